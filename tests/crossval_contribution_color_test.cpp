// The contribution factor per colour channel (SPEC §6, the paper's §8.3 item 3): per cell,
// w_c = T_before·C_k,c summed over pixels. Closed form of front-to-back compositing: on every
// ray C_c = Σ_k T_before,k·C_k,c, so Σ over cells of w_c equals the image's channel c summed over
// pixels — for every algorithm of the catalogue, to 1e-6 relative. With a TF of one constant
// colour every model's segment colour is c·α_k, so each cell's w_c is c times its w.

#include <catch2/catch.hpp>

#include <cmath>

#include <nlohmann/json.hpp>

#include "core/algorithm.h"
#include "crossval/comparison.h"
#include "io/scene.h"
#include "tests/test_registry.h"

using namespace dvrx;
using namespace dvrx::crossval;

namespace {

using test::testRegistry;

/// Marschner–Lobb on 9³ vertices, 20×16 pixels; `constantColor`: every TF point has the colour
/// (0.3, 0.6, 0.9), else colours vary along the TF (and exceed 1: emission is not bounded).
Scene colorScene(bool constantColor, const std::string& projection = "orthographic") {
    const nlohmann::json points = constantColor ? nlohmann::json{{0.0, 0.3, 0.6, 0.9, 0.0},
                                                                 {0.5, 0.3, 0.6, 0.9, 1.5},
                                                                 {1.0, 0.3, 0.6, 0.9, 3.0}}
                                                : nlohmann::json{{0.0, 0.2, 0.4, 1.0, 0.0},
                                                                 {0.5, 2.5, 0.6, 0.2, 1.5},
                                                                 {1.0, 1.0, 1.0, 3.0, 3.0}};
    const nlohmann::json j = {
        {"volume", {{"generator", "marschner-lobb"}, {"dims", {9, 9, 9}}}},
        {"transfer_function", {{"points", points}}},
        {"camera", {{"projection", projection}, {"azimuth", 30}, {"elevation", 20}}},
        {"image", {{"width", 20}, {"height", 16}}},
        {"threshold", 0.3}};
    return parseScene(j, "color.json");
}

CompareRequest colorRequest(const std::string& a, const std::string& b) {
    CompareRequest r;
    r.a = a;
    r.b = b;
    r.options.threads = 2;
    r.options.threshold = 0.3;
    r.similarity = false;
    r.contributionVolume = true;
    r.contributionColor = true;
    return r;
}

/// Every built algorithm of the catalogue, two at a time.
std::vector<std::pair<std::string, std::string>> catalogPairs() {
    std::vector<std::string> names;
    for (const AlgorithmInfo& info : algorithmCatalog())
        if (testRegistry().find(info.name) && testRegistry().find(info.name)->built())
            names.push_back(info.name);
    if (names.size() % 2)
        names.push_back(names.front());
    std::vector<std::pair<std::string, std::string>> pairs;
    for (size_t i = 0; i < names.size(); i += 2)
        pairs.emplace_back(names[i], names[i + 1]);
    return pairs;
}

} // namespace

TEST_CASE("contribution per channel: the w_c of all cells sum to the channel of the image",
          "[crossval][contribution]") {
    for (const char* projection : {"orthographic", "perspective"}) {
        const Scene scene = colorScene(false, projection);
        const Camera camera = scene.makeCamera();
        int algorithms = 0;
        for (const auto& [a, b] : catalogPairs()) {
            const CompareResult r =
                runComparison(testRegistry(), scene, camera, colorRequest(a, b));
            for (const AlgorithmRun* run : {&r.a, &r.b}) {
                INFO(projection << " " << run->name);
                ++algorithms;
                for (int c = 0; c < 3; ++c) {
                    INFO("channel "
                         << "RGB"[c]);
                    const std::vector<double> vol = run->streams->contributionColorVolume(c);
                    REQUIRE(int64_t(vol.size()) == scene.grid.cellCount());
                    double sumCells = 0, sumPixels = 0;
                    for (double w : vol) {
                        CHECK(w >= 0.0);
                        sumCells += w;
                    }
                    for (float v : run->result.image.channel(std::string(1, "RGB"[c])))
                        sumPixels += double(v);
                    REQUIRE(sumPixels > 1.0); // the channel is not empty
                    CHECK(std::abs(sumCells - sumPixels) <= 1e-6 * sumPixels);
                }
            }
        }
        CHECK(algorithms >= int(algorithmCatalog().size()));
    }
}

TEST_CASE("contribution per channel: a constant colour gives w_c = c times w in every cell",
          "[crossval][contribution]") {
    const Scene scene = colorScene(true);
    const Camera camera = scene.makeCamera();
    const double color[3] = {0.3, 0.6, 0.9};
    for (const auto& [a, b] : catalogPairs()) {
        const CompareResult r = runComparison(testRegistry(), scene, camera, colorRequest(a, b));
        for (const AlgorithmRun* run : {&r.a, &r.b}) {
            INFO(run->name);
            const std::vector<double> w = run->streams->contributionVolume();
            double maxW = 0;
            for (double x : w)
                maxW = std::max(maxW, x);
            REQUIRE(maxW > 0.01);
            for (int c = 0; c < 3; ++c) {
                const std::vector<double> wc = run->streams->contributionColorVolume(c);
                double worst = 0;
                for (size_t cell = 0; cell < w.size(); ++cell)
                    worst = std::max(worst, std::abs(wc[cell] - color[c] * w[cell]));
                INFO("channel "
                     << "RGB"[c] << ": worst |w_c - c w| " << worst);
                CHECK(worst <= 1e-9 * maxW);
            }
        }
    }
}

TEST_CASE("contribution per channel: independent of the thread count, off unless asked",
          "[crossval][contribution]") {
    const Scene scene = colorScene(false);
    const Camera camera = scene.makeCamera();
    CompareRequest one = colorRequest("ray-face-color", "proj-gouraud");
    one.options.threads = 1;
    CompareRequest many = one;
    many.options.threads = 4;
    const CompareResult r1 = runComparison(testRegistry(), scene, camera, one);
    const CompareResult r4 = runComparison(testRegistry(), scene, camera, many);
    for (int c = 0; c < 3; ++c) {
        CHECK(r1.a.streams->contributionColorVolume(c) == r4.a.streams->contributionColorVolume(c));
        CHECK(r1.b.streams->contributionColorVolume(c) == r4.b.streams->contributionColorVolume(c));
    }
    CompareRequest off = one;
    off.contributionColor = false;
    const CompareResult r0 = runComparison(testRegistry(), scene, camera, off);
    CHECK(r0.a.streams->contributionColorVolume(0).empty());
    CHECK_FALSE(r0.a.streams->contributionVolume().empty());
}
