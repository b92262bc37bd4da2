#include "projection/algorithms.h"

#include "projection/projector.h"

namespace dvrx::projection {

void registerAlgorithms(AlgorithmRegistry& registry) {
    // Every cell-projection entry of the catalogue.
    for (const AlgorithmInfo& a : algorithmCatalog()) {
        if (a.basis != Basis::CellProjection)
            continue;
        const SegmentModel m = a.model;
        registry.provide(
            a.name, [m](const Volume& volume, const Camera& camera, const RenderOptions& opt) {
                ProjectionOptions p;
                p.model = m;
                p.order = opt.backToFront ? Order::BackToFront : Order::FrontToBack;
                if (!opt.segmentVisitor)
                    return renderProjection(volume, camera, opt, p);
                // The projection basis streamed as SegmentRecords (SPEC §5): one per fragment,
                // cell by cell in visibility order.
                const auto& visit = opt.segmentVisitor;
                const FragmentVisitor forward = [&visit](const Fragment& f) {
                    visit(SegmentRecord{
                        f.x, f.y, Segment{f.cell, f.tIn, f.tOut, f.sIn, f.sOut, f.alpha, f.color}});
                };
                return renderProjection(volume, camera, opt, p, forward);
            });
    }
}

} // namespace dvrx::projection
