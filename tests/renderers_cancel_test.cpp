// Cancellation of every algorithm (core/render_harness.h, RenderOptions::cancel): a render
// whose token is cancelled before it starts, from inside it, or from another thread while it
// runs throws dvrx::Cancelled instead of returning a partial image; a token that is never
// cancelled changes no bit of the image or the counters.

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>

#include "core/algorithm.h"
#include "core/progress.h"
#include "core/render_harness.h"
#include "tests/test_registry.h"
#include "tests/test_scene.h"
#include "tests/test_support.h"

using namespace dvrx;

namespace {

using test::makeGrid;
using test::makeScene;
using test::testRegistry;

/// Two blobs in empty space on an n³ grid (bricks both empty and not), seen at w×h.
Scene blobScene(int n, int w, int h) {
    const double c = (n - 1) / 2.0;
    return makeScene(
        makeGrid({n, n, n}, {1, 1, 1}, {0, 0, 0},
                 [=](int i, int j, int k) {
                     const double x = (i - c) / c, y = (j - c) / c, z = (k - c) / c;
                     const double a =
                         std::exp(-8 * ((x - 0.3) * (x - 0.3) + y * y + (z + 0.2) * (z + 0.2)));
                     const double b =
                         std::exp(-12 * ((x + 0.35) * (x + 0.35) + (y - 0.3) * (y - 0.3) + z * z));
                     return a + 0.8 * b;
                 }),
        TransferFunction::fromSigma({{0.0, 0, 0, 0, 0.0},
                                     {0.2, 0.9, 0.4, 0.1, 0.0},
                                     {0.5, 0.3, 0.8, 0.2, 1.5},
                                     {1.0, 1.0, 1.0, 0.9, 4.0}}),
        w, h);
}

/// The built algorithms, with the ray caster's algorithms once more under embree-faces (its
/// face mesh is a phase of its own).
struct Variant {
    const AlgorithmInfo* algo;
    RayTraversal traversal;
    std::string name() const {
        return algo->name + (traversal == RayTraversal::EmbreeFaces ? " (embree-faces)" : "");
    }
};

std::vector<Variant> variants() {
    std::vector<Variant> out;
    for (const AlgorithmInfo& a : testRegistry().all()) {
        if (!a.built())
            continue;
        out.push_back({&a, RayTraversal::CellWalk});
        if (a.basis == Basis::Ray && !a.isReference())
            out.push_back({&a, RayTraversal::EmbreeFaces});
    }
    return out;
}

/// Every channel identical bit for bit (NaN included).
bool sameBits(const LayeredImage& a, const LayeredImage& b) {
    if (a.channelNames() != b.channelNames())
        return false;
    for (const std::string& name : a.channelNames()) {
        const std::vector<float>& x = a.channel(name);
        const std::vector<float>& y = b.channel(name);
        if (x.size() != y.size() || std::memcmp(x.data(), y.data(), x.size() * sizeof(float)) != 0)
            return false;
    }
    return true;
}

/// The counters without the timings ("..._ms"), which differ from run to run.
std::map<std::string, double> countersOf(const RenderResult& r) {
    std::map<std::string, double> out;
    for (const auto& [key, value] : r.stats)
        if (!(key.size() > 3 && key.compare(key.size() - 3, 3, "_ms") == 0))
            out[key] = value;
    return out;
}

} // namespace

TEST_CASE("every algorithm throws Cancelled for a token cancelled before the render",
          "[renderers][cancel]") {
    const Scene scene = blobScene(20, 48, 40);
    const Camera camera = scene.makeCamera();
    CancelToken token;
    token.cancel();
    for (const Variant& v : variants()) {
        INFO(v.name());
        for (const bool noMetrics : {false, true}) {
            INFO("metrics " << (noMetrics ? "none" : "all"));
            Progress progress("", 1, false);
            RenderOptions opt = scene.render;
            opt.threads = 2;
            opt.traversal = v.traversal;
            opt.progress = &progress;
            opt.cancel = &token;
            if (noMetrics)
                opt.metrics = MetricSet::none();
            CHECK_THROWS_AS(v.algo->render(scene.volume(), camera, opt), Cancelled);
            CHECK(progress.count() == 0); // no tile ran
        }
    }
}

TEST_CASE("every algorithm throws Cancelled for a token cancelled inside the render",
          "[renderers][cancel]") {
    // The segment visitor runs inside the tiles: the first segment cancels, the tiles already
    // running finish (or, in the projector, stop at their next brick), the rest are skipped.
    // 160×120: 20 projector tiles, 80 ray tiles, the blobs in the middle.
    const int w = 160, h = 120;
    const Scene scene = blobScene(20, w, h);
    const Camera camera = scene.makeCamera();
    for (const Variant& v : variants())
        for (const int threads : {1, 2}) {
            INFO(v.name() << ", " << threads << " threads");
            CancelToken token;
            Progress progress("", 1, false);
            RenderOptions opt = scene.render;
            opt.threads = threads;
            opt.traversal = v.traversal;
            opt.progress = &progress;
            opt.cancel = &token;
            std::atomic<int64_t> visited{0};
            opt.segmentVisitor = [&](const SegmentRecord&) {
                ++visited;
                token.cancel();
            };
            CHECK_THROWS_AS(v.algo->render(scene.volume(), camera, opt), Cancelled);
            CHECK(visited > 0);
            CHECK(progress.count() < int64_t(w) * h);
        }
}

TEST_CASE("a token that is never cancelled changes no bit of any algorithm's output",
          "[renderers][cancel]") {
    const Scene scene = blobScene(20, 53, 37); // odd sizes: partial tiles
    const Camera camera = scene.makeCamera();
    for (const Variant& v : variants())
        for (const bool noMetrics : {false, true}) {
            INFO(v.name() << ", metrics " << (noMetrics ? "none" : "all"));
            RenderOptions plain = scene.render;
            plain.threads = 2;
            plain.traversal = v.traversal;
            if (noMetrics)
                plain.metrics = MetricSet::none();
            const RenderResult a = v.algo->render(scene.volume(), camera, plain);
            CancelToken token;
            Progress progress("", 1, false);
            RenderOptions withToken = plain;
            withToken.cancel = &token;
            withToken.progress = &progress;
            const RenderResult b = v.algo->render(scene.volume(), camera, withToken);
            CHECK(sameBits(a.image, b.image));
            CHECK(countersOf(a) == countersOf(b));
            CHECK(progress.count() == int64_t(53) * 37);
        }
}

TEST_CASE("ray-exact cancelled from another thread stops long before it would finish",
          "[renderers][cancel]") {
    // 64³ at 256×256 with ray-exact: long enough (well over 50 ms) that a cancel 1 ms after
    // the start lands mid-render. Times are compared only loosely (the machine is shared).
    const int w = 256, h = 256;
    const Scene scene = blobScene(64, w, h);
    const Camera camera = scene.makeCamera();
    const AlgorithmInfo& exact = *testRegistry().find("ray-exact");
    RenderOptions opt = scene.render;
    opt.threads = 2;

    const auto t0 = std::chrono::steady_clock::now();
    const RenderResult full = exact.render(scene.volume(), camera, opt);
    const double fullSeconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    INFO("uncancelled render " << fullSeconds << " s");

    CancelToken token;
    Progress progress("", 1, false);
    opt.cancel = &token;
    opt.progress = &progress;
    const auto t1 = std::chrono::steady_clock::now();
    std::thread canceller([&] {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        token.cancel();
    });
    bool cancelled = false;
    try {
        (void)exact.render(scene.volume(), camera, opt);
    } catch (const Cancelled&) {
        cancelled = true;
    }
    const double cancelledSeconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    canceller.join();
    INFO("cancelled render " << cancelledSeconds << " s, " << progress.count() << " of " << w * h
                             << " pixels");
    CHECK(cancelled);
    CHECK(progress.count() < int64_t(w) * h);
    // Loose: a cancelled render stops within a few tiles; the full one takes every tile.
    CHECK(cancelledSeconds < fullSeconds);
    CHECK(full.stats.at("rays_hit") > 0);
}
