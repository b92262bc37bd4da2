// The four ray-caster models against ray-exact: ray-face-data is exact on a ramp with a linear
// TF; ray-regular converges at the documented order 2; empty-space skipping and early
// termination change nothing they must not; 1 and N threads are bit-identical.

#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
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

namespace {

using test::makeGrid;
using test::makeScene;

/// ramp in x over a 9×7×6 grid (values 0…1, exact in float32), linear TF in one piece.
Scene rampScene(int size) {
    return makeScene(
        makeGrid({9, 7, 6}, {0.5, 0.75, 0.6}, {1e5, -20, 3},
                 [](int i, int, int) { return i / 8.0; }),
        TransferFunction::fromSigma({{0.0, 0.9, 0.2, 0.1, 0.3}, {1.0, 0.1, 0.6, 1.0, 2.5}}), size,
        size);
}

/// A ball of σ > 0 in empty space: distance from the centre of a 41³ grid, opaque inside
/// radius 7 (most bricks empty).
Scene ballScene(int size) {
    return makeScene(
        makeGrid({41, 41, 41}, {1, 1, 1}, {0, 0, 0},
                 [](int i, int j, int k) {
                     const double x = i - 20, y = j - 20, z = k - 20;
                     return std::sqrt(x * x + y * y + z * z) / 20.0;
                 }),
        TransferFunction::fromSigma({{0.0, 1, 0.5, 0.2, 0.4}, {0.35, 0.2, 0.5, 1, 0.0}}), size,
        size);
}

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

double rmsRgbaDiff(const RenderResult& a, const RenderResult& b) {
    double s = 0;
    size_t n = 0;
    for (const char* c : {"R", "G", "B", "A"}) {
        const auto& x = a.image.channel(c);
        const auto& y = b.image.channel(c);
        for (size_t i = 0; i < x.size(); ++i, ++n)
            s += (double(x[i]) - double(y[i])) * (double(x[i]) - double(y[i]));
    }
    return std::sqrt(s / double(n));
}

void requireSameChannels(const RenderResult& a, const RenderResult& b,
                         const std::vector<std::string>& names) {
    for (const auto& n : names) {
        INFO("channel " << n);
        const auto& x = a.image.channel(n);
        const auto& y = b.image.channel(n);
        REQUIRE(x.size() == y.size());
        size_t bad = 0;
        for (size_t i = 0; i < x.size(); ++i)
            bad += x[i] != y[i] ? 1 : 0;
        CHECK(bad == 0);
    }
}

std::vector<std::string> metricChannels(const MetricSet& m) {
    std::vector<std::string> out;
    for (Metric x : m.list())
        out.push_back(metricChannel(x));
    return out;
}

} // namespace

TEST_CASE("ray-face-data equals ray-exact on a ramp with a linear TF", "[raycast][models]") {
    const Scene scene = rampScene(24);
    struct V {
        const char* name;
        Projection proj;
        OrbitView view;
    };
    for (const V& v : {V{"orthographic oblique", Projection::Orthographic, {30, 20, 0, 1}},
                       V{"perspective oblique", Projection::Perspective, {-40, 35, 10, 1.2}},
                       V{"axis-aligned z", Projection::Orthographic, {0, 0, 0, 1}},
                       V{"axis-aligned x, perspective", Projection::Perspective, {90, 0, 0, 1}}}) {
        INFO(v.name);
        const Camera camera = Camera::fromOrbit(v.proj, v.view, scene.grid.boundsLower(),
                                                scene.grid.boundsUpper(), 24, 24);
        RenderOptions opt;
        opt.threads = 2;
        opt.threshold = 0.3;
        const RenderResult exact = renderRayExact(scene.volume(), camera, opt);
        const RenderResult fd =
            renderRayCaster(scene.volume(), camera, opt, SegmentModel::FaceData);
        const double err = maxRgbaDiff(exact, fd);
        INFO("max |dRGBA| = " << err);
        CHECK(err <= 1e-6);
        CHECK(exact.image.channel("A")[24 * 12 + 12] > 0.1f);
        // The same cells, so ncells agree everywhere (no tie pixel here differs either).
        requireSameChannels(exact, fd, {"metrics.ncells", "metrics.reached"});
        const auto& va = exact.image.channel("metrics.vdist");
        const auto& vb = fd.image.channel("metrics.vdist");
        for (size_t i = 0; i < va.size(); ++i)
            REQUIRE(va[i] == Approx(vb[i]).margin(1e-5));
    }
}

TEST_CASE("ray-face-color equals ray-face-data where the TF is linear and σ is constant",
          "[raycast][models]") {
    // Constant σ and colour linear in v: classifying at the vertices and interpolating the
    // colour commutes with the linear TF, so both models integrate the same linear pieces.
    const Scene scene = makeScene(
        makeGrid({9, 7, 6}, {0.5, 0.75, 0.6}, {0, 0, 0},
                 [](int i, int j, int k) { return (i + j + k) / 19.0; }),
        TransferFunction::fromSigma({{0.0, 0.9, 0.2, 0.1, 0.8}, {1.0, 0.1, 0.6, 1.0, 0.8}}), 20,
        20);
    const Camera camera =
        Camera::fromOrbit(Projection::Orthographic, {25, 30, 0, 1}, scene.grid.boundsLower(),
                          scene.grid.boundsUpper(), 20, 20);
    RenderOptions opt;
    opt.threads = 1;
    const RenderResult a = renderRayCaster(scene.volume(), camera, opt, SegmentModel::FaceData);
    const RenderResult b = renderRayCaster(scene.volume(), camera, opt, SegmentModel::FaceColor);
    CHECK(maxRgbaDiff(a, b) <= 1e-6);
    requireSameChannels(a, b, {"metrics.ncells"});
}

TEST_CASE("ray-regular converges to ray-exact at order 2", "[raycast][models][order]") {
    // A smooth field (a ramp along a diagonal) and a linear TF: the only error is the
    // one-point (midpoint-like) rule of each sample; docs/segment_models.md derives order 2.
    // Steps 0.8 … 0.05 of the unit spacing, RMS of RGBA over the image.
    const Scene scene = makeScene(
        makeGrid({9, 9, 9}, {1, 1, 1}, {0, 0, 0},
                 [](int i, int j, int k) { return (i + 0.5 * j + 0.25 * k) / 14.0; }),
        TransferFunction::fromSigma({{0.0, 0.9, 0.2, 0.1, 0.05}, {1.0, 0.1, 0.6, 1.0, 0.6}}), 24,
        24);
    const Camera camera =
        Camera::fromOrbit(Projection::Orthographic, {33, 21, 0, 1.1}, scene.grid.boundsLower(),
                          scene.grid.boundsUpper(), 24, 24);
    RenderOptions opt;
    opt.threads = 2;
    opt.metrics = MetricSet::none();
    const RenderResult exact = renderRayExact(scene.volume(), camera, opt);
    for (SegmentModel model : {SegmentModel::Regular, SegmentModel::RegularColor}) {
        std::vector<double> logH, logE;
        for (double h : {0.8, 0.4, 0.2, 0.1, 0.05}) {
            opt.step = h;
            const RenderResult r = renderRayCaster(scene.volume(), camera, opt, model);
            const double e = rmsRgbaDiff(exact, r);
            logH.push_back(std::log(h));
            logE.push_back(std::log(e));
        }
        // Least-squares slope of log error over log step.
        double mh = 0, me = 0;
        for (size_t i = 0; i < logH.size(); ++i)
            mh += logH[i] / double(logH.size()), me += logE[i] / double(logE.size());
        double sxy = 0, sxx = 0;
        for (size_t i = 0; i < logH.size(); ++i)
            sxy += (logH[i] - mh) * (logE[i] - me), sxx += (logH[i] - mh) * (logH[i] - mh);
        const double order = sxy / sxx;
        INFO(algorithmName(model) << ": observed order " << order << ", errors "
                                  << std::exp(logE.front()) << " … " << std::exp(logE.back()));
        // With a linear TF, classifying before or after the trilinear interpolation is the
        // same, so ray-regular-color converges to ray-exact too, at the same order.
        CHECK(std::abs(order - 2.0) <= 0.15);
        WARN(algorithmName(model) << " observed order " << order);
    }
}

TEST_CASE("empty-space skipping changes neither colour nor metrics, and visits fewer cells",
          "[raycast][models][skip]") {
    const Scene scene = ballScene(32);
    const Camera camera =
        Camera::fromOrbit(Projection::Orthographic, {30, 20, 0, 1}, scene.grid.boundsLower(),
                          scene.grid.boundsUpper(), 32, 32);
    for (SegmentModel model : {SegmentModel::FaceData, SegmentModel::FaceColor,
                               SegmentModel::Regular, SegmentModel::RegularColor}) {
        for (const char* metrics : {"ncells,vdist,pdepth,nsamples,reached,first", "all"}) {
            INFO(algorithmName(model) << " metrics " << metrics);
            RenderOptions on;
            on.threads = 2;
            on.metrics = MetricSet::parse(metrics);
            RenderOptions off = on;
            off.emptySpaceSkipping = false;
            const RenderResult a = renderRayCaster(scene.volume(), camera, on, model);
            const RenderResult b = renderRayCaster(scene.volume(), camera, off, model);
            CHECK(maxRgbaDiff(a, b) <= 1e-6);
            requireSameChannels(a, b, metricChannels(on.metrics));
            CHECK(a.stats.at("cells_visited") < b.stats.at("cells_visited"));
            CHECK(a.stats.at("cells_skipped") > 0);
            CHECK(a.stats.at("bricks_nonempty") < a.stats.at("bricks_total"));
        }
    }
}

TEST_CASE("early termination changes RGBA by at most epsilon and metrics not at all",
          "[raycast][models][early]") {
    const Scene scene = makeScene(
        makeGrid({17, 17, 17}, {1, 1, 1}, {0, 0, 0},
                 [](int i, int j, int k) { return ((i * 7 + j * 3 + k * 5) % 11) / 10.0; }),
        TransferFunction::fromSigma({{0.0, 0.9, 0.2, 0.1, 2.0}, {1.0, 0.1, 0.6, 1.0, 6.0}}), 24,
        24);
    const Camera camera =
        Camera::fromOrbit(Projection::Perspective, {20, 30, 0, 1}, scene.grid.boundsLower(),
                          scene.grid.boundsUpper(), 24, 24);
    for (SegmentModel model : {SegmentModel::FaceData, SegmentModel::FaceColor,
                               SegmentModel::Regular, SegmentModel::RegularColor}) {
        INFO(algorithmName(model));
        RenderOptions on;
        on.threads = 2;
        on.threshold = 0.5;
        RenderOptions off = on;
        off.earlyExit = false;
        const RenderResult a = renderRayCaster(scene.volume(), camera, on, model);
        const RenderResult b = renderRayCaster(scene.volume(), camera, off, model);
        // ε, plus the float32 rounding of the stored image (2^-23 near A = 1).
        CHECK(maxRgbaDiff(a, b) <= kOpaqueEpsilon + 0x1p-23);
        requireSameChannels(a, b, metricChannels(on.metrics));
        CHECK(a.stats.at("rays_terminated_early") > 0);
        CHECK(b.stats.at("rays_terminated_early") == 0);
        CHECK(a.stats.at("cells_visited") < b.stats.at("cells_visited"));
    }
}

TEST_CASE("image-only ray-face-data stops early at the same segment as the walked render",
          "[raycast][models][early]") {
    // Image-only ray-face-data integrates its segments in batches and composites them after
    // (docs/raycast.md, "Batched segments"); the walk runs ahead of the compositing. The image
    // and the rays stopped early must be those of the render with exact counters (--stats),
    // which composites segment by segment, on an opaque field seen from three sides.
    const Scene scene = makeScene(
        makeGrid({17, 17, 17}, {1, 1, 1}, {0, 0, 0},
                 [](int i, int j, int k) { return ((i * 7 + j * 3 + k * 5) % 11) / 10.0; }),
        TransferFunction::fromSigma(
            {{0.0, 0.9, 0.2, 0.1, 0.0}, {0.3, 0.9, 0.2, 0.1, 0.0}, {1.0, 0.1, 0.6, 1.0, 12.0}}),
        32, 32);
    for (const OrbitView view :
         {OrbitView{20, 30, 0, 1}, OrbitView{-70, 10, 0, 1.5}, OrbitView{90, 0, 0, 1}}) {
        INFO("azimuth " << view.azimuth);
        const Camera camera =
            Camera::fromOrbit(Projection::Perspective, view, scene.grid.boundsLower(),
                              scene.grid.boundsUpper(), 32, 32);
        RenderOptions image;
        image.threads = 2;
        image.metrics = MetricSet::none();
        RenderOptions counted = image;
        counted.fullStats = true;
        for (int brick : {2, 4}) { // the default for this grid, and the one for larger grids
            INFO("bricks " << brick);
            const RenderResult a =
                RayCaster(scene.volume(), camera, image, SegmentModel::FaceData, brick).render();
            const RenderResult b =
                RayCaster(scene.volume(), camera, counted, SegmentModel::FaceData, brick).render();
            CHECK(a.stats.at("brick_size") == brick);
            CHECK(maxRgbaDiff(a, b) <= 1e-6);
            CHECK(a.stats.at("rays_terminated_early") == b.stats.at("rays_terminated_early"));
            CHECK(a.stats.at("rays_terminated_early") > 0.5 * a.stats.at("rays_hit"));
        }
    }
}

TEST_CASE("one thread and several threads give bit-identical images", "[raycast][models]") {
    const Scene scene =
        makeScene(makeGrid({12, 10, 9}, {1, 1, 1.5}, {0, 0, 0},
                           [](int i, int j, int k) {
                               return std::sin(i * 0.7 + j * 0.3) * std::cos(k * 0.5) * 0.5 + 0.5;
                           }),
                  TransferFunction::fromSigma({{0.0, 0.9, 0.2, 0.1, 0.0},
                                               {0.5, 0.2, 0.9, 0.1, 0.0},
                                               {0.5, 0.2, 0.9, 0.1, 1.5},
                                               {1.0, 0.1, 0.6, 1.0, 0.4}}),
                  40, 36);
    const Camera camera =
        Camera::fromOrbit(Projection::Perspective, {-25, 15, 5, 1}, scene.grid.boundsLower(),
                          scene.grid.boundsUpper(), 40, 36);
    for (SegmentModel model : {SegmentModel::FaceData, SegmentModel::FaceColor,
                               SegmentModel::Regular, SegmentModel::RegularColor}) {
        INFO(algorithmName(model));
        RenderOptions one;
        one.threads = 1;
        RenderOptions many = one;
        many.threads = 2;
        const RenderResult a = renderRayCaster(scene.volume(), camera, one, model);
        const RenderResult b = renderRayCaster(scene.volume(), camera, many, model);
        requireSameChannels(a, b, renderChannelNames(one.metrics));
    }
}

TEST_CASE("image-only renders (direct sampling, empty starts skipped) equal the measured ones",
          "[raycast][models][skip]") {
    // With no metric requested the regular models sample straight from their points and the
    // walk skips a ray's empty start without setting up its crossings (docs/raycast.md,
    // "Direct sampling"); with metrics every model walks cell by cell. The images must agree
    // (to float32 rounding) for oblique, perspective and axis-aligned views, including one whose
    // rays run along cell edges and whose samples fall exactly on cell faces (ties).
    const Scene scene = ballScene(40);
    const glm::dvec3 lo = scene.grid.boundsLower(), hi = scene.grid.boundsUpper();
    struct View {
        const char* name;
        Camera camera;
    };
    const glm::dvec3 c(20.5, 20.5, 20);
    const std::vector<View> views = {
        {"oblique", Camera::fromOrbit(Projection::Orthographic, {30, 20, 0, 1}, lo, hi, 40, 40)},
        {"perspective",
         Camera::fromOrbit(Projection::Perspective, {-40, 25, 10, 1}, lo, hi, 40, 40)},
        {"axis-aligned",
         Camera::fromOrbit(Projection::Orthographic, {90, 0, 0, 1}, lo, hi, 40, 40)},
        // Pixel centres on x = 1 … 40 and y = 1 … 40 planes, eye on z = 60: along −z every ray
        // runs along cell edges, and with h = 1 every sample lies on a z face.
        {"edges",
         Camera::fromExplicit(Projection::Orthographic,
                              {c + glm::dvec3(0, 0, 40), c, {0, 1, 0}, 40.0, 30.0}, 40, 40)},
    };
    for (const View& v : views)
        for (SegmentModel model : {SegmentModel::FaceData, SegmentModel::FaceColor,
                                   SegmentModel::Regular, SegmentModel::RegularColor})
            for (double step : {1.0, 0.37}) {
                if (step != 1.0 &&
                    (model == SegmentModel::FaceData || model == SegmentModel::FaceColor))
                    continue;
                INFO(v.name << " " << algorithmName(model) << " step " << step);
                RenderOptions measured;
                measured.threads = 2;
                measured.step = step;
                measured.metrics = MetricSet::parse("all");
                RenderOptions imageOnly = measured;
                imageOnly.metrics = MetricSet::none();
                RenderOptions walked = imageOnly;
                walked.fullStats = true; // --stats: the walk with its exact counters
                const RenderResult a = renderRayCaster(scene.volume(), v.camera, measured, model);
                const RenderResult b = renderRayCaster(scene.volume(), v.camera, imageOnly, model);
                const RenderResult w = renderRayCaster(scene.volume(), v.camera, walked, model);
                CHECK(maxRgbaDiff(a, b) <= 1e-6);
                CHECK(maxRgbaDiff(w, b) <= 1e-6);
                CHECK(b.stats.at("rays_hit") == a.stats.at("rays_hit"));
                // The image render skips the pixels no non-empty brick projects onto (the ball
                // covers a small part of every view here); the measured ones trace them all.
                CHECK(b.stats.at("pixels_culled") > 0);
                CHECK(a.stats.count("pixels_culled") == 0);
                CHECK(b.stats.at("embree_queries") < w.stats.at("embree_queries"));
                if (model == SegmentModel::Regular || model == SegmentModel::RegularColor) {
                    // The same samples are classified, apart from those a tie puts in an
                    // empty brick on one side and a non-empty one on the other.
                    CHECK(std::abs(b.stats.at("samples") - w.stats.at("samples")) <=
                          0.01 * w.stats.at("samples"));
                    CHECK(b.stats.at("samples") > 0);
                }
            }
}
