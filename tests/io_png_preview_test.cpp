// PNG previews (SPEC §7): premultiplied images over a background in sRGB, metric maps through
// a colour map with a colour bar whose ends match the map, and the colour maps themselves.

#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <filesystem>
#include <memory>

#include <stb/stb_image.h>

#include "core/error.h"
#include "io/colormap.h"
#include "io/png_preview.h"
#include "tests/test_support.h"

namespace fs = std::filesystem;
using dvrx::ColorMapKind;
using dvrx::InputError;
using dvrx::LayeredImage;
using Rgb8 = std::array<unsigned char, 3>;

namespace {

/// A PNG read back as 8-bit RGB.
struct Png {
    int width = 0, height = 0;
    std::unique_ptr<unsigned char, void (*)(void*)> data{nullptr, stbi_image_free};

    Rgb8 at(int x, int y) const {
        if (x < 0 || y < 0 || x >= width || y >= height)
            FAIL("pixel " << x << "," << y << " outside the " << width << "x" << height << " PNG");
        const unsigned char* p = data.get() + (size_t(y) * size_t(width) + size_t(x)) * 3;
        return {p[0], p[1], p[2]};
    }
};

Png loadPng(const fs::path& file) {
    Png png;
    int channels = 0;
    png.data.reset(stbi_load(file.c_str(), &png.width, &png.height, &channels, 3));
    INFO("stbi_load " << file << ": " << (png.data ? "ok" : stbi_failure_reason()));
    REQUIRE(png.data);
    CHECK(channels == 3);
    return png;
}

/// The sRGB transfer curve written out independently of the library: linear → 8-bit.
int srgbByte(double linear) {
    linear = std::clamp(linear, 0.0, 1.0);
    const double v =
        linear <= 0.0031308 ? linear * 12.92 : 1.055 * std::pow(linear, 1 / 2.4) - 0.055;
    return int(std::floor(v * 255.0 + 0.5));
}

std::string show(const Rgb8& c) {
    return "(" + std::to_string(c[0]) + "," + std::to_string(c[1]) + "," + std::to_string(c[2]) +
           ")";
}

bool near(const Rgb8& a, const Rgb8& b, int tolerance) {
    for (int i = 0; i < 3; ++i)
        if (std::abs(int(a[i]) - int(b[i])) > tolerance)
            return false;
    return true;
}

/// A w×h image with one channel `name` ramping from lo (pixel 0) to hi (last pixel).
LayeredImage rampImage(int w, int h, const std::string& name, double lo, double hi) {
    LayeredImage image(w, h);
    std::vector<float>& v = image.addChannel(name);
    for (size_t i = 0; i < v.size(); ++i)
        v[i] = float(v.size() == 1 ? hi : lo + (hi - lo) * double(i) / double(v.size() - 1));
    return image;
}

/// Count pixels of exactly `color` inside [x0, x1) × [y0, y1).
int countColor(const Png& png, int x0, int y0, int x1, int y1, Rgb8 color) {
    int n = 0;
    for (int y = std::max(y0, 0); y < std::min(y1, png.height); ++y)
        for (int x = std::max(x0, 0); x < std::min(x1, png.width); ++x)
            n += png.at(x, y) == color;
    return n;
}

constexpr Rgb8 kWhite = {255, 255, 255};

} // namespace

TEST_CASE("Colour maps have the documented ends and centre", "[io][png]") {
    using dvrx::colorMapLookup;
    INFO("viridis(0) " << show(colorMapLookup(ColorMapKind::Viridis, 0.0)));
    CHECK(near(colorMapLookup(ColorMapKind::Viridis, 0.0), {68, 1, 84}, 1));
    CHECK(near(colorMapLookup(ColorMapKind::Viridis, 1.0), {253, 231, 37}, 1));
    // viridis at 0.5 is matplotlib's #21918c (33,145,140).
    CHECK(near(colorMapLookup(ColorMapKind::Viridis, 0.5), {33, 145, 140}, 3));

    const Rgb8 centre = colorMapLookup(ColorMapKind::Diverging, 0.5);
    INFO("diverging(0.5) " << show(centre));
    CHECK(centre[0] >= 240);
    CHECK(centre[1] >= 240);
    CHECK(centre[2] >= 240);
    const Rgb8 low = colorMapLookup(ColorMapKind::Diverging, 0.0);
    const Rgb8 high = colorMapLookup(ColorMapKind::Diverging, 1.0);
    CHECK(low[2] > low[0]);   // blue end
    CHECK(high[0] > high[2]); // red end

    CHECK(colorMapLookup(ColorMapKind::Rainbow, 0.0) == Rgb8{0, 0, 255});
    CHECK(colorMapLookup(ColorMapKind::Rainbow, 0.25) == Rgb8{0, 255, 255});
    CHECK(colorMapLookup(ColorMapKind::Rainbow, 0.5) == Rgb8{0, 255, 0});
    CHECK(colorMapLookup(ColorMapKind::Rainbow, 0.75) == Rgb8{255, 255, 0});
    CHECK(colorMapLookup(ColorMapKind::Rainbow, 1.0) == Rgb8{255, 0, 0});
    CHECK(colorMapLookup(ColorMapKind::Grey, 0.0) == Rgb8{0, 0, 0});
    CHECK(colorMapLookup(ColorMapKind::Grey, 1.0) == kWhite);

    // Out-of-range and NaN inputs clamp to the ends.
    for (ColorMapKind k : {ColorMapKind::Rainbow, ColorMapKind::Grey, ColorMapKind::Viridis,
                           ColorMapKind::Diverging}) {
        INFO(dvrx::colorMapName(k));
        CHECK(colorMapLookup(k, -3.0) == colorMapLookup(k, 0.0));
        CHECK(colorMapLookup(k, 7.0) == colorMapLookup(k, 1.0));
        CHECK(colorMapLookup(k, std::nan("")) == colorMapLookup(k, 0.0));
        CHECK(dvrx::parseColorMap(dvrx::colorMapName(k)) == k);
    }
    // Grey and viridis get lighter all the way.
    for (int i = 1; i <= 100; ++i) {
        const Rgb8 a = colorMapLookup(ColorMapKind::Grey, (i - 1) / 100.0);
        const Rgb8 b = colorMapLookup(ColorMapKind::Grey, i / 100.0);
        CHECK(b[0] >= a[0]);
        const Rgb8 va = colorMapLookup(ColorMapKind::Viridis, (i - 1) / 100.0);
        const Rgb8 vb = colorMapLookup(ColorMapKind::Viridis, i / 100.0);
        CHECK(0.3 * vb[0] + 0.59 * vb[1] + 0.11 * vb[2] >=
              0.3 * va[0] + 0.59 * va[1] + 0.11 * va[2]);
    }
}

TEST_CASE("parseColorMap accepts the documented names only", "[io][png]") {
    CHECK(dvrx::parseColorMap("rainbow") == ColorMapKind::Rainbow);
    CHECK(dvrx::parseColorMap("grey") == ColorMapKind::Grey);
    CHECK(dvrx::parseColorMap("gray") == ColorMapKind::Grey);
    CHECK(dvrx::parseColorMap("viridis") == ColorMapKind::Viridis);
    CHECK(dvrx::parseColorMap("diverging") == ColorMapKind::Diverging);
    try {
        dvrx::parseColorMap("jet");
        FAIL("no exception");
    } catch (const InputError& e) {
        CHECK(e.field() == "--colormap");
        CHECK(e.value() == "jet");
    }
}

TEST_CASE("writeImagePng composites premultiplied colour over the background in sRGB",
          "[io][png]") {
    const fs::path dir = dvrx::test::scratchDir("png-image");
    LayeredImage image(3, 2);
    // Pixels: (0,0) half-transparent colour, (1,0) empty, (2,0) opaque, (0,1) over-bright,
    // (1,1) dark values in the linear toe of the curve, (2,1) NaN colour.
    const float r[] = {0.2f, 0.0f, 0.9f, 3.0f, 0.002f, NAN};
    const float g[] = {0.1f, 0.0f, 0.5f, 0.5f, 0.0f, 0.0f};
    const float b[] = {0.0f, 0.0f, 0.1f, -1.0f, 0.001f, 0.0f};
    const float a[] = {0.5f, 0.0f, 1.0f, 1.0f, 1.0f, 1.0f};
    const std::string prefix = "a.";
    for (auto [name, values] :
         {std::pair{"R", r}, std::pair{"G", g}, std::pair{"B", b}, std::pair{"A", a}}) {
        std::vector<float>& channel = image.addChannel(prefix + name);
        std::copy(values, values + 6, channel.begin());
    }
    image.addChannel("R", 1.0f); // an unprefixed layer that must not be used
    const std::array<double, 3> background = {0.2, 0.4, 0.6};
    const fs::path file = dir / "image.png";
    dvrx::writeImagePng(image, file, background, prefix);

    const Png png = loadPng(file);
    REQUIRE(png.width == 3);
    REQUIRE(png.height == 2);
    for (int i = 0; i < 6; ++i) {
        const int x = i % 3, y = i / 3;
        const double alpha = a[i];
        Rgb8 expected{};
        const float* colour[] = {r, g, b};
        for (int c = 0; c < 3; ++c) {
            const double linear = std::isnan(colour[c][i]) ? 0.0 : colour[c][i];
            expected[size_t(c)] = (unsigned char)srgbByte(linear + (1.0 - alpha) * background[c]);
        }
        INFO("pixel " << x << "," << y << " got " << show(png.at(x, y)) << " expected "
                      << show(expected));
        CHECK(png.at(x, y) == expected);
    }
    // A hand-checked value: 0.2 + 0.5·0.2 = 0.3 linear is sRGB 149.
    CHECK(png.at(0, 0)[0] == 149);
    CHECK(png.at(1, 0) == Rgb8{124, 170, 203}); // the background alone
    CHECK(fs::exists(file));
    CHECK(std::distance(fs::directory_iterator(dir), fs::directory_iterator()) == 1);
    fs::remove_all(dir);
}

TEST_CASE("PNG writers reject missing channels and bad folders without leaving files",
          "[io][png]") {
    const fs::path dir = dvrx::test::scratchDir("png-fail");
    LayeredImage image(4, 4);
    image.addChannel("R");
    image.addChannel("G");
    image.addChannel("B"); // no A
    try {
        dvrx::writeImagePng(image, dir / "x.png");
        FAIL("no exception");
    } catch (const InputError& e) {
        CHECK(e.value() == "A");
    }
    CHECK_THROWS_AS(dvrx::writeMetricPng(image, "ncells", dir / "m.png", {}), InputError);
    CHECK_THROWS_AS(dvrx::metricPngLayout(image, "ncells", {}), InputError);
    image.addChannel("A", 1.0f);
    try {
        dvrx::writeImagePng(image, dir / "missing" / "x.png");
        FAIL("no exception");
    } catch (const InputError& e) {
        CHECK(e.field() == "-o");
    }
    CHECK(fs::is_empty(dir));
    fs::remove_all(dir);
}

TEST_CASE("Metric PNG: data through the map, a colour bar panel whose ends match the map",
          "[io][png]") {
    const fs::path dir = dvrx::test::scratchDir("png-metric");
    const ColorMapKind maps[] = {ColorMapKind::Rainbow, ColorMapKind::Grey, ColorMapKind::Viridis,
                                 ColorMapKind::Diverging};
    const std::pair<int, int> sizes[] = {{64, 48}, {1, 1}, {8, 8}, {300, 20}, {20, 300}};
    for (ColorMapKind map : maps)
        for (const auto& [w, h] : sizes) {
            INFO(dvrx::colorMapName(map) << " " << w << "x" << h);
            LayeredImage image = rampImage(w, h, "ncells", 3.0, 40.0);
            dvrx::MetricPngOptions options;
            options.map = map;
            options.title = "ncells";
            const dvrx::MetricPngLayout layout = dvrx::metricPngLayout(image, "ncells", options);
            const fs::path file = dir / ("m_" + dvrx::colorMapName(map) + std::to_string(w) + "x" +
                                         std::to_string(h) + ".png");
            dvrx::writeMetricPng(image, "ncells", file, options);
            const Png png = loadPng(file);

            // The PNG has the announced size: wider than the image, at least a 128 px bar.
            REQUIRE(png.width == layout.width);
            REQUIRE(png.height == layout.height);
            CHECK(png.width > w + 20);
            CHECK(png.height >= h);
            CHECK(layout.barX0 >= w);
            CHECK(layout.barX1 - layout.barX0 >= 20);
            CHECK(layout.barY1 - layout.barY0 >= 128);
            CHECK(layout.barY1 - layout.barY0 >= h - 80);
            CHECK(layout.scale == (std::max(w, h) >= 256 ? 2 : 1));
            if (map == ColorMapKind::Diverging) {
                CHECK(layout.lo == Approx(-40.0));
                CHECK(layout.hi == Approx(40.0));
            } else {
                CHECK(layout.lo == Approx(w * h == 1 ? 40.0 : 3.0));
                CHECK(layout.hi == Approx(w * h == 1 ? 41.0 : 40.0));
            }

            // Bar ends: the top row is the map at 1, the bottom row the map at 0.
            const int barX = (layout.barX0 + layout.barX1) / 2;
            CHECK(png.at(barX, layout.barY0) == dvrx::colorMapLookup(map, 1.0));
            CHECK(png.at(layout.barX0, layout.barY1 - 1) == dvrx::colorMapLookup(map, 0.0));
            CHECK(png.at(layout.barX1 - 1, layout.barY1 - 1) == dvrx::colorMapLookup(map, 0.0));

            // Image pixels: the first and last pixel are the range ends.
            const double f0 = (3.0 - layout.lo) / (layout.hi - layout.lo);
            if (w * h > 1)
                CHECK(png.at(0, 0) == dvrx::colorMapLookup(map, f0));
            CHECK(png.at(w - 1, h - 1) ==
                  dvrx::colorMapLookup(map, (40.0 - layout.lo) / (layout.hi - layout.lo)));

            // Labels and title are drawn in white: right of the bar and above it.
            const int labelPixels =
                countColor(png, layout.barX1 + 1, 0, png.width, png.height, kWhite);
            const int titlePixels = countColor(png, w, 0, png.width, layout.barY0 - 8, kWhite);
            CHECK(labelPixels > 30);
            CHECK(titlePixels > 10);
            // Panel rows below a short image are panel-coloured, not garbage.
            if (png.height > h)
                CHECK(png.at(0, png.height - 1) == Rgb8{48, 48, 48});
        }
    fs::remove_all(dir);
}

TEST_CASE("Metric PNG: fixed range, NaN in magenta, no bar on request", "[io][png]") {
    const fs::path dir = dvrx::test::scratchDir("png-metric-opts");
    LayeredImage image(4, 1);
    std::vector<float>& v = image.addChannel("vdist.diff");
    v = {-1.0f, 0.0f, NAN, 5.0f};
    dvrx::MetricPngOptions options;
    options.map = ColorMapKind::Grey;
    options.lo = 0.0;
    options.hi = 2.0;
    options.colorBar = false;
    const dvrx::MetricPngLayout layout = dvrx::metricPngLayout(image, "vdist.diff", options);
    CHECK(layout.width == 4);
    CHECK(layout.height == 1);
    CHECK(layout.barX1 == layout.barX0);
    dvrx::writeMetricPng(image, "vdist.diff", dir / "noBar.png", options);
    const Png png = loadPng(dir / "noBar.png");
    REQUIRE(png.width == 4);
    REQUIRE(png.height == 1);
    CHECK(png.at(0, 0) == Rgb8{0, 0, 0});     // below the range: clamped
    CHECK(png.at(1, 0) == Rgb8{0, 0, 0});     // lo
    CHECK(png.at(2, 0) == Rgb8{255, 0, 255}); // NaN
    CHECK(png.at(3, 0) == kWhite);            // above the range: clamped

    SECTION("diverging auto range is symmetric and zero is white") {
        dvrx::MetricPngOptions d;
        d.map = ColorMapKind::Diverging;
        d.title = "vdist.diff";
        const dvrx::MetricPngLayout dl = dvrx::metricPngLayout(image, "vdist.diff", d);
        CHECK(dl.lo == -5.0);
        CHECK(dl.hi == 5.0);
        dvrx::writeMetricPng(image, "vdist.diff", dir / "div.png", d);
        const Png dp = loadPng(dir / "div.png");
        const Rgb8 zero = dp.at(1, 0);
        INFO("zero is " << show(zero));
        CHECK(zero == dvrx::colorMapLookup(ColorMapKind::Diverging, 0.5));
        CHECK(zero[0] >= 240);
        CHECK(zero[1] >= 240);
        CHECK(zero[2] >= 240);
        // The bar's middle row is the neutral colour too.
        const int mid = (dl.barY0 + dl.barY1 - 1) / 2;
        CHECK(near(dp.at((dl.barX0 + dl.barX1) / 2, mid),
                   dvrx::colorMapLookup(ColorMapKind::Diverging, 0.5), 6));
    }
    SECTION("an all-NaN or constant channel still writes") {
        LayeredImage flat(3, 3);
        flat.addChannel("nan", NAN);
        flat.addChannel("zero", 0.0f);
        dvrx::writeMetricPng(flat, "nan", dir / "nan.png", {});
        dvrx::writeMetricPng(flat, "zero", dir / "zero.png", {});
        CHECK(loadPng(dir / "nan.png").at(1, 1) == Rgb8{255, 0, 255});
        CHECK(loadPng(dir / "zero.png").at(1, 1) ==
              dvrx::colorMapLookup(ColorMapKind::Rainbow, 0.0));
    }
    fs::remove_all(dir);
}
