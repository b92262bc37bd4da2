// `dvrx compare --report DIR` end to end: the HTML page, the sculpted surfaces and the EXR
// that the report describes, as a user gets them from the command line.

#include <catch2/catch.hpp>

#include <filesystem>
#include <regex>
#include <string>

#include <nlohmann/json.hpp>

#include "core/layered_image.h"
#include "io/exr.h"
#include "tests/test_support.h"

using namespace dvrx;
namespace fs = std::filesystem;

TEST_CASE("compare --report writes one offline page, the sculpted surfaces and the EXR",
          "[apps][report]") {
    const fs::path dir = test::scratchDir("compare-report");
    const nlohmann::json scene = {
        {"volume", {{"generator", "orbital"}, {"dims", {12, 12, 12}}}},
        {"transfer_function",
         {{"points",
           {{0.0, 0.0, 0.0, 0.0, 0.0}, {60.0, 0.2, 0.5, 1.0, 0.05}, {255.0, 1.0, 0.8, 0.2, 0.4}}}}},
        {"camera", {{"azimuth", 30}, {"elevation", 20}}},
        {"image", {{"width", 20}, {"height", 16}}},
        {"threshold", 0.1},
        {"compare", {{"a", "proj-gouraud"}, {"b", "ray-face-data"}}}};
    test::writeText(dir / "s.json", scene.dump());
    const fs::path report = dir / "report";
    const auto r =
        test::runDvrx("compare '" + (dir / "s.json").string() + "' -o '" +
                      (dir / "c.exr").string() + "' --report '" + report.string() + "' --quiet");
    INFO(r.err);
    REQUIRE((r.exitCode == 0 || r.exitCode == 1)); // 1: the pair differs beyond tolerance
    REQUIRE(fs::exists(dir / "c.exr"));
    REQUIRE(fs::exists(report / "index.html"));
    const std::string html = test::readText(report / "index.html");

    // Self-contained: every picture is inlined, nothing is fetched from a server.
    CHECK(html.find("<img") != std::string::npos);
    CHECK(html.find("data:image/png;base64,") != std::string::npos);
    CHECK_FALSE(std::regex_search(html, std::regex(R"((src|href)=\"https?:)")));
    // What the brief asks of a report: both images, the difference, metric maps, the summary
    // table with its numbers, the scene and the command that reproduces the run, timings.
    for (const char* text : {"proj-gouraud", "ray-face-data", "diff.A", "ncells", "pdepth",
                             "<table", "rms", "psnr", "dvrx compare"})
        CHECK(html.find(text) != std::string::npos);
    CHECK(html.find("id=\"sculpted\"") != std::string::npos);
    // The pixel probe of the largest |ΔA| explains the difference, inlined as SVG.
    CHECK(html.find("id=\"probes\"") != std::string::npos);
    CHECK(html.find("(largest |ΔA|)") != std::string::npos);
    CHECK(html.find("data:image/svg+xml;base64,") != std::string::npos);
    CHECK(fs::exists(report / "probe.pixel.svg"));
    // The sculpted surfaces of both algorithms, linked from the page.
    for (const char* f : {"sculpted.a.wrl", "sculpted.a.glb", "sculpted.b.wrl", "sculpted.b.glb"}) {
        INFO(f);
        CHECK(fs::exists(report / f));
        CHECK(html.find(f) != std::string::npos);
    }
    CHECK(test::readText(report / "sculpted.a.wrl").rfind("#VRML V2.0 utf8", 0) == 0);
    // The EXR the page describes holds the layers it shows.
    const LayeredImage img = readExr(dir / "c.exr");
    for (const char* ch : {"a.R", "b.A", "diff.A", "a.ncells", "diff.ncells", "b.pdepth"})
        CHECK(img.find(ch) != nullptr);
}

TEST_CASE("compare --report --pixel --cell adds both probes, and without --report they are refused",
          "[apps][report]") {
    const fs::path dir = test::scratchDir("compare-probes");
    const std::string scene = (test::sourceDir() / "scenes" / "demo.json").string();
    const fs::path report = dir / "r";
    const auto r = test::runDvrx("compare '" + scene + "' --size 16x12 --metrics none --report '" +
                                 report.string() + "' --pixel 3,4 --cell 30,31,32 --quiet");
    INFO(r.err);
    REQUIRE((r.exitCode == 0 || r.exitCode == 1));
    const std::string html = test::readText(report / "index.html");
    CHECK(html.find("Pixel probe (3,4)") != std::string::npos);
    CHECK(html.find("w of cell 30,31,32") != std::string::npos);
    CHECK(fs::exists(report / "probe.cell.a.png"));
    CHECK(fs::exists(report / "probe.cell.b.png"));

    const auto noReport = test::runDvrx("compare '" + scene + "' --size 16x12 --pixel 3,4");
    CHECK(noReport.exitCode == 2);
    CHECK(noReport.err.find("--pixel") != std::string::npos);
    const auto outside = test::runDvrx("compare '" + scene + "' --size 16x12 --report '" +
                                       (dir / "r2").string() + "' --pixel 16,0");
    CHECK(outside.exitCode == 2);
    CHECK(outside.err.find("outside the image") != std::string::npos);
    const auto badCell = test::runDvrx("compare '" + scene + "' --size 16x12 --report '" +
                                       (dir / "r3").string() + "' --cell 1,2");
    CHECK(badCell.exitCode == 2);
    CHECK(badCell.err.find("--cell") != std::string::npos);
}

TEST_CASE("crossval --report: an index and one page per pair, the worst pixel probed when a "
          "pair disagrees",
          "[apps][report]") {
    const fs::path dir = test::scratchDir("crossval-report");
    const std::string scene = (test::sourceDir() / "scenes" / "demo.json").string();
    const auto ok = test::runDvrx("crossval '" + scene + "' --size 16x16 --report '" +
                                  (dir / "ok").string() + "' --quiet");
    INFO(ok.err);
    CHECK(ok.exitCode == 0);
    const std::string index = test::readText(dir / "ok" / "index.html");
    for (const char* pair : {"face-data", "face-color", "regular-color"}) {
        INFO(pair);
        CHECK(index.find(std::string("href=\"") + pair + "/index.html\"") != std::string::npos);
        const std::string page = test::readText(dir / "ok" / pair / "index.html");
        CHECK(page.find("agree.cells") != std::string::npos);
        CHECK_FALSE(fs::exists(dir / "ok" / pair / "probe.pixel.svg")); // nothing to explain
    }
    CHECK(index.find("DISAGREE") == std::string::npos);

    // A pair that is not reciprocal disagrees: its page holds the probe of the worst pixel.
    const auto bad = test::runDvrx("crossval '" + scene +
                                   "' --size 16x16 --a proj-gouraud --b ray-face-data --report '" +
                                   (dir / "bad").string() + "' --quiet");
    CHECK(bad.exitCode == 1);
    const fs::path pairDir = dir / "bad" / "proj-gouraud_vs_ray-face-data";
    CHECK(test::readText(dir / "bad" / "index.html").find("DISAGREE") != std::string::npos);
    CHECK(fs::exists(pairDir / "probe.pixel.svg"));
    CHECK(test::readText(pairDir / "index.html").find("the worst disagreement") !=
          std::string::npos);
}

TEST_CASE("render --report writes the page of a single render", "[apps][report]") {
    const fs::path dir = test::scratchDir("render-report");
    const std::string scene = (test::sourceDir() / "scenes" / "demo.json").string();
    const auto r = test::runDvrx("render '" + scene + "' --algo ray-face-data --size 16x12 -o '" +
                                 (dir / "r.exr").string() + "' --report '" +
                                 (dir / "rep").string() + "' --quiet");
    INFO(r.err);
    REQUIRE(r.exitCode == 0);
    const std::string html = test::readText(dir / "rep" / "index.html");
    CHECK(html.find("ray-face-data") != std::string::npos);
    CHECK(html.find("data:image/png;base64,") != std::string::npos);
    CHECK(fs::exists(dir / "rep" / "metrics.ncells.png"));
    // A folder that cannot be made is bad input, before any work and with no output.
    test::writeText(dir / "file", "x");
    const auto bad =
        test::runDvrx("render '" + scene + "' --size 8x8 -o '" + (dir / "r2.exr").string() +
                      "' --report '" + (dir / "file" / "sub").string() + "'");
    CHECK(bad.exitCode == 2);
    CHECK(bad.err.find("--report") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "r2.exr"));
}

TEST_CASE("bad input leaves no empty --report folder behind", "[apps][report]") {
    const fs::path dir = test::scratchDir("report-bad-input");
    // A scene with an unknown key: rejected when it loads, after the options were checked.
    test::writeText(dir / "bad.json", R"({"volume": {"generator": "constant", "dims": [4, 4, 4]},
      "transfer_function": {"points": [[0, 1, 1, 1, 0.1]]}, "colour": 1})");
    const std::string scene = "'" + (dir / "bad.json").string() + "'";
    for (const std::string& cmd : {"render " + scene + " -o '" + (dir / "r.exr").string() + "'",
                                   "compare " + scene, "crossval " + scene}) {
        INFO(cmd);
        const fs::path report = dir / ("rep-" + cmd.substr(0, cmd.find(' ')));
        const auto r = test::runDvrx(cmd + " --report '" + report.string() + "'");
        CHECK(r.exitCode == 2);
        CHECK(r.err.find("colour") != std::string::npos);
        CHECK_FALSE(fs::exists(report));
    }
}
