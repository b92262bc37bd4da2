// Supersampling (`--spp N`, core/supersample.h) for every algorithm of both bases: a constant
// field seen along −z is piecewise constant in screen space, so a silhouette pixel's filtered
// colour is the covered fraction of its N×N sub-pixel centres times the inside colour — equal to
// the analytic coverage where the edges sit on the strata, within 1/(2N) per edge otherwise;
// metrics stay those of the primary ray; N = 1 is the plain render.

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "core/algorithm.h"
#include "core/supersample.h"
#include "tests/test_registry.h"
#include "tests/test_support.h"

using namespace dvrx;

namespace {

struct SppScene {
    Grid grid = test::makeGrid({3, 3, 3}, {1, 1, 1}, {0, 0, 0}, [](int, int, int) { return 0.5; });
    TransferFunction tf =
        TransferFunction::fromSigma({{0, 0.9, 0.6, 0.3, 0.8}, {1, 0.9, 0.6, 0.3, 0.8}});
    // Orthographic along −z, 8×8 pixels of 1×1 world units: pixel column x covers world
    // x ∈ [x − 2.7, x − 1.7], row y covers y ∈ [4.4 − y, 5.4 − y]; the box is [0, 2]³. So
    // columns 2, 3, 4 are covered 0.3, 1, 0.7 and rows 3, 4, 5 are covered 0.6, 1, 0.4.
    Camera camera =
        Camera::fromExplicit(Projection::Orthographic,
                             ExplicitView{{1.3, 1.4, 10}, {1.3, 1.4, 0}, {0, 1, 0}, 8, 30}, 8, 8);
};

double sppColumnCover(int x) {
    return x == 2 ? 0.3 : x == 3 ? 1.0 : x == 4 ? 0.7 : 0.0;
}
double sppRowCover(int y) {
    return y == 3 ? 0.6 : y == 4 ? 1.0 : y == 5 ? 0.4 : 0.0;
}

/// The covered fraction of N stratified centres (k + ½)/N along an axis whose inside part of
/// the pixel is the interval [lo, hi] ⊂ [0, 1] (in pixel units).
double sppStrataCover(double lo, double hi, int n) {
    int in = 0;
    for (int k = 0; k < n; ++k) {
        const double c = (k + 0.5) / n;
        in += c >= lo && c < hi ? 1 : 0;
    }
    return double(in) / n;
}

RenderResult sppRender(const std::string& algo, const SppScene& s, int spp,
                       const MetricSet& metrics = MetricSet::all()) {
    RenderOptions o;
    o.threads = 2;
    o.spp = spp;
    o.metrics = metrics;
    return test::testRegistry().find(algo)->render(Volume{s.grid, s.tf}, s.camera, o);
}

} // namespace

TEST_CASE("supersampling: silhouette pixels meet the analytic coverage in every algorithm",
          "[renderers][spp]") {
    const SppScene s;
    const double aIn = -std::expm1(-0.8 * 2.0);
    for (const AlgorithmInfo& info : test::testRegistry().all()) {
        if (!info.built())
            continue;
        INFO(info.name);
        // N = 10: every edge lies between strata at a multiple of 1/10, so the strata count the
        // covered area exactly.
        const RenderResult r = sppRender(info.name, s, 10);
        double worst = 0;
        for (int y = 0; y < 8; ++y)
            for (int x = 0; x < 8; ++x) {
                const double cover = sppColumnCover(x) * sppRowCover(y);
                worst = std::max(worst, std::abs(double(r.image.at("A", x, y)) - cover * aIn));
                CHECK(r.image.at("R", x, y) == Approx(0.9 * cover * aIn).margin(2e-6));
                CHECK(r.image.at("G", x, y) == Approx(0.6 * cover * aIn).margin(2e-6));
            }
        std::printf("spp 10 %-17s max|A - coverage*A_in| %.3g\n", info.name.c_str(), worst);
        CHECK(worst <= 2e-6);
        CHECK(r.stats.at("spp") == 10);

        // Other N: the strata's count, which is within 1/(2N) of the area per edge.
        for (int n : {2, 3, 4}) {
            INFO("spp " << n);
            const RenderResult q = sppRender(info.name, s, n, MetricSet::none());
            // Column 2's inside part is [0.7, 1], column 4's [0, 0.7]; row 3's [0.4, 1] from the
            // top, row 5's [0, 0.4].
            const double c2 = sppStrataCover(0.7, 1.0, n), c4 = sppStrataCover(0.0, 0.7, n);
            const double r3 = sppStrataCover(0.4, 1.0, n), r5 = sppStrataCover(0.0, 0.4, n);
            CHECK(std::abs(c2 - 0.3) <= 0.5 / n);
            CHECK(std::abs(r5 - 0.4) <= 0.5 / n);
            CHECK(q.image.at("A", 2, 4) == Approx(c2 * aIn).margin(2e-6));
            CHECK(q.image.at("A", 4, 4) == Approx(c4 * aIn).margin(2e-6));
            CHECK(q.image.at("A", 3, 3) == Approx(r3 * aIn).margin(2e-6));
            CHECK(q.image.at("A", 4, 5) == Approx(c4 * r5 * aIn).margin(2e-6));
            CHECK(q.image.at("A", 3, 4) == Approx(aIn).margin(2e-6));
        }
    }
}

TEST_CASE("supersampling: metrics stay those of the primary ray, N = 1 is the plain render",
          "[renderers][spp]") {
    const SppScene s;
    for (const AlgorithmInfo& info : test::testRegistry().all()) {
        if (!info.built())
            continue;
        INFO(info.name);
        const RenderResult one = sppRender(info.name, s, 1);
        const RenderResult plain = [&] {
            RenderOptions o;
            o.threads = 2;
            return info.render(Volume{s.grid, s.tf}, s.camera, o);
        }();
        for (const std::string& ch : one.image.channelNames())
            CHECK(one.image.channel(ch) == plain.image.channel(ch));
        CHECK(one.stats.count("spp") == 0);
        for (int n : {2, 3}) {
            const RenderResult r = sppRender(info.name, s, n);
            for (const std::string& ch : one.image.channelNames())
                if (ch.rfind("metrics.", 0) == 0)
                    CHECK(r.image.channel(ch) == one.image.channel(ch));
            // An inside pixel's colour is the same for every N (the mean of equal values).
            CHECK(r.image.at("A", 3, 4) == one.image.at("A", 3, 4));
            // The silhouette pixels are filtered, not the primary ray's.
            CHECK(r.image.at("A", 2, 4) != one.image.at("A", 2, 4));
        }
    }
    CHECK(sppOffset(0, 2) == -0.25);
    CHECK(sppOffset(1, 3) == 0.0);
}
