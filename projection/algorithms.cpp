#include "projection/algorithms.h"

#include "projection/projector.h"

namespace dvrx::projection {

void registerAlgorithms(AlgorithmRegistry& registry) {
    for (SegmentModel m : {SegmentModel::Gouraud, SegmentModel::FaceData, SegmentModel::FaceColor,
                           SegmentModel::Texture}) {
        registry.provide(modelName(m),
                         [m](const Scene& scene, const Camera& camera,
                                    const RenderOptions& opt) {
                             ProjectionOptions p;
                             p.model = m;
                             p.order = opt.backToFront ? Order::BackToFront : Order::FrontToBack;
                             return renderProjection(scene, camera, opt, p);
                         });
    }
}

} // namespace dvrx::projection
