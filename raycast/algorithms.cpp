#include "raycast/algorithms.h"

#include "raycast/ray_caster.h"
#include "raycast/ray_exact.h"

namespace dvrx::raycast {

void registerAlgorithms(AlgorithmRegistry& registry) {
    registry.provide("ray-exact", renderRayExact);
    for (SegmentModel model : {SegmentModel::FaceData, SegmentModel::FaceColor,
                               SegmentModel::Regular, SegmentModel::RegularColor})
        registry.provide(
            std::string(algorithmName(model)),
            [model](const Scene& scene, const Camera& camera, const RenderOptions& opt) {
                return renderRayCaster(scene, camera, opt, model);
            });
}

} // namespace dvrx::raycast
