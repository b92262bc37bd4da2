// `--spp N` on the command line: bad N exits 2 naming --spp with nothing written; a render
// records N in its parameters and stats; compare's diff of one algorithm against itself at other
// N is the filtering alone, on silhouette pixels only.

#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "io/exr.h"
#include "tests/test_support.h"

namespace fs = std::filesystem;

namespace {

fs::path writeSppScene(const fs::path& dir) {
    const nlohmann::json j = {
        {"volume", {{"generator", "sphere"}, {"dims", {12, 12, 12}}}},
        {"transfer_function",
         {{"points", {{0.0, 1.0, 0.8, 0.5, 0.6}, {3.0, 1.0, 0.8, 0.5, 0.6}, {3.01, 0, 0, 0, 0}}}}},
        {"camera", {{"azimuth", 0}, {"elevation", 0}}},
        {"image", {{"width", 24}, {"height", 24}}}};
    const fs::path p = dir / "spp.json";
    dvrx::test::writeText(p, j.dump(2));
    return p;
}

std::string sppQ(const fs::path& p) {
    return "'" + p.string() + "'";
}

} // namespace

TEST_CASE("spp option: bad values exit 2, a render records N", "[apps][spp]") {
    const fs::path dir = dvrx::test::scratchDir("spp");
    const fs::path scene = writeSppScene(dir);
    const fs::path out = dir / "out.exr";
    for (const char* bad : {"0", "-1", "17", "x"}) {
        INFO(bad);
        const auto r = dvrx::test::runDvrx("render " + sppQ(scene) + " --spp " + bad +
                                           " --quiet -o " + sppQ(out));
        CHECK(r.exitCode == 2);
        CHECK(r.err.find("--spp") != std::string::npos);
        CHECK_FALSE(fs::exists(out));
    }
    const auto ok = dvrx::test::runDvrx("render " + sppQ(scene) +
                                        " --algo ray-face-data --spp 3 --quiet -o " + sppQ(out));
    INFO(ok.err);
    REQUIRE(ok.exitCode == 0);
    const dvrx::LayeredImage img = dvrx::readExr(out);
    CHECK(nlohmann::json::parse(img.attributes().at("dvrx:parameters"))["spp"] == 3);
    CHECK(nlohmann::json::parse(img.attributes().at("dvrx:stats"))["spp"] == 3);
    fs::remove_all(dir);
}
