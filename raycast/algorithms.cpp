#include "raycast/algorithms.h"

#include "raycast/ray_caster.h"
#include "raycast/ray_exact.h"

namespace dvrx::raycast {

void registerAlgorithms(AlgorithmRegistry& registry) {
    // Every ray-order entry of the catalogue: ray-exact has its own tracer, the other models
    // are the ray caster's.
    for (const AlgorithmInfo& a : algorithmCatalog()) {
        if (a.basis != Basis::Ray)
            continue;
        if (a.model == SegmentModel::Exact) {
            registry.provide(a.name, renderRayExact);
            continue;
        }
        const SegmentModel model = a.model;
        registry.provide(
            a.name, [model](const Volume& volume, const Camera& camera, const RenderOptions& opt) {
                return renderRayCaster(volume, camera, opt, model);
            });
    }
}

} // namespace dvrx::raycast
