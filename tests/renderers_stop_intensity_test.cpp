// The intensity condition (SPEC §6, `--stop intensity:T`) in every algorithm of both bases:
// pdepth, ncells, reached and vdist against closed forms on a constant field (C(d) =
// c·(1 − e^{−σd}), pdepth = −ln(1 − T/lum(c))/σ) and on a ramp with linear colour (constant σ:
// L(d) = l₀(1 − e^{−σd}) + k((1 − e^{−σd})/σ − d·e^{−σd}), its root by bisection), and the
// reciprocal pairs' metrics against each other under the intensity stop.

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/algorithm.h"
#include "io/generators.h"
#include "io/scene.h"
#include "tests/test_registry.h"
#include "tests/test_support.h"

using namespace dvrx;

namespace {

using test::testRegistry;

constexpr double kStopColour[3] = {0.9, 0.6, 0.3};

Volume stopVolume(const Grid& g, const TransferFunction& tf) {
    return Volume{g, tf};
}

struct StopRender {
    std::vector<float> a, pdepth, ncells, reached, vdist;
};

StopRender stopRender(const std::string& algo, const Grid& g, const TransferFunction& tf,
                      const Camera& cam, StopKind kind, double t, double step = 0.0) {
    RenderOptions o;
    o.threads = 2;
    o.stop = kind;
    o.threshold = t;
    o.step = step;
    const RenderResult r = testRegistry().find(algo)->render(stopVolume(g, tf), cam, o);
    return {r.image.channel("A"), r.image.channel("metrics.pdepth"),
            r.image.channel("metrics.ncells"), r.image.channel("metrics.reached"),
            r.image.channel("metrics.vdist")};
}

Camera stopAxisCamera(const Grid& g, int size) {
    // Orbit azimuth 0, elevation 0: along −z, exactly axis-parallel (SPEC §3).
    return Camera::fromOrbit(Projection::Orthographic, OrbitView{0, 0, 0, 1}, g.boundsLower(),
                             g.boundsUpper(), size, size);
}

} // namespace

TEST_CASE("intensity stop on a constant field: every algorithm meets the closed form",
          "[renderers][stop]") {
    // 3x3x16 cells of 1 x 1 x 0.25: every ray along −z that hits has the chord 4.
    const Grid g =
        test::makeGrid({4, 4, 17}, {1, 1, 0.25}, {0, 0, 0}, [](int, int, int) { return 0.25; });
    const double sigma = 0.7;
    const auto& c = kStopColour;
    const TransferFunction tf =
        TransferFunction::fromSigma({{0, c[0], c[1], c[2], sigma}, {1, c[0], c[1], c[2], sigma}});
    const double lum = luminance(c[0], c[1], c[2]);
    const double finalI = lum * -std::expm1(-4.0 * sigma);
    const Camera cam = stopAxisCamera(g, 16);
    for (const AlgorithmInfo& info : testRegistry().all()) {
        if (!info.built())
            continue;
        for (const double t : {1e-7, 0.3, 0.999 * finalI, 1.001 * finalI}) {
            INFO(info.name << " T " << t);
            const StopRender r = stopRender(info.name, g, tf, cam, StopKind::Intensity, t);
            const bool reach = t < finalI;
            const double depth = reach ? -std::log1p(-t / lum) / sigma : 4.0;
            const double cells = reach ? std::floor(depth / 0.25) + 1 : 16;
            int hits = 0;
            double worst = 0;
            for (size_t i = 0; i < r.a.size(); ++i) {
                if (r.a[i] < 0.5)
                    continue; // a miss
                ++hits;
                worst = std::max(worst, std::abs(double(r.pdepth[i]) - depth));
                CHECK(r.reached[i] == (reach ? 1.0f : 0.0f));
                CHECK(r.ncells[i] == float(cells));
                CHECK(r.vdist[i] == Approx(0.25 * (cells - 0.5)).margin(1e-5));
            }
            std::printf("stop intensity constant %-17s T %-10.4g pdepth %.6f max|d| %.3g (%d "
                        "pixels)\n",
                        info.name.c_str(), t, depth, worst, hits);
            CHECK(hits >= 16);
            CHECK(worst <= 2e-6);
        }
        // The opacity form on the same field: −ln(1 − T)/σ, here 0.625, mid-cell. (Within half
        // a step of a cell boundary the regular models put the sample whose part straddles it
        // into the next cell, which clamps pdepth to that cell: not this test's subject.)
        const double tOpacity = -std::expm1(-sigma * 0.625);
        const StopRender o = stopRender(info.name, g, tf, cam, StopKind::Opacity, tOpacity);
        for (size_t i = 0; i < o.a.size(); ++i)
            if (o.a[i] >= 0.5)
                CHECK(o.pdepth[i] == Approx(0.625).margin(2e-6));
    }
}

TEST_CASE("intensity stop on a ramp with linear colour: exact models meet the closed form",
          "[renderers][stop]") {
    // v = z/4 on 2x2x8 cells of 1 x 1 x 0.5, σ constant, colour linear in v: along −z from
    // z = 4 the luminance is l(s) = l1 + (l0 − l1)·s/4, so C(d) has the closed form above.
    const Grid g =
        test::makeGrid({3, 3, 9}, {1, 1, 0.5}, {0, 0, 0}, [](int, int, int k) { return k / 8.0; });
    const double sigma = 0.6;
    const glm::dvec3 c0(0.1, 0.2, 0.9), c1(1.0, 0.8, 0.2);
    const TransferFunction tf =
        TransferFunction::fromSigma({{0, c0.x, c0.y, c0.z, sigma}, {1, c1.x, c1.y, c1.z, sigma}});
    const double l0 = luminance(c1), k = (luminance(c0) - luminance(c1)) / 4.0;
    auto closed = [&](double d) {
        const double e = std::exp(-sigma * d), one = -std::expm1(-sigma * d);
        return l0 * one + k * (one / sigma - d * e);
    };
    const Camera cam = stopAxisCamera(g, 12);
    for (const double t : {0.01, 0.2, 0.95 * closed(4.0)}) {
        double lo = 0, hi = 4;
        for (int i = 0; i < 200; ++i)
            (closed(0.5 * (lo + hi)) < t ? lo : hi) = 0.5 * (lo + hi);
        const double depth = 0.5 * (lo + hi);
        // Exact here: the data models (data linear along the ray, TF linear), the colour models
        // (σ constant, so classification commutes), ray-exact. The regular models converge at
        // order 2 in the step (their sampled colour is off by O(h²)); proj-gouraud's segments
        // have a constant colour, off by O(L) for a cell of length L.
        for (const AlgorithmInfo& info : testRegistry().all()) {
            if (!info.built())
                continue;
            const bool regular = info.sampling == Sampling::Regular;
            const bool gouraud = info.model == SegmentModel::Gouraud;
            auto worstOf = [&](double step) {
                const StopRender r =
                    stopRender(info.name, g, tf, cam, StopKind::Intensity, t, step);
                double worst = 0;
                int hits = 0;
                for (size_t i = 0; i < r.a.size(); ++i) {
                    if (r.a[i] < 0.5)
                        continue;
                    ++hits;
                    worst = std::max(worst, std::abs(double(r.pdepth[i]) - depth));
                    CHECK(r.reached[i] == 1.0f);
                    if (!regular)
                        CHECK(r.ncells[i] == float(std::floor(depth / 0.5) + 1));
                }
                CHECK(hits >= 4);
                return worst;
            };
            INFO(info.name << " T " << t);
            const double worst = worstOf(0.0);
            std::printf("stop intensity ramp %-17s T %-8.4g pdepth %.6f max|d| %.3g",
                        info.name.c_str(), t, depth, worst);
            if (regular) {
                // Default step 0.25, then 0.125 and 0.0625. The sampled colour is off by O(h²);
                // and a sample whose part of the ray straddles a cell boundary counts in the
                // cell that holds its point, so a condition met in that part before the
                // boundary is clamped to it: up to h/2 (docs/segment_models.md).
                const double half = worstOf(0.125), quarter = worstOf(0.0625);
                std::printf(", step 0.125 %.3g, 0.0625 %.3g", half, quarter);
                CHECK(worst <= 0.125 + 1e-2);
                CHECK(half <= 0.0625 + 2.5e-3);
                CHECK(quarter <= 0.03125 + 7e-4);
            } else if (gouraud)
                CHECK(worst <= 2e-2);
            else
                CHECK(worst <= 2e-6);
            std::printf("\n");
        }
    }
}

TEST_CASE("reciprocal pairs agree under the intensity stop", "[renderers][reciprocity][stop]") {
    const Grid ml = generateVolume("marschner-lobb", glm::ivec3(17, 17, 17),
                                   nlohmann::json::object(), std::nullopt, std::nullopt);
    const TransferFunction mlTf = TransferFunction::fromSigma({{0.0, 0, 0, 0, 0},
                                                               {0.45, 0.2, 0.5, 1.0, 0.2},
                                                               {0.6, 1, 0.7, 0.2, 4.0},
                                                               {1.0, 1, 1, 1, 8.0}});
    const Grid c3 = generateVolume("corners3", std::nullopt, nlohmann::json::object(), std::nullopt,
                                   std::nullopt);
    const TransferFunction c3Tf =
        TransferFunction::fromSigma({{0, 1, 1, 1, 4.0}, {1, 0, 0, 0, 0.0}});
    struct Case {
        const char* name;
        const Grid* g;
        const TransferFunction* tf;
    };
    struct View {
        const char* name;
        Projection p;
        double az, el;
    };
    const View views[] = {{"oblique", Projection::Orthographic, 30, 20},
                          {"az90", Projection::Orthographic, 90, 0},
                          {"persp", Projection::Perspective, 30, 20}};
    for (const Case& cs : {Case{"ml", &ml, &mlTf}, Case{"corners3", &c3, &c3Tf}})
        for (const View& v : views)
            for (const auto& [a, b] : reciprocalPairs())
                for (const double t : {0.02, 0.3}) {
                    INFO(cs.name << " " << v.name << " " << a << " vs " << b << " T " << t);
                    const Camera cam =
                        Camera::fromOrbit(v.p, OrbitView{v.az, v.el, 0, 1}, cs.g->boundsLower(),
                                          cs.g->boundsUpper(), 24, 24);
                    const StopRender ra = stopRender(a, *cs.g, *cs.tf, cam, StopKind::Intensity, t);
                    const StopRender rb = stopRender(b, *cs.g, *cs.tf, cam, StopKind::Intensity, t);
                    int cellsDiffer = 0, reachedDiffer = 0, reached = 0;
                    double worst = 0;
                    for (size_t i = 0; i < ra.a.size(); ++i) {
                        cellsDiffer += ra.ncells[i] != rb.ncells[i] ? 1 : 0;
                        reachedDiffer += ra.reached[i] != rb.reached[i] ? 1 : 0;
                        reached += ra.reached[i] > 0 ? 1 : 0;
                        worst = std::max(worst, double(std::abs(ra.pdepth[i] - rb.pdepth[i])));
                    }
                    std::printf("stop intensity reciprocity %-8s %-7s %-16s T %-4g reached %3d, "
                                "ncells differ %d, reached differ %d, max|dpdepth| %.3g\n",
                                cs.name, v.name, a.c_str(), t, reached, cellsDiffer, reachedDiffer,
                                worst);
                    CHECK(cellsDiffer == 0);
                    CHECK(reachedDiffer == 0);
                    CHECK(worst <= 1e-4);
                    if (t < 0.1)
                        CHECK(reached > 0);
                }
}
