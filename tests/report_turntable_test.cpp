// Turntables (report/turntable.h): every frame of the animation is the single render of its view
// (azimuth 360·i/N, the scene's elevation or --elevation) as `dvrx render` would draw it — the
// image PNG, or the metric PNG through its colour map with the range of all frames — mapped to
// the animation's one palette by nearest colour; the shared range is the frames' min and max
// (diverging: ±max|v|); frames in parallel, in sequence and on 1 thread are identical; bad
// requests are refused before any work; a cancelled token stops it.

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include <nlohmann/json.hpp>
#include <stb/stb_image.h>

#include "core/error.h"
#include "core/render_harness.h"
#include "io/png_preview.h"
#include "io/scene.h"
#include "report/turntable.h"
#include "tests/test_registry.h"

using namespace dvrx;
using namespace dvrx::report;

namespace {

using test::testRegistry;

/// A small orbital field seen from elevation 25 (orbit camera), 32×28 pixels.
Scene turntableScene() {
    const nlohmann::json j = {
        {"volume", {{"generator", "orbital"}, {"dims", {17, 17, 17}}}},
        {"transfer_function",
         {{"points",
           {{0, 0, 0, 0, 0},
            {30, 0.1, 0.5, 1.0, 0.3},
            {120, 1.0, 0.8, 0.1, 1.5},
            {255, 1.0, 0.2, 0.1, 3.0}}}}},
        {"camera", {{"azimuth", 30}, {"elevation", 25}, {"roll", 10}, {"zoom", 1.2}}},
        {"image", {{"width", 32}, {"height", 28}}},
        {"threshold", 0.3}};
    return parseScene(j, "turntable.json");
}

/// A PNG's pixels, decoded by stb_image (independent of io/'s encoder).
RgbPicture decodePng(const std::string& png) {
    int w = 0, h = 0, n = 0;
    std::unique_ptr<unsigned char, void (*)(void*)> px(
        stbi_load_from_memory(reinterpret_cast<const unsigned char*>(png.data()), int(png.size()),
                              &w, &h, &n, 3),
        stbi_image_free);
    REQUIRE(px);
    RgbPicture p;
    p.width = w;
    p.height = h;
    p.rgb.assign(px.get(), px.get() + size_t(w) * size_t(h) * 3);
    return p;
}

/// Brute-force nearest palette colour (squared sRGB distance, ties to the lowest index).
RgbBytes nearestColor(const std::vector<RgbBytes>& palette, RgbBytes c) {
    int best = 0, bestD = std::numeric_limits<int>::max();
    for (size_t i = 0; i < palette.size(); ++i) {
        int d = 0;
        for (size_t k = 0; k < 3; ++k)
            d += (int(c[k]) - int(palette[i][k])) * (int(c[k]) - int(palette[i][k]));
        if (d < bestD) {
            bestD = d;
            best = int(i);
        }
    }
    return palette[size_t(best)];
}

/// Frame `f` of the animation equals `expected` mapped to the palette, pixel by pixel.
void checkFrame(const TurntableResult& t, int f, const RgbPicture& expected) {
    INFO("frame " << f);
    REQUIRE(expected.width == t.animation.width);
    REQUIRE(expected.height == t.animation.height);
    const auto& idx = t.animation.frames[size_t(f)];
    int wrong = 0;
    for (int y = 0; y < expected.height; ++y)
        for (int x = 0; x < expected.width; ++x) {
            const RgbBytes got =
                t.animation.palette[idx[size_t(y) * size_t(expected.width) + size_t(x)]];
            wrong += got != nearestColor(t.animation.palette, expected.at(x, y)) ? 1 : 0;
        }
    CHECK(wrong == 0);
}

/// The single render of frame f (its own camera, built here from SPEC §3's orbit form).
RenderResult singleRender(const Scene& scene, const std::string& algo, int f, int frames,
                          MetricSet metrics, double elevation = 25.0) {
    OrbitView v;
    v.azimuth = 360.0 * f / frames;
    v.elevation = elevation;
    v.roll = 10;
    v.zoom = 1.2;
    const Camera cam = Camera::fromOrbit(Projection::Orthographic, v, scene.grid.boundsLower(),
                                         scene.grid.boundsUpper(), scene.width, scene.height);
    RenderOptions o = scene.render;
    o.threads = 2;
    o.metrics = metrics;
    return testRegistry().require(algo, "--algo").render(scene.volume(), cam, o);
}

TurntableRequest ttRequest(const Scene& scene, const std::string& a, const std::string& layer,
                           int frames) {
    TurntableRequest r;
    r.a = a;
    r.layer = layer;
    r.frames = frames;
    r.options = scene.render;
    r.options.threads = 2;
    return r;
}

} // namespace

TEST_CASE("turntable: each frame is the single render of its view through the palette",
          "[report][turntable]") {
    const Scene scene = turntableScene();
    const TurntableResult t =
        renderTurntable(testRegistry(), scene, ttRequest(scene, "ray-face-data", "", 4));
    REQUIRE(t.animation.frames.size() == 4);
    REQUIRE(t.views.size() == 4);
    CHECK(t.layer.image);
    CHECK_FALSE(t.range);
    CHECK(t.animation.width == 32);
    CHECK(t.animation.height == 28);
    CHECK(t.animation.palette.size() <= 256);
    for (int f = 0; f < 4; ++f) {
        CHECK(t.views[size_t(f)].azimuth == 90.0 * f);
        CHECK(t.views[size_t(f)].elevation == 25.0);
        CHECK(t.views[size_t(f)].roll == 10.0);
        const RenderResult r = singleRender(scene, "ray-face-data", f, 4, MetricSet::none());
        checkFrame(t, f, decodePng(encodeImagePng(r.image)));
    }
    // Another elevation, and the frames differ from view to view.
    TurntableRequest high = ttRequest(scene, "ray-face-data", "image", 3);
    high.elevation = -60;
    const TurntableResult h = renderTurntable(testRegistry(), scene, high);
    checkFrame(h, 1,
               decodePng(encodeImagePng(
                   singleRender(scene, "ray-face-data", 1, 3, MetricSet::none(), -60).image)));
    CHECK(h.animation.frames[0] != h.animation.frames[1]);
}

TEST_CASE("turntable: a metric layer shares one range and colour bar across frames",
          "[report][turntable]") {
    const Scene scene = turntableScene();
    const int n = 4;
    const TurntableResult t = renderTurntable(
        testRegistry(), scene, ttRequest(scene, "proj-face-data", "metrics.vmax", n));
    REQUIRE(t.range);
    CHECK(t.colorMap == ColorMapKind::Rainbow);
    MetricSet vmax = MetricSet::none();
    vmax.insert(Metric::VMax);
    // The range: min and max of vmax over every frame's single render.
    std::vector<RenderResult> renders;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (int f = 0; f < n; ++f) {
        renders.push_back(singleRender(scene, "proj-face-data", f, n, vmax));
        for (float v : renders.back().image.channel("metrics.vmax")) {
            lo = std::min(lo, double(v));
            hi = std::max(hi, double(v));
        }
    }
    CHECK((*t.range)[0] == lo);
    CHECK((*t.range)[1] == hi);
    MetricPngOptions mo;
    mo.map = ColorMapKind::Rainbow;
    mo.title = "metrics.vmax";
    mo.lo = lo;
    mo.hi = hi;
    int ownRangeDiffers = 0;
    for (int f = 0; f < n; ++f) {
        const RenderResult& r = renders[size_t(f)];
        checkFrame(t, f, decodePng(encodeMetricPng(r.image, "metrics.vmax", mo)));
        // The frame's own range would label its colour bar differently.
        MetricPngOptions own = mo;
        own.lo = own.hi = 0;
        const MetricPngLayout l = metricPngLayout(r.image, "metrics.vmax", own);
        ownRangeDiffers += (l.lo != lo || l.hi != hi) ? 1 : 0;
    }
    CHECK(ownRangeDiffers > 0);
    // Every frame has the same colour bar: the panel right of the image is one picture.
    const int w = t.animation.width;
    for (int f = 1; f < n; ++f)
        for (int y = 0; y < t.animation.height; ++y)
            for (int x = 32; x < w; ++x) {
                const size_t i = size_t(y) * size_t(w) + size_t(x);
                REQUIRE(t.animation.frames[size_t(f)][i] == t.animation.frames[0][i]);
            }
}

TEST_CASE("turntable: the difference layer of a pair uses the symmetric range of all frames",
          "[report][turntable]") {
    const Scene scene = turntableScene();
    TurntableRequest r = ttRequest(scene, "proj-gouraud", "", 3);
    r.b = "ray-face-data";
    const TurntableResult t = renderTurntable(testRegistry(), scene, r);
    CHECK(t.layer.name == "diff.A");
    CHECK(t.colorMap == ColorMapKind::Diverging);
    double m = 0;
    std::vector<LayeredImage> diffs;
    for (int f = 0; f < 3; ++f) {
        const RenderResult a = singleRender(scene, "proj-gouraud", f, 3, MetricSet::none());
        const RenderResult b = singleRender(scene, "ray-face-data", f, 3, MetricSet::none());
        LayeredImage d(32, 28);
        auto& v = d.addChannel("diff.A");
        for (size_t i = 0; i < v.size(); ++i) {
            v[i] = float(double(a.image.channel("A")[i]) - double(b.image.channel("A")[i]));
            m = std::max(m, std::abs(double(v[i])));
        }
        diffs.push_back(std::move(d));
    }
    REQUIRE(m > 0);
    REQUIRE(t.range);
    CHECK((*t.range)[0] == -m);
    CHECK((*t.range)[1] == m);
    MetricPngOptions mo;
    mo.map = ColorMapKind::Diverging;
    mo.title = "diff.A";
    mo.lo = -m;
    mo.hi = m;
    for (int f = 0; f < 3; ++f)
        checkFrame(t, f, decodePng(encodeMetricPng(diffs[size_t(f)], "diff.A", mo)));
}

TEST_CASE("turntable: frames in parallel, in sequence and on one thread are identical",
          "[report][turntable]") {
    const Scene scene = turntableScene();
    TurntableRequest r = ttRequest(scene, "ray-face-color", "metrics.ncells", 5);
    r.options.threads = 3;
    const TurntableResult par = renderTurntable(testRegistry(), scene, r);
    r.schedule = FrameSchedule::Sequential;
    const TurntableResult seq = renderTurntable(testRegistry(), scene, r);
    r.options.threads = 1;
    const TurntableResult one = renderTurntable(testRegistry(), scene, r);
    CHECK(par.schedule == FrameSchedule::Parallel);
    CHECK(seq.schedule == FrameSchedule::Sequential);
    CHECK(par.animation.palette == seq.animation.palette);
    CHECK(par.animation.frames == seq.animation.frames);
    CHECK(one.animation.frames == seq.animation.frames);
    CHECK(encodeGif(par.animation) == encodeGif(one.animation));
}

TEST_CASE("turntable: bad requests are refused before any work, and a cancel stops it",
          "[report][turntable]") {
    const Scene scene = turntableScene();
    auto field = [&](const TurntableRequest& r) {
        try {
            validateTurntableRequest(testRegistry(), r);
        } catch (const InputError& e) {
            return e.field();
        }
        return std::string("(accepted)");
    };
    TurntableRequest r = ttRequest(scene, "ray-face-data", "", 0);
    CHECK(field(r) == "--frames");
    r.frames = 10001;
    CHECK(field(r) == "--frames");
    r.frames = 2;
    CHECK(field(r) == "(accepted)");
    r.elevation = 91;
    CHECK(field(r) == "--elevation");
    r.elevation = std::nan("");
    CHECK(field(r) == "--elevation");
    r.elevation.reset();
    for (const char* bad : {"diff.A", "metrics.nope", "ncells", "a.R", "img"}) {
        r.layer = bad;
        INFO(bad);
        CHECK(field(r) == "--layer");
    }
    r.b = "ray-face-data";
    for (const char* bad : {"image", "R", "diff.X", "c.A", "metrics.ncells", "diff."}) {
        r.layer = bad;
        INFO(bad);
        CHECK(field(r) == "--layer");
    }
    r.layer = "b.ncells";
    CHECK(field(r) == "(accepted)");
    r.b = "ray-nonsense";
    CHECK(field(r) == "--b");
    r.b.clear();
    r.layer.clear();
    r.a = "nope";
    CHECK(field(r) == "--algo");
    CHECK_THROWS_AS(renderTurntable(testRegistry(), scene, r), InputError);

    // A cancelled token: no animation, Cancelled — in parallel and in sequence.
    CancelToken token;
    token.cancel();
    r = ttRequest(scene, "ray-face-data", "", 4);
    r.options.cancel = &token;
    CHECK_THROWS_AS(renderTurntable(testRegistry(), scene, r), Cancelled);
    r.schedule = FrameSchedule::Sequential;
    CHECK_THROWS_AS(renderTurntable(testRegistry(), scene, r), Cancelled);
}
