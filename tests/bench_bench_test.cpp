// Benchmarks (docs/benchmarks.md): the observed orders of convergence on the analytic scene
// match the documented ones; the log–log fit, the Pareto front and the error measure on closed
// forms; `dvrx bench` writes its CSV, JSON and SVG files and rejects bad input with exit 2.

#include <catch2/catch.hpp>

#include <cmath>

#include <nlohmann/json.hpp>

#include "bench/bench.h"
#include "report/svg_plot.h"
#include "tests/test_registry.h"
#include "tests/test_support.h"

using namespace dvrx;
using namespace dvrx::bench;
using namespace dvrx::report;
using Catch::Matchers::WithinAbs;

namespace {

using test::testRegistry;

} // namespace

TEST_CASE("fitLogLog recovers the exponent of a power law", "[bench][bench]") {
    std::vector<double> h = {0.8, 0.4, 0.2, 0.1}, e;
    for (double x : h)
        e.push_back(3.0 * std::pow(x, 2.0));
    const LineFit f = fitLogLog(h, e);
    CHECK_THAT(f.slope, WithinAbs(2.0, 1e-12));
    CHECK_THAT(f.intercept, WithinAbs(std::log(3.0), 1e-12));
    CHECK_THAT(f.r2, WithinAbs(1.0, 1e-12));
    CHECK(f.points == 4);
    // Zeros and non-finite points are left out (log undefined), not fitted.
    const LineFit g = fitLogLog({1, 2, 4}, {0.0, 2.0, 4.0});
    CHECK(g.points == 2);
    CHECK_THAT(g.slope, WithinAbs(1.0, 1e-12));
}

TEST_CASE("paretoFront keeps the points no other point beats in time and error", "[bench][bench]") {
    //              0    1    2    3    4
    const std::vector<double> t = {1.0, 2.0, 3.0, 0.5, 2.5};
    const std::vector<double> e = {0.1, 0.2, 0.01, 0.5, 0.01};
    const auto front = paretoFront(t, e);
    // 3 (fastest), 0, 4 (as accurate as 2 and faster); 1 is beaten by 0, 2 by 4.
    REQUIRE(front.size() == 3);
    CHECK(front[0] == 3);
    CHECK(front[1] == 0);
    CHECK(front[2] == 4);
}

TEST_CASE("imageError pools RMS over RGBA and keeps the max per channel", "[bench][bench]") {
    LayeredImage a(2, 1), b(2, 1);
    for (const char* c : {"R", "G", "B", "A"}) {
        a.addChannel(c, 0.5f);
        b.addChannel(c, 0.5f);
    }
    (*b.find("R"))[1] = 0.75f; // one of 8 values off by 0.25
    a.addChannel("metrics.ncells", 3.0f);
    b.addChannel("metrics.ncells", 3.0f);
    (*b.find("metrics.ncells"))[0] = 5.0f;
    const ImageError err = imageError(a, b);
    CHECK_THAT(err.rmsRgba, WithinAbs(0.25 / std::sqrt(8.0), 1e-9));
    CHECK_THAT(err.maxRgba, WithinAbs(0.25, 1e-9));
    CHECK_THAT(err.maxAbs.at("ncells"), WithinAbs(2.0, 1e-9));
    CHECK(err.maxAbs.at("G") == 0.0);
}

TEST_CASE("the SVG plot has labelled axes, a legend and the Pareto front", "[bench][bench]") {
    PlotSpec spec;
    spec.title = "t";
    spec.xLabel = "time (s)";
    spec.yLabel = "RMS error";
    spec.logX = spec.logY = true;
    PlotSeries s;
    s.name = "ray-regular";
    s.points = {{0.1, 1e-2, "h=1"}, {0.2, 1e-3, "h=0.5"}};
    spec.series.push_back(s);
    spec.front = s.points;
    const std::string svg = renderSvgPlot(spec);
    CHECK(svg.find("<svg") == 0);
    CHECK(svg.find("time (s)") != std::string::npos);
    CHECK(svg.find("RMS error") != std::string::npos);
    CHECK(svg.find("ray-regular") != std::string::npos);
    CHECK(svg.find("Pareto front") != std::string::npos);
    CHECK(svg.find("nan") == std::string::npos);
    CHECK(svg.rfind("</svg>") != std::string::npos);
}

TEST_CASE("observed orders of convergence match the documented ones", "[bench][bench][order]") {
    // The analytic scene of docs/benchmarks.md: Marschner–Lobb (fm = 1, smooth) on an 8-unit
    // box, one linear TF piece, oblique orthographic view. Small images keep it fast (and
    // ASan-friendly); the fit tolerance is the ±0.15 of the ray-caster issue.
    ConvergenceOptions opt;
    opt.width = opt.height = 24;
    opt.threads = 2;
    opt.cells = {8, 16, 32};
    const Scene scene = convergenceScene(16, opt.width, opt.height);
    const auto series = runConvergence(
        testRegistry(), scene,
        [&](int cells) { return convergenceScene(cells, opt.width, opt.height); }, opt);
    int checked = 0;
    for (const ConvergenceSeries& s : series) {
        INFO(s.algorithm << " refined in " << s.parameter << ": observed " << s.fit.slope << " (R² "
                         << s.fit.r2 << "), documented " << s.documentedOrder << " ("
                         << s.documentedIn << ")");
        std::string points;
        for (size_t i = 0; i < s.error.size(); ++i)
            points += " (h " + std::to_string(s.h[i]) + ", e " + std::to_string(s.error[i]) + ")";
        INFO("points:" << points);
        REQUIRE(s.fit.points == int(s.h.size()));
        if (!std::isfinite(s.documentedOrder))
            continue;
        CHECK_THAT(s.fit.slope, WithinAbs(s.documentedOrder, 0.15));
        CHECK(s.fit.r2 > 0.98);
        ++checked;
    }
    // Every step algorithm, and the face models under grid refinement.
    CHECK(checked >= 3);
}

TEST_CASE("dvrx bench writes CSV, JSON and plots, and bad input exits 2", "[bench][bench][cli]") {
    using namespace dvrx::test;
    const auto dir = scratchDir("bench");
    writeText(dir / "s.json", R"({
  "volume": {"generator": "marschner-lobb", "dims": [9, 9, 9], "params": {"fm": 1}},
  "transfer_function": {"points": [[0, 0.9, 0.2, 0.1, 0.05], [1, 0.1, 0.6, 1.0, 0.6]]},
  "camera": {"azimuth": 30, "elevation": 20},
  "image": {"width": 16, "height": 16},
  "threshold": 0.06
})");
    const auto out = dir / "out";
    const CommandResult r = runDvrx("bench " + (dir / "s.json").string() +
                                    " --algos ray-regular,ray-face-data --steps 0.5,0.25 "
                                    "--threads 1,2 --repeat 2 --quiet -o " +
                                    out.string());
    INFO(r.err);
    REQUIRE(r.exitCode == 0);
    for (const char* f : {"bench.csv", "bench.json", "error_vs_time.svg", "speedup.svg"})
        CHECK(std::filesystem::exists(out / f));
    const auto j = nlohmann::json::parse(readText(out / "bench.json"));
    // ray-regular: 2 steps × 2 thread counts; ray-face-data: 2 thread counts.
    REQUIRE(j["records"].size() == 6);
    for (const auto& rec : j["records"]) {
        CHECK(rec["seconds"]["runs"].size() == 2);
        CHECK(rec["error_vs_ray_exact"]["rms_rgba"].get<double>() >= 0);
        CHECK(rec["error_vs_ray_exact"]["max_abs"].contains("ncells"));
    }
    const std::string csv = readText(out / "bench.csv");
    CHECK(csv.rfind("source,algorithm,", 0) == 0);

    CHECK(runDvrx("bench " + (dir / "s.json").string() + " --algos nope -o " + out.string())
              .exitCode == 2);
    CHECK(
        runDvrx("bench " + (dir / "s.json").string() + " --repeat 0 -o " + out.string()).exitCode ==
        2);
    CHECK(runDvrx("bench " + (dir / "s.json").string() + " --threads 1.5 -o " + out.string())
              .exitCode == 2);
    CHECK(runDvrx("bench " + (dir / "s.json").string() + " -o " + (dir / "no" / "such").string())
              .exitCode == 2);
}
