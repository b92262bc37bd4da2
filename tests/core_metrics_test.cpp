// The §6 metric accumulator: threshold reached mid-segment, never reached, a miss, and the
// metric-set vocabulary.

#include <catch2/catch.hpp>

#include <cmath>

#include "core/error.h"
#include "core/metrics.h"

using namespace dvrx;

namespace {

SegmentMetricInput seg(double tIn, double tOut, double alpha, double vMin, double vMax,
                       int samples) {
    SegmentMetricInput s;
    s.tIn = tIn;
    s.tOut = tOut;
    s.alpha = alpha;
    s.vMin = vMin;
    s.vMax = vMax;
    s.samples = samples;
    return s;
}

} // namespace

TEST_CASE("metrics: threshold reached inside a segment, constant-sigma depth", "[core][metrics]") {
    // Entry at t = 1. Segment 1: α 0.2 on [1,2]; segment 2: α 0.5 on [2,4]; T = 0.4.
    // After segment 1 A = 0.2; inside segment 2 the opacity needed is x = 1 − 0.6/0.8 = 0.25,
    // reached at 2 + 2·ln(0.75)/ln(0.5) for a constant σ.
    MetricAccumulator acc(0.4);
    acc.beginRay(1.0);
    double a = 0.0;
    auto feed = [&](const SegmentMetricInput& s) {
        acc.addSegment(s, a);
        a += (1.0 - a) * s.alpha;
    };
    feed(seg(1, 2, 0.2, 0.5, 1.5, 2));
    CHECK_FALSE(acc.conditionHeld());
    feed(seg(2, 4, 0.5, -1.0, 0.7, 1));
    CHECK(acc.conditionHeld());
    feed(seg(4, 5, 0.9, -7.0, 9.0, 1)); // after the condition: ignored
    const PixelMetrics m = acc.finish(5.0);
    const double depth = 2.0 + 2.0 * std::log(0.75) / std::log(0.5);
    CHECK(m[Metric::NCells] == 2);
    CHECK(m[Metric::VDist] == Approx(3.0 - 1.0));
    CHECK(m[Metric::PDepth] == Approx(depth - 1.0).margin(1e-14));
    CHECK(m[Metric::NSamples] == 3);
    CHECK(m[Metric::Reached] == 1);
    CHECK(m[Metric::VMin] == -1.0);
    CHECK(m[Metric::VMax] == 1.5);
    CHECK(m[Metric::First] == 0.0);
}

TEST_CASE("metrics: a custom depth functor is called once with the needed opacity",
          "[core][metrics]") {
    MetricAccumulator acc(0.5);
    acc.beginRay(0.0);
    int calls = 0;
    double asked = 0;
    auto depth = [&](StopKind kind, double x) {
        CHECK(kind == StopKind::Opacity);
        ++calls;
        asked = x;
        return 0.75;
    };
    acc.addSegment(seg(0, 1, 0.0, 0, 0, 2), 0.0, depth); // transparent: first stays −1
    acc.addSegment(seg(1, 2, 0.0, 0, 0, 1), 0.0, depth);
    acc.addSegment(seg(2, 3, 0.8, 0, 1, 1), 0.0, depth);
    acc.addSegment(seg(3, 4, 0.8, 0, 1, 1), 0.8, depth);
    const PixelMetrics m = acc.finish(4.0);
    CHECK(calls == 1);
    CHECK(asked == Approx(0.5));
    CHECK(m[Metric::First] == 2.0);
    CHECK(m[Metric::NCells] == 3);
    // The functor's t is clamped into its segment [2, 3].
    CHECK(m[Metric::PDepth] == 2.0);
    CHECK(m[Metric::VDist] == 2.5);
}

TEST_CASE("metrics: a ray that never reaches the threshold counts the whole chord",
          "[core][metrics]") {
    MetricAccumulator acc(0.9);
    acc.beginRay(3.0);
    double a = 0.0;
    for (int k = 0; k < 4; ++k) {
        const auto s = seg(3.0 + k, 4.0 + k, 0.1, 0.1 * k, 0.1 * k + 0.05, k == 0 ? 2 : 1);
        acc.addSegment(s, a);
        a += (1.0 - a) * s.alpha;
    }
    const PixelMetrics m = acc.finish(7.0);
    CHECK_FALSE(acc.conditionHeld());
    CHECK(m[Metric::NCells] == 4);
    CHECK(m[Metric::VDist] == Approx(6.5 - 3.0));
    CHECK(m[Metric::PDepth] == 4.0);
    CHECK(m[Metric::NSamples] == 5);
    CHECK(m[Metric::Reached] == 0);
    CHECK(m[Metric::VMin] == 0.0);
    CHECK(m[Metric::VMax] == Approx(0.35));
    CHECK(m[Metric::First] == 0.0);
}

TEST_CASE("metrics: a miss gives 0 everywhere and first = -1, no NaN", "[core][metrics]") {
    MetricAccumulator acc(0.06);
    acc.beginRay(0.0);
    const PixelMetrics m = acc.finish(0.0);
    for (Metric k : kAllMetrics) {
        INFO(metricName(k));
        CHECK(m[k] == (k == Metric::First ? -1.0 : 0.0));
        CHECK_FALSE(std::isnan(m[k]));
    }
    const PixelMetrics p = PixelMetrics::miss();
    CHECK(p.v == m.v);
    // beginRay resets a used accumulator.
    acc.addSegment(seg(0, 1, 0.5, 0, 1, 2), 0.0);
    acc.beginRay(2.0);
    CHECK(acc.finish(2.0).v == p.v);
}

TEST_CASE("metrics: threshold 1 and a fully opaque segment", "[core][metrics]") {
    MetricAccumulator acc(1.0);
    acc.beginRay(0.0);
    acc.addSegment(seg(0, 2, 1.0, 0, 1, 2), 0.0);
    const PixelMetrics m = acc.finish(2.0);
    CHECK(m[Metric::Reached] == 1);
    CHECK(m[Metric::PDepth] == 2.0);
}

TEST_CASE("metrics: constantSigmaDepth", "[core][metrics]") {
    CHECK(constantSigmaDepth(1, 3, 0.5, 0.0) == 1.0);
    CHECK(constantSigmaDepth(1, 3, 0.5, 0.5) == 3.0);
    // Half the optical depth: 1 − √(1 − α).
    CHECK(constantSigmaDepth(1, 3, 0.75, 0.5) == Approx(2.0).margin(1e-15));
}

TEST_CASE("metrics: names and metric sets", "[core][metrics]") {
    CHECK(metricName(Metric::NCells) == "ncells");
    CHECK(metricName(Metric::First) == "first");
    CHECK(MetricSet::all().list().size() == size_t(kMetricCount));
    CHECK(MetricSet::none().empty());
    CHECK(MetricSet::parse("none").toString() == "none");
    const MetricSet s = MetricSet::parse("vmin,ncells");
    CHECK(s.contains(Metric::NCells));
    CHECK(s.contains(Metric::VMin));
    CHECK_FALSE(s.contains(Metric::VMax));
    CHECK(s.toString() == "ncells,vmin"); // canonical order of §6
    CHECK_THROWS_AS(MetricSet::parse("ncells,bogus"), InputError);
    try {
        MetricSet::parse("bogus");
    } catch (const InputError& e) {
        CHECK(e.field() == "--metrics");
        CHECK(e.value() == "bogus");
    }
}
