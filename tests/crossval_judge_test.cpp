// dvrx judge (SPEC §11): injected defects made from dvrx's own renders are named with the right
// parameter and leave a residual at float noise; the Riemann model against closed forms; bad
// input. docs/judge.md.

#include <catch2/catch.hpp>

#include <cmath>

#include "core/error.h"
#include "crossval/judge.h"
#include "io/outside_image.h"
#include "test_registry.h"
#include "test_scene.h"

using namespace dvrx;
using crossval::JudgedImage;

namespace {

/// A smooth blob off the centre with a colour ramp, 20³, seen obliquely at 40×40.
Scene blobScene(double sigmaScale = 1.0) {
    const glm::ivec3 dims(20, 20, 20);
    std::vector<float> v(size_t(dims.x) * dims.y * dims.z);
    for (int k = 0; k < dims.z; ++k)
        for (int j = 0; j < dims.y; ++j)
            for (int i = 0; i < dims.x; ++i) {
                const double x = (i - 8.5) / 5.0, y = (j - 10.0) / 6.0, z = (k - 9.0) / 5.5;
                v[size_t(i) + size_t(dims.x) * (size_t(j) + size_t(dims.y) * size_t(k))] =
                    float(std::exp(-(x * x + y * y + z * z)));
            }
    Grid g(dims, glm::dvec3(1.0), glm::dvec3(0.0), std::move(v));
    const double s = 0.35 * sigmaScale;
    TransferFunction tf = TransferFunction::fromSigma(
        {{0.0, 0.1, 0.2, 0.9, 0.0}, {0.3, 0.9, 0.6, 0.2, 0.4 * s}, {1.0, 1.0, 0.1, 0.1, s}});
    Scene sc = test::makeScene(std::move(g), std::move(tf), 40, 40);
    sc.camera.view = OrbitView{30, 20, 0, 1};
    return sc;
}

JudgedImage fromLayers(const LayeredImage& img, const std::string& name = "test") {
    JudgedImage j;
    j.name = name;
    j.width = img.width();
    j.height = img.height();
    const char* c[4] = {"R", "G", "B", "A"};
    for (int i = 0; i < 4; ++i)
        j.rgba[size_t(i)] = img.channel(c[i]);
    return j;
}

JudgedImage renderAs(const Scene& scene, const Camera& camera,
                     const std::string& algo = "ray-exact") {
    RenderOptions o;
    o.metrics = MetricSet::none();
    return fromLayers(
        test::testRegistry().require(algo, "--a").render(scene.volume(), camera, o).image);
}

crossval::JudgeResult run(const Scene& scene, const JudgedImage& img) {
    crossval::JudgeRequest req;
    req.worstPixels = 3;
    return crossval::judge(test::testRegistry(), scene, img, req);
}

/// The orthographic camera of `scene` moved by (dx, dy) pixels through its explicit form — not
/// through Camera::withPixelOffset, the code under test.
Camera shiftedByEye(const Scene& scene, double dx, double dy) {
    const Camera c = scene.makeCamera();
    const double px = c.viewWidth() / c.imageWidth(), py = c.viewHeight() / c.imageHeight();
    ExplicitView v;
    const glm::dvec3 move = dx * px * c.right() - dy * py * c.up();
    v.eye = c.eye() + move;
    v.center = c.center() + move;
    v.up = c.up();
    v.width = c.viewWidth();
    return Camera::fromExplicit(Projection::Orthographic, v, c.imageWidth(), c.imageHeight());
}

const crossval::FitStep* step(const crossval::JudgeResult& r, const std::string& name) {
    for (const auto& s : r.fit)
        if (s.convention == name)
            return &s;
    return nullptr;
}

} // namespace

TEST_CASE("judge: the reference itself passes with nothing fitted", "[crossval][judge]") {
    const Scene scene = blobScene();
    const auto r = run(scene, renderAs(scene, scene.makeCamera()));
    CHECK(r.rms == 0.0);
    CHECK(r.ssim == Approx(1.0).margin(1e-9));
    CHECK(r.flip == Approx(0.0).margin(1e-9));
    CHECK(r.residualRms == 0.0);
    CHECK_FALSE(r.conventions.flipY);
    CHECK(r.conventions.encoding == "linear");
    CHECK_FALSE(r.conventions.sampleStep);
    CHECK(r.pass);
    CHECK(r.layers.find("ref.ncells"));
    CHECK(r.layers.find("ref.chord"));
    CHECK(r.layers.find("ref.grazing"));
    const auto j = crossval::toJson(r);
    for (const char* k : {"reference", "rms", "max_abs", "psnr", "ssim", "flip", "conventions",
                          "residual_rms", "verdict"})
        CHECK(j.contains(k));
    for (const char* k :
         {"shift_px", "flip_y", "straight_alpha", "gamma", "unit_distance_factor", "sample_step"})
        CHECK(j["conventions"].contains(k));
    CHECK(j["verdict"] == "pass");
}

TEST_CASE("judge: a half-pixel shift of the pixel grid is named within 0.05 px",
          "[crossval][judge]") {
    const Scene scene = blobScene();
    for (auto [dx, dy] : {std::pair{0.5, 0.0}, std::pair{-0.5, 0.3}}) {
        const auto r = run(scene, renderAs(scene, shiftedByEye(scene, dx, dy)));
        INFO(r.summary);
        CHECK(r.conventions.shiftPx.x == Approx(dx).margin(0.05));
        CHECK(r.conventions.shiftPx.y == Approx(dy).margin(0.05));
        CHECK(r.rms > 1e-3);
        CHECK(r.residualRms < 1e-4);
        CHECK(r.residualRms < 0.02 * r.rms);
        CHECK_FALSE(r.conventions.flipY);
        CHECK_FALSE(r.conventions.sampleStep);
    }
}

TEST_CASE("judge: flip, straight alpha and sRGB are named and undone exactly",
          "[crossval][judge]") {
    const Scene scene = blobScene();
    const JudgedImage exact = renderAs(scene, scene.makeCamera());
    const int w = exact.width, h = exact.height;
    SECTION("vertical flip") {
        JudgedImage t = exact;
        for (int c = 0; c < 4; ++c)
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x)
                    t.rgba[size_t(c)][size_t(y * w + x)] =
                        exact.rgba[size_t(c)][size_t((h - 1 - y) * w + x)];
        const auto r = run(scene, t);
        CHECK(r.conventions.flipY);
        CHECK(r.residualRms == 0.0);
    }
    SECTION("straight alpha") {
        JudgedImage t = exact;
        for (size_t i = 0; i < t.rgba[3].size(); ++i)
            for (int c = 0; c < 3; ++c)
                t.rgba[size_t(c)][i] =
                    t.rgba[3][i] > 0 ? t.rgba[size_t(c)][i] / t.rgba[3][i] : 0.0f;
        const auto r = run(scene, t);
        CHECK(r.conventions.straightAlpha);
        CHECK(r.conventions.encoding == "linear");
        CHECK(r.residualRms < 1e-6);
    }
    SECTION("sRGB encoding") {
        JudgedImage t = exact;
        for (int c = 0; c < 3; ++c)
            for (float& v : t.rgba[size_t(c)])
                v = float(linearToSrgb(v));
        const auto r = run(scene, t);
        CHECK(r.conventions.encoding == "srgb");
        CHECK_FALSE(r.conventions.straightAlpha);
        CHECK(r.residualRms < 1e-6);
    }
    SECTION("a gamma of 1.8") {
        JudgedImage t = exact;
        for (int c = 0; c < 3; ++c)
            for (float& v : t.rgba[size_t(c)])
                v = float(std::pow(double(v), 1.0 / 1.8));
        const auto r = run(scene, t);
        CHECK(r.conventions.encoding == "gamma");
        CHECK(r.conventions.gamma == Approx(1.8).epsilon(0.01));
        CHECK(r.residualRms < 1e-5);
    }
    SECTION("two at once: flip and straight alpha") {
        JudgedImage t = exact;
        for (size_t i = 0; i < t.rgba[3].size(); ++i)
            for (int c = 0; c < 3; ++c)
                t.rgba[size_t(c)][i] =
                    t.rgba[3][i] > 0 ? t.rgba[size_t(c)][i] / t.rgba[3][i] : 0.0f;
        JudgedImage f = t;
        for (int c = 0; c < 4; ++c)
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x)
                    f.rgba[size_t(c)][size_t(y * w + x)] =
                        t.rgba[size_t(c)][size_t((h - 1 - y) * w + x)];
        const auto r = run(scene, f);
        CHECK(r.conventions.flipY);
        CHECK(r.conventions.straightAlpha);
        CHECK(r.residualRms < 1e-6);
    }
}

TEST_CASE("judge: an opacity unit distance off by a factor is named within 5 percent",
          "[crossval][judge]") {
    const Scene scene = blobScene();
    // The outside renderer read the same alpha per unit distance 2: its sigma is half ours.
    const Scene half = blobScene(0.5);
    const auto r = run(scene, renderAs(half, half.makeCamera()));
    INFO(r.summary);
    CHECK(r.conventions.unitDistanceFactor == Approx(2.0).epsilon(0.05));
    CHECK(r.residualRms < 1e-5);
    SECTION("with a shift as well") {
        const auto r2 = run(scene, renderAs(half, shiftedByEye(half, 0.5, 0.0)));
        INFO(r2.summary);
        CHECK(r2.conventions.unitDistanceFactor == Approx(2.0).epsilon(0.05));
        CHECK(r2.conventions.shiftPx.x == Approx(0.5).margin(0.05));
        CHECK(r2.residualRms < 1e-4);
    }
    SECTION("with sRGB as well") {
        JudgedImage t = renderAs(half, half.makeCamera());
        for (int c = 0; c < 3; ++c)
            for (float& v : t.rgba[size_t(c)])
                v = float(linearToSrgb(v));
        const auto r3 = run(scene, t);
        CHECK(r3.conventions.unitDistanceFactor == Approx(2.0).epsilon(0.05));
        CHECK(r3.conventions.encoding == "srgb");
        CHECK(r3.residualRms < 1e-5);
    }
}

TEST_CASE("judge: a Riemann sum at a known step is named within 5 percent", "[crossval][judge]") {
    const Scene scene = blobScene();
    for (double h0 : {0.6, 1.5}) {
        JudgedImage t;
        t.name = "riemann";
        t.width = scene.width;
        t.height = scene.height;
        t.rgba = crossval::riemannSum(scene.volume(), scene.makeCamera(), h0, 0);
        const auto r = run(scene, t);
        INFO(r.summary);
        REQUIRE(r.conventions.sampleStep);
        CHECK(*r.conventions.sampleStep == Approx(h0).epsilon(0.05));
        CHECK(r.conventions.unitDistanceFactor == Approx(1.0).epsilon(0.05));
        CHECK(r.residualRms < 1e-5);
        CHECK(r.summary.find("Riemann") != std::string::npos);
    }
}

TEST_CASE("judge: the step is found on long rays and dense data and with k",
          "[crossval][judge][heavy]") {
    // Rays of 64-110 cells: the residual's valley in h is ~1 % wide (docs/judge.md), which a
    // coarse scan of h misses. The demo's orbital and the dense Marschner-Lobb scene, whose
    // Riemann bias the unit distance fit absorbs first (k ~ 1.004 at h = 0), and a sum with the
    // unit distance doubled.
    SceneOverrides o;
    o.width = 48;
    o.height = 40;
    const Scene demo = loadScene(std::string(DVRX_SOURCE_DIR) + "/scenes/demo.json", o);
    const Scene dense =
        loadScene(std::string(DVRX_SOURCE_DIR) + "/scenes/marschner-lobb-dense.json", o);
    struct Case {
        const Scene* scene;
        double h, k;
    };
    for (const Case& c : {Case{&demo, 0.6, 1.0}, Case{&demo, 2.5, 1.0}, Case{&demo, 1.0, 2.0},
                          Case{&dense, 0.7, 1.0}}) {
        INFO("h = " << c.h << ", k = " << c.k << ", scene " << c.scene->name);
        TransferFunction tf = c.scene->tf;
        if (c.k != 1.0) {
            std::vector<TfPoint> pts = tf.points();
            for (TfPoint& p : pts)
                p.sigma /= c.k;
            tf = TransferFunction::fromSigma(std::move(pts));
        }
        JudgedImage t;
        t.name = "riemann";
        t.width = o.width.value();
        t.height = o.height.value();
        t.rgba = crossval::riemannSum({c.scene->grid, tf}, c.scene->makeCamera(), c.h, 0);
        const auto r = run(*c.scene, t);
        INFO(r.summary);
        REQUIRE(r.conventions.sampleStep);
        CHECK(*r.conventions.sampleStep == Approx(c.h).epsilon(1e-3));
        CHECK(r.conventions.unitDistanceFactor == Approx(c.k).epsilon(1e-3));
        CHECK(r.residualRms < 1e-6);
        CHECK(r.residualRms < 1e-3 * r.rms);
        CHECK(r.summary.rfind("consistent with a sampling ray caster", 0) == 0);
        const crossval::FitStep* fs = step(r, "sample_step");
        REQUIRE(fs);
        CHECK(fs->accepted);
        CHECK(fs->rmsAfter < 1e-3 * fs->rmsBefore);
    }
}

TEST_CASE("judge: a fit that removes part of the error says how much", "[crossval][judge]") {
    // A Riemann sum at 1.5 cells with a bright square added: the step explains the sum's part,
    // not the square's, and the verdict says "partly explained" with the share.
    const Scene scene = blobScene();
    JudgedImage t;
    t.name = "riemann+square";
    t.width = scene.width;
    t.height = scene.height;
    t.rgba = crossval::riemannSum(scene.volume(), scene.makeCamera(), 1.5, 0);
    for (int y = 14; y < 22; ++y)
        for (int x = 14; x < 22; ++x)
            for (auto& ch : t.rgba)
                ch[size_t(y * scene.width + x)] += 0.004f;
    const auto r = run(scene, t);
    INFO(r.summary);
    CHECK(r.summary.rfind("partly explained (", 0) == 0);
    // And an image no convention explains says so.
    JudgedImage u = renderAs(scene, scene.makeCamera());
    for (auto& ch : u.rgba)
        for (size_t i = 0; i < ch.size(); i += 7)
            ch[i] += 0.01f;
    const auto q = run(scene, u);
    INFO(q.summary);
    CHECK(q.summary.rfind("no fitted convention explains the difference from ray-exact", 0) == 0);
}

TEST_CASE("judge: the Riemann model against closed forms", "[crossval][judge]") {
    // A ramp v = x along an axis-aligned view and sigma(v) = v: the left sum over samples at
    // t_k = k·h of the chord [0, L] has tau = h·sum_k v(t_k) (the last piece clipped).
    const glm::ivec3 dims(9, 3, 3);
    std::vector<float> v(size_t(dims.x) * 9);
    for (int k = 0; k < 3; ++k)
        for (int j = 0; j < 3; ++j)
            for (int i = 0; i < 9; ++i)
                v[size_t(i + 9 * (j + 3 * k))] = float(0.1 * i);
    Grid g(dims, glm::dvec3(1.0), glm::dvec3(0.0), std::move(v));
    TransferFunction tf = TransferFunction::fromSigma({{0.0, 1, 1, 1, 0.0}, {0.8, 1, 1, 1, 0.8}});
    Scene sc = test::makeScene(std::move(g), std::move(tf), 4, 4);
    sc.camera.view = OrbitView{-90, 0, 0, 4}; // along +x, entering at x = 0; zoom: every pixel hits
    const Camera cam = sc.makeCamera();
    for (double h : {1.0, 0.7, 3.0}) {
        const auto img = crossval::riemannSum(sc.volume(), cam, h, 1);
        const double L = 8.0;
        double tau = 0;
        for (int k = 0; h * k < L; ++k)
            tau += 0.1 * (h * k) * std::min(h, L - h * k);
        const size_t centre = size_t(2 * 4 + 2);
        CHECK(img[3][centre] == Approx(1.0 - std::exp(-tau)).epsilon(1e-6));
        CHECK(img[0][centre] == Approx(img[3][centre]).epsilon(1e-6)); // white: C = A
    }
    // A constant field: the sum is exact at any step.
    Grid c(glm::ivec3(5, 5, 5), glm::dvec3(1.0), glm::dvec3(0.0), std::vector<float>(125, 0.5f));
    Scene cs = test::makeScene(
        std::move(c), TransferFunction::fromSigma({{0.0, 1, 0, 0, 0.3}, {1.0, 1, 0, 0, 0.3}}), 4,
        4);
    cs.camera.view = OrbitView{0, 0, 0, 1};
    const auto img = crossval::riemannSum(cs.volume(), cs.makeCamera(), 0.77, 1);
    CHECK(img[3][size_t(2 * 4 + 2)] == Approx(1.0 - std::exp(-0.3 * 4.0)).epsilon(1e-6));
    CHECK_THROWS_AS(crossval::riemannSum(cs.volume(), cs.makeCamera(), 0.0, 1), InputError);
}

TEST_CASE("judge: the gate and the size check", "[crossval][judge]") {
    const Scene scene = blobScene();
    JudgedImage t = renderAs(scene, shiftedByEye(scene, 0.5, 0.0));
    crossval::JudgeRequest req;
    req.failRms = 1e-6;
    const auto r = crossval::judge(test::testRegistry(), scene, t, req);
    CHECK_FALSE(r.pass);
    REQUIRE(r.failures.size() == 1);
    CHECK(r.failures[0].rfind("rms", 0) == 0);
    req.failRms = 1.0;
    req.failResidualRms = 1e-3;
    CHECK(crossval::judge(test::testRegistry(), scene, t, req).pass);
    // Worst pixels come with a probe line.
    REQUIRE_FALSE(r.worst.empty());
    CHECK(r.worst[0].probeCommand.find("--pixel") != std::string::npos);
    JudgedImage small = t;
    small.width = 20;
    try {
        (void)crossval::judge(test::testRegistry(), scene, small, req);
        FAIL("no error");
    } catch (const InputError& e) {
        CHECK(std::string(e.what()).find("20x40") != std::string::npos);
        CHECK(std::string(e.what()).find("40x40") != std::string::npos);
    }
}
