#include "raycast/algorithms.h"

#include "raycast/ray_exact.h"

namespace dvrx::raycast {

void registerAlgorithms(AlgorithmRegistry& registry) {
    registry.provide("ray-exact", renderRayExact);
}

} // namespace dvrx::raycast
