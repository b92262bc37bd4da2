#pragma once
/// \file algorithms.h
/// Registers the cell-projection algorithms of this library with the shared registry.

#include "core/algorithm.h"
#include "projection/visibility_order.h"

namespace dvrx::projection {

/// Attach proj-gouraud, proj-face-data, proj-face-color and proj-texture. Each run composites
/// front to back, or back to front when RenderOptions::backToFront (both give the same image).
void registerAlgorithms(AlgorithmRegistry& registry);

} // namespace dvrx::projection
