// The compare report shows the paper's signed, hue-coded RGB difference (issue 18 item 3) beside
// the per-channel diverging maps: writeCompareReport writes diff.rgb.png, whose image pixels are
// the documented code of io/signed_difference.h applied to the comparison's diff.R, G, B with
// s = their largest |Δ|, and the page shows it.

#include <catch2/catch.hpp>

#include <cmath>
#include <memory>

#include <nlohmann/json.hpp>
#include <stb/stb_image.h>

#include "crossval/comparison.h"
#include "io/scene.h"
#include "io/signed_difference.h"
#include "report/report.h"
#include "tests/test_registry.h"
#include "tests/test_support.h"

using namespace dvrx;

TEST_CASE("compare report: the signed hue-coded difference beside the per-channel maps",
          "[report][signed-difference]") {
    const nlohmann::json j = {
        {"volume", {{"generator", "marschner-lobb"}, {"dims", {9, 9, 9}}}},
        {"transfer_function",
         {{"points",
           {{0.0, 0.2, 0.4, 1.0, 0.0}, {0.5, 1.0, 0.6, 0.2, 1.5}, {1.0, 1.0, 1.0, 1.0, 3.0}}}}},
        {"camera", {{"azimuth", 30}, {"elevation", 20}}},
        {"image", {{"width", 20}, {"height", 16}}},
        {"threshold", 0.3}};
    const Scene scene = parseScene(j, "signed.json");
    crossval::CompareRequest req;
    req.a = "proj-gouraud";
    req.b = "ray-face-data";
    req.options = scene.render;
    req.options.threads = 2;
    const crossval::CompareResult r = crossval::compare(test::testRegistry(), scene, req);
    const auto dir = test::scratchDir("signed-report");
    report::writeCompareReport(dir, r, scene.json);

    // s: the largest |Δ| over diff.R, G, B (the two models differ).
    double s = 0;
    for (const char* c : {"diff.R", "diff.G", "diff.B"})
        for (float v : r.layers.channel(c))
            s = std::max(s, std::abs(double(v)));
    REQUIRE(s > 0);
    int w = 0, h = 0, n = 0;
    std::unique_ptr<unsigned char, void (*)(void*)> px(
        stbi_load((dir / "diff.rgb.png").c_str(), &w, &h, &n, 3), stbi_image_free);
    REQUIRE(px);
    CHECK(w > 20); // the legend's panel
    int wrong = 0, notGrey = 0;
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 20; ++x) {
            const unsigned char* p = px.get() + 3 * (size_t(y) * size_t(w) + size_t(x));
            for (int c = 0; c < 3; ++c) {
                const double d = r.layers.at(std::string("diff.") + "RGB"[c], x, y);
                const int want = 128 + int(std::lround(127.0 * std::clamp(d / s, -1.0, 1.0)));
                wrong += int(p[c]) != want ? 1 : 0;
                notGrey += p[c] != 128 ? 1 : 0;
            }
        }
    CHECK(wrong == 0);
    CHECK(notGrey > 0);
    const std::string html = test::readText(dir / "index.html");
    CHECK(html.find("id=\"signed-difference\"") != std::string::npos);
    CHECK(html.find("id=\"differences\"") < html.find("id=\"signed-difference\""));
    CHECK(html.find("alt=\"diff.rgb.png\"") != std::string::npos);
}
