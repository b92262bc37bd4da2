// `dvrx sweep` as a user runs it (docs/sweep.md): a sweep of 50 items with one deliberately failing
// item (49 ok rows, 1 failed row naming the error, exit 1), an item's row against a direct
// `dvrx compare --json` of the same parameters, a rerun that renders nothing and --retry-failed,
// bad sweep files (exit 2, the key named, no output folder), and a SIGTERM mid-sweep that
// leaves a table consistent with the item folders.

#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "tests/test_scene.h"
#include "tests/test_support.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string sweepQ(const fs::path& p) {
    return "'" + p.string() + "'";
}

using dvrx::test::fiftyItemSweep;
using dvrx::test::writeSweepScene;

std::vector<std::string> sweepCsvLines(const fs::path& p) {
    std::istringstream is(dvrx::test::readText(p));
    std::vector<std::string> lines;
    for (std::string line; std::getline(is, line);)
        lines.push_back(line);
    return lines;
}

} // namespace

TEST_CASE("sweep of 50 items with one failing item writes 49 ok rows and 1 failed row",
          "[apps][sweep]") {
    const fs::path dir = dvrx::test::scratchDir("sweep-fifty");
    writeSweepScene(dir);
    dvrx::test::writeText(dir / "fifty.json", fiftyItemSweep().dump(2));
    const fs::path out = dir / "out";
    const auto r =
        dvrx::test::runDvrx("sweep " + sweepQ(dir / "fifty.json") + " -o " + sweepQ(out));
    INFO(r.out << r.err);
    CHECK(r.exitCode == 1);
    CHECK(r.err.find("no-such-scene.json") != std::string::npos);
    CHECK(r.out.find("50 items, 50 run, 0 skipped (done before), 1 failed") != std::string::npos);

    const json table = json::parse(dvrx::test::readText(out / "sweep.json"));
    REQUIRE(table["rows"].size() == 50);
    int ok = 0, failed = 0;
    for (const auto& row : table["rows"]) {
        if (row["status"] == "ok") {
            ++ok;
            CHECK(row["reciprocal"] == true);
            CHECK(row["agree_pass"] == true);
            CHECK(row["pass"] == true);
            CHECK(row["width"] == 16);
            CHECK(
                fs::is_regular_file(out / "items" / row["id"].get<std::string>() / "compare.exr"));
        } else {
            ++failed;
            CHECK(row["status"] == "failed");
            CHECK(row["scene"] == "no-such-scene.json");
            CHECK(row["error"].get<std::string>().find("no-such-scene.json") != std::string::npos);
        }
    }
    CHECK(ok == 49);
    CHECK(failed == 1);
    const auto lines = sweepCsvLines(out / "sweep.csv");
    REQUIRE(lines.size() == 51); // header + 50
    CHECK(lines[0].rfind("id,scene,a,b,view_az,view_el,", 0) == 0);
    CHECK(fs::is_regular_file(out / "sweep.svg"));
    CHECK(dvrx::test::readText(out / "sweep.svg").find("<svg") != std::string::npos);

    // A rerun renders nothing (the EXRs keep their times); --retry-failed reruns only the failed
    // item, which fails again.
    const fs::path someExr =
        out / "items" / table["rows"][0]["id"].get<std::string>() / "compare.exr";
    const auto before = fs::last_write_time(someExr);
    const auto again =
        dvrx::test::runDvrx("sweep " + sweepQ(dir / "fifty.json") + " -o " + sweepQ(out));
    CHECK(again.exitCode == 1);
    CHECK(again.out.find("0 run, 50 skipped") != std::string::npos);
    CHECK(fs::last_write_time(someExr) == before);
    CHECK(json::parse(dvrx::test::readText(out / "sweep.json"))["rows"] == table["rows"]);
    const auto retry = dvrx::test::runDvrx("sweep " + sweepQ(dir / "fifty.json") + " -o " +
                                           sweepQ(out) + " --retry-failed --json");
    CHECK(retry.exitCode == 1);
    const json rj = json::parse(retry.out);
    CHECK(rj["ran"] == 1);
    CHECK(rj["skipped"] == 49);
    CHECK(rj["failed"] == 1);

    // Editing the sweep (one more view) runs only the new items.
    json more = fiftyItemSweep();
    more["product"]["views"].push_back("60,10");
    dvrx::test::writeText(dir / "fifty.json", more.dump(2));
    const auto edited = dvrx::test::runDvrx("sweep " + sweepQ(dir / "fifty.json") + " -o " +
                                            sweepQ(out) + " --json");
    const json ej = json::parse(edited.out);
    CHECK(ej["ran"] == 7);
    CHECK(ej["skipped"] == 50);
}

TEST_CASE("sweep row equals a direct dvrx compare of the same parameters", "[apps][sweep]") {
    const fs::path dir = dvrx::test::scratchDir("sweep-direct");
    writeSweepScene(dir);
    const json s = {{"items",
                     {{{"scene", "scene.json"},
                       {"a", "proj-gouraud"},
                       {"b", "ray-face-data"},
                       {"view", "20,5"},
                       {"size", "16x12"},
                       {"stop", "intensity:0.3"}}}}};
    dvrx::test::writeText(dir / "direct.json", s.dump());
    const auto sw = dvrx::test::runDvrx("sweep " + sweepQ(dir / "direct.json") + " -o " +
                                        sweepQ(dir / "out") + " --json");
    INFO(sw.out << sw.err);
    CHECK(sw.exitCode == 0); // a non-reciprocal pair differs, as expected: not a failure
    const json row = json::parse(sw.out)["rows"][0];
    REQUIRE(row["status"] == "ok");
    const auto cmp = dvrx::test::runDvrx("compare " + sweepQ(dir / "scene.json") +
                                         " --a proj-gouraud --b ray-face-data --view 20,5 "
                                         "--size 16x12 --stop intensity:0.3 --json");
    INFO(cmp.err);
    CHECK(cmp.exitCode == 1); // over the 1e-6 image tolerance
    const json c = json::parse(cmp.out);
    double rms = 0, maxAbs = 0;
    for (const auto& l : c["layers"]) {
        const std::string ch = l["channel"];
        if (ch == "diff.R" || ch == "diff.G" || ch == "diff.B" || ch == "diff.A") {
            rms = std::max(rms, l["rms"].get<double>());
            maxAbs = std::max(maxAbs, l["max_abs"].get<double>());
        } else if (ch.rfind("diff.", 0) == 0) {
            INFO(ch);
            CHECK(row["mean_abs_d" + ch.substr(5)] == l["mean_abs"]);
            CHECK(row["max_abs_d" + ch.substr(5)] == l["max_abs"]);
        }
    }
    CHECK(row["rms_rgba"].get<double>() == rms);
    CHECK(row["max_rgba"].get<double>() == maxAbs);
    CHECK(row["pass"] == c["pass"]);
    CHECK(row["stop_kind"] == "intensity");
    CHECK(row["stop_value"] == 0.3);
    CHECK(row["view_az"] == 20);
    CHECK(row["height"] == 12);
    // The item's compare.json is what `dvrx compare --json` prints for the same comparison.
    const json itemJson = json::parse(dvrx::test::readText(
        dir / "out" / "items" / row["id"].get<std::string>() / "compare.json"));
    CHECK(itemJson["layers"] == c["layers"]);
}

TEST_CASE("sweep bad files exit 2 naming the key and write nothing", "[apps][sweep]") {
    const fs::path dir = dvrx::test::scratchDir("sweep-bad");
    writeSweepScene(dir);
    struct Case {
        std::string text;
        const char* want;
    };
    const Case cases[] = {
        {R"({"product": {"scenes": ["scene.json"], "view": ["0,0"]}})", "product.view"},
        {R"({"product": {"scenes": ["scene.json"], "views": ["0,0", "a,b"]}})", "product.views[1]"},
        {R"({"product": {"scenes": ["scene.json"], "stops": ["intensity:-1"]}})",
         "product.stops[0]"},
        {R"({"items": [{"scene": "scene.json", "pair": ["a", "b"]}]})", "items[0].pair"},
        {R"({"items": [{"scene": "scene.json"}], )", "bad.json"},
    };
    for (const Case& c : cases) {
        INFO(c.text);
        dvrx::test::writeText(dir / "bad.json", c.text);
        const fs::path out = dir / "never";
        const auto r =
            dvrx::test::runDvrx("sweep " + sweepQ(dir / "bad.json") + " -o " + sweepQ(out));
        INFO(r.err);
        CHECK(r.exitCode == 2);
        CHECK(r.err.find(c.want) != std::string::npos);
        CHECK(r.err.find("bad.json") != std::string::npos);
        CHECK_FALSE(fs::exists(out));
    }
    const auto missing = dvrx::test::runDvrx("sweep " + sweepQ(dir / "absent.json") + " -o " +
                                             sweepQ(dir / "never"));
    CHECK(missing.exitCode == 2);
    CHECK_FALSE(fs::exists(dir / "never"));
}

TEST_CASE("sweep stopped by SIGTERM keeps a table consistent with its item folders",
          "[apps][sweep]") {
    const fs::path dir = dvrx::test::scratchDir("sweep-term");
    writeSweepScene(dir);
    json s = fiftyItemSweep();
    s.erase("items");
    s["defaults"]["size"] = "128x128"; // about 0.1 s an item: the signal comes mid-sweep
    dvrx::test::writeText(dir / "term.json", s.dump());
    const fs::path out = dir / "out";
    // SIGTERM, not SIGINT: a shell's background job ignores SIGINT. Both take the same route
    // (apps/interrupt.h): 143 instead of 130.
    const std::string cmd = "cd " + sweepQ(dir) + " && { " + sweepQ(dvrx::test::dvrxBinary()) +
                            " sweep term.json -o out --quiet & p=$!; sleep 1.5; kill -TERM $p; "
                            "wait $p; echo $? > rc.txt; }";
    REQUIRE(std::system(cmd.c_str()) == 0);
    const int rc = std::stoi(dvrx::test::readText(dir / "rc.txt"));
    CHECK((rc == 143 || rc == 0));
    size_t folders = 0;
    for (const auto& e : fs::directory_iterator(out / "items")) {
        CHECK(e.path().filename().string().rfind(".tmp-", 0) != 0);
        ++folders;
    }
    for (const auto& e : fs::directory_iterator(out))
        CHECK(e.path().filename().string().rfind(".tmp-", 0) != 0);
    // No table before the first item is done; after it, one row per item folder.
    if (folders > 0) {
        const json table = json::parse(dvrx::test::readText(out / "sweep.json"));
        CHECK(table["rows"].size() == folders);
        CHECK(sweepCsvLines(out / "sweep.csv").size() == folders + 1);
    } else {
        CHECK_FALSE(fs::exists(out / "sweep.json"));
    }
    if (rc == 143)
        CHECK(folders < 49);
    // The rerun finishes the rest.
    const auto rest = dvrx::test::runDvrx("sweep " + sweepQ(dir / "term.json") + " -o " +
                                          sweepQ(out) + " --json");
    CHECK(rest.exitCode == 0);
    const json rj = json::parse(rest.out);
    CHECK(rj["skipped"] == folders);
    CHECK(rj["rows"].size() == 49);
}
