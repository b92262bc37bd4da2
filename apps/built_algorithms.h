#pragma once
/// \file built_algorithms.h
/// The registry of every built algorithm: the ray caster's and the projector's. The one place
/// that names both (raycast/ and projection/ never see each other; crossval/ sees them only
/// through AlgorithmInfo). Header-only so that the dvrx command and the tests share it.

#include "core/algorithm.h"
#include "projection/algorithms.h"
#include "raycast/algorithms.h"

namespace dvrx::app {

/// Built once, on first use (thread-safe static).
inline const AlgorithmRegistry& builtAlgorithms() {
    static const AlgorithmRegistry reg = [] {
        AlgorithmRegistry r;
        raycast::registerAlgorithms(r);
        projection::registerAlgorithms(r);
        return r;
    }();
    return reg;
}

} // namespace dvrx::app
