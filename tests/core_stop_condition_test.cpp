// The intensity condition of SPEC §6 (`--stop intensity:T`) in core/: the accumulator's test
// I ≥ T with I = luminance of the composited colour, and the segment models' depth where the
// partial colour's luminance reaches x — against closed forms (constant colour; constant σ with
// linear colour) and an independent brute-force quadrature (linear σ and colour, TF pieces).

#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <vector>

#include "core/metrics.h"
#include "core/segment_models.h"
#include "core/transfer_function.h"

using namespace dvrx;

namespace {

SegmentMetricInput stopSeg(double tIn, double tOut, double alpha, double lum) {
    SegmentMetricInput s;
    s.tIn = tIn;
    s.tOut = tOut;
    s.alpha = alpha;
    s.luminance = lum;
    s.samples = 1;
    return s;
}

/// ∫₀ᵈ l(s)·σ(s)·e^{−∫₀ˢσ} ds in long double: 3-point Gauss–Legendre on `n` panels between
/// the `breaks` (where l or σ may jump), σ linear on each panel so that τ at a node is exact by
/// the midpoint rule; every evaluation lies strictly inside a panel, so a jump is seen from the
/// correct side.
long double stopBrutePartial(double d, const std::function<double(double)>& lum,
                             const std::function<double(double)>& sigma, int n = 2000,
                             std::vector<double> breaks = {}) {
    static const long double x[3] = {-0.774596669241483377035853079956L, 0.0L,
                                     0.774596669241483377035853079956L};
    static const long double w[3] = {5.0L / 9, 8.0L / 9, 5.0L / 9};
    std::vector<double> cuts = {0.0};
    for (double b : breaks)
        if (b > 0.0 && b < d)
            cuts.push_back(b);
    cuts.push_back(d);
    long double tau = 0, sum = 0;
    for (size_t c = 0; c + 1 < cuts.size(); ++c) {
        const long double h = ((long double)cuts[c + 1] - cuts[c]) / n;
        for (int i = 0; i < n; ++i) {
            const long double a = cuts[c] + i * h;
            for (int k = 0; k < 3; ++k) {
                const long double s = a + h / 2 * (1 + x[k]);
                const long double t = tau + (s - a) * sigma(double((a + s) / 2));
                sum += h / 2 * w[k] * lum(double(s)) * sigma(double(s)) * std::exp(-t);
            }
            tau += h * sigma(double(a + h / 2));
        }
    }
    return sum;
}

/// The root of a non-decreasing g on [lo, hi] by plain bisection to the last bit.
double stopBisect(const std::function<double(double)>& g, double lo, double hi, double x) {
    for (int i = 0; i < 200 && hi - lo > 0; ++i) {
        const double m = 0.5 * (lo + hi);
        if (m == lo || m == hi)
            break;
        (g(m) < x ? lo : hi) = m;
    }
    return 0.5 * (lo + hi);
}

} // namespace

TEST_CASE("stop intensity: the accumulator stops where the composited luminance reaches T",
          "[core][metrics][stop]") {
    // Entry at t = 1. Segment 1 on [1,2]: α 0.2, luminance 0.2; segment 2 on [2,4]: α 0.5,
    // luminance 0.4 (constant colour). T = 0.4: after segment 1 I = 0.2; segment 2 adds
    // 0.8·0.4 = 0.32, so it holds there; the luminance needed from segment 2 alone is
    // x = (0.4 − 0.2)/0.8 = 0.25, i.e. its partial opacity 0.25·0.5/0.4 = 0.3125, reached at
    // 2 + 2·ln(1 − 0.3125)/ln(0.5) for a constant σ.
    MetricAccumulator acc(0.4, StopKind::Intensity);
    CHECK(acc.stopKind() == StopKind::Intensity);
    acc.beginRay(1.0);
    double a = 0.0;
    auto feed = [&](const SegmentMetricInput& s) {
        acc.addSegment(s, a);
        a += (1.0 - a) * s.alpha;
    };
    feed(stopSeg(1, 2, 0.2, 0.2));
    CHECK_FALSE(acc.conditionHeld());
    feed(stopSeg(2, 4, 0.5, 0.4));
    CHECK(acc.conditionHeld());
    feed(stopSeg(4, 5, 0.9, 0.9)); // after the condition: ignored
    const PixelMetrics m = acc.finish(5.0);
    const double depth = 2.0 + 2.0 * std::log(1.0 - 0.3125) / std::log(0.5);
    CHECK(m[Metric::Reached] == 1);
    CHECK(m[Metric::NCells] == 2);
    CHECK(m[Metric::VDist] == Approx(2.0));
    CHECK(m[Metric::PDepth] == Approx(depth - 1.0).epsilon(1e-14));

    // The opacity form of the same segments holds later (A after segment 2 is 0.6 ≥ 0.5 only).
    MetricAccumulator op(0.5, StopKind::Opacity);
    op.beginRay(1.0);
    op.addSegment(stopSeg(1, 2, 0.2, 0.2), 0.0);
    CHECK_FALSE(op.conditionHeld());
    op.addSegment(stopSeg(2, 4, 0.5, 0.4), 0.2);
    CHECK(op.conditionHeld());
    CHECK(op.finish(5.0)[Metric::PDepth] ==
          Approx(1.0 + 2.0 * std::log(1.0 - (1.0 - 0.5 / 0.8)) / std::log(0.5)).epsilon(1e-14));
}

TEST_CASE("stop intensity: the depth functor is asked for the luminance of the segment alone",
          "[core][metrics][stop]") {
    MetricAccumulator acc(0.3, StopKind::Intensity);
    acc.beginRay(0.0);
    int calls = 0;
    double asked = 0;
    auto depth = [&](StopKind kind, double x) {
        CHECK(kind == StopKind::Intensity);
        ++calls;
        asked = x;
        return 2.5;
    };
    // An opaque segment without colour: A = 0.5, I stays 0 (opacity alone never stops it).
    acc.addSegment(stopSeg(0, 1, 0.5, 0.0), 0.0, depth);
    acc.addSegment(stopSeg(1, 2, 0.2, 0.5), 0.5, depth); // I = 0.25 < 0.3
    CHECK_FALSE(acc.conditionHeld());
    acc.addSegment(stopSeg(2, 3, 0.4, 0.3), 0.6, depth); // I = 0.25 + 0.4·0.3 = 0.37
    CHECK(acc.conditionHeld());
    const PixelMetrics m = acc.finish(3.0);
    CHECK(calls == 1);
    CHECK(asked == Approx((0.3 - 0.25) / 0.4).epsilon(1e-14));
    CHECK(m[Metric::PDepth] == 2.5);
    CHECK(m[Metric::NCells] == 3);
}

TEST_CASE("stop intensity: never reached counts the whole ray, and a black ray never reaches",
          "[core][metrics][stop]") {
    // Fully opaque but black: A reaches 1, I stays 0.
    MetricAccumulator acc(1e-9, StopKind::Intensity);
    acc.beginRay(1.0);
    acc.addSegment(stopSeg(1, 2, 1.0, 0.0), 0.0);
    acc.addSegment(stopSeg(2, 3, 0.5, 0.9), 1.0); // hidden behind A = 1: adds nothing
    const PixelMetrics m = acc.finish(3.0);
    CHECK(m[Metric::Reached] == 0);
    CHECK(m[Metric::PDepth] == 2.0);
    CHECK(m[Metric::NCells] == 2);
    // A T above the final intensity (colours may exceed 1: no upper bound on T).
    MetricAccumulator hi(2.5, StopKind::Intensity);
    hi.beginRay(0.0);
    hi.addSegment(stopSeg(0, 1, 0.5, 2.0), 0.0);
    hi.addSegment(stopSeg(1, 2, 0.5, 2.0), 0.5); // I = 3 ≥ 2.5
    CHECK(hi.conditionHeld());
    CHECK(hi.finish(2.0)[Metric::PDepth] ==
          Approx(1.0 + std::log(1.0 - 1.0 * 0.5 / 2.0) / std::log(0.5)).epsilon(1e-14));
    CHECK(constantSigmaDepthAtLuminance(1, 3, 0.5, 0.4, 0.0) == 1.0);
    CHECK(constantSigmaDepthAtLuminance(1, 3, 0.5, 0.4, 0.4) == 3.0);
    CHECK(stopKindName(StopKind::Intensity) == "intensity");
    CHECK(parseStopKind("opacity") == StopKind::Opacity);
    CHECK_FALSE(parseStopKind("Intensity").has_value());
    CHECK(luminance(glm::dvec3(1, 1, 1)) == Approx(1.0).epsilon(1e-15));
}

TEST_CASE("stop intensity: linear-piece depth against closed forms",
          "[core][segment_models][stop]") {
    // Constant colour: lum·(1 − e^{−τ(d)}) with τ quadratic; constant σ: d = −ln(1 − x/lum)/σ.
    const double lum = 0.64212, sigma = 0.7, len = 4.0;
    for (double x : {1e-9, 0.01, 0.3, 0.6}) {
        INFO("x " << x);
        const double d = linearPieceDepthAtLuminance(len, lum, sigma, lum, sigma, x);
        CHECK(d == Approx(-std::log1p(-x / lum) / sigma).epsilon(1e-13));
    }
    // Beyond what the piece reaches: its whole length.
    CHECK(linearPieceDepthAtLuminance(len, lum, sigma, lum, sigma, 0.7) == len);
    CHECK(linearPieceDepthAtLuminance(len, lum, sigma, lum, sigma, 0.0) == 0.0);

    // Constant σ, colour linear in d, l(s) = l0 + k·s:
    // L(d) = l0·(1 − e^{−σd}) + k·((1 − e^{−σd})/σ − d·e^{−σd}); the root by bisection.
    for (const auto& [l0, l1, sg] : {std::tuple{0.1, 0.9, 0.7}, std::tuple{0.9, 0.05, 2.0},
                                     std::tuple{0.0, 0.5, 1e-3}, std::tuple{0.3, 0.6, 40.0}}) {
        const double L = 1.5, k = (l1 - l0) / L;
        auto closed = [&](double d) {
            const double e = std::exp(-sg * d), one = -std::expm1(-sg * d);
            return l0 * one + k * (one / sg - d * e);
        };
        for (double f : {1e-6, 0.25, 0.5, 0.999}) {
            const double x = f * closed(L);
            INFO("l0 " << l0 << " l1 " << l1 << " sigma " << sg << " fraction " << f);
            const double ref = stopBisect(closed, 0.0, L, x);
            const double d = linearPieceDepthAtLuminance(L, l0, sg, l1, sg, x);
            CHECK(std::abs(d - ref) <= 1e-12 * L);
        }
    }
}

TEST_CASE("stop intensity: linear-piece depth against brute force, sigma and colour linear",
          "[core][segment_models][stop]") {
    // σ and the luminance both linear in d: no closed form; the brute-force partial luminance
    // at the returned depth must equal x (its error over the slope is the depth error).
    struct Piece {
        double len, l0, s0, l1, s1;
    };
    for (const Piece& p : {Piece{1.0, 0.2, 0.1, 0.9, 3.0}, Piece{2.0, 0.9, 2.0, 0.1, 0.0},
                           Piece{0.5, 0.0, 0.0, 1.0, 5.0}, Piece{3.0, 0.5, 1e-4, 0.6, 2e-4}}) {
        auto lum = [&](double s) { return p.l0 + (p.l1 - p.l0) * s / p.len; };
        auto sig = [&](double s) { return p.s0 + (p.s1 - p.s0) * s / p.len; };
        const double total = double(stopBrutePartial(p.len, lum, sig));
        for (double f : {1e-4, 0.3, 0.9}) {
            const double x = f * total;
            const double d = linearPieceDepthAtLuminance(p.len, p.l0, p.s0, p.l1, p.s1, x);
            const double at = double(stopBrutePartial(d, lum, sig));
            const double slope =
                lum(d) * sig(d) * std::exp(-(p.s0 * d + (p.s1 - p.s0) * d * d / (2 * p.len)));
            INFO("piece " << p.len << " " << p.l0 << " " << p.s0 << " " << p.l1 << " " << p.s1
                          << " fraction " << f << " d " << d);
            REQUIRE(slope > 0);
            CHECK(std::abs(at - x) / slope <= 1e-10 * p.len);
        }
    }
}

TEST_CASE("stop intensity: data-segment depth across TF control values and steps",
          "[core][segment_models][stop]") {
    // Colour and σ both change piece by piece, with a step at 0.5; data linear 0.1 → 0.9.
    const TransferFunction tf = TransferFunction::fromSigma({{0.0, 0.0, 0.0, 0.0, 0.0},
                                                             {0.3, 1.0, 0.2, 0.1, 1.5},
                                                             {0.5, 0.2, 0.9, 0.3, 0.4},
                                                             {0.5, 0.9, 0.9, 0.9, 3.0},
                                                             {1.0, 0.1, 0.1, 1.0, 0.5}});
    const double len = 1.7, sIn = 0.1, sOut = 0.9;
    auto value = [&](double s) { return sIn + (sOut - sIn) * s / len; };
    auto lum = [&](double s) {
        const TfSample c = tf(value(s));
        return luminance(c.r, c.g, c.b);
    };
    auto sig = [&](double s) { return tf(value(s)).sigma; };
    const SegmentColor whole = integrateDataSegment(tf, len, sIn, sOut);
    const double total = luminance(whole.color);
    for (double f : {1e-5, 0.2, 0.5, 0.8, 0.9999}) {
        const double x = f * total;
        const double d = dataSegmentDepthAtLuminance(tf, len, sIn, sOut, x);
        // The model's own partial colour at d, and the independent brute force (cut at the
        // control values).
        const double at = luminance(integrateDataSegment(tf, d, sIn, value(d)).color);
        INFO("fraction " << f << " d " << d);
        CHECK(at == Approx(x).epsilon(1e-11));
        const std::vector<double> breaks = {(0.3 - sIn) / (sOut - sIn) * len,
                                            (0.5 - sIn) / (sOut - sIn) * len};
        CHECK(double(stopBrutePartial(d, lum, sig, 2000, breaks)) == Approx(x).epsilon(1e-11));
    }
    // Reversed direction and a constant sample.
    const double xr = 0.5 * luminance(integrateDataSegment(tf, len, sOut, sIn).color);
    const double dr = dataSegmentDepthAtLuminance(tf, len, sOut, sIn, xr);
    CHECK(luminance(integrateDataSegment(tf, dr, sOut, sOut + (sIn - sOut) * dr / len).color) ==
          Approx(xr).epsilon(1e-11));
    const TfSample c = tf(0.7);
    const double lc = luminance(c.r, c.g, c.b);
    CHECK(dataSegmentDepthAtLuminance(tf, len, 0.7, 0.7, 0.3 * lc) ==
          Approx(-std::log1p(-0.3) / c.sigma).epsilon(1e-14));
    // Colour-model segment: the luminance of the classified ends.
    const TfSample in{0.9, 0.6, 0.3, 1.0}, out{0.1, 0.2, 0.8, 2.0};
    CHECK(colorSegmentDepthAtLuminance(1.0, in, out, 0.1) ==
          linearPieceDepthAtLuminance(1.0, luminance(0.9, 0.6, 0.3), 1.0, luminance(0.1, 0.2, 0.8),
                                      2.0, 0.1));
}
