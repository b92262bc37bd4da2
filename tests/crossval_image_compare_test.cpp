// The comparison vocabulary: RMS, mean, max with pixel, PSNR, counts over tolerance.

#include <catch2/catch.hpp>

#include <cmath>

#include "crossval/image_compare.h"

using namespace dvrx::crossval;

TEST_CASE("channel statistics against hand-computed values", "[crossval]") {
    // 3×2 image, differences 0, 0.1, −0.2, 0, 0, 0.3
    const std::vector<float> a = {0.f, 0.5f, 0.2f, 1.f, 1.f, 0.3f};
    const std::vector<float> b = {0.f, 0.4f, 0.4f, 1.f, 1.f, 0.0f};
    const ChannelDiff d = compareChannel("R", a, b, 3, 0.15);
    const double e1 = double(0.5f) - double(0.4f), e2 = double(0.2f) - double(0.4f),
                 e3 = double(0.3f);
    CHECK(d.rms == Approx(std::sqrt((e1 * e1 + e2 * e2 + e3 * e3) / 6.0)));
    CHECK(d.meanAbs == Approx((std::abs(e1) + std::abs(e2) + e3) / 6.0));
    CHECK(d.maxAbs == Approx(e3));
    CHECK(d.maxX == 2);
    CHECK(d.maxY == 1);
    CHECK(d.overTolerance == 2);
    CHECK(d.psnr == Approx(-20.0 * std::log10(d.rms)));
    Tolerances t;
    t.fail = 0.15;
    t.failPercent = 50.0;
    CHECK(judge(d, t) == Verdict::Pass);
    t.failPercent = 10.0;
    CHECK(judge(d, t) == Verdict::Fail);
}

TEST_CASE("identical channels: PSNR infinite, no failures, and NaN fails", "[crossval]") {
    std::vector<float> a = {0.25f, 0.5f};
    const ChannelDiff d = compareChannel("A", a, a, 2, 0.0);
    CHECK(d.rms == 0.0);
    CHECK(std::isinf(d.psnr));
    CHECK(d.overTolerance == 0);
    std::vector<float> b = a;
    b[1] = NAN;
    const ChannelDiff n = compareChannel("A", a, b, 2, 1.0);
    CHECK(n.nonFinite == 1);
    CHECK(judge(n, Tolerances{}) == Verdict::Fail);
}
