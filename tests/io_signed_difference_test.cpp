// The paper's signed, hue-coded RGB difference picture (io/signed_difference.h, the paper's §2
// Figure 2.1): known signed differences map to the documented bytes 128 + round(127·Δ/s) per
// bank, the legend's swatches show each bank at ±s, "all ±s" and 0 in the documented colours,
// and the PNG decodes (stb_image) to the same picture.

#include <catch2/catch.hpp>

#include <cmath>
#include <memory>

#include <stb/stb_image.h>

#include "core/error.h"
#include "io/signed_difference.h"

using namespace dvrx;

namespace {

/// A 4×3 comparison's diff.R, diff.G, diff.B: pixel i holds the triple values[i].
LayeredImage signedDiffLayers(const std::vector<std::array<float, 3>>& values) {
    LayeredImage img(4, 3);
    auto& r = img.addChannel("diff.R");
    auto& g = img.addChannel("diff.G");
    auto& b = img.addChannel("diff.B");
    for (size_t i = 0; i < values.size(); ++i) {
        r[i] = values[i][0];
        g[i] = values[i][1];
        b[i] = values[i][2];
    }
    return img;
}

} // namespace

TEST_CASE("signed difference: a known difference maps to the documented colours",
          "[io][signed-difference]") {
    const double s = 0.25;
    // 128 + round(127·Δ/s) per bank, clamped to ±s.
    CHECK(signedDifferenceColor(0, 0, 0, s) == RgbBytes{128, 128, 128});
    CHECK(signedDifferenceColor(0.25, 0, 0, s) == RgbBytes{255, 128, 128});
    CHECK(signedDifferenceColor(-0.25, 0, 0, s) == RgbBytes{1, 128, 128});
    CHECK(signedDifferenceColor(0, 0.25, -0.25, s) == RgbBytes{128, 255, 1});
    CHECK(signedDifferenceColor(0.125, -0.0625, 1.0, s) == RgbBytes{192, 96, 255});
    CHECK(signedDifferenceColor(-9, 9, -0.01, s) == RgbBytes{1, 255, 123});
    CHECK(signedDifferenceColor(std::nan(""), 0, 0, s) == RgbBytes{0, 0, 0});
}

TEST_CASE("signed difference: the picture and its legend", "[io][signed-difference]") {
    // The largest |Δ| is 0.4 (pixel 2's blue): s = 0.4.
    std::vector<std::array<float, 3>> v(12, {0.0f, 0.0f, 0.0f});
    v[1] = {0.2f, 0.0f, 0.0f};   // a larger in red by s/2
    v[2] = {0.0f, 0.0f, -0.4f};  // b larger in blue by s
    v[5] = {0.1f, 0.1f, 0.1f};   // a brighter in every bank by s/4
    v[6] = {-0.1f, 0.3f, -0.2f}; // mixed signs
    const LayeredImage img = signedDiffLayers(v);
    const SignedDifferenceLayout l = signedDifferenceLayout(img);
    CHECK(l.scale == Approx(0.4));
    CHECK(l.width > 4);
    CHECK(l.height >= 3);
    const RgbPicture p = signedDifferencePicture(img);
    REQUIRE(p.width == l.width);
    REQUIRE(p.height == l.height);
    CHECK(p.at(0, 0) == RgbBytes{128, 128, 128});
    CHECK(p.at(1, 0) == RgbBytes{192, 128, 128}); // 128 + round(63.5)
    CHECK(p.at(2, 0) == RgbBytes{128, 128, 1});
    CHECK(p.at(1, 1) == RgbBytes{160, 160, 160}); // 128 + round(31.75)
    CHECK(p.at(2, 1) == RgbBytes{96, 223, 64}); // 128 − 32, 128 + round(95.25), 128 − 64 (63.5)

    // The legend: every bank at ±s, all banks at ±s, and 0, in the documented colours.
    const std::map<std::string, RgbBytes> documented = {
        {"R +s", {255, 128, 128}},   {"R -s", {1, 128, 128}},   {"G +s", {128, 255, 128}},
        {"G -s", {128, 1, 128}},     {"B +s", {128, 128, 255}}, {"B -s", {128, 128, 1}},
        {"all +s", {255, 255, 255}}, {"all -s", {1, 1, 1}},     {"0", {128, 128, 128}}};
    REQUIRE(l.swatches.size() == documented.size());
    for (const SignedDifferenceSwatch& sw : l.swatches) {
        INFO(sw.label);
        REQUIRE(documented.count(sw.label) == 1);
        CHECK(sw.color == documented.at(sw.label));
        CHECK(sw.x0 >= 4); // in the panel, right of the image
        CHECK(sw.x1 <= p.width);
        CHECK(sw.y1 <= p.height);
        CHECK(p.at((sw.x0 + sw.x1) / 2, (sw.y0 + sw.y1) / 2) == sw.color);
        CHECK(p.at(sw.x0, sw.y0) == sw.color);
        CHECK(p.at(sw.x1 - 1, sw.y1 - 1) == sw.color);
    }

    // A given scale; no legend; the PNG decodes to the same picture.
    SignedDifferenceOptions o;
    o.scale = 0.1;
    o.legend = false;
    const RgbPicture q = signedDifferencePicture(img, o);
    CHECK(q.width == 4);
    CHECK(q.at(1, 0) == RgbBytes{255, 128, 128});
    const std::string png = encodeSignedDifferencePng(img);
    int w = 0, h = 0, n = 0;
    std::unique_ptr<unsigned char, void (*)(void*)> px(
        stbi_load_from_memory(reinterpret_cast<const unsigned char*>(png.data()), int(png.size()),
                              &w, &h, &n, 3),
        stbi_image_free);
    REQUIRE(px);
    CHECK(w == p.width);
    CHECK(h == p.height);
    CHECK(std::vector<unsigned char>(px.get(), px.get() + size_t(w) * size_t(h) * 3) == p.rgb);

    // All zero: s = 1, every pixel grey.
    const LayeredImage zero = signedDiffLayers({});
    CHECK(signedDifferenceLayout(zero).scale == 1.0);
    CHECK(signedDifferencePicture(zero).at(3, 2) == RgbBytes{128, 128, 128});

    // A missing channel names itself.
    LayeredImage missing(2, 2);
    missing.addChannel("diff.R");
    try {
        signedDifferencePicture(missing);
        FAIL("no error");
    } catch (const InputError& e) {
        CHECK(e.value() == "diff.G");
    }
}
