// `dvrx render SCENE --algo NAME -o OUT.exr`: one algorithm, one layered EXR (R,G,B,A and the
// requested metric channels, reproduction attributes), a PNG preview beside it and, with
// --metric-pngs, one colour-mapped PNG per metric.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <optional>

#include <nlohmann/json.hpp>

#include "apps/cli_common.h"
#include "apps/commands.h"
#include "apps/interrupt.h"
#include "bench/bench.h"
#include "core/error.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "io/colormap.h"
#include "io/core_json.h"
#include "io/exr.h"
#include "io/output_set.h"
#include "io/png_preview.h"
#include "io/reproduction.h"
#include "mpi/distributed.h"
#include "report/report.h"

namespace dvrx::app {
namespace {

struct RenderArgs {
    CommonOptions common;
    std::string algo = "ray-exact";
    std::string output;
    std::string reportDir;
    int repeat = 0; ///< --repeat N: a warm-up render, then N timed ones (0: one render)
    bool noPng = false;
    bool metricPngs = false;
    std::string colormap = "rainbow";
    std::vector<double> background = {0.0, 0.0, 0.0};
};

/// Everything checked before the scene is loaded.
void checkArgs(const RenderArgs& args) {
    requireAlgorithm(args.algo, "--algo");
    checkOutputPath(args.output, "-o", ".exr");
    parseColorMap(args.colormap);
    backgroundOption(args.background);
    if (args.repeat < 0 || args.repeat > 1000)
        throw InputError("", "--repeat", std::to_string(args.repeat), "expected 0 ... 1000");
    if (!args.reportDir.empty())
        checkOutputFolder(args.reportDir, "--report");
}

/// The EXR, its PNG preview and (--metric-pngs) one colour-mapped PNG per metric.
void writeRenderFiles(const RenderArgs& args, const LayeredImage& img, const MetricSet& metrics,
                      OutputSet& outputs, std::vector<std::string>& written) {
    const std::filesystem::path out = args.output;
    writeExr(img, outputs.file(out));
    written.push_back(out.string());
    const auto stem = out.parent_path() / out.stem();
    if (!args.noPng) {
        const auto png = stem.string() + ".png";
        writeImagePng(img, outputs.file(png),
                      {args.background[0], args.background[1], args.background[2]});
        written.push_back(png);
    }
    if (args.metricPngs) {
        // One colour-mapped PNG per metric, all of one width (the widest colour-bar panel).
        std::vector<std::pair<std::string, MetricPngOptions>> pngs;
        for (Metric m : metrics.list()) {
            MetricPngOptions mo;
            mo.map = (m == Metric::Reached) ? ColorMapKind::Grey : parseColorMap(args.colormap);
            mo.title = std::string(metricName(m));
            pngs.emplace_back(metricChannel(m), mo);
        }
        alignMetricPngWidths(img, pngs);
        for (const auto& [channel, mo] : pngs) {
            const auto png = stem.string() + "." + mo.title + ".png";
            writeMetricPng(img, channel, outputs.file(png), mo);
            written.push_back(png);
        }
    }
}

/// The report of one render into `dir`: the image, every metric map, the run and its attributes.
void writeRenderReport(const std::filesystem::path& dir, const Scene& scene,
                       const AlgorithmInfo& algo, const RenderResult& result,
                       const nlohmann::json& j) {
    const LayeredImage& img = result.image;
    report::ReportInput in;
    in.layers = &img;
    in.summary.facts = {{"algorithm", algo.name},
                        {"render seconds", std::to_string(result.seconds)},
                        {"threads", img.attributes().at("dvrx:threads")},
                        {"volume values", j.at("value_range").dump()}};
    const nlohmann::json stats = statsJson(result.stats); // items() refers into it
    for (const auto& [name, value] : stats.items())
        in.summary.facts.emplace_back(name, value.dump());
    in.summary.json = j;
    in.title = algo.name + " on " + scene.name;
    in.command = img.attributes().at("dvrx:command");
    in.scene = scene.json;
    report::writeReport(dir, in);
}

int runRender(const RenderArgs& args, const GlobalOptions& g) {
    const auto& c = args.common;
    // Validate everything before any work.
    SceneOverrides overrides = makeOverrides(c);
    checkArgs(args);
    const AlgorithmInfo& algo = requireAlgorithm(args.algo, "--algo");
    // Under mpirun every rank loads the scene and renders its region (docs/distributed.md); an
    // error on one rank stops all of them with its message (mpi::agree).
    const bool distributed = mpi::distributed();
    if (distributed && args.repeat > 0)
        throw InputError("", "--repeat", std::to_string(args.repeat),
                         "not under mpirun (time distributed renders with `time mpirun ...`)");
    // Each rank reads only its region's vertices (docs/distributed.md, "Reading only the region").
    const VolumeRegion region = distributed ? mpi::regionRead() : VolumeRegion{};
    if (distributed)
        overrides.region = &region;
    const auto t0 = std::chrono::steady_clock::now();
    std::optional<Scene> loaded;
    mpi::agree([&] { loaded.emplace(loadSceneNoticed(c, overrides)); });
    const Scene& scene = *loaded;
    const double loadSeconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const Camera camera = scene.makeCamera();
    RenderOptions ro = makeRenderOptions(c, scene);
    if (distributed)
        mpi::checkDistributable(ro);

    Progress progress(algo.name, int64_t(scene.width) * scene.height,
                      progressWanted(c) && mpi::rank() == 0);
    ro.progress = &progress;
    RenderResult result = distributed ? mpi::renderDistributed(algo, scene.volume(), camera, ro,
                                                               mpi::compositingFromEnv())
                                      : algo.render(scene.volume(), camera, ro);
    progress.done();
    const std::vector<mpi::RankMemory> memory =
        distributed ? mpi::gatherMemory(int64_t(scene.grid.values().size() * sizeof(float)))
                    : std::vector<mpi::RankMemory>{};
    if (mpi::rank() != 0)
        return 0; // rank 0 writes the outputs
    std::vector<double> timed;
    if (args.repeat > 0) { // benchmarks: warm up, then N timed renders, their median
        bench::RepeatedRender rr =
            bench::renderRepeated(algo, scene.volume(), camera, ro, args.repeat, std::move(result));
        result = std::move(rr.result);
        timed = std::move(rr.timedRuns);
    }

    LayeredImage& img = result.image;
    addSceneAttributes(img, scene, camera);
    addRunAttributes(img, "", algo.name, ro, result);
    addCommandAttribute(img, g.argc, g.argv);
    img.attributes()["dvrx:timeLoadSeconds"] = nlohmann::json(loadSeconds).dump();

    // Every output under a temporary name, renamed together at the end: an error or a Ctrl-C
    // leaves no partial output and the previous outputs as they were (io/output_set.h).
    OutputSet outputs(&interruptToken());
    std::vector<std::string> written;
    writeRenderFiles(args, img, ro.metrics, outputs, written);
    const auto [valueMin, valueMax] = scene.grid.valueRange();
    nlohmann::json j = {{"algorithm", algo.name},
                        {"scene", scene.path.string()},
                        {"width", img.width()},
                        {"height", img.height()},
                        {"value_range", {valueMin, valueMax}},
                        {"seconds", result.seconds},
                        {"load_seconds", loadSeconds},
                        {"timed_runs", timed},
                        {"threads", resolveThreads(ro.threads)},
                        {"stats", statsJson(result.stats)},
                        {"channels", img.channelNames()},
                        {"outputs", written}};
    if (distributed)
        j["ranks"] = ranksJson(memory);
    if (!args.reportDir.empty()) {
        writeRenderReport(outputs.folder(args.reportDir), scene, algo, result, j);
        written.push_back((std::filesystem::path(args.reportDir) / "index.html").string());
        j["outputs"] = written;
    }
    outputs.commit();

    if (c.json) {
        std::cout << j.dump(2) << "\n";
    } else if (!c.quiet) {
        std::printf("%s on %s: %dx%d in %.3f s (%d threads); volume values %.6g ... %.6g\n",
                    algo.name.c_str(), scene.name.c_str(), img.width(), img.height(),
                    result.seconds, resolveThreads(ro.threads), double(valueMin), double(valueMax));
        if (c.stats)
            for (const auto& [k, v] : result.stats)
                std::printf("  %-28s %.6g\n", k.c_str(), v);
        std::printf("Wrote:\n");
        for (const auto& w : written)
            std::printf("  %s\n", w.c_str());
    }
    return 0;
}

} // namespace

Command addRenderCommand(CLI::App& app, const GlobalOptions& g) {
    auto* cmd =
        app.add_subcommand("render", "Render a scene with one algorithm into a layered EXR");
    auto args = std::make_shared<RenderArgs>();
    addCommonOptions(*cmd, args->common);
    cmd->add_option("--algo", args->algo, "Algorithm (see `dvrx list`)");
    cmd->add_option("-o,--output", args->output, "Output EXR file")->required();
    cmd->add_option("--report", args->reportDir,
                    "Folder for an HTML report of the render (image, metric maps, run)");
    cmd->add_option("--repeat", args->repeat,
                    "Warm up (render for at least 0.5 s), then render N timed times in this "
                    "process; the JSON's `seconds` is their median, `timed_runs` lists them "
                    "(benchmarks; default 0: one render)");
    cmd->add_flag("--no-png", args->noPng, "Do not write the PNG preview beside the EXR");
    cmd->add_flag("--metric-pngs", args->metricPngs,
                  "Also write one colour-mapped PNG per metric (OUT.<metric>.png)");
    cmd->add_option("--colormap", args->colormap, "rainbow, grey, viridis or diverging");
    cmd->add_option("--background", args->background, "Preview background R,G,B in [0,1]")
        ->delimiter(',')
        ->expected(3);
    return [args, &g]() { return runRender(*args, g); };
}

} // namespace dvrx::app
