#pragma once
/// \file algorithms.h
/// Registers the ray-order algorithms of this library with the shared registry.

#include "core/algorithm.h"

namespace dvrx::raycast {

void registerAlgorithms(AlgorithmRegistry& registry);

} // namespace dvrx::raycast
