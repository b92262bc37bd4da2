#pragma once
/// \file renderers.h
/// The registry of every built algorithm: the ray caster's and the projector's. The one place
/// that names both (raycast/ and projection/ never see each other; crossval/ sees them only
/// through AlgorithmInfo).

#include "core/algorithm.h"

namespace dvrx {

/// Every algorithm of the catalogue with its renderer attached. Built once, on first use
/// (thread-safe).
const AlgorithmRegistry& builtAlgorithms();

} // namespace dvrx
