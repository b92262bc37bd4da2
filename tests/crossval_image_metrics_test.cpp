// SSIM and LDR-FLIP (crossval/image_metrics.h) against closed forms: identical images, constant
// images (SSIM's luminance term alone; FLIP's colour pipeline alone), a contrast-scaled
// checkerboard whose windowed statistics follow from the window's alternating sum, symmetry,
// monotonicity in noise, black against white, and the reach of a one-pixel change.
// scikit-image's SSIM on real renders: tests/python/test_image_metrics.py.

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/layered_image.h"
#include "crossval/image_metrics.h"
#include "tests/catch_support.h"

using namespace dvrx;
using namespace dvrx::crossval;

namespace {

RgbImage filled(int w, int h, std::array<float, 3> rgb) {
    RgbImage img;
    img.width = w;
    img.height = h;
    for (size_t c = 0; c < 3; ++c)
        img.c[c].assign(size_t(w) * size_t(h), rgb[c]);
    return img;
}

/// A deterministic pattern in [0, 1) (a 64-bit LCG), different per channel.
RgbImage pattern(int w, int h, uint64_t seed) {
    RgbImage img = filled(w, h, {0, 0, 0});
    uint64_t s = seed;
    for (auto& c : img.c)
        for (float& v : c) {
            s = s * 6364136223846793005ull + 1442695040888963407ull;
            v = float(double(s >> 11) / double(uint64_t(1) << 53));
        }
    return img;
}

/// Noise in [−1, 1) of the same generator, one plane.
std::vector<double> noise(size_t n, uint64_t seed) {
    std::vector<double> out(n);
    uint64_t s = seed;
    for (double& v : out) {
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        v = 2.0 * double(s >> 11) / double(uint64_t(1) << 53) - 1.0;
    }
    return out;
}

/// Σ_k w_k·(−1)^k of the SSIM window (σ 1.5, radius 5, normalised), computed here from its
/// definition: the response of the window to a ±1 alternation along one axis.
double windowAlternatingSum() {
    double sum = 0.0, alt = 0.0;
    for (int k = -5; k <= 5; ++k) {
        const double w = std::exp(-double(k * k) / (2.0 * 1.5 * 1.5));
        sum += w;
        alt += (k % 2 == 0 ? 1.0 : -1.0) * w;
    }
    return alt / sum;
}

constexpr double kC1 = 0.01 * 0.01, kC2 = 0.03 * 0.03;

} // namespace

TEST_CASE("SSIM of an image with itself is 1 at every pixel", "[crossval][ssim]") {
    const RgbImage a = pattern(37, 23, 1);
    const SsimResult r = ssim(a, a);
    for (size_t c = 0; c < 3; ++c) {
        REQUIRE(r.map[c].size() == size_t(37 * 23));
        for (float v : r.map[c])
            REQUIRE(v == Approx(1.0).margin(1e-7));
        CHECK(r.mean[c] == Approx(1.0).margin(1e-12));
    }
    CHECK(r.meanAll == Approx(1.0).margin(1e-12));
}

TEST_CASE("SSIM of two constant images is the luminance term alone", "[crossval][ssim]") {
    // Windowed variances and covariance are 0, so the contrast-structure term is C2/C2 = 1 and
    // SSIM = (2·a·b + C1)/(a² + b² + C1) at every pixel, the border included (a reflected
    // constant is the same constant).
    const std::array<float, 3> va = {0.2f, 0.0f, 0.9f}, vb = {0.6f, 0.0f, 0.3f};
    const SsimResult r = ssim(filled(16, 12, va), filled(16, 12, vb));
    for (size_t c = 0; c < 3; ++c) {
        const double a = va[c], b = vb[c];
        const double expected = (2 * a * b + kC1) / (a * a + b * b + kC1);
        INFO("channel " << c << ": " << expected);
        for (float v : r.map[c])
            REQUIRE(v == Approx(expected).epsilon(1e-6));
        CHECK(r.mean[c] == Approx(expected).epsilon(1e-6));
    }
    CHECK(r.mean[1] == Approx(1.0)); // 0 against 0: C1/C1
}

TEST_CASE("SSIM of a contrast-scaled checkerboard follows the closed form", "[crossval][ssim]") {
    // a = m + d·s, b = m' + k·d·s with s = ±1 a checkerboard. A separable window of alternating
    // sum G sees, at an interior pixel of sign s: mean(a) = m + d·s·G², var(a) = d²(1 − G⁴),
    // var(b) = k²d²(1 − G⁴), cov = k·d²(1 − G⁴) — so SSIM = luminance(μa, μb) ·
    // (2k·v + C2)/((1 + k²)·v + C2) with v = d²(1 − G⁴). Per channel: k = 0.5 with the mean
    // kept, k = 1 with the mean shifted, k = −1 (inverted contrast: negative SSIM).
    const int w = 31, h = 27;
    const double G = windowAlternatingSum();
    const double G2 = G * G;
    const double m[3] = {0.5, 0.4, 0.5}, mb[3] = {0.5, 0.6, 0.5}, d[3] = {0.3, 0.2, 0.25},
                 k[3] = {0.5, 1.0, -1.0};
    RgbImage a = filled(w, h, {0, 0, 0}), b = a;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const double s = (x + y) % 2 == 0 ? 1.0 : -1.0;
            for (size_t c = 0; c < 3; ++c) {
                a.c[c][size_t(y * w + x)] = float(m[c] + d[c] * s);
                b.c[c][size_t(y * w + x)] = float(mb[c] + k[c] * d[c] * s);
            }
        }
    const SsimResult r = ssim(a, b);
    for (size_t c = 0; c < 3; ++c) {
        // The float images hold the values rounded to float: use those in the closed form.
        const double ap = a.c[c][0], an = a.c[c][1], bp = b.c[c][0], bn = b.c[c][1];
        const double ma = (ap + an) / 2, da = (ap - an) / 2, mbb = (bp + bn) / 2,
                     db = (bp - bn) / 2;
        auto expected = [&](double s) {
            const double ux = ma + da * s * G2, uy = mbb + db * s * G2;
            const double vx = da * da * (1 - G2 * G2), vy = db * db * (1 - G2 * G2),
                         vxy = da * db * (1 - G2 * G2);
            return (2 * ux * uy + kC1) * (2 * vxy + kC2) /
                   ((ux * ux + uy * uy + kC1) * (vx + vy + kC2));
        };
        double sum = 0.0;
        int count = 0;
        for (int y = 5; y < h - 5; ++y)
            for (int x = 5; x < w - 5; ++x) {
                const double e = expected((x + y) % 2 == 0 ? 1.0 : -1.0);
                INFO("channel " << c << " pixel " << x << "," << y);
                REQUIRE(r.map[c][size_t(y * w + x)] == Approx(e).margin(1e-6));
                sum += e;
                ++count;
            }
        CHECK(r.mean[c] == Approx(sum / count).margin(1e-7));
    }
    // The closed forms at a glance: k = 1 keeps structure and contrast, only the mean moves;
    // k = −1 gives −(1 − C2/(2v + C2)) · luminance.
    CHECK(r.mean[1] < 1.0);
    CHECK(r.mean[2] < -0.9);
    CHECK(r.meanAll == Approx((r.mean[0] + r.mean[1] + r.mean[2]) / 3).epsilon(1e-15));
}

TEST_CASE("SSIM is symmetric and independent of the thread count", "[crossval][ssim]") {
    const RgbImage a = pattern(40, 30, 7), b = pattern(40, 30, 8);
    const SsimResult ab = ssim(a, b, 1), ba = ssim(b, a, 1), ab4 = ssim(a, b, 4);
    for (size_t c = 0; c < 3; ++c) {
        CHECK(ab.map[c] == ba.map[c]);
        CHECK(ab.map[c] == ab4.map[c]);
    }
    CHECK(ab.meanAll == ba.meanAll);
    CHECK(ab.meanAll == ab4.meanAll);
    CHECK(ab.meanAll < 0.2); // two unrelated noise images
}

TEST_CASE("SSIM and FLIP reject images of different sizes, SSIM images under 11x11",
          "[crossval][ssim][flip]") {
    using dvrx::test::catchInputError;
    const InputError e1 = catchInputError([] { ssim(filled(12, 12, {}), filled(12, 13, {})); });
    CHECK(e1.value() == "12x12 vs 12x13");
    const InputError e2 = catchInputError([] { ssim(filled(10, 40, {}), filled(10, 40, {})); });
    CHECK(e2.field() == "ssim");
    CHECK(e2.value() == "10x40");
    const InputError e3 = catchInputError([] { flip(filled(4, 4, {}), filled(5, 4, {})); });
    CHECK(e3.field() == "flip");
    const InputError e4 = catchInputError([] { flip(filled(4, 4, {}), filled(4, 4, {}), 0.0); });
    CHECK(e4.field() == "pixels_per_degree");
}

TEST_CASE("compositeOver: premultiplied colour over the background, clamped", "[crossval]") {
    LayeredImage img(2, 1);
    img.addChannel("a.R") = {0.25f, 0.9f};
    img.addChannel("a.G") = {0.0f, NAN};
    img.addChannel("a.B") = {0.5f, 0.1f};
    img.addChannel("a.A") = {0.5f, 0.2f};
    const RgbImage c = compositeOver(img, "a.", {0.4, 1.0, 0.2});
    // C + (1 − A)·bg: pixel 0 (0.25 + 0.2, 0 + 0.5, 0.5 + 0.1); pixel 1 R 0.9 + 0.32 → 1, NaN → 0.
    CHECK(c.c[0][0] == Approx(0.45));
    CHECK(c.c[1][0] == Approx(0.5));
    CHECK(c.c[2][0] == Approx(0.6));
    CHECK(c.c[0][1] == 1.0f);
    CHECK(c.c[1][1] == 0.0f);
    CHECK(c.c[2][1] == Approx(0.26));
    const InputError e = dvrx::test::catchInputError([&] { compositeOver(img, "b.", {}); });
    CHECK(e.value() == "b.R");
}

TEST_CASE("FLIP of an image with itself is 0", "[crossval][flip]") {
    const RgbImage a = pattern(33, 21, 3);
    const FlipResult r = flip(a, a);
    REQUIRE(r.map.size() == size_t(33 * 21));
    for (float v : r.map)
        REQUIRE(v == 0.0f);
    CHECK(r.mean == 0.0);
    CHECK(r.pixelsPerDegree == kFlipDefaultPixelsPerDegree);
}

TEST_CASE("FLIP is symmetric, between 0 and 1, and independent of the thread count",
          "[crossval][flip]") {
    // Every step treats both images alike and the distances (HyAB; the differences of edge and
    // point magnitudes) are symmetric, so swapping reference and test gives the same map —
    // bit for bit. "reference first" matters only for HDR-FLIP's exposure range.
    const RgbImage a = pattern(45, 32, 11), b = pattern(45, 32, 12);
    const FlipResult ab = flip(a, b, 67.0, 1), ba = flip(b, a, 67.0, 1), ab4 = flip(a, b, 67.0, 4);
    CHECK(ab.map == ba.map);
    CHECK(ab.map == ab4.map);
    CHECK(ab.mean == ba.mean);
    CHECK(*std::min_element(ab.map.begin(), ab.map.end()) >= 0.0f);
    CHECK(*std::max_element(ab.map.begin(), ab.map.end()) <= 1.0f);
    CHECK(ab.mean > 0.3);
}

TEST_CASE("FLIP grows with the amplitude of noise", "[crossval][flip]") {
    const int w = 48, h = 40;
    const RgbImage ref = filled(w, h, {0.5f, 0.45f, 0.4f});
    const std::vector<double> n = noise(size_t(w * h), 99);
    double previous = 0.0;
    for (double amplitude : {0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.35}) {
        RgbImage test = ref;
        for (size_t c = 0; c < 3; ++c)
            for (size_t i = 0; i < n.size(); ++i)
                test.c[c][i] = float(ref.c[c][i] + amplitude * n[i]); // grey noise, no clamping
        const double mean = flip(ref, test).mean;
        INFO("amplitude " << amplitude << ": mean " << mean);
        CHECK(mean > previous);
        previous = mean;
    }
    CHECK(previous < 1.0);
}

TEST_CASE("FLIP of uniform images is the redistributed HyAB distance of their colours",
          "[crossval][flip]") {
    // Uniform images have no features (both detectors' weights sum to 0), so FLIP is the colour
    // error alone: HyAB^0.7 of the Hunt-adjusted L*a*b* colours, redistributed with c_max, the
    // distance of pure green and pure blue. Greys (v, v, v) have Y/Yn = v, a* = b* = 0 and
    // L* = 116·v^(1/3) − 16, so only c_max needs the CIELAB of the sRGB primaries: green
    // (87.737, −86.185, 83.181) and blue (32.303, 79.197, −107.864), D65 (IEC 61966-2-1).
    const double gL = 87.737, ga = -86.185, gb = 83.181, bL = 32.303, ba = 79.197, bb = -107.864;
    const double hyabGB = std::abs(gL - bL) + std::hypot(0.01 * gL * ga - 0.01 * bL * ba,
                                                         0.01 * gL * gb - 0.01 * bL * bb);
    const double cmax = std::pow(hyabGB, 0.7), knee = 0.4 * cmax;
    auto redistribute = [&](double e) {
        return e < knee ? 0.95 / knee * e : 0.95 + (e - knee) / (cmax - knee) * 0.05;
    };
    auto lStar = [](double v) {
        const double d = 6.0 / 29.0;
        return 116.0 * (v > d * d * d ? std::cbrt(v) : v / (3 * d * d) + 4.0 / 29.0) - 16.0;
    };
    struct Case {
        float a, b;
    };
    for (const Case& c :
         {Case{0.0f, 1.0f}, Case{0.5f, 0.52f}, Case{0.0f, 0.5f}, Case{0.001f, 0.004f}}) {
        const double expected = redistribute(std::pow(std::abs(lStar(c.a) - lStar(c.b)), 0.7));
        INFO("grey " << c.a << " vs " << c.b << ": expected " << expected);
        const FlipResult r = flip(filled(20, 16, {c.a, c.a, c.a}), filled(20, 16, {c.b, c.b, c.b}));
        CHECK(r.mean == Approx(expected).epsilon(2e-4));
        for (float v : r.map)
            REQUIRE(v == Approx(r.mean).epsilon(1e-5));
    }
    // Black against white: L* 0 against 100, 100^0.7 = 25.12 above the knee: 0.96738.
    const FlipResult bw = flip(filled(20, 16, {0, 0, 0}), filled(20, 16, {1, 1, 1}));
    CHECK(bw.mean == Approx(0.96738).margin(2e-5));
}

TEST_CASE("FLIP: a one-pixel change reaches only as far as the filters", "[crossval][flip]") {
    // At 67 pixels per degree the CSF kernels reach ceil(3·sqrt(0.04/(2π²))·67) = ceil(9.05) = 10
    // pixels, the feature detectors ceil(3·0.041·67) = ceil(8.24) = 9.
    CHECK(flipRadii(67.0).colour == 10);
    CHECK(flipRadii(67.0).feature == 9);
    CHECK(flipRadii(67.0206).colour == 10); // the reference's 0.7·3840/0.7·π/180
    CHECK(flipRadii(67.0206).feature == 9);
    CHECK(flipRadii(30.0).colour == 5);  // 4.05 → 5
    CHECK(flipRadii(30.0).feature == 4); // 3.69 → 4

    const int w = 64, h = 56, px = 30, py = 25;
    const RgbImage ref = pattern(w, h, 5);
    RgbImage test = ref;
    test.c[0][size_t(py * w + px)] = 1.0f - test.c[0][size_t(py * w + px)];
    test.c[2][size_t(py * w + px)] = 0.0f;
    for (double ppd : {67.0, 30.0}) {
        const int reach = std::max(flipRadii(ppd).colour, flipRadii(ppd).feature);
        const FlipResult r = flip(ref, test, ppd);
        int outside = 0, inside = 0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const bool near = std::abs(x - px) <= reach && std::abs(y - py) <= reach;
                const float v = r.map[size_t(y * w + x)];
                outside += !near && v != 0.0f;
                inside += near && v > 0.0f;
            }
        INFO("ppd " << ppd << ", reach " << reach);
        CHECK(outside == 0);
        CHECK(r.map[size_t(py * w + px)] > 0.0f);
        CHECK(inside > (2 * reach + 1) * (2 * reach + 1) / 2); // it does reach out
    }
}
