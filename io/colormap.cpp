#include "io/colormap.h"

#include <algorithm>
#include <cmath>
#include <span>

#include "core/error.h"

namespace dvrx {

namespace {

using Rgb8 = std::array<unsigned char, 3>;

// Each map is a list of sRGB byte anchors at equal spacing over [0, 1]; lookups interpolate
// linearly between neighbouring anchors (in sRGB byte space, as matplotlib does).

/// The paper's rainbow: HSV hue from 240° (blue) down to 0° (red) at full saturation and value.
constexpr Rgb8 kRainbow[] = {{0, 0, 255}, {0, 255, 255}, {0, 255, 0}, {255, 255, 0}, {255, 0, 0}};

constexpr Rgb8 kGrey[] = {{0, 0, 0}, {255, 255, 255}};

/// matplotlib's viridis sampled at 16 equally spaced points (i / 15).
constexpr Rgb8 kViridis[] = {
    {0x44, 0x01, 0x54}, {0x48, 0x1a, 0x6c}, {0x47, 0x2f, 0x7d}, {0x41, 0x44, 0x87},
    {0x39, 0x56, 0x8c}, {0x31, 0x68, 0x8e}, {0x2a, 0x78, 0x8e}, {0x23, 0x88, 0x8e},
    {0x1f, 0x98, 0x8b}, {0x22, 0xa8, 0x84}, {0x35, 0xb7, 0x79}, {0x54, 0xc5, 0x68},
    {0x7a, 0xd1, 0x51}, {0xa5, 0xdb, 0x36}, {0xd2, 0xe2, 0x1b}, {0xfd, 0xe7, 0x25}};

/// Blue–white–red: ColorBrewer's 11-class RdBu, reversed (blue for negative differences),
/// with the neutral centre (f = 0.5, a difference of zero) made pure white.
constexpr Rgb8 kDiverging[] = {{0x05, 0x30, 0x61}, {0x21, 0x66, 0xac}, {0x43, 0x93, 0xc3},
                               {0x92, 0xc5, 0xde}, {0xd1, 0xe5, 0xf0}, {0xff, 0xff, 0xff},
                               {0xfd, 0xdb, 0xc7}, {0xf4, 0xa5, 0x82}, {0xd6, 0x60, 0x4d},
                               {0xb2, 0x18, 0x2b}, {0x67, 0x00, 0x1f}};

std::span<const Rgb8> anchors(ColorMapKind k) {
    switch (k) {
    case ColorMapKind::Rainbow:
        return kRainbow;
    case ColorMapKind::Grey:
        return kGrey;
    case ColorMapKind::Viridis:
        return kViridis;
    case ColorMapKind::Diverging:
        return kDiverging;
    }
    return kGrey;
}

} // namespace

ColorMapKind parseColorMap(const std::string& name) {
    if (name == "rainbow")
        return ColorMapKind::Rainbow;
    if (name == "grey" || name == "gray")
        return ColorMapKind::Grey;
    if (name == "viridis")
        return ColorMapKind::Viridis;
    if (name == "diverging")
        return ColorMapKind::Diverging;
    throw InputError("", "--colormap", name,
                     "unknown colour map (rainbow, grey, viridis, diverging)");
}

std::string colorMapName(ColorMapKind k) {
    switch (k) {
    case ColorMapKind::Rainbow:
        return "rainbow";
    case ColorMapKind::Grey:
        return "grey";
    case ColorMapKind::Viridis:
        return "viridis";
    case ColorMapKind::Diverging:
        return "diverging";
    }
    return "?";
}

std::array<unsigned char, 3> colorMapLookup(ColorMapKind k, double f) {
    const std::span<const Rgb8> table = anchors(k);
    if (!(f > 0.0)) // also catches NaN
        f = 0.0;
    f = std::min(f, 1.0);
    const double position = f * double(table.size() - 1);
    const size_t i = std::min(size_t(position), table.size() - 2);
    const double t = position - double(i);
    Rgb8 out{};
    for (int c = 0; c < 3; ++c) {
        const double value = (1.0 - t) * table[i][c] + t * table[i + 1][c];
        out[c] = static_cast<unsigned char>(std::lround(std::clamp(value, 0.0, 255.0)));
    }
    return out;
}

} // namespace dvrx
