// `dvrx judge` end to end (SPEC §11, docs/judge.md): the JSON keys other projects parse, the
// gate's exit codes, a named convention through a file, and bad input (exit 2, one message
// naming file and field, nothing written).

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>

#include <nlohmann/json.hpp>

#include "io/exr.h"
#include "tests/test_support.h"

using namespace dvrx::test;
namespace fs = std::filesystem;

namespace {

const char* kScene = R"({
  "volume": {"generator": "sphere", "dims": [12, 12, 12], "params": {"radius": 5}},
  "transfer_function": {"points": [[0, 1, 0.8, 0.2, 0.6], [6, 0.2, 0.4, 1, 0.0]]},
  "camera": {"azimuth": 30, "elevation": 20},
  "image": {"width": 24, "height": 20}
})";

/// A float32 (h, w, channels) .npy of `planes` (row 0 the top), written by hand (NPY 1.0).
void writeNpy(const fs::path& p, const std::vector<std::vector<float>>& planes, int w, int h,
              std::function<float(int, int, int)> at = {}) {
    const int n = int(planes.size());
    std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + std::to_string(h) +
                         ", " + std::to_string(w) + ", " + std::to_string(n) + "), }";
    while ((10 + header.size() + 1) % 64)
        header += ' ';
    header += '\n';
    std::ofstream f(p, std::ios::binary);
    f.write("\x93NUMPY\x01\x00", 8);
    const uint16_t len = uint16_t(header.size());
    f.write(reinterpret_cast<const char*>(&len), 2);
    f << header;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < n; ++c) {
                const float v = at ? at(x, y, c) : planes[size_t(c)][size_t(y * w + x)];
                f.write(reinterpret_cast<const char*>(&v), 4);
            }
}

struct Fixture {
    fs::path dir = scratchDir("judge");
    fs::path scene = dir / "scene.json";
    std::vector<std::vector<float>> ref;
    Fixture() {
        writeText(scene, kScene);
        const auto r = runDvrx("render " + scene.string() + " --algo ray-exact --metrics none -o " +
                               (dir / "ref.exr").string() + " --quiet");
        REQUIRE(r.exitCode == 0);
        const dvrx::LayeredImage img = dvrx::readExr(dir / "ref.exr");
        for (const char* c : {"R", "G", "B", "A"})
            ref.push_back(img.channel(c));
    }
};

nlohmann::json parse(const CommandResult& r) {
    INFO(r.err);
    return nlohmann::json::parse(r.out);
}

} // namespace

TEST_CASE("dvrx judge: the reference itself passes, with the keys of SPEC 11", "[apps][judge]") {
    Fixture fx;
    const auto r =
        runDvrx("judge " + fx.scene.string() + " " + (fx.dir / "ref.exr").string() + " --json -o " +
                (fx.dir / "j.exr").string() + " --report " + (fx.dir / "report").string());
    REQUIRE(r.exitCode == 0);
    const auto j = parse(r);
    for (const char* k : {"reference", "rms", "max_abs", "psnr", "ssim", "flip", "conventions",
                          "residual_rms", "verdict"})
        CHECK(j.contains(k));
    CHECK(j["reference"] == "ray-exact");
    CHECK(j["verdict"] == "pass");
    CHECK(j["rms"].get<double>() == 0.0);
    CHECK(j["conventions"]["shift_px"] == nlohmann::json::array({0.0, 0.0}));
    CHECK(j["conventions"]["sample_step"].is_null());
    CHECK(fs::exists(fx.dir / "j.exr"));
    CHECK(fs::exists(fx.dir / "report" / "index.html"));
    const dvrx::LayeredImage out = dvrx::readExr(fx.dir / "j.exr");
    for (const char* c :
         {"ref.R", "ref.ncells", "ref.chord", "ref.grazing", "ref.tfsteep", "test.A", "diff.A",
          "abserr.A", "relerr.A", "ssim.R", "flip.error", "fit.A", "resid.A"})
        CHECK(out.find(c));
}

TEST_CASE("dvrx judge: a flipped .npy is named, and the gate decides the exit code",
          "[apps][judge]") {
    Fixture fx;
    const int w = 24, h = 20;
    const fs::path npy = fx.dir / "flipped.npy";
    writeNpy(npy, fx.ref, w, h,
             [&](int x, int y, int c) { return fx.ref[size_t(c)][size_t((h - 1 - y) * w + x)]; });
    const auto r =
        runDvrx("judge " + fx.scene.string() + " " + npy.string() + " --json --fail-residual 1e-6");
    REQUIRE(r.exitCode == 0);
    const auto j = parse(r);
    CHECK(j["conventions"]["flip_y"] == true);
    CHECK(j["residual_rms"].get<double>() < 1e-6);
    CHECK(j["rms"].get<double>() > 1e-3);
    // The same image against a bound on the error before the fit: exit 1, the bound named.
    const auto f =
        runDvrx("judge " + fx.scene.string() + " " + npy.string() + " --json --fail-rms 1e-4");
    REQUIRE(f.exitCode == 1);
    const auto jf = parse(f);
    CHECK(jf["verdict"] == "fail");
    REQUIRE(jf["failures"].size() == 1);
    CHECK(jf["failures"][0].get<std::string>().rfind("rms", 0) == 0);
}

TEST_CASE("dvrx judge: bad input gives exit 2, one message, nothing written", "[apps][judge]") {
    Fixture fx;
    const int w = 24, h = 20;
    // Wrong size.
    const auto small = runDvrx("render " + fx.scene.string() + " --size 12x10 --metrics none -o " +
                               (fx.dir / "small.exr").string() + " --quiet");
    REQUIRE(small.exitCode == 0);
    // NaN pixel, RGB without alpha, garbage, a VTK TF with non-increasing points.
    writeNpy(fx.dir / "nan.npy", fx.ref, w, h,
             [&](int x, int y, int c) { return x == 3 && y == 2 && c == 1 ? NAN : 0.1f; });
    writeNpy(fx.dir / "rgb.npy", {fx.ref[0], fx.ref[1], fx.ref[2]}, w, h);
    writeText(fx.dir / "garbage.png", "not a png at all");
    writeText(fx.dir / "vtk.json", R"({"transfer_function": {"color": [[0, 1, 1, 1], [6, 1, 1, 1]],
        "opacity": [[0, 0.1], [4, 0.3], [2, 0.5]], "scalar_opacity_unit_distance": 1}})");
    struct Case {
        std::string args;
        std::vector<std::string> mention;
    };
    const std::vector<Case> cases = {
        {(fx.dir / "small.exr").string(), {"small.exr", "12x10", "24x20"}},
        {(fx.dir / "nan.npy").string(), {"nan.npy", "3"}},
        {(fx.dir / "rgb.npy").string(), {"rgb.npy", "--background"}},
        {(fx.dir / "garbage.png").string(), {"garbage.png"}},
        {(fx.dir / "missing.exr").string(), {"missing.exr"}},
        {(fx.dir / "ref.exr").string() + " --from-vtk " + (fx.dir / "vtk.json").string(),
         {"vtk.json", "opacity[2]"}},
        {(fx.dir / "ref.exr").string() + " --reference ray-nothing", {"--reference"}},
        {(fx.dir / "ref.exr").string() + " --fail-rms -1", {"--fail-rms"}},
    };
    for (const auto& c : cases) {
        const fs::path out = fx.dir / "out.exr", report = fx.dir / "rep";
        const auto r = runDvrx("judge " + fx.scene.string() + " " + c.args + " -o " + out.string() +
                               " --report " + report.string());
        INFO(c.args << "\n" << r.err);
        CHECK(r.exitCode == 2);
        for (const auto& m : c.mention)
            CHECK(r.err.find(m) != std::string::npos);
        CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
        CHECK_FALSE(fs::exists(out));
        CHECK_FALSE(fs::exists(report));
    }
    // An RGB image with --background is accepted: compared as composited colour.
    const auto ok = runDvrx("judge " + fx.scene.string() + " " + (fx.dir / "rgb.npy").string() +
                            " --background 0,0,0 --json");
    CHECK(ok.exitCode == 0);
}
