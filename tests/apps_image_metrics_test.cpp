// `dvrx compare --image-metrics ssim,flip --background R,G,B` through the binary: the layers,
// the JSON means (the library's numbers on the EXR's own a.* and b.*), an algorithm against
// itself (SSIM 1, FLIP 0), and bad input (exit 2, the option and value named, no output).

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include "crossval/image_metrics.h"
#include "io/exr.h"
#include "tests/test_support.h"

using namespace dvrx;
using namespace dvrx::test;
namespace fs = std::filesystem;

namespace {

/// A small generated scene (12³ sphere) at 24×20: big enough for SSIM's 11×11 window.
fs::path writeScene(const fs::path& dir) {
    writeText(dir / "scene.json",
              R"({"volume": {"generator": "sphere", "dims": [12, 12, 12], "params": {"radius": 5}},
  "transfer_function": {"points": [[0, 1, 1, 1, 0.6], [8, 0.2, 0.4, 1, 0.0]]},
  "camera": {"azimuth": 30, "elevation": 20},
  "image": {"width": 24, "height": 20},
  "threshold": 0.5,
  "compare": {"a": "proj-gouraud", "b": "ray-face-data"}})");
    return dir / "scene.json";
}

std::string quoted(const fs::path& p) {
    return "'" + p.string() + "'";
}

} // namespace

TEST_CASE("compare --image-metrics ssim,flip writes the layers and the means",
          "[apps][image-metrics]") {
    const fs::path dir = scratchDir("image-metrics");
    const fs::path scene = writeScene(dir), out = dir / "out.exr";
    const CommandResult r = runDvrx("compare " + quoted(scene) +
                                    " --image-metrics ssim,flip --background 0.2,0.3,0.4 "
                                    "--metrics none --no-sim --json -o " +
                                    quoted(out));
    INFO(r.err);
    REQUIRE((r.exitCode == 0 || r.exitCode == 1));
    const nlohmann::json j = nlohmann::json::parse(r.out);
    REQUIRE(j.contains("ssim"));
    REQUIRE(j.contains("flip"));
    CHECK(j["image_metrics"]["background"] == nlohmann::json({0.2, 0.3, 0.4}));
    CHECK(j["image_metrics"]["ssim"]["window"] == 11);
    CHECK(j["image_metrics"]["ssim"]["border"] == 5);
    CHECK(j["image_metrics"]["flip"]["pixels_per_degree"] == 67.0);

    // The numbers are the library's on the EXR's own renders over the same background.
    const LayeredImage exr = readExr(out);
    for (const char* c : {"ssim.R", "ssim.G", "ssim.B", "flip.error"})
        CHECK(exr.find(c) != nullptr);
    const crossval::RgbImage a = crossval::compositeOver(exr, "a.", {0.2, 0.3, 0.4});
    const crossval::RgbImage b = crossval::compositeOver(exr, "b.", {0.2, 0.3, 0.4});
    const crossval::SsimResult s = crossval::ssim(a, b);
    const crossval::FlipResult f = crossval::flip(a, b);
    CHECK(j["ssim"].get<double>() == s.meanAll);
    CHECK(j["image_metrics"]["ssim"]["R"].get<double>() == s.mean[0]);
    CHECK(j["flip"].get<double>() == f.mean);
    CHECK(exr.channel("ssim.G") == s.map[1]);
    CHECK(exr.channel("flip.error") == f.map);
    CHECK(s.meanAll < 1.0); // the two algorithms differ on this scene
    CHECK(f.mean > 0.0);
    CHECK(exr.attributes().count("dvrx:imageMetrics") == 1);

    // The text summary names them too.
    const CommandResult text =
        runDvrx("compare " + quoted(scene) + " --image-metrics flip --metrics none --no-sim");
    CHECK(text.out.find("FLIP (a as reference, mean)") != std::string::npos);
    CHECK(text.out.find("SSIM") == std::string::npos);
}

TEST_CASE("compare --image-metrics of an algorithm against itself: SSIM 1, FLIP 0",
          "[apps][image-metrics]") {
    const fs::path dir = scratchDir("image-metrics-self");
    const fs::path scene = writeScene(dir);
    const CommandResult r =
        runDvrx("compare " + quoted(scene) +
                " --a ray-face-data --b ray-face-data --image-metrics flip,ssim --metrics none "
                "--no-sim --json");
    INFO(r.err);
    REQUIRE(r.exitCode == 0);
    const nlohmann::json j = nlohmann::json::parse(r.out);
    CHECK(j["ssim"].get<double>() == Approx(1.0).margin(1e-12));
    CHECK(j["flip"].get<double>() == 0.0);
    // Without the option: no image metrics at all.
    const CommandResult plain = runDvrx("compare " + quoted(scene) + " --metrics none --json");
    REQUIRE((plain.exitCode == 0 || plain.exitCode == 1));
    const nlohmann::json p = nlohmann::json::parse(plain.out);
    CHECK_FALSE(p.contains("ssim"));
    CHECK_FALSE(p.contains("image_metrics"));
    for (const auto& c : p["channels"])
        CHECK(c.get<std::string>().rfind("ssim.", 0) != 0);
}

TEST_CASE("compare --image-metrics bad input: exit 2, option and value named, no output",
          "[apps][image-metrics][badinput]") {
    const fs::path dir = scratchDir("image-metrics-bad");
    const fs::path scene = writeScene(dir), out = dir / "out.exr";
    struct Case {
        std::string args;
        std::vector<std::string> mention;
    };
    for (const Case& c : std::vector<Case>{
             {"--image-metrics ssim,psnr", {"--image-metrics", "psnr"}},
             {"--image-metrics ''", {"--image-metrics"}},
             {"--image-metrics flip --background 0,nan,0", {"--background"}},
             {"--image-metrics flip --background 0,2,0", {"--background", "[0, 1]"}},
             {"--image-metrics flip --background 1,1", {"--background"}},
             {"--image-metrics ssim --size 10x10", {"--image-metrics", "ssim", "11x11"}},
         }) {
        const CommandResult r =
            runDvrx("compare " + quoted(scene) + " " + c.args + " -o " + quoted(out));
        INFO(c.args << ": " << r.err);
        CHECK(r.exitCode == 2);
        for (const std::string& m : c.mention)
            CHECK(r.err.find(m) != std::string::npos);
        CHECK_FALSE(fs::exists(out));
    }
}
