// `dvrx stress` end to end: the quick suite passes with every case family present and no NaN,
// --case selects cases, --list names them, -o writes the JSON table, and bad options exit 2.

#include <catch2/catch.hpp>

#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "tests/test_support.h"

using namespace dvrx;
namespace fs = std::filesystem;

TEST_CASE("stress quick passes with every case family and no NaN or Inf", "[apps][stress]") {
    const test::CommandResult r = test::runDvrx("stress --quick --json --threads 2");
    INFO(r.out.substr(0, 4000) << r.err);
    REQUIRE(r.exitCode == 0);
    const auto j = nlohmann::json::parse(r.out);
    CHECK(j["pass"].get<bool>());
    CHECK(j["quick"].get<bool>());
    CHECK(j["counts"]["fail"] == 0);
    const std::set<std::string> families = {
        "axis-faces",  "axis-edges",         "vertices",      "off-axis",
        "graze-edges", "perspective-vertex", "eye-outside",   "anisotropic",
        "origin-1e6",  "small-dims",         "optical-depth", "tf-step",
        "float-range", "closed-form",        "image-size",    "threshold"};
    for (const auto& f : families) {
        INFO("family " << f);
        CHECK(j["families"].contains(f));
    }
    std::set<std::string> checks;
    for (const auto& row : j["rows"]) {
        INFO(row.dump());
        CHECK(row["non_finite"] == 0);
        CHECK(row["verdict"] != "fail");
        checks.insert(row["check"].get<std::string>());
    }
    for (const char* c : {"face-data", "face-color", "regular-color", "face-data vs exact",
                          "face-color vs exact", "exact vs closed form", "finite"})
        CHECK(checks.count(c) == 1);
}

TEST_CASE("stress case filter runs a subset and -o writes the JSON table", "[apps][stress]") {
    const auto dir = test::scratchDir("stress");
    const fs::path out = dir / "stress.json";
    const test::CommandResult r =
        test::runDvrx("stress --quick --case axis-faces --quiet -o '" + out.string() + "'");
    INFO(r.out << r.err);
    REQUIRE(r.exitCode == 0);
    CHECK(r.out.empty());
    const auto j = nlohmann::json::parse(test::readText(out));
    CHECK(j["cases"] == 3);
    for (const auto& row : j["rows"])
        CHECK(row["case"].get<std::string>().rfind("axis-faces/", 0) == 0);

    // The human table has the header, a row per check and the counts.
    const test::CommandResult t = test::runDvrx("stress --quick --case image-size/1x1");
    CHECK(t.exitCode == 0);
    CHECK(t.out.find("max|dRGBA|") != std::string::npos);
    CHECK(t.out.find("image-size/1x1") != std::string::npos);
    CHECK(t.out.find("0 fail") != std::string::npos);

    const test::CommandResult l = test::runDvrx("stress --list --json");
    REQUIRE(l.exitCode == 0);
    CHECK(nlohmann::json::parse(l.out).size() > 40);
}

TEST_CASE("stress rejects bad options with exit status 2", "[apps][stress]") {
    CHECK(test::runDvrx("stress --nope").exitCode == 2);
    CHECK(test::runDvrx("stress --case no-such-case").exitCode == 2);
    CHECK(test::runDvrx("stress --threads -1").exitCode == 2);
    CHECK(test::runDvrx("stress --quick -o /no/such/dir/s.json").exitCode == 2);
    CHECK(test::runDvrx("stress --quick -o out.txt").exitCode == 2);
}
