#pragma once
/// \file algorithms.h
/// Registers the cell-projection algorithms of this library with the shared registry.

#include "core/algorithm.h"
#include "projection/visibility_order.h"

namespace dvrx::projection {

/// Attach proj-gouraud, proj-face-data, proj-face-color and proj-texture, compositing in
/// `order` (front to back by default; both orders give the same image).
void registerAlgorithms(AlgorithmRegistry& registry, Order order = Order::FrontToBack);

} // namespace dvrx::projection
