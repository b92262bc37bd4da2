// `dvrx bench SCENE --algos LIST [--steps LIST] [--sizes LIST] [--threads LIST] [--repeat N]
// -o DIR`: run time against error (docs/benchmarks.md). Per configuration one warm-up and N
// timed runs; the error is measured against ray-exact on the same scene and size. Writes
// DIR/bench.csv, DIR/bench.json, DIR/error_vs_time*.svg and DIR/speedup.svg, prints a table.
// `dvrx bench --convergence [SCENE] -o DIR`: observed orders of convergence beside the
// documented ones (DIR/convergence.{csv,json,svg}).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <regex>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "apps/cli_common.h"
#include "apps/commands.h"
#include "apps/interrupt.h"
#include "bench/bench.h"
#include "bench/suite.h"
#include "core/error.h"
#include "core/layered_image.h"
#include "core/progress.h"
#include "io/exr.h"
#include "io/reproduction.h"

namespace dvrx::app {
namespace {

namespace fs = std::filesystem;
using bench::BenchConfig;
using bench::BenchRecord;

struct BenchArgs {
    std::string scenePath;
    std::string algos = "all";
    std::string steps; ///< world units, comma list; "" → the algorithm's default
    std::string sizes; ///< "512,256x128"; "" → the scene's
    std::string threads = "2";
    int repeat = 5;
    std::string output;
    std::string view, projection, metrics = "none", errorMetrics = "ncells,vdist,pdepth";
    std::optional<double> threshold;
    std::string stop;  ///< --stop KIND:T
    std::string peers; ///< JSON file from bench/peers (images + timings)
    std::string title;
    bool convergence = false;
    bool check = false; ///< --convergence: exit 1 when an order is off by > tolerance
    double tolerance = 0.15;
    std::string convSize = "48x48";
    bool json = false, quiet = false;
    int64_t maxVoxels = int64_t(1) << 30;
};

std::vector<std::string> splitList(const std::string& s, char sep = ',') {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string part;
    while (std::getline(ss, part, sep)) {
        part.erase(0, part.find_first_not_of(" \t"));
        part.erase(part.find_last_not_of(" \t") + 1);
        if (!part.empty())
            out.push_back(part);
    }
    return out;
}

double parsePositive(const std::string& s, const std::string& option) {
    try {
        size_t used = 0;
        const double v = std::stod(s, &used);
        if (used == s.size() && std::isfinite(v) && v > 0)
            return v;
    } catch (const std::exception&) {
    }
    throw InputError("", option, s, "expected a finite number > 0");
}

std::pair<int, int> parseSize(const std::string& s, const std::string& option) {
    static const std::regex square(R"(^(\d{1,6})$)"), rect(R"(^(\d{1,6})[xX](\d{1,6})$)");
    std::smatch m;
    int w = 0, h = 0;
    if (std::regex_match(s, m, square))
        w = h = std::stoi(m[1]);
    else if (std::regex_match(s, m, rect)) {
        w = std::stoi(m[1]);
        h = std::stoi(m[2]);
    }
    if (w < 1 || h < 1)
        throw InputError("", option, s, "expected sizes like 512 or 512x256");
    return {w, h};
}

using bench::fmtNum;

/// Under a temporary name, renamed when complete (io/exr.h): no partial file on a Ctrl-C.
void writeFile(const fs::path& p, const std::string& text) {
    writeFileAtomically(p, [&](const fs::path& tmp) {
        std::ofstream f(tmp, std::ios::binary);
        f << text;
        f.close();
        if (!f)
            throw InputError(p.string(), "-o", p.string(), "cannot write this file");
    });
}

/// The output folder: created when missing (its parent must exist), must be writable.
fs::path prepareOutputDir(const std::string& dir) {
    if (dir.empty())
        throw InputError("", "-o", "", "an output folder is required");
    const fs::path p(dir);
    std::error_code ec;
    if (fs::exists(p, ec) && !fs::is_directory(p, ec))
        throw InputError("", "-o", dir, "exists and is not a folder");
    const fs::path parent = p.parent_path().empty() ? fs::path(".") : p.parent_path();
    if (!fs::is_directory(parent, ec))
        throw InputError("", "-o", dir, "the folder " + parent.string() + " does not exist");
    fs::create_directories(p, ec);
    if (ec)
        throw InputError("", "-o", dir, "cannot create the folder: " + ec.message());
    return p;
}

/// The peers file of bench/peers: a JSON array of runs (validated before the long runs).
nlohmann::json readPeers(const std::string& path) {
    nlohmann::json peers = nlohmann::json::array();
    if (path.empty())
        return peers;
    std::ifstream f(path);
    if (!f)
        throw InputError(path, "--peers", path, "cannot open the peers file");
    try {
        peers = nlohmann::json::parse(f);
    } catch (const std::exception& e) {
        throw InputError(path, "--peers", "", std::string("malformed JSON: ") + e.what());
    }
    if (!peers.is_array())
        throw InputError(path, "--peers", "", "expected a JSON array of peer runs");
    return peers;
}

/// The table printed on stdout.
void printTable(const std::vector<BenchRecord>& recs) {
    std::printf("%-18s %-9s %3s %6s %9s %9s %9s %9s %9s %8s %8s %9s %9s\n", "algorithm", "size",
                "thr", "step", "median_s", "min_s", "max_s", "Mrays/s", "Mseg/s", "setup_ms",
                "peak_MiB", "rms_rgba", "max_rgba");
    for (const BenchRecord& r : recs) {
        const std::string size =
            std::to_string(r.config.width) + "x" + std::to_string(r.config.height);
        const double step =
            std::isfinite(r.stepUsed) ? r.stepUsed : (r.config.step > 0 ? r.config.step : NAN);
        std::printf("%-18s %-9s %3d %6s %9s %9s %9s %9s %9s %8s %8s %9s %9s\n",
                    (r.source == "dvrx" ? r.config.algorithm : r.source).c_str(), size.c_str(),
                    r.config.threads, fmtNum(step, "%.3g").c_str(), fmtNum(r.time.median).c_str(),
                    fmtNum(r.time.min).c_str(), fmtNum(r.time.max).c_str(),
                    fmtNum(r.raysPerSecond / 1e6).c_str(),
                    fmtNum(r.segmentsPerSecond / 1e6).c_str(), fmtNum(r.setupMs, "%.3g").c_str(),
                    fmtNum(r.peakMiB, "%.0f").c_str(),
                    r.hasError ? fmtNum(r.error.rmsRgba, "%.3e").c_str() : "-",
                    r.hasError ? fmtNum(r.error.maxRgba, "%.3e").c_str() : "-");
    }
}

int runConvergenceMode(const BenchArgs& args, const fs::path& dir) {
    bench::ConvergenceOptions opt;
    const auto [w, h] = parseSize(args.convSize, "--conv-size");
    opt.width = w;
    opt.height = h;
    const auto threadList = splitList(args.threads);
    opt.threads = threadList.empty() ? 0 : std::stoi(threadList.back());
    opt.cancel = &interruptToken(); // Ctrl-C stops the renders (apps/interrupt.h)
    Scene scene;
    std::function<Scene(int)> grid;
    if (args.scenePath.empty()) {
        scene = bench::convergenceScene(16, w, h);
        grid = [w = w, h = h](int cells) { return bench::convergenceScene(cells, w, h); };
    } else {
        SceneOverrides ov;
        ov.limits.maxVoxels = args.maxVoxels;
        scene = loadScene(args.scenePath, ov);
        grid = bench::generatorRefinement(scene);
    }
    Progress progress("convergence", int64_t(opt.stepAlgorithms.size() + opt.cells.size()),
                      !args.json && !args.quiet);
    const auto series = bench::runConvergence(registry(), scene, grid, opt,
                                              [&](const std::string&) { progress.add(1); });
    progress.done();

    // CSV, JSON, table, plot.
    bool ok = true;
    const nlohmann::json j = bench::convergenceJson(series, args.tolerance, &ok);
    writeFile(dir / "convergence.csv", bench::convergenceCsv(series));
    writeFile(dir / "convergence.json", j.dump(2) + "\n");
    writeFile(dir / "convergence.svg",
              bench::convergencePlot(
                  series, "Convergence to ray-exact (" +
                              (scene.name.empty() ? std::string("analytic") : scene.name) + ")"));
    writeFile(dir / "convergence.md", bench::convergenceMarkdown(series));

    if (args.json) {
        std::cout << j.dump(2) << "\n";
    } else if (!args.quiet) {
        std::printf("Orders of convergence against ray-exact (RMS of RGBA, %dx%d, least squares "
                    "on log-log):\n",
                    w, h);
        std::printf("%-18s %-5s %-10s %-9s %-8s %-7s %s\n", "algorithm", "refine", "h range",
                    "observed", "R^2", "docs", "where");
        for (const auto& s : series)
            std::printf("%-18s %-5s %-10s %-9s %-8s %-7s %s\n", s.algorithm.c_str(),
                        s.parameter.c_str(),
                        (fmtNum(s.h.front(), "%.2g") + "-" + fmtNum(s.h.back(), "%.2g")).c_str(),
                        fmtNum(s.fit.slope, "%.3f").c_str(), fmtNum(s.fit.r2, "%.4f").c_str(),
                        fmtNum(s.documentedOrder, "%.0f").c_str(), s.documentedIn.c_str());
        std::printf("Wrote %s/convergence.{csv,json,svg,md}\n", dir.string().c_str());
    }
    return (args.check && !ok) ? 1 : 0;
}

/// The thread counts of --threads.
std::vector<int> parseThreadList(const std::string& text) {
    std::vector<int> threadList;
    for (const std::string& t : splitList(text)) {
        const double v = parsePositive(t, "--threads");
        if (v != std::floor(v) || v > 1024)
            throw InputError("", "--threads", t, "expected whole thread counts >= 1");
        threadList.push_back(int(v));
    }
    if (threadList.empty())
        throw InputError("", "--threads", text, "expected a list like 1,2");
    return threadList;
}

/// The algorithms of --algos ("all": every built one).
std::vector<const AlgorithmInfo*> parseAlgorithms(const std::string& text) {
    std::vector<const AlgorithmInfo*> algos;
    if (text == "all") {
        for (const AlgorithmInfo& a : registry().all())
            if (a.built())
                algos.push_back(&a);
    } else {
        for (const std::string& n : splitList(text))
            algos.push_back(&requireAlgorithm(n, "--algos"));
    }
    if (algos.empty())
        throw InputError("", "--algos", text, "no algorithm to run");
    return algos;
}

/// The scene with the view, projection, threshold and size limits of the command line.
Scene loadBenchScene(const BenchArgs& args) {
    CommonOptions common;
    common.scenePath = args.scenePath;
    common.view = args.view;
    common.projection = args.projection;
    common.threshold = args.threshold;
    common.stop = args.stop;
    common.metrics = args.metrics;
    common.maxVoxels = args.maxVoxels;
    return loadScene(args.scenePath, makeOverrides(common));
}

/// bench.csv, bench.json, bench.md and the plots; returns the JSON and the plot files.
std::pair<nlohmann::json, std::vector<std::string>>
writeBenchOutputs(const BenchArgs& args, const fs::path& dir, const Scene& base,
                  const bench::SuiteRequest& suite, const std::vector<BenchRecord>& records) {
    writeFile(dir / "bench.csv", bench::benchCsv(records));
    nlohmann::json j = {
        {"scene", base.path.string()},
        {"scene_name", base.name},
        {"view", suite.view},
        {"repeat", suite.repeat},
        {"timed_metrics", suite.timedMetrics.toString()},
        {"error_metrics", suite.errorMetrics.toString()},
        {"peak_memory",
         "VmHWM over one configuration group's (its thread counts') warm-ups and timed runs "
         "(reset through /proc/self/clear_refs), MiB"},
        {"dvrx_version", dvrxVersion()},
        {"records", nlohmann::json::array()}};
    for (const BenchRecord& r : records)
        j["records"].push_back(bench::benchJson(r));
    writeFile(dir / "bench.json", j.dump(2) + "\n");
    std::vector<std::string> plots;
    const std::string title = args.title.empty() ? base.name : args.title;
    writeFile(dir / "bench.md",
              bench::markdownTable(records, title + ", view " + suite.view +
                                                ", warm-up + median of " +
                                                std::to_string(suite.repeat) + " runs"));
    const int th = *std::max_element(suite.threads.begin(), suite.threads.end());
    for (const auto& [w, h] : suite.sizes) {
        std::vector<BenchRecord> atSize;
        for (const BenchRecord& r : records)
            if (r.config.width == w && r.config.height == h &&
                (r.source != "dvrx" || r.config.threads == th))
                atSize.push_back(r);
        const std::string name = suite.sizes.size() == 1 ? "error_vs_time.svg"
                                                         : "error_vs_time_" + std::to_string(w) +
                                                               "x" + std::to_string(h) + ".svg";
        writeFile(dir / name,
                  bench::errorTimePlot(atSize, title + ": error against time, " +
                                                   std::to_string(w) + "x" + std::to_string(h) +
                                                   ", " + std::to_string(th) + " threads"));
        plots.push_back((dir / name).string());
    }
    if (suite.threads.size() > 1) {
        writeFile(dir / "speedup.svg",
                  bench::speedupPlot(records, title + ": speed-up against threads"));
        plots.push_back((dir / "speedup.svg").string());
    }
    return {j, plots};
}

int runBench(const BenchArgs& args, const GlobalOptions&) {
    // Validate everything before any work.
    const fs::path dir = prepareOutputDir(args.output);
    if (args.repeat < 1 || args.repeat > 1000)
        throw InputError("", "--repeat", std::to_string(args.repeat), "expected 1 to 1000");
    bench::SuiteRequest suite;
    suite.cancel = &interruptToken(); // Ctrl-C stops the renders (apps/interrupt.h)
    suite.threads = parseThreadList(args.threads);
    if (args.convergence)
        return runConvergenceMode(args, dir);
    if (args.scenePath.empty())
        throw InputError("", "scene", "", "a scene file is required (except with --convergence)");
    suite.algorithms = parseAlgorithms(args.algos);
    for (const std::string& s : splitList(args.steps))
        suite.steps.push_back(parsePositive(s, "--steps"));
    suite.timedMetrics = MetricSet::parse(args.metrics);
    suite.errorMetrics = MetricSet::parse(args.errorMetrics);
    const Scene base = loadBenchScene(args);
    for (const std::string& s : splitList(args.sizes))
        suite.sizes.push_back(parseSize(s, "--sizes"));
    if (suite.sizes.empty())
        suite.sizes.push_back({base.width, base.height});
    suite.view = args.view;
    if (suite.view.empty())
        if (const auto* o = std::get_if<OrbitView>(&base.camera.view))
            suite.view = fmtNum(o->azimuth, "%g") + "," + fmtNum(o->elevation, "%g");
    // Peers: images and timings measured by bench/peers (validated before the long runs).
    suite.peers = readPeers(args.peers);
    suite.peersDir = fs::path(args.peers).parent_path();
    suite.repeat = args.repeat;

    Progress progress("bench " + base.name, bench::suiteSteps(suite), !args.json && !args.quiet);
    const std::vector<BenchRecord> records =
        bench::runSuite(requireAlgorithm("ray-exact", "--algos"), base, suite, &progress);
    progress.done();

    const auto [j, plots] = writeBenchOutputs(args, dir, base, suite, records);
    if (args.json) {
        std::cout << j.dump(2) << "\n";
    } else if (!args.quiet) {
        std::printf("dvrx bench %s: view %s, warm-up + %d runs per configuration, timed with "
                    "--metrics %s\n",
                    base.name.c_str(), suite.view.c_str(), args.repeat,
                    suite.timedMetrics.toString().c_str());
        printTable(records);
        std::printf("Wrote %s/bench.csv, %s/bench.json", dir.string().c_str(),
                    dir.string().c_str());
        for (const auto& p : plots)
            std::printf(", %s", p.c_str());
        std::printf("\n");
    }
    return 0;
}

} // namespace

Command addBenchCommand(CLI::App& app, const GlobalOptions& g) {
    auto* cmd = app.add_subcommand(
        "bench", "Run time against error: time algorithms, measure their error against ray-exact");
    auto a = std::make_shared<BenchArgs>();
    cmd->add_option("scene", a->scenePath, "Scene file (optional with --convergence)");
    cmd->add_option("--algos", a->algos,
                    "Algorithms, comma list, or all (default: every built one)");
    cmd->add_option(
        "--steps", a->steps,
        "Regular sampling steps in world units, comma list (ray-regular*, proj-texture)");
    cmd->add_option("--sizes", a->sizes,
                    "Image sizes, comma list: 512 or 512x256 (default: the scene's)");
    cmd->add_option("--threads", a->threads, "Thread counts, comma list (default 2)");
    cmd->add_option("--repeat", a->repeat,
                    "Timed runs per configuration after one warm-up (default 5)");
    cmd->add_option("-o,--output", a->output, "Output folder (bench.csv, bench.json, *.svg)")
        ->required();
    cmd->add_option("--view", a->view, "Orbit view AZ,EL[,ROLL] in degrees (overrides the scene)");
    cmd->add_option("--projection", a->projection, "orthographic or perspective");
    cmd->add_option("--threshold", a->threshold, "Stopping condition A >= T for the metrics");
    cmd->add_option("--stop", a->stop,
                    "Stopping condition KIND:T for the metrics (opacity:T or intensity:T)");
    cmd->add_option("--metrics", a->metrics,
                    "Metric layers computed in the timed runs (default none)");
    cmd->add_option("--error-metrics", a->errorMetrics,
                    "Metrics compared with ray-exact in one extra untimed run (default "
                    "ncells,vdist,pdepth; none to skip)");
    cmd->add_option("--peers", a->peers,
                    "JSON of peer renderer runs from bench/peers (images, times)");
    cmd->add_option("--title", a->title, "Title of the plots (default: the scene name)");
    cmd->add_option("--max-voxels", a->maxVoxels, "Largest volume a run may allocate (samples)");
    cmd->add_flag(
        "--convergence", a->convergence,
        "Orders of convergence: refine step and grid, fit log-log, compare with the docs");
    cmd->add_flag("--check", a->check,
                  "With --convergence: exit 1 when a documented order is missed");
    cmd->add_option("--tolerance", a->tolerance,
                    "With --check: allowed |observed - documented| (0.15)");
    cmd->add_option("--conv-size", a->convSize, "With --convergence: image size (default 48x48)");
    cmd->add_flag("--json", a->json, "Print the results as JSON on stdout");
    cmd->add_flag("--quiet", a->quiet, "No progress or table");
    return [a, &g]() { return runBench(*a, g); };
}

} // namespace dvrx::app
