// `--stop KIND:T` on the command line (SPEC §6, §8): every command that takes --threshold takes
// it, bad values exit 2 naming --stop and the value with nothing written, the EXR records the
// condition, and crossval's reciprocal pairs pass under the intensity stop.

#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "io/exr.h"
#include "tests/test_support.h"

namespace fs = std::filesystem;

namespace {

fs::path writeStopScene(const fs::path& dir, const nlohmann::json& extra = {}) {
    nlohmann::json j = {
        {"volume", {{"generator", "marschner-lobb"}, {"dims", {10, 9, 8}}}},
        {"transfer_function",
         {{"points",
           {{0.0, 0.2, 0.4, 1.0, 0.0}, {0.5, 1.0, 0.6, 0.2, 1.5}, {1.0, 1.0, 1.0, 1.0, 3.0}}}}},
        {"camera", {{"azimuth", 30}, {"elevation", 20}}},
        {"image", {{"width", 20}, {"height", 16}}}};
    for (const auto& item : extra.items())
        j[item.key()] = item.value();
    const fs::path p = dir / "stop.json";
    dvrx::test::writeText(p, j.dump(2));
    return p;
}

std::string stopQ(const fs::path& p) {
    return "'" + p.string() + "'";
}

} // namespace

TEST_CASE("stop option on the command line: bad values exit 2 naming --stop", "[apps][stop]") {
    const fs::path dir = dvrx::test::scratchDir("stop-bad");
    const fs::path scene = writeStopScene(dir);
    const fs::path out = dir / "out.exr";
    for (const char* bad : {"intensity", "colour:0.3", "intensity:abc", "intensity:0",
                            "intensity:-1", "opacity:1.5", "opacity:0"}) {
        INFO(bad);
        const auto r = dvrx::test::runDvrx("render " + stopQ(scene) + " --stop '" + bad +
                                           "' --quiet -o " + stopQ(out));
        CHECK(r.exitCode == 2);
        CHECK(r.err.find("--stop") != std::string::npos);
        CHECK(r.err.find(bad) != std::string::npos);
        CHECK_FALSE(fs::exists(out));
    }
    const auto both =
        dvrx::test::runDvrx("render " + stopQ(scene) +
                            " --stop intensity:0.2 --threshold 0.3 --quiet -o " + stopQ(out));
    CHECK(both.exitCode == 2);
    CHECK(both.err.find("--threshold") != std::string::npos);
    CHECK_FALSE(fs::exists(out));
    // A scene giving both forms.
    const fs::path twice =
        writeStopScene(dir, {{"threshold", 0.1}, {"stop", {{"kind", "opacity"}, {"value", 0.2}}}});
    const auto t = dvrx::test::runDvrx("render " + stopQ(twice) + " --quiet -o " + stopQ(out));
    CHECK(t.exitCode == 2);
    CHECK(t.err.find("stop") != std::string::npos);
    for (const char* cmd : {"compare", "crossval", "probe --pixel 3,3", "bench"})
        CHECK(dvrx::test::runDvrx(std::string(cmd) + " " + stopQ(scene) +
                                  " --stop nope:1 --quiet -o " + stopQ(dir / "x"))
                  .exitCode == 2);
    fs::remove_all(dir);
}

TEST_CASE("stop option intensity renders, records the condition and changes where metrics stop",
          "[apps][stop]") {
    const fs::path dir = dvrx::test::scratchDir("stop-render");
    const fs::path scene = writeStopScene(dir);
    const fs::path a = dir / "a.exr", b = dir / "b.exr";
    const auto ra =
        dvrx::test::runDvrx("render " + stopQ(scene) +
                            " --algo ray-face-data --stop intensity:0.05 --quiet -o " + stopQ(a));
    INFO(ra.err);
    REQUIRE(ra.exitCode == 0);
    const auto rb =
        dvrx::test::runDvrx("render " + stopQ(scene) +
                            " --algo ray-face-data --stop opacity:0.05 --quiet -o " + stopQ(b));
    REQUIRE(rb.exitCode == 0);
    const dvrx::LayeredImage ia = dvrx::readExr(a), ib = dvrx::readExr(b);
    CHECK(nlohmann::json::parse(ia.attributes().at("dvrx:stop")) ==
          nlohmann::json({{"kind", "intensity"}, {"value", 0.05}}));
    CHECK(nlohmann::json::parse(ib.attributes().at("dvrx:stop"))["kind"] == "opacity");
    CHECK(nlohmann::json::parse(ia.attributes().at("dvrx:scene"))["stop"]["kind"] == "intensity");
    // Same image, other stopping points.
    CHECK(ia.channel("A") == ib.channel("A"));
    CHECK(ia.channel("metrics.pdepth") != ib.channel("metrics.pdepth"));
    double reached = 0;
    for (float v : ia.channel("metrics.reached"))
        reached += v;
    CHECK(reached > 0);
    fs::remove_all(dir);
}

TEST_CASE("crossval passes under the intensity stop and replays it", "[apps][stop][crossval]") {
    const fs::path dir = dvrx::test::scratchDir("stop-crossval");
    const fs::path scene = writeStopScene(dir);
    const auto r = dvrx::test::runDvrx("crossval " + stopQ(scene) + " --stop intensity:0.1 --json");
    INFO(r.out.substr(0, 2000) << r.err);
    REQUIRE(r.exitCode == 0);
    CHECK(nlohmann::json::parse(r.out).dump().find("\"pass\":true") != std::string::npos);
    // A pair that differs: its replay line carries the condition.
    const auto f = dvrx::test::runDvrx("crossval " + stopQ(scene) +
                                       " --a proj-gouraud --b ray-face-data --stop intensity:0.1");
    CHECK(f.exitCode == 1);
    CHECK(f.out.find("--stop intensity:0.1") != std::string::npos);
    fs::remove_all(dir);
}
