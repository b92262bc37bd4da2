// The cross-validator library on tiny scenes built in code: the two bases and the mapping
// between them, the pair metrics of SPEC §6 (diff, sim.*, agree.*), reciprocal pairs agreeing
// segment by segment, a non-reciprocal pair failing, ties, and 1 vs N threads.

#include <catch2/catch.hpp>

#include <cmath>

#include <nlohmann/json.hpp>

#include "core/algorithm.h"
#include "crossval/comparison.h"
#include "crossval/pair_metrics.h"
#include "crossval/probe.h"
#include "crossval/streams.h"
#include "io/scene.h"
#include "tests/test_registry.h"
#include "tests/test_support.h"

using namespace dvrx;
using namespace dvrx::crossval;

namespace {

using test::testRegistry;

/// A Marschner–Lobb field on 9³ vertices with a smooth TF, 20×16 pixels.
Scene tinyScene(double az, double el, bool perspective = false) {
    nlohmann::json j = {
        {"volume", {{"generator", "marschner-lobb"}, {"dims", {9, 9, 9}}}},
        {"transfer_function",
         {{"points",
           {{0.0, 0.2, 0.4, 1.0, 0.0}, {0.5, 1.0, 0.6, 0.2, 1.5}, {1.0, 1.0, 1.0, 1.0, 3.0}}}}},
        {"camera",
         {{"projection", perspective ? "perspective" : "orthographic"},
          {"azimuth", az},
          {"elevation", el}}},
        {"image", {{"width", 20}, {"height", 16}}},
        {"threshold", 0.3}};
    return parseScene(j, "tiny.json");
}

CompareRequest request(const std::string& a, const std::string& b) {
    CompareRequest r;
    r.a = a;
    r.b = b;
    r.options.threads = 2;
    r.options.threshold = 0.3;
    r.agreement = true;
    r.footprints = true;
    r.contributionVolume = true;
    return r;
}

} // namespace

TEST_CASE("the two bases map into each other without loss", "[crossval]") {
    const Scene scene = tinyScene(30, 20);
    const Camera camera = scene.makeCamera();
    CompareResult r =
        runComparison(testRegistry(), scene, camera, request("ray-face-data", "proj-face-data"));
    for (const AlgorithmRun* run : {&r.a, &r.b}) {
        INFO(run->name);
        const RayBasis& rays = run->streams->rays();
        REQUIRE(rays.segmentCount() > 0);
        const Footprints fp = toFootprints(rays);
        const RayBasis back = toRays(fp);
        REQUIRE(back.pixels.size() == rays.pixels.size());
        int64_t fpEntries = 0;
        for (const auto& [cell, entries] : fp.cells)
            fpEntries += int64_t(entries.size());
        CHECK(fpEntries == rays.segmentCount());
        for (size_t p = 0; p < rays.pixels.size(); ++p) {
            REQUIRE(back.pixels[p].size() == rays.pixels[p].size());
            for (size_t k = 0; k < rays.pixels[p].size(); ++k) {
                CHECK(back.pixels[p][k].cell == rays.pixels[p][k].cell);
                CHECK(back.pixels[p][k].tIn == rays.pixels[p][k].tIn);
            }
        }
    }
}

TEST_CASE("reciprocal pairs agree segment by segment at every view", "[crossval]") {
    struct View {
        double az, el;
        bool persp;
    };
    for (const View v : {View{30, 20, false}, View{0, 0, false}, View{90, 0, false},
                         View{0, 90, false}, View{30, 20, true}}) {
        const Scene scene = tinyScene(v.az, v.el, v.persp);
        const Camera camera = scene.makeCamera();
        for (const auto& [a, b] : reciprocalPairs()) {
            INFO(a << " vs " << b << " at az " << v.az << " el " << v.el
                   << (v.persp ? " perspective" : ""));
            CompareResult r = runComparison(testRegistry(), scene, camera, request(a, b));
            const AgreementSummary& s = *r.agreement;
            INFO("worst pixel " << s.worstX << "," << s.worstY << " reason "
                                << disagreementName(s.worst.first) << " cells " << s.worst.cellA
                                << "/" << s.worst.cellB << " max rgba " << s.maxRgba);
            CHECK(s.pass());
            CHECK(s.cellsAgree == s.pixels);
            CHECK(s.maxRgba <= 1e-5);
            CHECK(s.maxDepth <= s.depthTolerance);
            REQUIRE(r.footprints);
            CHECK(r.footprints->cellsAgree == r.footprints->cells);
        }
    }
}

TEST_CASE("a non-reciprocal pair fails and names a pixel and a cell", "[crossval]") {
    const Scene scene = tinyScene(30, 20);
    const Camera camera = scene.makeCamera();
    CompareResult r =
        runComparison(testRegistry(), scene, camera, request("proj-gouraud", "ray-face-data"));
    const AgreementSummary& s = *r.agreement;
    CHECK_FALSE(s.pass());
    CHECK(s.failing > 0);
    CHECK(s.worstX >= 0);
    CHECK(s.worstY >= 0);
    CHECK(s.worst.first != Disagreement::None);
    CHECK(s.worst.cellA >= 0);
}

TEST_CASE("every <metric>.diff is <metric>.a - <metric>.b per pixel", "[crossval]") {
    const Scene scene = tinyScene(30, 20);
    const Camera camera = scene.makeCamera();
    CompareRequest req = request("proj-gouraud", "ray-face-data");
    req.agreement = false;
    CompareResult r = runComparison(testRegistry(), scene, camera, req);
    int nonZero = 0;
    for (Metric m : kAllMetrics) {
        const std::string name(metricName(m));
        const auto& a = r.layers.channel("a." + name);
        const auto& b = r.layers.channel("b." + name);
        const auto& d = r.layers.channel("diff." + name);
        for (size_t i = 0; i < d.size(); ++i) {
            INFO(name << " pixel " << i);
            CHECK(d[i] == float(double(a[i]) - double(b[i])));
            nonZero += d[i] != 0.0f;
        }
        CHECK(r.layers.channel("a." + name) == r.a.result.image.channel(metricChannel(m)));
    }
    CHECK(nonZero > 0); // the two algorithms do differ somewhere
    for (const char* c : {"R", "G", "B", "A"}) {
        const auto& a = r.layers.channel(std::string("a.") + c);
        const auto& b = r.layers.channel(std::string("b.") + c);
        const auto& d = r.layers.channel(std::string("diff.") + c);
        for (size_t i = 0; i < d.size(); ++i)
            CHECK(d[i] == float(double(a[i]) - double(b[i])));
    }
}

TEST_CASE("sim.jaccard is 1 where the cell sequences are identical", "[crossval]") {
    const Scene scene = tinyScene(30, 20);
    const Camera camera = scene.makeCamera();
    CompareResult r =
        runComparison(testRegistry(), scene, camera, request("ray-face-data", "proj-face-data"));
    const auto& jac = r.layers.channel("sim.jaccard");
    const auto& corr = r.layers.channel("sim.corr");
    const auto& cells = r.layers.channel("agree.cells");
    const auto& tie = r.layers.channel("agree.tie");
    int checked = 0;
    for (size_t i = 0; i < jac.size(); ++i)
        if (cells[i] == 1.0f && tie[i] == 0.0f) {
            INFO("pixel " << i);
            CHECK(jac[i] == 1.0f);
            CHECK(corr[i] == Approx(1.0).margin(1e-6));
            ++checked;
        }
    CHECK(checked > int(jac.size()) / 2);

    // An algorithm against itself: identical everywhere.
    CompareRequest self = request("proj-gouraud", "proj-gouraud");
    CompareResult s = runComparison(testRegistry(), scene, camera, self);
    for (float v : s.layers.channel("sim.jaccard"))
        CHECK(v == 1.0f);
    for (float v : s.layers.channel("sim.std"))
        CHECK(v == 0.0f);
    CHECK(s.agreement->pass());
}

TEST_CASE("cell similarity against hand-computed values", "[crossval]") {
    const std::vector<CellWeight> a = {{1, 0.5}, {2, 0.25}, {3, 0.125}};
    const std::vector<CellWeight> b = {{2, 0.25}, {3, 0.25}, {4, 0.1}};
    const CellSimilarity s = cellSimilarity(a, b);
    CHECK(s.jaccard == Approx(2.0 / 4.0));
    // Union {1,2,3,4}: wa = (0.5, 0.25, 0.125, 0), wb = (0, 0.25, 0.25, 0.1).
    const double wa[] = {0.5, 0.25, 0.125, 0}, wb[] = {0, 0.25, 0.25, 0.1};
    double ma = 0, mb = 0, md = 0;
    for (int k = 0; k < 4; ++k) {
        ma += wa[k] / 4;
        mb += wb[k] / 4;
        md += (wa[k] - wb[k]) / 4;
    }
    double saa = 0, sbb = 0, sab = 0, sdd = 0;
    for (int k = 0; k < 4; ++k) {
        saa += (wa[k] - ma) * (wa[k] - ma);
        sbb += (wb[k] - mb) * (wb[k] - mb);
        sab += (wa[k] - ma) * (wb[k] - mb);
        sdd += (wa[k] - wb[k] - md) * (wa[k] - wb[k] - md);
    }
    CHECK(s.corr == Approx(sab / std::sqrt(saa * sbb)));
    CHECK(s.std == Approx(std::sqrt(sdd / 4)));
    const CellSimilarity same = cellSimilarity(a, a);
    CHECK(same.jaccard == 1.0);
    CHECK(same.corr == 1.0);
    CHECK(same.std == 0.0);
    const CellSimilarity empty = cellSimilarity({}, {});
    CHECK(empty.jaccard == 1.0);
    CHECK(cellSimilarity(a, {}).jaccard == 0.0);
}

TEST_CASE("segment lists: ties and slivers count as agreeing, other cells do not", "[crossval]") {
    const Segment s1{1, 0.0, 1.0, 0, 0, 0.1, glm::dvec3(0.1)};
    const Segment s2{2, 1.0, 2.0, 0, 0, 0.2, glm::dvec3(0.2)};
    const Segment s2other{7, 1.0, 2.0, 0, 0, 0.2, glm::dvec3(0.2)}; // same values, other id
    const Segment sliver{5, 1.0, 1.0 + 1e-9, 0, 0, 0.0, glm::dvec3(0.0)};
    const Segment s2late{2, 1.0 + 1e-9, 2.0, 0, 0, 0.2, glm::dvec3(0.2)};
    const Segment s3{3, 1.0, 2.0, 0, 0, 0.5, glm::dvec3(0.5)};

    PixelAgreement p = compareSegmentLists({s1, s2}, {s1, s2}, 1e-6, 1e-5);
    CHECK(p.cells);
    CHECK_FALSE(p.tie);
    CHECK(p.depth == 0.0);

    p = compareSegmentLists({s1, s2}, {s1, s2other}, 1e-6, 1e-5);
    CHECK(p.cells);
    CHECK(p.tie);

    p = compareSegmentLists({s1, sliver, s2late}, {s1, s2}, 1e-6, 1e-5);
    CHECK(p.cells);
    CHECK(p.tie);
    CHECK(p.depth == Approx(1e-9));

    p = compareSegmentLists({s1, s2}, {s1, s3}, 1e-6, 1e-5);
    CHECK_FALSE(p.cells);
    CHECK(p.first == Disagreement::Cell);
    CHECK(p.index == 1);
    CHECK(p.cellA == 2);
    CHECK(p.cellB == 3);

    p = compareSegmentLists({s1, s2}, {s1}, 1e-6, 1e-5);
    CHECK_FALSE(p.cells);
    CHECK(p.first == Disagreement::Count);
}

TEST_CASE("the contribution volume sums to the image's opacity", "[crossval]") {
    const Scene scene = tinyScene(30, 20);
    const Camera camera = scene.makeCamera();
    CompareRequest req = request("ray-face-data", "proj-gouraud");
    req.agreement = false;
    CompareResult r = runComparison(testRegistry(), scene, camera, req);
    for (const AlgorithmRun* run : {&r.a, &r.b}) {
        INFO(run->name);
        const std::vector<double> vol = run->streams->contributionVolume();
        REQUIRE(int64_t(vol.size()) == scene.grid.cellCount());
        double sumW = 0, sumA = 0;
        for (double w : vol) {
            CHECK(w >= 0.0);
            sumW += w;
        }
        for (float a : run->result.image.channel("A"))
            sumA += a;
        // Σ_k w_k = A on every ray (w = T_before·α_k); A is stored as float32.
        CHECK(sumW == Approx(sumA).epsilon(1e-5));
    }
}

TEST_CASE("comparison layers do not depend on the thread count", "[crossval]") {
    const Scene scene = tinyScene(30, 20);
    const Camera camera = scene.makeCamera();
    CompareRequest one = request("ray-face-color", "proj-face-color");
    one.options.threads = 1;
    CompareRequest many = one;
    many.options.threads = 4;
    CompareResult r1 = runComparison(testRegistry(), scene, camera, one);
    CompareResult r4 = runComparison(testRegistry(), scene, camera, many);
    for (const auto& name : r1.layers.channelNames()) {
        INFO(name);
        CHECK(r1.layers.channel(name) == r4.layers.channel(name));
    }
    CHECK(r1.a.streams->contributionVolume() == r4.a.streams->contributionVolume());
    CHECK(r1.b.streams->contributionVolume() == r4.b.streams->contributionVolume());
}

TEST_CASE("pixel probes of a reciprocal pair give identical segment lists", "[crossval]") {
    const Scene scene = tinyScene(30, 20);
    const Camera camera = scene.makeCamera();
    RenderOptions ro;
    ro.threads = 1;
    ro.metrics = MetricSet::none();
    ro.emptySpaceSkipping = false;
    ro.earlyExit = false;
    const PixelProbe a = probePixel(testRegistry(), "ray-face-data", scene, camera, ro, 10, 8);
    const PixelProbe b = probePixel(testRegistry(), "proj-face-data", scene, camera, ro, 10, 8);
    REQUIRE(a.rows.size() > 2);
    REQUIRE(a.rows.size() == b.rows.size());
    for (size_t k = 0; k < a.rows.size(); ++k) {
        INFO("segment " << k);
        CHECK(a.rows[k].segment.cell == b.rows[k].segment.cell);
        CHECK(a.rows[k].segment.tIn == Approx(b.rows[k].segment.tIn).epsilon(1e-9));
        CHECK(a.rows[k].segment.alpha == Approx(b.rows[k].segment.alpha).margin(1e-9));
    }
    const nlohmann::json j = pixelProbeJson({a, b}, 1e-6);
    CHECK(j["same_cells"].get<bool>());
    CHECK(j["identical"].get<bool>());
    CHECK(j["algorithms"][0]["segments"].size() == a.rows.size());
    // A after the last segment equals the pixel's opacity when composited front to back.
    Rgba acc;
    for (const auto& row : a.rows)
        compositeFrontToBack(acc, row.segment.alpha, row.segment.color);
    CHECK(a.rows.back().alphaAfter == Approx(acc.alpha));
}

TEST_CASE("the data probe's w sums to the cell's contribution-volume entry", "[crossval]") {
    const Scene scene = tinyScene(30, 20);
    const Camera camera = scene.makeCamera();
    CompareRequest req = request("ray-face-data", "proj-face-data");
    req.agreement = false;
    CompareResult r = runComparison(testRegistry(), scene, camera, req);
    const std::vector<double> vol = r.a.streams->contributionVolume();
    const int64_t cell = int64_t(std::max_element(vol.begin(), vol.end()) - vol.begin());
    RenderOptions ro = req.options;
    const std::vector<float> img =
        probeCell(testRegistry(), "ray-face-data", scene, camera, ro, cell);
    double sum = 0;
    for (float w : img)
        sum += w;
    CHECK(vol[size_t(cell)] > 0);
    CHECK(sum == Approx(vol[size_t(cell)]).epsilon(1e-5));
}
