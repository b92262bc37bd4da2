// The ray caster's dense-volume paths (docs/raycast.md, "Dense volumes"): uniform bricks
// integrated as one constant segment over the ray's chord through them (ray-regular and
// ray-face-data image renders), and direct sampling that follows each sample's cell plane by
// plane without brick tests when no brick is empty. Each image render is checked against the
// render with exact counters (--stats), which walks and composites cell by cell with none of
// these shortcuts, and ray-face-data against ray-exact where its model is exact.

#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "core/camera.h"
#include "io/scene.h"
#include "raycast/ray_caster.h"
#include "raycast/ray_exact.h"
#include "tests/test_scene.h"
#include "tests/test_support.h"

using namespace dvrx;
using namespace dvrx::raycast;

namespace dense_test {

double maxRgbaDiff(const RenderResult& a, const RenderResult& b) {
    double m = 0;
    for (const char* c : {"R", "G", "B", "A"}) {
        const auto& x = a.image.channel(c);
        const auto& y = b.image.channel(c);
        for (size_t i = 0; i < x.size(); ++i)
            m = std::max(m, std::abs(double(x[i]) - double(y[i])));
    }
    return m;
}

double maxAlpha(const RenderResult& r) {
    double m = 0;
    for (float a : r.image.channel("A"))
        m = std::max(m, double(a));
    return m;
}

/// A 33³ grid that is 0 for x ≤ 12 and a ramp in x beyond — uniform bricks beside a field
/// that is linear along every segment, so that ray-face-data is exact there — and, with
/// `block`, one constant block (value 0.6) in the far corner, uniform inside, with trilinear
/// mixtures around it.
Grid stepRampGrid(bool block) {
    return test::makeGrid({33, 33, 33}, {1, 1, 1}, {0, 0, 0}, [block](int i, int j, int k) {
        if (block && i >= 24 && j >= 24 && k >= 24)
            return 0.6;
        return i <= 12 ? 0.0 : (i - 12) / 40.0;
    });
}

struct View {
    const char* name;
    Camera camera;
};

std::vector<View> views(const Grid& g, int size) {
    const glm::dvec3 lo = g.boundsLower(), hi = g.boundsUpper();
    const glm::dvec3 c = 0.5 * (lo + hi);
    return {
        {"oblique",
         Camera::fromOrbit(Projection::Orthographic, {30, 20, 0, 1}, lo, hi, size, size)},
        {"perspective",
         Camera::fromOrbit(Projection::Perspective, {-40, 25, 10, 1}, lo, hi, size, size)},
        {"axis-aligned",
         Camera::fromOrbit(Projection::Orthographic, {90, 0, 0, 1}, lo, hi, size, size)},
        // Rays along −z through the vertices' x and y (pixel centres on integer x, y): along
        // cell edges, through the faces of uniform bricks.
        {"edges", Camera::fromExplicit(Projection::Orthographic,
                                       {glm::dvec3(c.x + 0.5, c.y + 0.5, hi.z + 40),
                                        glm::dvec3(c.x + 0.5, c.y + 0.5, c.z),
                                        {0, 1, 0},
                                        double(size),
                                        30.0},
                                       size, size)},
    };
}

} // namespace dense_test

TEST_CASE("uniform bricks in one segment: image renders equal the cell-by-cell ones",
          "[raycast][dense]") {
    // Translucent (most rays reach the exit) and opaque (most stop early, inside uniform
    // bricks too), both with σ > 0 at every value: no brick is empty, many are uniform.
    const Grid grid = dense_test::stepRampGrid(true);
    const TransferFunction translucent = TransferFunction::fromSigma(
        {{0.0, 0.2, 0.3, 0.9, 0.02}, {0.5, 0.9, 0.6, 0.1, 0.08}, {1.0, 1.0, 1.0, 1.0, 0.1}});
    const TransferFunction opaque = TransferFunction::fromSigma(
        {{0.0, 0.2, 0.3, 0.9, 0.5}, {0.5, 0.9, 0.6, 0.1, 1.5}, {1.0, 1.0, 1.0, 1.0, 2.0}});
    for (const TransferFunction* tf : {&translucent, &opaque}) {
        const Scene scene = test::makeScene(grid, *tf, 32, 32);
        for (const dense_test::View& v : dense_test::views(scene.grid, 32))
            for (SegmentModel model :
                 {SegmentModel::FaceData, SegmentModel::Regular, SegmentModel::RegularColor})
                for (double step : {0.0, 0.37})
                    for (int brick : {2, 4}) { // the default here, and the one above 64³
                        if (step != 0.0 && model == SegmentModel::FaceData)
                            continue;
                        INFO((tf == &opaque ? "opaque " : "translucent ")
                             << v.name << " " << algorithmName(model) << " step " << step
                             << " bricks " << brick);
                        RenderOptions image;
                        image.threads = 2;
                        image.step = step;
                        image.metrics = MetricSet::none();
                        RenderOptions walked = image;
                        walked.fullStats = true;
                        const RenderResult a =
                            RayCaster(scene.volume(), v.camera, image, model, brick).render();
                        const RenderResult w =
                            RayCaster(scene.volume(), v.camera, walked, model, brick).render();
                        CHECK(dense_test::maxAlpha(w) > 0.2);
                        CHECK(dense_test::maxRgbaDiff(a, w) <= 1e-6);
                        CHECK(a.stats.at("rays_hit") == w.stats.at("rays_hit"));
                        CHECK(a.stats.at("bricks_nonempty") == a.stats.at("bricks_total"));
                        if (tf == &opaque)
                            continue;
                        // The shortcut was taken: fewer segments integrated than cells walked.
                        CHECK(a.stats.at("cells_visited") <
                              (brick == 2 ? 0.95 : 0.8) * w.stats.at("cells_visited"));
                        if (model != SegmentModel::FaceData) {
                            // Every sample is counted, merged or not (ties on brick faces
                            // aside). (Where rays stop early the counts differ anyway: the
                            // walked render finishes the cell, a merged brick counts it all.)
                            CHECK(std::abs(a.stats.at("samples") - w.stats.at("samples")) <=
                                  0.001 * w.stats.at("samples"));
                        }
                    }
    }
}

TEST_CASE("ray-face-data through uniform bricks equals ray-exact where the field is linear",
          "[raycast][dense]") {
    // The step-ramp field is constant or linear in x inside every cell, so the data model is
    // exact and the merged segments must give ray-exact's image (docs/segment_models.md).
    const Scene scene = test::makeScene(
        dense_test::stepRampGrid(false),
        TransferFunction::fromSigma({{0.0, 0.2, 0.3, 0.9, 0.03}, {1.0, 1.0, 0.6, 0.1, 0.3}}), 24,
        24);
    for (const dense_test::View& v : dense_test::views(scene.grid, 24)) {
        INFO(v.name);
        RenderOptions opt;
        opt.threads = 2;
        opt.metrics = MetricSet::none();
        const RenderResult exact = renderRayExact(scene.volume(), v.camera, opt);
        const RenderResult fd =
            renderRayCaster(scene.volume(), v.camera, opt, SegmentModel::FaceData);
        CHECK(dense_test::maxAlpha(exact) > 0.3);
        CHECK(dense_test::maxRgbaDiff(exact, fd) <= 1e-6);
    }
}

TEST_CASE("direct sampling of a volume without empty bricks equals the walked render",
          "[raycast][dense]") {
    // Every brick visible and varying: the regular models' image render follows the samples'
    // cells plane by plane and asks no brick; it must give the walked render's image and
    // sample count, also where samples fall exactly on cell faces (h = 1 along the edges).
    const Scene scene = test::makeScene(
        test::makeGrid({17, 15, 13}, {1, 1, 1.5}, {0, 0, 0},
                       [](int i, int j, int k) {
                           return 0.5 + 0.45 * std::sin(0.7 * i + 0.3 * j) * std::cos(0.5 * k);
                       }),
        TransferFunction::fromSigma(
            {{0.0, 0.9, 0.2, 0.1, 0.05}, {0.5, 0.2, 0.9, 0.1, 0.3}, {1.0, 0.1, 0.6, 1.0, 0.1}}),
        28, 28);
    for (const dense_test::View& v : dense_test::views(scene.grid, 28))
        for (SegmentModel model : {SegmentModel::Regular, SegmentModel::RegularColor})
            for (double step : {1.0, 0.37}) {
                INFO(v.name << " " << algorithmName(model) << " step " << step);
                RenderOptions image;
                image.threads = 2;
                image.step = step;
                image.metrics = MetricSet::none();
                RenderOptions walked = image;
                walked.fullStats = true;
                const RenderResult a = renderRayCaster(scene.volume(), v.camera, image, model);
                const RenderResult w = renderRayCaster(scene.volume(), v.camera, walked, model);
                CHECK(dense_test::maxAlpha(w) > 0.2);
                CHECK(dense_test::maxRgbaDiff(a, w) <= 1e-6);
                CHECK(a.stats.at("samples") == w.stats.at("samples"));
                CHECK(a.stats.at("embree_queries") == 0);
            }
}
