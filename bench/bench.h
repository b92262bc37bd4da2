#pragma once
/// \file bench.h
/// Run time against error (docs/benchmarks.md): time one algorithm configuration (warm-up, then
/// N runs: median / min / max), measure its throughput, peak memory and set-up time, and its
/// error against a reference image (ray-exact on the same scene and size). Also the pieces the
/// convergence study needs: a least-squares fit on log–log axes and the Pareto front of
/// (time, error) points. Sees algorithms only through core/algorithm.h.

#include <functional>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "core/algorithm.h"
#include "io/scene.h"

namespace dvrx::bench {

inline constexpr double kNotMeasured = std::numeric_limits<double>::quiet_NaN();

/// Median / min / max of a set of wall times in seconds.
struct TimingStats {
    double median = 0, min = 0, max = 0;
    std::vector<double> runs; ///< every timed run, in order
};
TimingStats summarizeTimes(std::vector<double> seconds);

/// The error of an image against a reference of the same size.
struct ImageError {
    double rmsRgba = 0; ///< RMS over the 4 channels R, G, B, A of every pixel, pooled
    double maxRgba = 0; ///< largest |Δ| over R, G, B, A
    std::map<std::string, double>
        maxAbs; ///< per channel (R, G, B, A and each metric present in both)
};
/// Compares every channel the two images share; R, G, B, A must be in both.
ImageError imageError(const LayeredImage& reference, const LayeredImage& image);

/// Resident memory of this process (Linux /proc/self/status), in MiB. The peak (VmHWM) can be
/// reset (`/proc/self/clear_refs` ← 5) so that it covers one configuration's runs only; where
/// the reset is refused the peak is the process's peak so far (`resetPeak` returns false).
struct ResidentMemory {
    static bool resetPeak();
    static double peakMiB();    ///< VmHWM (NaN when unreadable)
    static double currentMiB(); ///< VmRSS (NaN when unreadable)
};

/// One configuration of `dvrx bench`.
struct BenchConfig {
    std::string algorithm;
    double step = 0; ///< regular sampling step in world units; 0: the algorithm's default / none
    int width = 0, height = 0;
    int threads = 1;
    std::string view; ///< free label of the view ("30,20")
};

/// What one configuration measured.
struct BenchRecord {
    BenchConfig config;
    std::string source = "dvrx"; ///< "dvrx", or the name of a peer renderer
    TimingStats time;
    double raysPerSecond = kNotMeasured;     ///< primary rays (pixels) per second of the median
    double segmentsPerSecond = kNotMeasured; ///< cell segments (stats "segments"/"fragments")
    double setupMs = kNotMeasured;           ///< Embree / brick set-up (stats "*_build_ms", ranges)
    double peakMiB = kNotMeasured;           ///< VmHWM over the configuration's runs
    double peakDeltaMiB = kNotMeasured;      ///< that peak minus VmRSS before the warm-up
    bool hasError = false;
    ImageError error;                    ///< against the reference (ray-exact)
    std::map<std::string, double> stats; ///< the last run's counters
    double stepUsed = kNotMeasured;      ///< stats "step" when the algorithm reports it
};

/// `dvrx render --repeat N`: `first` is a render already made (it began the warm-up: first-touch
/// page faults, TBB's worker threads). Renders go on until the process has rendered for 0.5 s
/// (at most 20 renders), because on a virtual machine a CPU that was idle runs the first ~0.5 s
/// of work up to 40 % slower (docs/benchmarks.md), while a peer timed in a long-lived process
/// runs warm; then `repeat` timed renders, each after the previous image is released (so that it
/// finds the freed memory, core/allocator.h, as a renderer in a loop would).
struct RepeatedRender {
    RenderResult result;           ///< the last timed render, with seconds = the median
    std::vector<double> timedRuns; ///< seconds of each timed render, in run order
};
RepeatedRender renderRepeated(const AlgorithmInfo& algo, const Volume& volume, const Camera& camera,
                              RenderOptions options, int repeat, RenderResult first);

/// As runBenchConfig for several option sets of one algorithm (e.g. thread counts): a warm-up of
/// each, then `repeat` rounds that time each configuration once, interleaved, so that a change
/// of machine speed falls on all alike. One record per option set, labelled by `labels`; the
/// peak memory is the group's.
std::vector<BenchRecord> runBenchGroup(const AlgorithmInfo& algo, const Scene& scene,
                                       const Camera& camera,
                                       const std::vector<RenderOptions>& options, int repeat,
                                       const LayeredImage* reference, const MetricSet& metricRun,
                                       const std::vector<BenchConfig>& labels);

/// Warm-up run, then `repeat` timed runs of `algo` on `scene` (its width/height and camera as
/// given). `reference` (may be null) gives the error of the last timed run's image.
/// `metricRun` (may be empty) is a metric set for one extra, untimed run whose metric channels
/// are compared with those of `reference`.
BenchRecord runBenchConfig(const AlgorithmInfo& algo, const Scene& scene, const Camera& camera,
                           const RenderOptions& options, int repeat, const LayeredImage* reference,
                           const MetricSet& metricRun, const BenchConfig& label);

/// Least-squares line through (log x, log y): the observed order is `slope`.
struct LineFit {
    double slope = kNotMeasured, intercept = kNotMeasured, r2 = kNotMeasured;
    int points = 0;
};
LineFit fitLogLog(const std::vector<double>& x, const std::vector<double>& y);

/// Indices of the points on the Pareto front of (time, error), both minimised: no other point
/// is at least as fast and at least as accurate and better in one. Sorted by time.
std::vector<size_t> paretoFront(const std::vector<double>& time, const std::vector<double>& error);

/// CSV (one row per record, header first) and JSON (an array of objects) of records.
std::string benchCsv(const std::vector<BenchRecord>& records);
nlohmann::json benchJson(const BenchRecord& record);

// --- Orders of convergence (docs/benchmarks.md) ---------------------------------------------

/// One algorithm refined in one parameter: the step (regular sampling) or the cell size
/// (the grid of an analytic generator resampled at finer dims over the same box).
struct ConvergenceSeries {
    std::string algorithm;
    std::string parameter;       ///< "step" or "cell"
    std::vector<double> h;       ///< step or cell size, world units
    std::vector<double> error;   ///< RMS of RGBA against ray-exact
    std::vector<double> seconds; ///< render time of each point
    LineFit fit;
    double documentedOrder = kNotMeasured; ///< NaN where the docs derive none
    std::string documentedIn;              ///< where the documented order is derived
};

struct ConvergenceOptions {
    int width = 32, height = 32;
    int threads = 0;
    const CancelToken* cancel = nullptr; ///< read by every render (Ctrl-C: Cancelled)
    std::vector<double> steps = {0.8, 0.4, 0.2, 0.1, 0.05}; ///< in units of the smallest spacing
    std::vector<int> cells = {8, 16, 32, 64};               ///< cells per axis (grid refinement)
    std::vector<std::string> stepAlgorithms = {"ray-regular", "ray-regular-color", "proj-texture"};
    std::vector<std::string> gridAlgorithms = {"ray-face-data", "ray-face-color", "proj-face-data",
                                               "proj-face-color", "proj-gouraud"};
};

/// The analytic scene of the convergence study: Marschner–Lobb with fm = 1 (smooth) on an
/// 8-unit box sampled with `cells` cells per axis, a one-piece linear TF, oblique view.
Scene convergenceScene(int cells, int width, int height);

/// The order docs/ derive for an algorithm refined in `parameter` (NaN: none), and where.
double documentedOrder(const std::string& algorithm, const std::string& parameter,
                       std::string* where = nullptr);

/// Step refinement on `scene`, and grid refinement when `gridScene(cells)` is given (it returns
/// the same analytic field on a grid with that many cells per axis over the same box). Steps
/// are `options.steps` times the smallest spacing. Algorithms that are not built are skipped.
std::vector<ConvergenceSeries>
runConvergence(const AlgorithmRegistry& registry, const Scene& scene,
               const std::function<Scene(int cells)>& gridScene, const ConvergenceOptions& options,
               const std::function<void(const std::string&)>& onProgress = {});

} // namespace dvrx::bench
