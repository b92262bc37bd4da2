#pragma once
/// \file colormap.h
/// Colour maps for metric previews (SPEC §7): the paper's rainbow and grey scale, a perceptual
/// map (viridis) and a diverging map centred on zero for differences.

#include <array>
#include <string>
#include <vector>

namespace dvrx {

enum class ColorMapKind { Rainbow, Grey, Viridis, Diverging };

/// Parse "rainbow", "grey" (or "gray"), "viridis", "diverging"; throws InputError.
ColorMapKind parseColorMap(const std::string& name);
std::string colorMapName(ColorMapKind k);

/// sRGB bytes for f ∈ [0, 1] (clamped). For Diverging, f = 0.5 is the neutral centre.
std::array<unsigned char, 3> colorMapLookup(ColorMapKind k, double f);

} // namespace dvrx
