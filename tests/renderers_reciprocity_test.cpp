// Reciprocal pairs (SPEC §4): proj-face-data ↔ ray-face-data, proj-face-color ↔ ray-face-color,
// proj-texture ↔ ray-regular-color give the same colour (max |ΔRGBA| ≤ 1e-5) and the same
// per-pixel ncells on corners3, a Marschner–Lobb field and neghip (when ../shared/data is
// there), at oblique, axis-aligned and perspective views. Also: proj-face-data equals ray-exact
// where the data model is exact (a ramp), and proj-gouraud shows the paper's blur on corners3.

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/algorithm.h"
#include "io/generators.h"
#include "io/scene.h"
#include "io/volume_io.h"
#include "projection/algorithms.h"
#include "projection/projector.h"
#include "raycast/algorithms.h"
#include "tests/test_registry.h"
#include "tests/test_support.h"

using namespace dvrx;

namespace {

using test::testRegistry;

struct NamedView {
    const char* name;
    Projection proj;
    double az, el;
};

const NamedView kViews[] = {
    {"oblique", Projection::Orthographic, 30, 20}, {"az0", Projection::Orthographic, 0, 0},
    {"az90", Projection::Orthographic, 90, 0},     {"el90", Projection::Orthographic, 0, 90},
    {"persp", Projection::Perspective, 30, 20},    {"persp-az0", Projection::Perspective, 0, 0},
};

Scene sceneOf(Grid g, TransferFunction tf) {
    Scene s;
    s.grid = std::move(g);
    s.tf = std::move(tf);
    return s;
}

struct PairResult {
    double maxRgba = 0;
    int ncellsMismatch = 0;
    int pixels = 0;
    double maxOther = 0; ///< largest |Δ| over vdist, pdepth, nsamples, reached, vmin, vmax, first
    std::string worstOther;
    double maxAlpha = 0; ///< of the first image: the comparison is not between empty images
};

PairResult comparePair(const Scene& scene, const NamedView& v, const std::string& a,
                       const std::string& b, int size,
                       const MetricSet& metrics = MetricSet::all()) {
    const Camera cam =
        Camera::fromOrbit(v.proj, OrbitView{v.az, v.el, 0, 1}, scene.grid.boundsLower(),
                          scene.grid.boundsUpper(), size, size);
    RenderOptions o;
    o.threads = 2;
    o.metrics = metrics;
    o.threshold = 0.06;
    const RenderResult ra = testRegistry().find(a)->render(scene.volume(), cam, o);
    const RenderResult rb = testRegistry().find(b)->render(scene.volume(), cam, o);
    PairResult out;
    out.pixels = size * size;
    for (const char* ch : {"R", "G", "B", "A"}) {
        const auto& ca = ra.image.channel(ch);
        const auto& cb = rb.image.channel(ch);
        for (size_t i = 0; i < ca.size(); ++i)
            out.maxRgba = std::max(out.maxRgba, double(std::abs(ca[i] - cb[i])));
    }
    for (const char* name : {"vdist", "pdepth", "nsamples", "reached", "vmin", "vmax", "first"}) {
        const std::string ch = std::string("metrics.") + name;
        if (!ra.image.find(ch))
            continue;
        const auto& ca = ra.image.channel(ch);
        const auto& cb = rb.image.channel(ch);
        for (size_t i = 0; i < ca.size(); ++i)
            if (double(std::abs(ca[i] - cb[i])) > out.maxOther) {
                out.maxOther = std::abs(ca[i] - cb[i]);
                out.worstOther = ch;
            }
    }
    for (float x : ra.image.channel("A"))
        out.maxAlpha = std::max(out.maxAlpha, double(x));
    const auto& na = ra.image.channel("metrics.ncells");
    const auto& nb = rb.image.channel("metrics.ncells");
    for (size_t i = 0; i < na.size(); ++i)
        out.ncellsMismatch += na[i] != nb[i] ? 1 : 0;
    return out;
}

void checkPairs(const Scene& scene, const char* sceneName, int size) {
    const std::pair<const char*, const char*> pairs[] = {{"proj-face-data", "ray-face-data"},
                                                         {"proj-face-color", "ray-face-color"},
                                                         {"proj-texture", "ray-regular-color"}};
    for (const auto& [a, b] : pairs) {
        REQUIRE(testRegistry().find(a)->built());
        if (!testRegistry().find(b)->built()) {
            WARN(b << " is not built: pair skipped");
            continue;
        }
        for (const NamedView& v : kViews) {
            INFO(sceneName << " " << a << " vs " << b << " view " << v.name);
            const PairResult r = comparePair(scene, v, a, b, size);
            std::printf("reciprocity %-8s %-16s %-9s max|dRGBA| %.3g, ncells differ %d/%d "
                        "(max A %.3f); other metrics max|d| %.3g (%s)\n",
                        sceneName, a, v.name, r.maxRgba, r.ncellsMismatch, r.pixels, r.maxAlpha,
                        r.maxOther, r.worstOther.c_str());
            CHECK(r.maxAlpha > 0.05);
            CHECK(r.maxRgba <= 1e-5);
            CHECK(r.ncellsMismatch == 0);
            CHECK(r.maxOther <= 1e-4);
            // Without vmin/vmax both skip transparent space: the counts must stay exact.
            const PairResult k =
                comparePair(scene, v, a, b, size,
                            MetricSet::parse("ncells,vdist,pdepth,nsamples,reached,first"));
            CHECK(k.maxRgba <= 1e-5);
            CHECK(k.ncellsMismatch == 0);
            CHECK(k.maxOther <= 1e-4);
        }
    }
}

Grid marschnerLobb() {
    return generateVolume("marschner-lobb", glm::ivec3(17, 17, 17), nlohmann::json::object(),
                          std::nullopt, std::nullopt);
}

} // namespace

TEST_CASE("reciprocal pairs agree on corners3", "[renderers][reciprocity]") {
    const Scene s = sceneOf(generateVolume("corners3", std::nullopt, nlohmann::json::object(),
                                           std::nullopt, std::nullopt),
                            TransferFunction::fromSigma({{0, 1, 1, 1, 4.0}, {1, 0, 0, 0, 0.0}}));
    checkPairs(s, "corners3", 24);
}

TEST_CASE("reciprocal pairs agree on a Marschner-Lobb field", "[renderers][reciprocity]") {
    const Scene s =
        sceneOf(marschnerLobb(), TransferFunction::fromSigma({{0.0, 0, 0, 0, 0},
                                                              {0.45, 0.2, 0.5, 1.0, 0.2},
                                                              {0.6, 1, 0.7, 0.2, 4.0},
                                                              {1.0, 1, 1, 1, 8.0}}));
    checkPairs(s, "ml", 32);
}

TEST_CASE("reciprocal pairs agree on neghip", "[renderers][reciprocity][data][heavy]") {
    if (!test::haveSharedData()) {
        WARN("../shared/data not found: neghip skipped");
        return;
    }
    VolumeFileRequest req;
    req.file = test::sharedData() / "neghip_64x64x64_uint8.raw";
    const Scene s =
        sceneOf(loadVolumeFile(req), TransferFunction::fromSigma({{0, 0, 0, 0, 0},
                                                                  {40, 0.1, 0.3, 1.0, 0.0},
                                                                  {90, 1.0, 0.6, 0.2, 0.08},
                                                                  {255, 1, 1, 1, 0.3}}));
    checkPairs(s, "neghip", 32);
}

TEST_CASE("reciprocal pairs agree on a measured CT", "[renderers][reciprocity][data][heavy]") {
    if (!test::haveSharedData()) {
        WARN("../shared/data not found: CT skipped");
        return;
    }
    // The engine CT of the paper's Figure 6.3 scene, a 40x40x40 block of its 64x128x56
    // sub-volume where both cylinders' walls are (shifted origin, uint8 from .raw.gz), with
    // that scene's TF (air transparent).
    VolumeFileRequest req;
    req.file = test::sharedData() / "engine_256x256x128_uint8.raw.gz";
    req.subvolume = SubVolume{glm::ivec3(116, 100, 48), glm::ivec3(40, 40, 40)};
    const Scene s =
        sceneOf(loadVolumeFile(req), TransferFunction::fromSigma({{0, 0, 0, 0, 0},
                                                                  {60, 0, 0, 0, 0},
                                                                  {90, 0.3, 0.5, 0.9, 0.01},
                                                                  {140, 0.5, 0.7, 1.0, 0.03},
                                                                  {170, 1.0, 0.7, 0.3, 0.15},
                                                                  {255, 1.0, 1.0, 0.9, 0.6}}));
    checkPairs(s, "engine", 24);
}

TEST_CASE("proj-face-data equals ray-exact where the data model is exact",
          "[renderers][reciprocity]") {
    // A ramp: the trilinear field is linear along every ray, so face-data integration is exact.
    const Scene s = sceneOf(generateVolume("ramp", glm::ivec3(6, 5, 7),
                                           {{"axis", "x"}, {"v0", 0.0}, {"slope", 0.2}},
                                           glm::dvec3(1.0, 1.3, 0.7), glm::dvec3(-5e5, 3.0, 0.0)),
                            TransferFunction::fromSigma(
                                {{0.0, 0, 0, 1, 0.0}, {0.5, 1, 0.5, 0, 1.5}, {1.0, 1, 1, 1, 0.2}}));
    for (const NamedView& v : kViews) {
        INFO("view " << v.name);
        const PairResult r = comparePair(s, v, "proj-face-data", "ray-exact", 24);
        std::printf("exactness ramp     proj-face-data   %-9s max|dRGBA| %.3g, ncells differ %d/%d "
                    "(max A %.3f)\n",
                    v.name, r.maxRgba, r.ncellsMismatch, r.pixels, r.maxAlpha);
        CHECK(r.maxAlpha > 0.05);
        CHECK(r.maxRgba <= 1e-6);
        CHECK(r.ncellsMismatch == 0);
    }
}

TEST_CASE("proj-gouraud shows the Gouraud blur on corners3", "[renderers][gouraud]") {
    const Scene s = sceneOf(generateVolume("corners3", std::nullopt, nlohmann::json::object(),
                                           std::nullopt, std::nullopt),
                            TransferFunction::fromSigma({{0, 1, 1, 1, 4.0}, {1, 0, 0, 0, 0.0}}));
    const Camera cam = Camera::fromOrbit(Projection::Orthographic, OrbitView{30, 20, 0, 1},
                                         s.grid.boundsLower(), s.grid.boundsUpper(), 48, 48);
    RenderOptions o;
    o.threads = 2;
    o.metrics = MetricSet::parse("ncells");
    const RenderResult g = testRegistry().find("proj-gouraud")->render(s.volume(), cam, o);
    const RenderResult f = testRegistry().find("proj-face-data")->render(s.volume(), cam, o);
    double sum = 0, worst = 0;
    size_t n = 0;
    for (const char* ch : {"R", "G", "B", "A"}) {
        const auto& a = g.image.channel(ch);
        const auto& b = f.image.channel(ch);
        for (size_t i = 0; i < a.size(); ++i) {
            const double d = double(a[i]) - double(b[i]);
            sum += d * d;
            worst = std::max(worst, std::abs(d));
            ++n;
        }
    }
    const double rms = std::sqrt(sum / double(n));
    std::printf("gouraud corners3 vs proj-face-data: RMS %.4g, max %.4g\n", rms, worst);
    CHECK(rms > 1e-3);  // it differs: colour is interpolated, not integrated, across polygons
    CHECK(worst < 0.8); // but it is the same picture
    // The geometry is the same for both: the same fragments.
    CHECK(g.stats.at("fragments") == f.stats.at("fragments"));
}
