// The sweep file and the runner (sweep/sweep.h, docs/sweep.md): product expansion and its order,
// stable item ids, bad files named by key, and runSweep's resume and --retry-failed, counted
// through the ItemSource and the items it reran.

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "crossval/comparison.h"
#include "sweep/sweep.h"
#include "tests/test_registry.h"
#include "tests/test_support.h"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace dvrx;

namespace {

json sweepPlanScene() {
    return {{"volume", {{"generator", "marschner-lobb"}, {"dims", {10, 9, 8}}}},
            {"transfer_function",
             {{"points",
               {{0.0, 0.2, 0.4, 1.0, 0.0}, {0.5, 1.0, 0.6, 0.2, 1.5}, {1.0, 1.0, 1.0, 1.0, 3.0}}}}},
            {"camera", {{"azimuth", 30}, {"elevation", 20}}},
            {"image", {{"width", 12}, {"height", 10}}},
            {"compare", {{"a", "proj-face-data"}, {"b", "ray-face-data"}}}};
}

/// The InputError message of parseSweep, "" when it parses.
std::string sweepPlanError(const json& j) {
    try {
        sweep::parseSweep(j, "/tmp/x/bad.json");
    } catch (const InputError& e) {
        return e.message();
    }
    return "";
}

/// Counts what it hands out.
class CountingItems : public sweep::ItemSource {
public:
    explicit CountingItems(size_t n) : m_inner(n) {}
    std::optional<size_t> next() override {
        auto i = m_inner.next();
        if (i)
            ++handed;
        return i;
    }
    size_t handed = 0;

private:
    sweep::SequentialItems m_inner;
};

} // namespace

TEST_CASE("sweep product expands every axis in order with distinct stable ids", "[sweep]") {
    const json j = {
        {"product",
         {{"scenes", {"a.json", "sub/../b.json"}},
          {"pairs",
           {{"proj-face-data", "ray-face-data"}, {{"a", "proj-gouraud"}, {"b", "ray-face-data"}}}},
          {"thresholds", {0.1, 0.5}},
          {"views", {"0,0", json::array({30, 20, 5})}}}},
        {"defaults", {{"size", "16x8"}}}};
    const sweep::SweepPlan plan = sweep::parseSweep(j, "/tmp/x/s.json");
    REQUIRE(plan.items.size() == 2 * 2 * 2 * 2);
    CHECK(plan.name == "s");
    // Outermost first: scenes, pairs, stops, views.
    CHECK(plan.items[0].scene == "a.json");
    CHECK(plan.items[0].a == "proj-face-data");
    CHECK(plan.items[0].stop->value == 0.1);
    CHECK(plan.items[0].view->azimuth == 0);
    CHECK(plan.items[1].view->azimuth == 30);
    CHECK(plan.items[1].view->roll == 5);
    CHECK(plan.items[2].stop->value == 0.5);
    CHECK(plan.items[4].a == "proj-gouraud");
    CHECK(plan.items[8].scene == "sub/../b.json");
    CHECK(plan.items[8].scenePath == fs::path("/tmp/x/b.json"));
    CHECK((*plan.items[15].size)[0] == 16);
    CHECK((*plan.items[15].size)[1] == 8);
    std::set<std::string> ids;
    for (const auto& it : plan.items) {
        CHECK(it.id.size() == 16);
        CHECK(it.id == sweep::itemId(it));
        ids.insert(it.id);
    }
    CHECK(ids.size() == plan.items.size());

    // The same item written as a list entry, in another form (stop text, view without roll,
    // size as a list, the scene path normalized) has the same id; a changed parameter another.
    const json listed = {{"items",
                          {{{"scene", "a.json"},
                            {"a", "proj-face-data"},
                            {"b", "ray-face-data"},
                            {"stop", "opacity:0.1"},
                            {"view", "0,0"},
                            {"size", {16, 8}}},
                           {{"scene", "./a.json"},
                            {"a", "proj-face-data"},
                            {"b", "ray-face-data"},
                            {"threshold", 0.1},
                            {"view", {0, 0, 0}},
                            {"size", "16x8"}},
                           {{"scene", "a.json"},
                            {"a", "proj-face-data"},
                            {"b", "ray-face-data"},
                            {"threshold", 0.1},
                            {"view", "0,0"},
                            {"size", "16x9"}}}}};
    const sweep::SweepPlan other = sweep::parseSweep(listed, "/tmp/x/other.json");
    REQUIRE(other.items.size() == 2); // the first two are one item
    CHECK(other.items[0].id == plan.items[0].id);
    CHECK(other.items[1].id != plan.items[0].id);
    CHECK(sweep::itemParameters(other.items[0]).dump() ==
          R"({"a":"proj-face-data","b":"ray-face-data","scene":"a.json","size":[16,8],)"
          R"("stop":{"kind":"opacity","value":0.1},"view":[0.0,0.0,0.0]})");
    CHECK(sweep::hasViewAxis(plan));
    CHECK_FALSE(sweep::hasViewAxis(other));
}

TEST_CASE("sweep file errors name the file and the key", "[sweep]") {
    struct Case {
        json j;
        const char* want;
    };
    const Case cases[] = {
        {{{"scenes", {"a.json"}}}, "bad.json: scenes = "},
        {{{"product", {{"scenes", {"a.json"}}, {"view", {"0,0"}}}}}, "product.view = "},
        {{{"product", {{"scenes", {"a.json"}}, {"views", {"0,0", "1,2,3,4"}}}}},
         "product.views[1] = "},
        {{{"product", {{"scenes", {"a.json"}}, {"stops", {"colour:0.3"}}}}}, "product.stops[0] = "},
        {{{"product", {{"scenes", {"a.json"}}, {"thresholds", {1.5}}}}}, "product.thresholds[0]"},
        {{{"product", {{"scenes", {"a.json"}}, {"steps", {-1}}}}}, "product.steps[0] = "},
        {{{"product", {{"scenes", {"a.json"}}, {"sizes", {"0x3"}}}}}, "product.sizes[0] = "},
        {{{"product", {{"scenes", {"a.json"}}, {"pairs", {{"x"}}}}}}, "product.pairs[0] = "},
        {{{"product", {{"scenes", json::array()}}}}, "product.scenes = []: must not be empty"},
        {{{"items", {{{"scene", "a.json"}, {"colour", 1}}}}}, "items[0].colour = "},
        {{{"items", {{{"view", "0,0"}}}}}, "items[0].scene"},
        {{{"items", {{{"scene", "a.json"}, {"stop", "opacity:0.2"}, {"threshold", 0.2}}}}},
         "items[0].stop"},
        {{{"defaults", {{"sizes", "4x4"}}}, {"items", {{{"scene", "a.json"}}}}},
         "defaults.sizes = "},
        {{{"plot", {{"metric", "status"}}}, {"items", {{{"scene", "a.json"}}}}}, "plot.metric"},
        {{{"name", "x"}}, "needs \"product\" or \"items\""},
    };
    for (const Case& c : cases) {
        INFO(c.j.dump());
        const std::string msg = sweepPlanError(c.j);
        INFO(msg);
        CHECK(msg.find("/tmp/x/bad.json") == 0);
        CHECK(msg.find(c.want) != std::string::npos);
    }
}

TEST_CASE("sweep runner skips complete items on a rerun and retries failed ones when asked",
          "[sweep]") {
    const fs::path dir = test::scratchDir("sweep-resume");
    test::writeText(dir / "scene.json", sweepPlanScene().dump(2));
    const json j = {
        {"product", {{"scenes", {"scene.json", "missing.json"}}, {"views", {"0,0", "30,20"}}}},
        {"defaults", {{"size", "8x8"}}}};
    test::writeText(dir / "s.json", j.dump());
    const sweep::SweepPlan plan = sweep::loadSweep(dir / "s.json");
    REQUIRE(plan.items.size() == 4);
    sweep::SweepOptions o;
    o.outDir = dir / "out";
    size_t callbacks = 0;
    o.onItem = [&](const sweep::ItemRow&, bool) { ++callbacks; };

    CountingItems first(plan.items.size());
    const auto r1 = sweep::runSweep(test::testRegistry(), plan, o, first);
    CHECK(first.handed == 4);
    CHECK(callbacks == 4);
    CHECK(r1.ran == 4);
    CHECK(r1.skipped == 0);
    CHECK(r1.failed == 2);
    REQUIRE(r1.rows.size() == 4);
    CHECK(r1.rows[0]["status"] == "ok");
    CHECK(r1.rows[2]["status"] == "failed");
    CHECK(r1.rows[2]["error"].get<std::string>().find("missing.json") != std::string::npos);
    for (const auto& it : plan.items)
        CHECK(fs::is_regular_file(o.outDir / "items" / it.id / "row.json"));
    CHECK(fs::is_regular_file(o.outDir / "items" / plan.items[0].id / "compare.exr"));
    CHECK_FALSE(fs::exists(o.outDir / "items" / plan.items[2].id / "compare.exr"));
    const auto exrTime = fs::last_write_time(o.outDir / "items" / plan.items[0].id / "compare.exr");
    const std::string csv1 = test::readText(o.outDir / "sweep.csv");
    CHECK(fs::is_regular_file(o.outDir / "sweep.svg"));

    // Rerun: nothing is rendered again; the table has the same rows.
    sweep::SequentialItems second(plan.items.size());
    const auto r2 = sweep::runSweep(test::testRegistry(), plan, o, second);
    CHECK(r2.ran == 0);
    CHECK(r2.skipped == 4);
    CHECK(r2.failed == 2);
    CHECK(test::readText(o.outDir / "sweep.csv") == csv1);
    CHECK(fs::last_write_time(o.outDir / "items" / plan.items[0].id / "compare.exr") == exrTime);

    // --retry-failed: the two failed items run again, the two done ones do not.
    o.retryFailed = true;
    sweep::SequentialItems third(plan.items.size());
    const auto r3 = sweep::runSweep(test::testRegistry(), plan, o, third);
    CHECK(r3.ran == 2);
    CHECK(r3.skipped == 2);

    // An incomplete folder (row.json says ok but its EXR is gone) is run again.
    fs::remove(o.outDir / "items" / plan.items[1].id / "compare.exr");
    o.retryFailed = false;
    sweep::SequentialItems fourth(plan.items.size());
    const auto r4 = sweep::runSweep(test::testRegistry(), plan, o, fourth);
    CHECK(r4.ran == 1);
    CHECK(fs::is_regular_file(o.outDir / "items" / plan.items[1].id / "compare.exr"));
}

TEST_CASE("sweep item row holds the numbers of crossval compare with the same parameters",
          "[sweep]") {
    const fs::path dir = test::scratchDir("sweep-row");
    test::writeText(dir / "scene.json", sweepPlanScene().dump(2));
    const json j = {{"items",
                     {{{"scene", "scene.json"},
                       {"a", "proj-gouraud"},
                       {"b", "ray-face-data"},
                       {"view", "10,5"},
                       {"stop", "opacity:0.3"},
                       {"size", "9x7"}}}}};
    const sweep::SweepPlan plan = sweep::parseSweep(j, dir / "s.json");
    sweep::SweepOptions o;
    o.outDir = dir / "out";
    const sweep::ItemRow row = sweep::runItem(test::testRegistry(), plan, 0, o);
    REQUIRE(row["status"] == "ok");

    // The same comparison made directly.
    SceneOverrides ov;
    ov.width = 9;
    ov.height = 7;
    ov.view = OrbitView{10, 5, 0, 1};
    ov.stop = StopCondition{StopKind::Opacity, 0.3};
    const Scene scene = loadScene(dir / "scene.json", ov);
    crossval::CompareRequest req = crossval::defaultCompareRequest(scene);
    req.a = "proj-gouraud";
    const crossval::CompareResult r = crossval::compare(test::testRegistry(), scene, req);
    double rms = 0, maxAbs = 0, ncells = -1, vdist = -1;
    for (const auto& d : r.summary) {
        if (d.channel.size() == 6 && d.channel.rfind("diff.", 0) == 0) {
            rms = std::max(rms, d.rms);
            maxAbs = std::max(maxAbs, d.maxAbs);
        }
        if (d.channel == "diff.ncells")
            ncells = d.meanAbs;
        if (d.channel == "diff.vdist")
            vdist = d.meanAbs;
    }
    CHECK(row["a"] == "proj-gouraud");
    CHECK(row["b"] == "ray-face-data");
    CHECK(row["width"] == 9);
    CHECK(row["stop_value"] == 0.3);
    CHECK(row["rms_rgba"].get<double>() == rms);
    CHECK(row["max_rgba"].get<double>() == maxAbs);
    CHECK(row["mean_abs_dncells"].get<double>() == ncells);
    CHECK(row["mean_abs_dvdist"].get<double>() == vdist);
    CHECK(row["pass"] == (r.verdict == crossval::Verdict::Pass));
    CHECK(row["reciprocal"] == false);
    CHECK(row["agreement"].is_null()); // not a reciprocal pair: no agree.*
    CHECK_FALSE(sweep::rowIsBad(row)); // a non-reciprocal pair is expected to differ
    // The view's angle from the nearest axis: the camera looks along the direction of the orbit.
    const glm::dvec3 f = glm::normalize(scene.makeCamera().forward());
    const double c = std::max({std::abs(f.x), std::abs(f.y), std::abs(f.z)});
    CHECK(row["axis_angle"].get<double>() == Approx(std::acos(c) * 180.0 / M_PI).margin(1e-12));
    CHECK(row["axis_angle"].get<double>() > 5.0);
}
