// Image-only proj-face-data and proj-face-color project a brick whose vertices all hold one value
// as one box (docs/projection.md, "Uniform bricks"): its image must equal the cell-by-cell
// projection's to rounding, watertight, on views where pixel centres lie on the bricks' planes and
// edges (the pixels left to the cells) and on oblique and perspective ones; and the image-only path
// without uniform bricks must give the bits of the measured render.

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <string>

#include "core/camera.h"
#include "core/metrics.h"
#include "projection/projector.h"
#include "tests/test_support.h"

using namespace dvrx;

namespace {

// 12³ cells in bricks of 4: a piecewise-constant field (three values split at the cell planes
// x = 4 and z = 8, so most bricks hold one value) with a ramp in the bricks at y ≥ 8.
Grid uniformBrickGrid() {
    return test::makeGrid({13, 13, 13}, {1, 1, 1}, {0, 0, 0}, [](int i, int j, int k) {
        double v = i <= 4 ? 0.25 : 0.6;
        if (k >= 8)
            v += 0.2;
        if (j >= 9)
            v += 0.03 * (i + k);
        return v;
    });
}

RenderResult renderImageOnly(const Volume& volume, const Camera& camera, SegmentModel model,
                             bool uniform, projection::Order order, bool measure = false) {
    RenderOptions opt;
    opt.threads = 2;
    opt.metrics = measure ? MetricSet::all() : MetricSet::none();
    projection::ProjectionOptions p;
    p.model = model;
    p.brickSize = 4;
    p.tileSize = 16; // bricks straddle tiles
    p.order = order;
    p.uniformBricks = uniform;
    return projection::renderProjection(volume, camera, opt, p);
}

double maxRgbaDifference(const RenderResult& a, const RenderResult& b) {
    double m = 0.0;
    for (const char* c : {"R", "G", "B", "A"}) {
        const auto& x = a.image.channel(c);
        const auto& y = b.image.channel(c);
        for (size_t i = 0; i < x.size(); ++i)
            m = std::max(m, double(std::abs(x[i] - y[i])));
    }
    return m;
}

bool sameRgbaBits(const RenderResult& a, const RenderResult& b) {
    for (const char* c : {"R", "G", "B", "A"})
        if (a.image.channel(c) != b.image.channel(c))
            return false;
    return true;
}

} // namespace

TEST_CASE("uniform bricks projected as one box equal their cells' projection",
          "[projection][uniform]") {
    const Grid grid = uniformBrickGrid();
    const TransferFunction tf = TransferFunction::fromSigma(
        {{0.0, 0.9, 0.5, 0.2, 0.3}, {0.5, 0.2, 0.8, 0.4, 0.9}, {1.6, 0.9, 0.9, 0.1, 1.4}});
    const Volume volume{grid, tf};
    struct View {
        std::string name;
        Camera camera;
        bool edgePixels; // pixel centres on brick planes: some pixels must go to the cells
    };
    const std::vector<View> views = {
        {"orthographic oblique",
         Camera::fromOrbit(Projection::Orthographic, OrbitView{30, 20, 0, 1}, grid.boundsLower(),
                           grid.boundsUpper(), 41, 37),
         false},
        {"perspective oblique",
         Camera::fromOrbit(Projection::Perspective, OrbitView{-35, 25, 0, 1}, grid.boundsLower(),
                           grid.boundsUpper(), 39, 33),
         false},
        // Pixels of one world unit centred on integer x, y: the rays at x = 4, 8 run inside
        // brick faces, those at (4, 4) along brick edges.
        {"along -z, centres on brick planes",
         Camera::fromExplicit(Projection::Orthographic,
                              ExplicitView{{6, 6, 40}, {6, 6, 0}, {0, 1, 0}, 13, 30}, 13, 13),
         true},
        // Along the diagonal through the brick corner (4, 4, 4) and (8, 8, 8).
        {"diagonal through brick corners",
         Camera::fromExplicit(Projection::Orthographic,
                              ExplicitView{{30, 30, 30}, {6, 6, 6}, {0, 0, 1}, 18, 30}, 19, 19),
         false},
    };
    for (const SegmentModel model :
         {SegmentModel::FaceData, SegmentModel::FaceColor, SegmentModel::RegularColor})
        for (const View& v : views)
            for (const projection::Order order :
                 {projection::Order::FrontToBack, projection::Order::BackToFront}) {
                INFO((model == SegmentModel::FaceData    ? "proj-face-data, "
                      : model == SegmentModel::FaceColor ? "proj-face-color, "
                                                         : "proj-texture, ")
                     << v.name
                     << (order == projection::Order::FrontToBack ? ", front to back"
                                                                 : ", back to front"));
                const RenderResult boxes = renderImageOnly(volume, v.camera, model, true, order);
                const RenderResult cells = renderImageOnly(volume, v.camera, model, false, order);
                CHECK(boxes.stats.at("bricks_uniform") > 0);
                CHECK(cells.stats.count("bricks_uniform") == 0);
                CHECK(boxes.stats.at("fragments") < cells.stats.at("fragments"));
                for (const RenderResult* r : {&boxes, &cells}) {
                    CHECK(r->stats.at("holes") == 0);
                    CHECK(r->stats.at("overlaps") == 0);
                }
                if (v.edgePixels)
                    CHECK(boxes.stats.at("uniform_edge_pixels") > 0);
                CHECK(maxRgbaDifference(boxes, cells) <= 1e-6);
                // Some pixel sees the volume at all.
                const auto& A = boxes.image.channel("A");
                CHECK(*std::max_element(A.begin(), A.end()) > 0.1f);
                // Without uniform bricks the image-only path composites the measured render's
                // fragments: the same bits.
                const RenderResult measured =
                    renderImageOnly(volume, v.camera, model, true, order, true);
                CHECK(measured.stats.count("bricks_uniform") == 0);
                CHECK(sameRgbaBits(cells, measured));
            }
}
