// `dvrx info` and `dvrx inspect` end to end (issue 18 items 9 and 10): the value range,
// histogram, TF coverage and suggested preset of a volume or scene, the range in `render`'s
// summary; the layers, statistics, pixel values and PNGs of an EXR, and dvrx's older channel
// names. Expected values come from the volumes' construction and from io/exr.h's readExr.

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <fstream>

#include <nlohmann/json.hpp>

#include "io/exr.h"
#include "tests/test_support.h"

using namespace dvrx;
using namespace dvrx::test;
namespace fs = std::filesystem;

namespace {

/// The width and height of a PNG from its IHDR chunk (bytes 16–23, big-endian).
std::pair<int, int> pngSize(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    unsigned char h[24] = {};
    f.read(reinterpret_cast<char*>(h), 24);
    auto be = [&](int at) {
        return int(h[at]) << 24 | int(h[at + 1]) << 16 | int(h[at + 2]) << 8 | int(h[at + 3]);
    };
    return {be(16), be(20)};
}

/// A 4×3×2 uint16 raw volume with a sidecar: the value of vertex n (x fastest) is 10·n, so the
/// values are 0, 10, …, 230 (mean 115).
void writeRawVolume(const fs::path& dir, bool sidecar) {
    std::ofstream f(dir / "v.raw", std::ios::binary);
    for (int n = 0; n < 24; ++n) {
        const uint16_t v = uint16_t(10 * n);
        f.write(reinterpret_cast<const char*>(&v), 2);
    }
    if (sidecar)
        writeText(dir / "v.json",
                  R"({"dims": [4, 3, 2], "dtype": "uint16", "spacing": [1, 2, 3]})");
}

std::string infoQ(const fs::path& p) {
    return "'" + p.string() + "'";
}

} // namespace

TEST_CASE("info: a raw volume's dims, stored type, range and histogram", "[apps][info]") {
    const fs::path dir = scratchDir("info-raw");
    writeRawVolume(dir, true);
    const CommandResult r = runDvrx("info " + infoQ(dir / "v.raw") + " --bins 4 --json");
    INFO(r.err);
    REQUIRE(r.exitCode == 0);
    const auto j = nlohmann::json::parse(r.out);
    CHECK(j["kind"] == "volume");
    const auto& v = j["volume"];
    CHECK(v["dims"] == nlohmann::json{4, 3, 2});
    CHECK(v["dtype"] == "uint16");
    CHECK(v["spacing"] == nlohmann::json{1.0, 2.0, 3.0});
    CHECK(v["min"] == 0.0);
    CHECK(v["max"] == 230.0);
    CHECK(v["mean"] == 115.0);
    // Bins of width 57.5: 0..50 (6 values), 60..110 (6), 120..170 (6), 180..230 (6).
    CHECK(v["histogram"]["counts"] == nlohmann::json{6, 6, 6, 6});
    CHECK_FALSE(j.contains("tf_coverage"));
    CHECK(j["suggested_preset"]["transfer_function"]["preset"] == "grey-ramp");

    // The text form, and the histogram PNG with axes.
    const CommandResult t =
        runDvrx("info " + infoQ(dir / "v.raw") + " --bins 4 --png " + infoQ(dir / "h.png"));
    INFO(t.err);
    REQUIRE(t.exitCode == 0);
    CHECK(t.out.find("4 x 3 x 2 (24 voxels), stored as uint16") != std::string::npos);
    CHECK(t.out.find("value range  0 ... 230 (mean 115)") != std::string::npos);
    CHECK(t.out.find("\"transfer_function\": {\"preset\":\"grey-ramp\"") != std::string::npos);
    CHECK(pngSize(dir / "h.png") == std::pair{640, 400});

    // Without a sidecar: --dims and --dtype, or a message that names them.
    fs::remove(dir / "v.json");
    const CommandResult bare = runDvrx("info " + infoQ(dir / "v.raw"));
    CHECK(bare.exitCode == 2);
    CHECK(bare.err.find("--dims") != std::string::npos);
    CHECK(bare.err.find("--dtype") != std::string::npos);
    const CommandResult given =
        runDvrx("info " + infoQ(dir / "v.raw") + " --dims 4,3,2 --dtype uint16 --json");
    REQUIRE(given.exitCode == 0);
    CHECK(nlohmann::json::parse(given.out)["volume"]["max"] == 230.0);
    // A sidecar given as the input is not a scene.
    writeRawVolume(dir, true);
    const CommandResult side = runDvrx("info " + infoQ(dir / "v.json"));
    CHECK(side.exitCode == 2);
    CHECK(side.err.find("not a scene") != std::string::npos);
    CHECK(runDvrx("info " + infoQ(dir / "v.raw") + " --bins 0").exitCode == 2);
    fs::remove_all(dir);
}

TEST_CASE("info: a scene's TF coverage of the value range, and render's summary shows the range",
          "[apps][info]") {
    const fs::path dir = scratchDir("info-scene");
    // ramp along x over 5 vertices: values 0, 0.25, ..., 1; σ > 0 only above 0.5 (half the
    // range), i.e. on the vertices with x = 3, 4: 2 of 5 of the voxels.
    writeText(dir / "s.json",
              R"({"volume": {"generator": "ramp", "dims": [5, 3, 3],
                             "params": {"axis": "x", "v0": 0, "slope": 0.25}},
                  "transfer_function": {"points": [[0, 1, 1, 1, 0], [0.5, 1, 1, 1, 0],
                                                   [1, 1, 1, 1, 2]]},
                  "image": {"width": 8, "height": 8}})");
    const CommandResult r = runDvrx("info " + infoQ(dir / "s.json") + " --json");
    INFO(r.err);
    REQUIRE(r.exitCode == 0);
    const auto j = nlohmann::json::parse(r.out);
    CHECK(j["kind"] == "scene");
    CHECK(j["tf_coverage"]["range_share"] == 0.5);
    CHECK(j["tf_coverage"]["voxel_share"].get<double>() == Approx(0.4));
    CHECK(j["tf_coverage"]["intervals"] == nlohmann::json{{0.5, 1.0}});
    CHECK(j["volume"]["dtype"] == "float32");
    const CommandResult t = runDvrx("info " + infoQ(dir / "s.json"));
    CHECK(t.out.find("sigma > 0 on 50.0% of the value range") != std::string::npos);
    CHECK(t.out.find("on 40.0% of the voxels") != std::string::npos);
    // --dims is for volume files only.
    CHECK(runDvrx("info " + infoQ(dir / "s.json") + " --dims 2,2,2").exitCode == 2);

    // render prints the value range in its summary and its --json.
    const std::string render = "render " + infoQ(dir / "s.json") + " --algo ray-face-data -o " +
                               infoQ(dir / "r.exr") + " --threads 2";
    const CommandResult text = runDvrx(render);
    REQUIRE(text.exitCode == 0);
    CHECK(text.out.find("volume values 0 ... 1") != std::string::npos);
    const auto rj = nlohmann::json::parse(runDvrx(render + " --json").out);
    CHECK(rj["value_range"] == nlohmann::json{0.0, 1.0});
    fs::remove_all(dir);
}

TEST_CASE("inspect: layers, statistics and one pixel of a render and a comparison",
          "[apps][inspect]") {
    const fs::path dir = scratchDir("inspect-app");
    writeText(dir / "s.json",
              R"({"volume": {"generator": "sphere", "dims": [9, 9, 9]},
                  "transfer_function": {"points": [[0, 1, 0.5, 0.2, 0.5], [8, 1, 1, 1, 0]]},
                  "image": {"width": 12, "height": 10}})");
    REQUIRE(runDvrx("render " + infoQ(dir / "s.json") + " -o " + infoQ(dir / "r.exr") + " --no-png")
                .exitCode == 0);
    REQUIRE(runDvrx("compare " + infoQ(dir / "s.json") + " -o " + infoQ(dir / "c.exr") + " --quiet")
                .exitCode <= 1);

    // Statistics against the file read with readExr.
    const LayeredImage img = readExr(dir / "r.exr");
    const CommandResult r = runDvrx("inspect " + infoQ(dir / "r.exr") + " --json");
    INFO(r.err);
    REQUIRE(r.exitCode == 0);
    const auto j = nlohmann::json::parse(r.out);
    REQUIRE(j["parts"].size() == 1);
    const auto& part = j["parts"][0];
    CHECK(part["data_window"] == nlohmann::json{0, 0, 11, 9});
    int checked = 0;
    for (const auto& c : part["channels"]) {
        const std::vector<float>& v = img.channel(c["name"].get<std::string>());
        double lo = v[0], hi = v[0], sum = 0;
        for (float x : v) {
            lo = std::min(lo, double(x));
            hi = std::max(hi, double(x));
            sum += x;
        }
        INFO(c["name"]);
        CHECK(c["min"].get<double>() == lo);
        CHECK(c["max"].get<double>() == hi);
        CHECK(c["mean"].get<double>() == Approx(sum / double(v.size())).epsilon(1e-12));
        CHECK(c["nan"] == 0);
        ++checked;
    }
    CHECK(checked == int(img.channelNames().size()));
    // Layers: the base layer's colour group, and metrics.
    CHECK(part["layers"][0]["colour"] == nlohmann::json{"R", "G", "B", "A"});
    CHECK(part["layers"][1]["name"] == "metrics");

    // The text listing groups them the same way.
    const CommandResult t = runDvrx("inspect " + infoQ(dir / "r.exr"));
    CHECK(t.out.find("R,G,B,A (colour)") != std::string::npos);
    CHECK(t.out.find("metrics.ncells") != std::string::npos);
    CHECK(t.out.find("dvrx:algorithm (string): \"ray-exact\"") != std::string::npos);

    // --pixel: every channel's value there, as readExr reads it.
    const auto p = nlohmann::json::parse(
        runDvrx("inspect " + infoQ(dir / "r.exr") + " --pixel 6,4 --json").out);
    for (const auto& v : p["pixel"]["values"]) {
        INFO(v["name"]);
        CHECK(v["value"].get<double>() == img.at(v["name"].get<std::string>(), 6, 4));
    }
    const CommandResult outside = runDvrx("inspect " + infoQ(dir / "r.exr") + " --pixel 12,0");
    CHECK(outside.exitCode == 2);
    CHECK(outside.err.find("--pixel") != std::string::npos);

    // --layer --png: a metric through its colour map, diff.* through the diverging map, a colour
    // layer of the comparison.
    const CommandResult m = runDvrx("inspect " + infoQ(dir / "r.exr") +
                                    " --layer metrics.ncells --png " + infoQ(dir / "n.png"));
    REQUIRE(m.exitCode == 0);
    CHECK(m.out.find("viridis") != std::string::npos);
    CHECK(pngSize(dir / "n.png").second >= 10);
    const CommandResult d = runDvrx("inspect " + infoQ(dir / "c.exr") + " --layer diff.A --png " +
                                    infoQ(dir / "d.png"));
    REQUIRE(d.exitCode == 0);
    CHECK(d.out.find("diverging") != std::string::npos);
    const CommandResult a =
        runDvrx("inspect " + infoQ(dir / "c.exr") + " --layer a --png " + infoQ(dir / "a.png"));
    REQUIRE(a.exitCode == 0);
    CHECK(pngSize(dir / "a.png") == std::pair{12, 10});
    const CommandResult bad =
        runDvrx("inspect " + infoQ(dir / "c.exr") + " --layer nope --png " + infoQ(dir / "x.png"));
    CHECK(bad.exitCode == 2);
    CHECK(bad.err.find("a.ncells") != std::string::npos); // the message lists what there is
    CHECK_FALSE(fs::exists(dir / "x.png"));
    CHECK(runDvrx("inspect " + infoQ(dir / "c.exr") + " --png " + infoQ(dir / "x.png")).exitCode ==
          2);
    writeText(dir / "t.exr", "not an image");
    const CommandResult notExr = runDvrx("inspect " + infoQ(dir / "t.exr"));
    CHECK(notExr.exitCode == 2);
    CHECK(notExr.err.find("t.exr") != std::string::npos);
    fs::remove_all(dir);
}

TEST_CASE("inspect: a dvrx file with the channel names of before 2026-12", "[apps][inspect]") {
    const fs::path dir = scratchDir("inspect-old");
    LayeredImage old(3, 2);
    for (const char* c : {"a.R", "a.G", "a.B", "a.A", "ncells.a", "ncells.b", "ncells.diff"})
        old.addChannel(c, 2.0f);
    old.attributes()["dvrx:version"] = "0.0.9";
    writeExr(old, dir / "old.exr");
    const CommandResult t = runDvrx("inspect " + infoQ(dir / "old.exr"));
    INFO(t.err);
    REQUIRE(t.exitCode == 0);
    CHECK(t.out.find("before 2026-12") != std::string::npos);
    CHECK(t.out.find("ncells.a -> a.ncells") != std::string::npos);
    const auto j =
        nlohmann::json::parse(runDvrx("inspect " + infoQ(dir / "old.exr") + " --json").out);
    bool found = false;
    for (const auto& c : j["parts"][0]["channels"])
        if (c["name"] == "diff.ncells") {
            found = true;
            CHECK(c["stored_as"] == "ncells.diff");
        }
    CHECK(found);
    // Either name selects the channel.
    CHECK(runDvrx("inspect " + infoQ(dir / "old.exr") + " --layer a.ncells --png " +
                  infoQ(dir / "1.png"))
              .exitCode == 0);
    CHECK(runDvrx("inspect " + infoQ(dir / "old.exr") + " --layer ncells.a --png " +
                  infoQ(dir / "2.png"))
              .exitCode == 0);
    fs::remove_all(dir);
}
