// proj-face-data integrates a cell's fragments in batches (DataSegmentBatch) and reads corner
// positions from a per-brick lattice: every fragment must carry integrateDataSegment of its own
// (length, sIn, sOut), bit for bit, the single-segment reference, and the image must be the
// fragments composited front to back.

#include <catch2/catch.hpp>

#include <map>
#include <mutex>
#include <optional>

#include "core/camera.h"
#include "core/segment.h"
#include "core/segment_models.h"
#include "io/generators.h"
#include "projection/projector.h"

using namespace dvrx;

TEST_CASE("batched proj-face-data fragments equal the single-segment integral bit for bit",
          "[projection][dense]") {
    const Grid grid = generateVolume("marschner-lobb", glm::ivec3(13, 11, 12),
                                     {{"fm", 6}, {"alpha", 0.25}}, std::nullopt, std::nullopt);
    // Dense TF (σ > 0 over most values) and a transparent stretch, so that both the batch's
    // kept and its rejected segments occur.
    const TransferFunction tf = TransferFunction::fromSigma({{0.0, 0.0, 0.0, 0.0, 0.0},
                                                             {0.2, 0.1, 0.2, 0.6, 0.0},
                                                             {0.5, 0.9, 0.9, 0.9, 0.4},
                                                             {1.0, 1.0, 0.4, 0.1, 1.2}});
    const Volume volume{grid, tf};
    for (const Projection proj : {Projection::Orthographic, Projection::Perspective}) {
        const Camera cam = Camera::fromOrbit(proj, OrbitView{30, 20, 0, 1}, grid.boundsLower(),
                                             grid.boundsUpper(), 37, 29);
        RenderOptions opt;
        opt.threads = 2;
        opt.metrics = MetricSet::none();
        opt.earlyExit = false;
        projection::ProjectionOptions p;
        p.model = SegmentModel::FaceData;
        p.tileSize = 8;  // cells straddle tiles
        p.brickSize = 3; // partial bricks on every axis
        std::mutex mu;
        int64_t fragments = 0, mismatches = 0;
        std::map<std::pair<int, int>, Rgba> composited;
        const projection::FragmentVisitor visit = [&](const projection::Fragment& f) {
            const SegmentColor ref = integrateDataSegment(tf, f.tOut - f.tIn, f.sIn, f.sOut);
            std::lock_guard<std::mutex> lock(mu);
            ++fragments;
            if (!(f.alpha == ref.alpha && f.color == ref.color))
                ++mismatches;
            compositeFrontToBack(composited[{f.x, f.y}], f.alpha, f.color);
        };
        const RenderResult r = projection::renderProjection(volume, cam, opt, p, visit);
        INFO((proj == Projection::Orthographic ? "orthographic" : "perspective"));
        CHECK(fragments > 1000);
        CHECK(mismatches == 0);
        CHECK(r.stats.at("holes") == 0);
        CHECK(r.stats.at("overlaps") == 0);
        const auto& A = r.image.channel("A");
        int64_t pixelMismatches = 0;
        for (const auto& [xy, acc] : composited)
            pixelMismatches += A[size_t(xy.second) * size_t(cam.imageWidth()) + size_t(xy.first)] !=
                                       float(acc.alpha)
                                   ? 1
                                   : 0;
        CHECK(pixelMismatches == 0);
    }
}
