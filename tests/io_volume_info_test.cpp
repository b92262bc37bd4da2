// `dvrx info`'s library part (io/volume_info.h): range, mean and histogram of a volume, the
// share of the range and of the voxels a TF makes non-transparent, the suggested preset, and the
// histogram PNG — each against values counted by hand for small grids.

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <memory>

#include <stb/stb_image.h>

#include "core/error.h"
#include "io/volume_info.h"
#include "io/volume_io.h"
#include "tests/test_support.h"

namespace fs = std::filesystem;
using namespace dvrx;

namespace {

/// 5×2×2 vertices with value x (0 … 4): every value on 4 vertices.
Grid rampGrid() {
    return test::makeGrid({5, 2, 2}, glm::dvec3(0.5, 1, 2), glm::dvec3(1, 2, 3),
                          [](int i, int, int) { return double(i); });
}

TransferFunction sigmaPoints(std::vector<std::pair<double, double>> vs) {
    std::vector<TfPoint> p;
    for (auto [v, s] : vs)
        p.push_back({v, 1, 1, 1, s});
    return TransferFunction::fromSigma(p);
}

} // namespace

TEST_CASE("info: range, mean and histogram bins of a ramp", "[io][info]") {
    const Grid g = rampGrid();
    const VolumeInfo info = volumeInfo(g, 4);
    CHECK(info.dims == glm::ivec3(5, 2, 2));
    CHECK(info.spacing == glm::dvec3(0.5, 1, 2));
    CHECK(info.origin == glm::dvec3(1, 2, 3));
    CHECK(info.voxels == 20);
    CHECK(info.min == 0);
    CHECK(info.max == 4);
    CHECK(info.mean == 2);
    // Bins of width 1: [0,1) [1,2) [2,3) [3,4]; the top value 4 falls in the last bin.
    CHECK(info.histogram.binWidth() == 1);
    CHECK(info.histogram.counts == std::vector<int64_t>{4, 4, 4, 8});
    CHECK(volumeInfo(g, 1).histogram.counts == std::vector<int64_t>{20});
    CHECK(volumeInfo(g, 5).histogram.counts == std::vector<int64_t>{4, 4, 4, 4, 4});
    // A constant volume: every voxel in bin 0.
    const Grid flat =
        test::makeGrid({2, 2, 2}, glm::dvec3(1), glm::dvec3(0), [](int, int, int) { return 7.0; });
    CHECK(volumeInfo(flat, 3).histogram.counts == std::vector<int64_t>{8, 0, 0});
    CHECK_THROWS_AS(volumeInfo(g, 0), InputError);
    const nlohmann::json j = toJson(info);
    CHECK(j["voxels"].is_number_integer());
    CHECK(j["histogram"]["counts"] == nlohmann::json{4, 4, 4, 8});
}

TEST_CASE("info: the dtype is the one stored in the file", "[io][info]") {
    const fs::path dir = test::scratchDir("info-dtype");
    {
        std::ofstream f(dir / "v.raw", std::ios::binary);
        for (int i = 0; i < 8; ++i) {
            const int16_t v = int16_t(i * 100 - 300);
            f.write(reinterpret_cast<const char*>(&v), 2);
        }
    }
    VolumeFileRequest req;
    req.file = dir / "v.raw";
    req.dims = glm::ivec3(2, 2, 2);
    req.dtype = "int16";
    const VolumeInfo info = volumeInfo(loadVolumeFile(req), 2);
    CHECK(info.dtype == "int16");
    CHECK(info.min == -300);
    CHECK(info.max == 400);
    CHECK(info.mean == 50);
    CHECK(info.histogram.counts == std::vector<int64_t>{4, 4}); // split at 50
    fs::remove_all(dir);
}

TEST_CASE("info: TF coverage of the range and of the voxels, exact", "[io][info]") {
    const Grid g = rampGrid();
    // σ: 0 up to 1, a hat on (1, 3) peaking at 2, 0 from 3 on: σ > 0 on (1, 3), half of [0, 4];
    // of the values 0 … 4 only 2 has σ > 0: 4 of the 20 voxels.
    TfCoverage c = tfCoverage(sigmaPoints({{0, 0}, {1, 0}, {2, 1}, {3, 0}}), g);
    CHECK(c.rangeShare == 0.5);
    CHECK(c.voxelShare == 0.2);
    CHECK(c.sigmaMax == 1);
    REQUIRE(c.intervals.size() == 1);
    CHECK(c.intervals[0] == std::pair<double, double>{1, 3});
    // Two separate pieces: σ > 0 on [0, 0.5) and on (3.5, 4]: a quarter of the range; voxels with
    // value 0 and 4 (8 of 20).
    c = tfCoverage(sigmaPoints({{0, 1}, {0.5, 0}, {3.5, 0}, {4, 2}}), g);
    CHECK(c.rangeShare == 0.25);
    CHECK(c.voxelShare == 0.4);
    CHECK(c.intervals.size() == 2);
    // A TF whose points lie outside the range: constant σ beyond the last point.
    CHECK(tfCoverage(sigmaPoints({{-10, 0}, {-5, 3}}), g).rangeShare == 1);
    CHECK(tfCoverage(sigmaPoints({{10, 0}, {20, 3}}), g).rangeShare == 0);
    // A step at 2 (σ 0 below, 1 from 2 on): half of the range, values 2, 3, 4.
    c = tfCoverage(sigmaPoints({{0, 0}, {2, 0}, {2, 1}, {4, 1}}), g);
    CHECK(c.rangeShare == 0.5);
    CHECK(c.voxelShare == Approx(12.0 / 20.0));
}

TEST_CASE("info: the suggested preset skips a dominant background", "[io][info]") {
    // 4×4×4 vertices: the value is 0 where i < 2 (half of them) and 1 + j + k elsewhere.
    const Grid g = test::makeGrid({4, 4, 4}, glm::dvec3(1), glm::dvec3(0),
                                  [](int i, int j, int k) { return i < 2 ? 0.0 : 1.0 + j + k; });
    const VolumeInfo info = volumeInfo(g, 7); // [0, 7], bins of width 1
    REQUIRE(info.histogram.counts.front() == 32);
    const PresetSuggestion s = suggestPreset(info, g);
    CHECK(s.preset == "grey-ramp");
    CHECK(s.lo == 1); // the upper edge of the background's bin
    CHECK(s.hi == 7);
    CHECK(s.sceneTf == nlohmann::json{{"preset", "grey-ramp"}, {"range", {1.0, 7.0}}});
    // grey-ramp over [1, 7] has σ = 0 at v ≤ 1: the background and the 2·1 voxels with
    // j + k = 0 (i = 2, 3) are transparent; 64 − 32 − 2 = 30 voxels are not.
    for (const auto& [name, share] : s.voxelShares)
        if (name == "grey-ramp")
            CHECK(share == Approx(30.0 / 64.0));
    // Without a background: the whole range.
    const VolumeInfo ramp = volumeInfo(rampGrid(), 4);
    const PresetSuggestion r = suggestPreset(ramp, rampGrid());
    CHECK(r.lo == 0);
    CHECK(r.hi == 4);
    CHECK(r.voxelShares.size() == TransferFunction::presetNames().size());
}

TEST_CASE("info: the histogram PNG has one bar per bin of the height its count says",
          "[io][info]") {
    const fs::path dir = test::scratchDir("info-png");
    Histogram h;
    h.lo = 0;
    h.hi = 4;
    h.counts = {4, 8, 0, 2};
    HistogramPngOptions o;
    o.title = "test";
    writeHistogramPng(h, dir / "h.png", o);
    int w = 0, hgt = 0, n = 0;
    std::unique_ptr<unsigned char, void (*)(void*)> px(
        stbi_load((dir / "h.png").c_str(), &w, &hgt, &n, 3), stbi_image_free);
    REQUIRE(px);
    const HistogramPngLayout l = histogramPngLayout(h, o);
    CHECK(w == l.width);
    CHECK(hgt == l.height);
    CHECK(l.countMax == 8);
    auto isBar = [&](int x, int y) {
        const unsigned char* p = px.get() + (size_t(y) * size_t(w) + size_t(x)) * 3;
        return p[0] == 110 && p[1] == 170 && p[2] == 255;
    };
    const int rows = l.plotY1 - l.plotY0;
    for (size_t b = 0; b < h.counts.size(); ++b) {
        INFO("bin " << b);
        const int x0 = l.plotX0 + int(b) * (l.plotX1 - l.plotX0) / 4;
        const int x1 = l.plotX0 + int(b + 1) * (l.plotX1 - l.plotX0) / 4;
        const int xm = (x0 + x1) / 2;
        // Count the bar's rows in the bin's middle column: ceil(count / 8 · rows).
        int barRows = 0;
        for (int y = l.plotY0; y < l.plotY1; ++y)
            barRows += isBar(xm, y) ? 1 : 0;
        const int expected = int(std::ceil(double(h.counts[b]) / 8.0 * rows - 1e-9));
        CHECK(barRows == expected);
        if (expected > 0) {
            CHECK(isBar(xm, l.plotY1 - 1));
            CHECK(isBar(xm, l.plotY1 - expected));
        }
    }
    fs::remove_all(dir);
}
