#include "raycast/ray_exact.h"

#include <array>
#include <chrono>
#include <string>
#include <vector>

#include "core/render_harness.h"
#include "core/render_image.h"
#include "raycast/exact_trace.h"

namespace dvrx::raycast {

RenderResult renderRayExact(const Volume& volume, const Camera& camera, const RenderOptions& opt) {
    const auto start = std::chrono::steady_clock::now();
    throwIfCancelled(opt);
    const int width = camera.imageWidth(), height = camera.imageHeight();

    // Output channels: R, G, B, A, then one per requested metric (core/render_image.h).
    RenderResult result;
    result.image = LayeredImage(width, height);
    const RenderImageWriter output(result.image, opt.metrics, opt.exactAlphaOut);

    const ExactSegmentIntegrator integrator(volume.tf);
    const CellWindow* window = volume.window.coversAll(volume.grid) ? nullptr : &volume.window;

    enum { kSegments, kHit, kEarly, kQuad, kCounts };
    auto makeScratch = [] {
        // Per-tile scratch: reserved once, reused by every ray of the tile.
        ExactScratch scratch;
        scratch.splits.reserve(64);
        scratch.pieces.reserve(64);
        return scratch;
    };
    const auto counts = renderTiles<kCounts>(
        width, height, 16, opt, makeScratch,
        [&](const Tile& tile, ExactScratch& scratch, std::array<int64_t, kCounts>& tileCounts) {
            // Segment lists only when a visitor asks for them (SPEC §5 Memory): one ray's worth.
            std::vector<Segment> raySegments;
            std::vector<Segment>* const keep = opt.segmentVisitor ? &raySegments : nullptr;
            int64_t tSegments = 0, tHit = 0, tEarly = 0, tQuad = 0;
            for (int y = tile.y0; y < tile.y1; ++y)
                for (int x = tile.x0; x < tile.x1; ++x) {
                    raySegments.clear();
                    const ExactRayResult r = traceExactRay(
                        volume.grid, integrator, camera.pixelRay(x, y), opt, scratch, keep, window,
                        opt.metricFront
                            ? opt.metricFront->data() + 2 * (size_t(y) * size_t(width) + size_t(x))
                            : nullptr);
                    if (keep)
                        for (const Segment& s : raySegments)
                            opt.segmentVisitor(SegmentRecord{x, y, s});
                    output.store(x, y, r.rgba, r.metrics);
                    tSegments += r.segments;
                    tHit += r.hit ? 1 : 0;
                    tEarly += r.terminatedEarly ? 1 : 0;
                    tQuad += r.quadratureEvals;
                }
            tileCounts = {tSegments, tHit, tEarly, tQuad};
        });

    result.stats["segments"] = double(counts[kSegments]);
    result.stats["rays_hit"] = double(counts[kHit]);
    result.stats["rays_terminated_early"] = double(counts[kEarly]);
    result.stats["quadrature_evals"] = double(counts[kQuad]);
    result.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
}

} // namespace dvrx::raycast
