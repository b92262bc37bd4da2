#include "raycast/ray_exact.h"

#include <atomic>
#include <chrono>
#include <string>
#include <vector>

#include "core/parallel.h"
#include "core/progress.h"
#include "core/render_image.h"
#include "raycast/exact_trace.h"

namespace dvrx::raycast {

RenderResult renderRayExact(const Volume& volume, const Camera& camera, const RenderOptions& opt) {
    const auto start = std::chrono::steady_clock::now();
    const int width = camera.imageWidth(), height = camera.imageHeight();

    // Output channels: R, G, B, A, then one per requested metric (core/render_image.h).
    RenderResult result;
    result.image = LayeredImage(width, height);
    const RenderImageWriter output(result.image, opt.metrics);

    const ExactSegmentIntegrator integrator(volume.tf);
    ExactRayOptions rayOpt;
    rayOpt.threshold = opt.threshold;
    rayOpt.measureMetrics = !opt.metrics.empty();
    rayOpt.earlyExit = opt.earlyExit;

    std::atomic<int64_t> segments{0}, raysHit{0}, raysEarly{0}, quadEvals{0};
    parallelFor2D(width, height, 16, opt.threads, [&](const Tile& tile) {
        // Per-tile scratch: reserved once, reused by every ray of the tile.
        ExactScratch scratch;
        scratch.splits.reserve(64);
        scratch.pieces.reserve(64);
        // Segment lists only when a visitor asks for them (SPEC §5 Memory): one ray's worth.
        std::vector<Segment> raySegments;
        std::vector<Segment>* const keep = opt.segmentVisitor ? &raySegments : nullptr;
        int64_t tSegments = 0, tHit = 0, tEarly = 0, tQuad = 0;
        for (int y = tile.y0; y < tile.y1; ++y)
            for (int x = tile.x0; x < tile.x1; ++x) {
                raySegments.clear();
                const ExactRayResult r = traceExactRay(
                    volume.grid, integrator, camera.pixelRay(x, y), rayOpt, scratch, keep);
                if (keep)
                    for (const Segment& s : raySegments)
                        opt.segmentVisitor(SegmentRecord{x, y, s});
                output.store(x, y, r.rgba, r.metrics);
                tSegments += r.segments;
                tHit += r.hit ? 1 : 0;
                tEarly += r.terminatedEarly ? 1 : 0;
                tQuad += r.quadratureEvals;
            }
        segments += tSegments;
        raysHit += tHit;
        raysEarly += tEarly;
        quadEvals += tQuad;
        if (opt.progress)
            opt.progress->add(int64_t(tile.x1 - tile.x0) * (tile.y1 - tile.y0));
    });

    result.stats["segments"] = double(segments.load());
    result.stats["rays_hit"] = double(raysHit.load());
    result.stats["rays_terminated_early"] = double(raysEarly.load());
    result.stats["quadrature_evals"] = double(quadEvals.load());
    result.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
}

} // namespace dvrx::raycast
