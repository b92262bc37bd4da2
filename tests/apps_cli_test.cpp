// The dvrx command end to end: bad input of SPEC §10 (exit 2, one message naming file, field
// and value, no output file), `dvrx list`, `--version`, and the EXR header of a render.

#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include <nlohmann/json.hpp>

#include "tests/test_support.h"

using namespace dvrx::test;
namespace fs = std::filesystem;

namespace {

const char* kGoodTf =
    R"("transfer_function": {"points": [[0, 1, 1, 1, 0.0], [1, 1, 0.5, 0.2, 2.0]]})";

std::string sceneText(const std::string& volume, const std::string& extra = "",
                      const std::string& tf = kGoodTf) {
    return "{\n  \"volume\": " + volume + ",\n  " + tf +
           ",\n  \"camera\": {\"azimuth\": 30, \"elevation\": 20},\n"
           "  \"image\": {\"width\": 8, \"height\": 8},\n  \"threshold\": 0.1" +
           extra + "\n}\n";
}

const std::string kRampVolume =
    R"({"generator": "ramp", "dims": [4, 4, 4], "params": {"axis": "x", "v0": 0, "slope": 0.3}})";

struct BadCase {
    std::string name;
    std::string scene;                    ///< scene text ("" → use args only)
    std::string extraArgs;                ///< added to the command line
    std::vector<std::string> mustMention; ///< substrings the message must contain
};

void writeBytes(const fs::path& p, size_t n) {
    std::ofstream f(p, std::ios::binary);
    for (size_t i = 0; i < n; ++i)
        f.put(char(i & 0xff));
}

} // namespace

TEST_CASE("every bad-input class gives exit 2, a message with file/field/value, no output",
          "[apps][badinput]") {
    const fs::path dir = scratchDir("badinput");
    writeBytes(dir / "vol.raw", 4 * 4 * 4);   // 64 bytes: right for 4³ uint8
    writeBytes(dir / "short.raw", 4 * 4 * 3); // truncated for 4³
    const std::vector<BadCase> cases = {
        {"missing scene file", "", "", {"nope.json"}},
        {"malformed JSON", "{\"volume\": [1, 2,", "", {"scene.json", "JSON"}},
        {"unknown key", sceneText(kRampVolume, ",\n  \"colour\": 1"), "", {"scene.json", "colour"}},
        {"nested unknown key",
         sceneText(R"({"generator": "ramp", "dims": [4,4,4], "parms": {}})"),
         "",
         {"scene.json", "parms"}},
        {"missing volume file",
         sceneText(R"({"file": "absent.raw", "dims": [4,4,4], "dtype": "uint8"})"),
         "",
         {"scene.json", "volume.file", "absent.raw", "searched", "make data"}},
        {"truncated file",
         sceneText(R"({"file": "short.raw", "dims": [4,4,4], "dtype": "uint8"})"),
         "",
         {"short.raw"}},
        {"dims do not match the byte size",
         sceneText(R"({"file": "vol.raw", "dims": [4,4,2], "dtype": "uint8"})"),
         "",
         {"vol.raw", "dims"}},
        {"overflowing dims",
         sceneText(
             R"({"file": "vol.raw", "dims": [4294967295, 4294967295, 4294967295], "dtype": "uint8"})"),
         "",
         {"dims"}},
        {"unknown dtype",
         sceneText(R"({"file": "vol.raw", "dims": [4,4,4], "dtype": "uint7"})"),
         "",
         {"dtype", "uint7"}},
        {"unsorted TF points",
         sceneText(kRampVolume, "",
                   R"("transfer_function": {"points": [[1, 1, 1, 1, 0.5], [0, 1, 1, 1, 0.5]]})"),
         "",
         {"scene.json", "transfer_function.points[1]"}},
        {"negative TF point",
         sceneText(kRampVolume, "",
                   R"("transfer_function": {"points": [[0, 1, 1, 1, -0.5], [1, 1, 1, 1, 0.5]]})"),
         "",
         {"scene.json", "transfer_function.points[0]", "-0.5"}},
        {"degenerate camera",
         "{\"volume\": " + kRampVolume + ", " + kGoodTf +
             R"(, "camera": {"eye": [0,0,10], "center": [0,0,0], "up": [0,0,1], "width": 4},
                "image": {"width": 8, "height": 8}, "threshold": 0.1})",
         "",
         {"scene.json", "camera.up"}},
        {"zero image size",
         "{\"volume\": " + kRampVolume + ", " + kGoodTf +
             R"(, "camera": {"azimuth": 0}, "image": {"width": 0, "height": 8}, "threshold": 0.1})",
         "",
         {"scene.json", "image.width", "0"}},
        {"threshold above 1 in the scene",
         "{\"volume\": " + kRampVolume + ", " + kGoodTf +
             R"(, "camera": {"azimuth": 0}, "image": {"width": 8, "height": 8}, "threshold": 1.5})",
         "",
         {"scene.json", "threshold", "1.5"}},
        {"threshold 0 on the command line",
         sceneText(kRampVolume),
         "--threshold 0",
         {"--threshold", "0"}},
        {"zero size on the command line", sceneText(kRampVolume), "--size 0x8", {"--size", "0x8"}},
        {"unknown algorithm", sceneText(kRampVolume), "--algo ray-magic", {"--algo", "ray-magic"}},
        {"output folder missing",
         sceneText(kRampVolume),
         "-o " + (dir / "no/such/out.exr").string(),
         {"-o", "does not exist"}},
    };
    for (const auto& c : cases) {
        INFO(c.name);
        const fs::path scene = dir / "scene.json";
        fs::remove(scene);
        if (!c.scene.empty())
            writeText(scene, c.scene);
        const fs::path out = dir / "out.exr";
        const std::string sceneArg =
            c.scene.empty() ? (dir / "nope.json").string() : scene.string();
        std::string args = "render '" + sceneArg + "' ";
        if (c.extraArgs.find("--algo") == std::string::npos)
            args += "--algo ray-exact ";
        args +=
            c.extraArgs.find("-o ") == 0 ? c.extraArgs : "-o '" + out.string() + "' " + c.extraArgs;
        const CommandResult r = runDvrx(args);
        INFO("stderr: " << r.err);
        CHECK(r.exitCode == 2);
        for (const auto& s : c.mustMention)
            CHECK(r.err.find(s) != std::string::npos);
        // one message: a single line starting with "dvrx: error:"
        CHECK(r.err.rfind("dvrx: error:", 0) == 0);
        CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
        CHECK_FALSE(fs::exists(out));
        CHECK_FALSE(fs::exists(dir / "out.png"));
    }
    fs::remove_all(dir);
}

TEST_CASE("dvrx list names all nine algorithms and marks the unbuilt ones", "[apps]") {
    const CommandResult r = runDvrx("list");
    REQUIRE(r.exitCode == 0);
    const CommandResult js = runDvrx("list --json");
    REQUIRE(js.exitCode == 0);
    const auto j = nlohmann::json::parse(js.out);
    REQUIRE(j["algorithms"].size() == 9);
    size_t i = 0;
    for (const char* name :
         {"ray-exact", "ray-face-data", "ray-face-color", "ray-regular", "ray-regular-color",
          "proj-gouraud", "proj-face-data", "proj-face-color", "proj-texture"}) {
        INFO(name);
        CHECK(j["algorithms"][i]["name"] == name);
        // The text line of this algorithm carries the mark exactly when it is not built.
        const size_t at = r.out.find(std::string("  ") + name + " ");
        REQUIRE(at != std::string::npos);
        const std::string line = r.out.substr(at, r.out.find('\n', at) - at);
        CHECK((line.find("[not built yet]") != std::string::npos) ==
              !j["algorithms"][i]["built"].get<bool>());
        ++i;
    }
    CHECK(j["algorithms"][0]["built"] == true); // ray-exact, the reference, is always built
    for (const char* gen :
         {"corners3", "constant", "ramp", "sphere", "marschner-lobb", "orbital", "phantom"})
        CHECK(r.out.find(gen) != std::string::npos);
    for (const char* m :
         {"ncells", "vdist", "pdepth", "nsamples", "reached", "vmax", "vmin", "first"})
        CHECK(r.out.find(m) != std::string::npos);
    CHECK(js.out.find("\"generators\"") != std::string::npos);
    const CommandResult v = runDvrx("--version");
    CHECK(v.exitCode == 0);
    CHECK(v.out.find("dvrx ") != std::string::npos);
}

TEST_CASE("render writes an EXR whose header shows channels and reproduction attributes",
          "[apps][exr]") {
    const fs::path dir = scratchDir("render");
    writeText(dir / "scene.json", sceneText(kRampVolume));
    const fs::path out = dir / "out.exr";
    const CommandResult r =
        runDvrx("render '" + (dir / "scene.json").string() + "' --algo ray-exact --threads 2 -o '" +
                out.string() + "' --metric-pngs --json");
    INFO(r.err);
    REQUIRE(r.exitCode == 0);
    REQUIRE(fs::exists(out));
    CHECK(fs::exists(dir / "out.png"));
    CHECK(fs::exists(dir / "out.ncells.png"));
    CHECK(r.out.find("\"outputs\"") != std::string::npos);
    if (std::system("command -v exrheader >/dev/null 2>&1") != 0) {
        WARN("exrheader not installed; header check skipped");
        return;
    }
    const fs::path headerTxt = dir / "header.txt";
    REQUIRE(std::system(
                ("exrheader '" + out.string() + "' > '" + headerTxt.string() + "'").c_str()) == 0);
    const std::string h = readText(headerTxt);
    for (const char* s : {"R, 32-bit floating-point",
                          "A, 32-bit floating-point",
                          "metrics.ncells, 32-bit",
                          "metrics.vdist",
                          "vdist",
                          "pdepth",
                          "nsamples",
                          "reached",
                          "vmax",
                          "vmin",
                          "first",
                          "zip",
                          "dvrx:version",
                          "dvrx:algorithm",
                          "ray-exact",
                          "dvrx:volumeSha256",
                          "dvrx:dims",
                          "dvrx:spacing",
                          "dvrx:transferFunction",
                          "dvrx:camera",
                          "dvrx:threshold",
                          "dvrx:threads",
                          "dvrx:timeRenderSeconds",
                          "dvrx:command"})
        CHECK(h.find(s) != std::string::npos);
    fs::remove_all(dir);
}

TEST_CASE("metrics none writes the image alone", "[apps]") {
    const fs::path dir = scratchDir("nometrics");
    writeText(dir / "scene.json", sceneText(kRampVolume));
    const fs::path out = dir / "img.exr";
    const CommandResult r = runDvrx("render '" + (dir / "scene.json").string() +
                                    "' --metrics none --quiet -o '" + out.string() + "'");
    REQUIRE(r.exitCode == 0);
    if (std::system("command -v exrheader >/dev/null 2>&1") == 0) {
        std::system(
            ("exrheader '" + out.string() + "' > '" + (dir / "h.txt").string() + "'").c_str());
        const std::string h = readText(dir / "h.txt");
        CHECK(h.find("R, 32-bit") != std::string::npos);
        CHECK(h.find("metrics.ncells") == std::string::npos);
    }
    fs::remove_all(dir);
}

TEST_CASE("render --repeat times N renders after a warm-up and reports their median", "[apps]") {
    const fs::path dir = scratchDir("repeat");
    writeText(dir / "scene.json", sceneText(kRampVolume));
    const fs::path out = dir / "img.exr";
    const std::string base = "render '" + (dir / "scene.json").string() +
                             "' --algo ray-face-data --metrics none --no-png -o '" + out.string() +
                             "'";
    const CommandResult r = runDvrx(base + " --repeat 3 --json");
    REQUIRE(r.exitCode == 0);
    const nlohmann::json j = nlohmann::json::parse(r.out);
    const std::vector<double> runs = j.at("timed_runs").get<std::vector<double>>();
    REQUIRE(runs.size() == 3);
    // timed_runs in run order; seconds is their median.
    std::vector<double> sorted = runs;
    std::sort(sorted.begin(), sorted.end());
    CHECK(j.at("seconds").get<double>() == sorted[1]);
    CHECK(fs::exists(out));
    // Without --repeat: one render, no timed runs.
    const CommandResult once = runDvrx(base + " --json");
    REQUIRE(once.exitCode == 0);
    CHECK(nlohmann::json::parse(once.out).at("timed_runs").empty());
    // Out of range: exit 2 naming the option, and no output.
    fs::remove(out);
    const CommandResult bad = runDvrx(base + " --repeat -1");
    CHECK(bad.exitCode == 2);
    CHECK(bad.err.find("--repeat") != std::string::npos);
    CHECK_FALSE(fs::exists(out));
    fs::remove_all(dir);
}
