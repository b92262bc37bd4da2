#pragma once
/// \file suite.h
/// The benchmark suite of `dvrx bench` as a library call: for each image size, ray-exact as the
/// reference, then every algorithm × step configuration with its thread counts timed
/// interleaved (runBenchGroup), and the peers' runs (bench/peers) measured against the same
/// reference; and the tables and plots made from the records.

#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench/bench.h"
#include "core/algorithm.h"
#include "core/progress.h"
#include "io/scene.h"

namespace dvrx::bench {

struct SuiteRequest {
    std::vector<const AlgorithmInfo*> algorithms; ///< built, from the registry
    std::vector<double> steps; ///< world units, for the algorithms that take a step ("" → default)
    std::vector<std::pair<int, int>> sizes; ///< image sizes (w, h)
    std::vector<int> threads;               ///< thread counts, timed interleaved
    int repeat = 5;                         ///< timed runs per configuration
    MetricSet timedMetrics = MetricSet::none();
    MetricSet errorMetrics = MetricSet::none();     ///< compared against ray-exact
    std::string view;                               ///< label of the view
    nlohmann::json peers = nlohmann::json::array(); ///< bench/peers runs
    std::filesystem::path peersDir;                 ///< where relative peer image paths start
    const CancelToken* cancel = nullptr;            ///< read by every render (Ctrl-C: Cancelled)
};

/// A number in the tables and plots: printf format `f`, "-" when not finite.
std::string fmtNum(double v, const char* f = "%.4g");

/// The number of Progress steps runSuite reports: one per size (the reference) and one per
/// configuration and thread count.
int64_t suiteSteps(const SuiteRequest& request);

/// Run the suite on `base` (resized per request size). Records in run order: per size, the
/// dvrx configurations, then the peers of that size.
std::vector<BenchRecord> runSuite(const AlgorithmInfo& exact, const Scene& base,
                                  const SuiteRequest& request, Progress* progress);

/// A peer's image: raw float32 RGBA, premultiplied, row 0 at the top (bench/peers/README.md).
LayeredImage readPeerImage(const std::filesystem::path& file, int w, int h);

/// The records as a Markdown table (bench/RESULTS.md collects these), with speed-ups when
/// several thread counts ran.
std::string markdownTable(const std::vector<BenchRecord>& recs, const std::string& heading);
/// Error against time, one series per algorithm (the Pareto front marked), as SVG.
std::string errorTimePlot(const std::vector<BenchRecord>& recs, const std::string& title);
/// Speed-up against thread count per algorithm, as SVG.
std::string speedupPlot(const std::vector<BenchRecord>& recs, const std::string& title);

/// Grid refinement of a generator scene for the convergence series: the same generator on
/// `cells` cells along the longest axis (the aspect of the cell counts kept); empty for scenes
/// read from files and for corners3.
std::function<Scene(int cells)> generatorRefinement(const Scene& scene);

/// The convergence series as CSV (algorithm, parameter, h, rms_rgba, seconds).
std::string convergenceCsv(const std::vector<ConvergenceSeries>& series);
/// ... as JSON, one object per series with the observed and documented order; `*ok` is false
/// when an observed order is off the documented one by more than `tolerance`.
nlohmann::json convergenceJson(const std::vector<ConvergenceSeries>& series, double tolerance,
                               bool* ok);
/// ... as a log-log SVG plot.
std::string convergencePlot(const std::vector<ConvergenceSeries>& series, const std::string& title);
/// ... as a Markdown table.
std::string convergenceMarkdown(const std::vector<ConvergenceSeries>& series);

} // namespace dvrx::bench
