// `dvrx compare SCENE --a X --b Y -o out.exr`: two algorithms on one scene → one layered EXR
// with the SPEC §7 names (a.*, b.*, diff.* for colour and every metric, sim.*, agree.* for
// reciprocal pairs, a.err/b.err with --reference), the summary table (and --json), idiff-style
// tolerances and exit codes (0 pass, 1 over tolerance, 2 bad input). --contribution writes each
// algorithm's contribution-factor volume (NRRD) and, with --iso, its isosurface (glTF);
// --report writes the HTML report and the sculpted surfaces. --image-metrics ssim,flip adds SSIM
// and FLIP of a against b on the renders composited over --background (crossval/image_metrics.h).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <optional>

#include <nlohmann/json.hpp>

#include "apps/cli_common.h"
#include "apps/commands.h"
#include "apps/interrupt.h"
#include "core/error.h"
#include "core/progress.h"
#include "crossval/comparison.h"
#include "crossval/contribution.h"
#include "io/exr.h"
#include "io/output_set.h"
#include "io/png_preview.h"
#include "io/reproduction.h"
#include "mpi/distributed.h"
#include "report/mesh_glb.h"
#include "report/probe_plot.h"
#include "report/report.h"

namespace dvrx::app {
namespace {

struct CompareArgs {
    CommonOptions common;
    std::string a, b; ///< default: the scene's compare pair
    std::string output;
    bool reference = false;
    std::string contributionDir;
    std::optional<double> iso;
    std::string reportDir;
    std::string pixel; ///< report: pixel probe at x,y (default: the pixel of the largest |ΔA|)
    std::string cell;  ///< report: data probe of cell i,j,k
    bool noSim = false;
    bool noAgree = false;
    crossval::Tolerances tol;
    int64_t maxSegments = int64_t(1) << 24;
    std::string imageMetrics = "none"; ///< --image-metrics: "none" or a list of ssim, flip
    std::vector<double> background = {0.0, 0.0, 0.0};
};

/// The names of --image-metrics ("none" → none), each once; bad input names the option.
std::vector<std::string> parseImageMetrics(const std::string& text) {
    std::vector<std::string> names;
    if (text == "none")
        return names;
    size_t start = 0;
    while (true) {
        const size_t comma = text.find(',', start);
        const std::string name = text.substr(start, comma - start);
        if (name != "ssim" && name != "flip")
            throw InputError("", "--image-metrics", name.empty() ? "\"" + text + "\"" : name,
                             "unknown image metric (expected ssim, flip, a list of both, or none)");
        if (std::find(names.begin(), names.end(), name) == names.end())
            names.push_back(name);
        if (comma == std::string::npos)
            return names;
        start = comma + 1;
    }
}

std::string fmt(double v) {
    return crossval::formatShort(v);
}

/// Everything checked before the scene is loaded: output paths, folders, option combinations.
void checkArgs(const CompareArgs& args) {
    if (!args.output.empty())
        checkOutputPath(args.output, "-o", ".exr");
    if (args.iso && args.contributionDir.empty())
        throw InputError("", "--iso", std::to_string(*args.iso), "needs --contribution DIR");
    if (args.iso && !std::isfinite(*args.iso))
        throw InputError("", "--iso", std::to_string(*args.iso), "must be a finite number");
    for (const auto& [name, dir] :
         {std::pair{"--contribution", args.contributionDir}, std::pair{"--report", args.reportDir}})
        if (!dir.empty())
            checkOutputFolder(dir, name);
    for (const auto& [name, value] :
         {std::pair{"--pixel", args.pixel}, std::pair{"--cell", args.cell}})
        if (!value.empty() && args.reportDir.empty())
            throw InputError("", name, value, "the probes go into the report: needs --report DIR");
    if (!(args.tol.fail >= 0) || !(args.tol.failPercent >= 0) || !(args.tol.hardFail >= 0) ||
        !(args.tol.failRelative >= 0))
        throw InputError("", "--fail", std::to_string(args.tol.fail), "tolerances must be >= 0");
    parseImageMetrics(args.imageMetrics);
    backgroundOption(args.background);
}

/// The library request from the parsed arguments and the loaded scene.
crossval::CompareRequest makeRequest(const CompareArgs& args, const Scene& scene) {
    crossval::CompareRequest req = crossval::defaultCompareRequest(scene);
    if (!args.a.empty())
        req.a = args.a;
    if (!args.b.empty())
        req.b = args.b;
    requireAlgorithm(req.a, "--a");
    requireAlgorithm(req.b, "--b");
    req.options = makeRenderOptions(args.common, scene);
    req.similarity = !args.noSim;
    req.reference = args.reference;
    req.contributionVolume = !args.contributionDir.empty();
    req.contributionColor = req.contributionVolume; // w_R, w_G, w_B beside w
    req.maxSegments = args.maxSegments;
    req.agreementIfReciprocal = !args.noAgree;
    req.tolerances = args.tol;
    // The probes go into the report: a pixel (default: the largest |ΔA|) and, when asked, a cell.
    req.probePixel = !args.reportDir.empty();
    if (!args.pixel.empty()) {
        const auto xy = parseInts(args.pixel, 2, "--pixel", "x,y");
        req.probeXY = std::array<int, 2>{int(xy[0]), int(xy[1])};
        if (xy[0] != (*req.probeXY)[0] || xy[1] != (*req.probeXY)[1])
            throw InputError("", "--pixel", args.pixel, "outside the image");
    }
    if (!args.cell.empty())
        req.probeCell = cellIdOption(args.cell, scene.grid);
    req.imageMetrics = parseImageMetrics(args.imageMetrics);
    req.background = backgroundOption(args.background).value_or(std::array<double, 3>{});
    return req;
}

/// Each algorithm's contribution volume (NRRD) and, with --iso, its isosurface (glTF); the same
/// for each colour channel (`<algo>.contribution.R.nrrd`, `<algo>.iso.R.glb`, ...).
void writeContributions(const CompareArgs& args, const Scene& scene,
                        const crossval::CompareResult& r, nlohmann::json& j, OutputSet& outputs,
                        const std::function<void(const std::filesystem::path&)>& wrote) {
    for (const crossval::AlgorithmRun* run : {&r.a, &r.b}) {
        const auto base = std::filesystem::path(args.contributionDir) / run->name;
        // "" is w itself; then w_R, w_G, w_B.
        for (int c = -1; c < 3; ++c) {
            const std::string channel = c < 0 ? "" : crossval::kContributionChannels[c];
            const std::string dot = c < 0 ? "" : "." + channel;
            const std::string what =
                c < 0 ? "w = T_before*alpha_k summed over pixels"
                      : "w_" + channel + " = T_before*C_k," + channel + " summed over pixels";
            const auto vol = crossval::makeContributionVolume(
                scene.grid, c < 0 ? run->streams->contributionVolume()
                                  : run->streams->contributionColorVolume(c));
            const auto nrrd = base.string() + ".contribution" + dot + ".nrrd";
            crossval::writeContributionNrrd(vol, outputs.file(nrrd, "--contribution"),
                                            {{"dvrx_algorithm", run->name},
                                             {"dvrx_scene", scene.path.string()},
                                             {"dvrx_field", "contribution factor " + what}},
                                            "per cell, " + what);
            wrote(nrrd);
            if (c >= 0)
                j["contribution_color"][run->name][channel] = {{"file", nrrd}};
            if (args.iso) {
                const auto mesh = crossval::isosurface(vol, *args.iso);
                const auto glb = base.string() + ".iso" + dot + ".glb";
                report::writeMeshGlb(mesh, outputs.file(glb, "--contribution"),
                                     run->name + " contribution" + (c < 0 ? "" : " " + channel) +
                                         " = " + fmt(*args.iso));
                wrote(glb);
                const nlohmann::json iso = {{"file", glb}, {"triangles", mesh.indices.size() / 3}};
                if (c < 0)
                    j["isosurface"][run->name] = iso;
                else
                    j["contribution_color"][run->name][channel]["isosurface"] = iso;
            }
        }
    }
}

/// What the verdict judged, in words: "image only (diff.R, diff.G, diff.B, diff.A), tolerance
/// 1e-6" and the other tolerances where set (crossval::judgeImage judges the colour rows).
std::string judgedText(const crossval::Tolerances& t) {
    // "1e-6", not "1e-06": the form the options are written in.
    auto tol = [](double v) {
        std::string x = fmt(v);
        for (const char* e : {"e-0", "e+0"})
            if (const size_t at = x.find(e); at != std::string::npos)
                x.erase(at + 2, 1);
        return x;
    };
    std::string s = "image only (diff.R, diff.G, diff.B, diff.A), tolerance " + tol(t.fail);
    if (t.failRelative > 0)
        s += " and " + tol(t.failRelative) + " x max(|a|,|b|)";
    s += t.failPercent > 0 ? ", up to " + fmt(t.failPercent) + "% of pixels over it"
                           : ", no pixel over it";
    if (t.hardFail > 0)
        s += ", hard limit " + tol(t.hardFail);
    return s;
}

/// The summary rows the verdict judges (crossval::judgeImage: the colour rows diff.R ... A).
bool isJudgedRow(const crossval::ChannelDiff& d) {
    return d.channel.rfind("diff.", 0) == 0 && d.channel.size() == 6;
}

void printSummary(const crossval::CompareResult& r, const std::vector<std::string>& written) {
    const bool pass = r.verdict == crossval::Verdict::Pass;
    std::printf("%s vs %s on %s (%dx%d): %s, judged on the %s\n", r.a.name.c_str(),
                r.b.name.c_str(), r.sceneName.c_str(), r.layers.width(), r.layers.height(),
                pass ? "PASS" : "FAIL", judgedText(r.tolerances).c_str());
    std::printf("  %-14s %11s %11s %11s %11s %9s %9s\n", "layer", "RMS", "mean|d|", "max|d|",
                "at pixel", "PSNR", ">tol");
    for (const auto& d : r.summary) {
        const bool judged = isJudgedRow(d);
        const bool err = d.channel.ends_with(".err");
        const std::string at = "(" + std::to_string(d.maxX) + "," + std::to_string(d.maxY) + ")";
        // Rows the verdict does not judge (metrics, .err) show no count over the tolerance.
        std::printf("  %-14s %11s %11s %11s %11s %9s %9s\n", d.channel.c_str(), fmt(d.rms).c_str(),
                    fmt(d.meanAbs).c_str(), fmt(d.maxAbs).c_str(), at.c_str(),
                    judged || err ? fmt(d.psnr).c_str() : "-",
                    judged ? std::to_string(d.overTolerance).c_str() : "-");
    }
    if (r.summary.size() > 4)
        std::printf("  (rows after diff.A are shown, not judged: the verdict is the image's)\n");
    if (!pass) {
        std::string failing;
        for (const auto& d : r.summary)
            if (isJudgedRow(d) && judge(d, r.tolerances) == crossval::Verdict::Fail)
                failing += (failing.empty() ? "" : ", ") + d.channel + " " +
                           std::to_string(d.overTolerance) + " (" +
                           fmt(d.pixels ? 100.0 * double(d.overTolerance) / double(d.pixels) : 0) +
                           "%)";
        std::printf("  FAIL because of the pixels over the tolerance: %s\n", failing.c_str());
    }
    if (r.agreement)
        std::printf("  agreement: cell sequences agree on %lld of %lld pixels (%lld ties), "
                    "max |dRGBA| %s, max |dt| %s\n",
                    (long long)r.agreement->cellsAgree, (long long)r.agreement->pixels,
                    (long long)r.agreement->ties, fmt(r.agreement->maxRgba).c_str(),
                    fmt(r.agreement->maxDepth).c_str());
    if (r.ssim)
        std::printf("  SSIM (a vs b, interior mean): %s (R %s, G %s, B %s)\n",
                    fmt(r.ssim->meanAll).c_str(), fmt(r.ssim->mean[0]).c_str(),
                    fmt(r.ssim->mean[1]).c_str(), fmt(r.ssim->mean[2]).c_str());
    if (r.flip)
        std::printf("  FLIP (a as reference, mean): %s at %s pixels per degree\n",
                    fmt(r.flip->mean).c_str(), fmt(r.flip->pixelsPerDegree).c_str());
    for (const std::string& n : r.notes)
        std::printf("  %s\n", n.c_str());
    std::printf("Wrote:\n");
    for (const auto& w : written)
        std::printf("  %s\n", w.c_str());
}

int runCompare(const CompareArgs& args, const GlobalOptions& g) {
    const auto& c = args.common;
    checkArgs(args); // everything that needs no scene, before any work
    // Under mpirun every rank loads the scene, each render is distributed over the ranks and its
    // result sent to all, so every rank runs the same comparison; rank 0 writes and prints
    // (docs/distributed.md).
    // Each rank reads only its region's vertices when every render of the comparison is
    // distributed (mpi::regionsSuffice; docs/distributed.md).
    mpi::ComparisonNeeds needs;
    needs.agreement = !args.noAgree;
    needs.similarity = !args.noSim;
    needs.probes = !args.reportDir.empty();
    needs.contributions = !args.contributionDir.empty();
    needs.spp = c.spp;
    const bool regionOnly = mpi::distributed() && mpi::regionsSuffice(needs);
    const VolumeRegion region = regionOnly ? mpi::regionRead() : VolumeRegion{};
    SceneOverrides overrides = makeOverrides(c);
    if (regionOnly)
        overrides.region = &region;
    std::optional<Scene> loaded;
    mpi::agree([&] { loaded.emplace(loadSceneNoticed(c, overrides)); });
    const Scene& scene = *loaded;
    crossval::CompareRequest req = makeRequest(args, scene);
    // The inputs are good: now create the contribution folder (the report folder is built under
    // a temporary name at the end).
    const bool root = mpi::rank() == 0;
    if (!args.contributionDir.empty() && root)
        prepareOutputFolder(args.contributionDir, "--contribution");

    Progress progress("compare " + req.a + " / " + req.b,
                      (req.reference ? 3 : 2) * int64_t(scene.width) * scene.height,
                      progressWanted(c) && root);
    req.options.progress = &progress;
    const AlgorithmRegistry algorithms = mpi::distributedRegistry(registry());
    crossval::CompareResult r = crossval::compare(algorithms, scene, req);
    progress.done();
    const std::vector<mpi::RankMemory> memory =
        mpi::distributed() ? mpi::gatherMemory(int64_t(scene.grid.values().size() * sizeof(float)))
                           : std::vector<mpi::RankMemory>{};
    if (!root)
        return r.verdict == crossval::Verdict::Pass ? 0 : 1;
    addCommandAttribute(r.layers, g.argc, g.argv);
    nlohmann::json j = crossval::toJson(r);
    if (mpi::distributed())
        j["ranks"] = ranksJson(memory);

    // Every output under a temporary name (the report in a temporary folder), renamed together
    // at the end: an error or a Ctrl-C leaves no partial output, and the previous outputs (a
    // whole previous report folder) stay as they were until the new ones are complete.
    OutputSet outputs(&interruptToken());
    std::vector<std::string> written;
    auto wrote = [&](const std::filesystem::path& p) {
        written.push_back(outputs.finalPathOf(p).string());
    };
    if (!args.output.empty()) {
        writeExr(r.layers, outputs.file(args.output));
        wrote(args.output);
    }
    if (req.contributionVolume)
        writeContributions(args, scene, r, j, outputs, wrote);
    if (!args.reportDir.empty()) {
        for (const auto& p :
             report::writeCompareReport(outputs.folder(args.reportDir), r, scene.json))
            wrote(p);
    }
    outputs.commit();
    j["outputs"] = written;
    if (c.json)
        std::cout << j.dump(2) << "\n";
    else if (!c.quiet)
        printSummary(r, written);
    return r.verdict == crossval::Verdict::Pass ? 0 : 1;
}

} // namespace

Command addCompareCommand(CLI::App& app, const GlobalOptions& g) {
    auto* cmd = app.add_subcommand("compare", "Compare two algorithms on one scene, per pixel");
    auto args = std::make_shared<CompareArgs>();
    addCommonOptions(*cmd, args->common);
    cmd->add_option("--a", args->a, "First algorithm (default: the scene's compare.a)");
    cmd->add_option("--b", args->b, "Second algorithm (default: the scene's compare.b)");
    cmd->add_option("-o,--output", args->output, "Output EXR with every layer");
    cmd->add_flag("--reference", args->reference, "Also a.err / b.err against ray-exact");
    cmd->add_option("--contribution", args->contributionDir,
                    "Folder for each algorithm's contribution-factor volumes (NRRD): w and its "
                    "colour channels w_R, w_G, w_B");
    cmd->add_option("--iso", args->iso,
                    "Isosurfaces of the contribution volumes (w, w_R, w_G, w_B) at V (glTF .glb)");
    cmd->add_option("--report", args->reportDir, "Folder for the HTML report and surfaces");
    cmd->add_option("--pixel", args->pixel,
                    "Report: pixel probe at x,y (default: the pixel of the largest |dA|)");
    cmd->add_option("--cell", args->cell, "Report: data probe of cell i,j,k");
    cmd->add_flag("--no-sim", args->noSim, "Do not compute sim.jaccard/corr/std");
    cmd->add_flag("--no-agree", args->noAgree, "Do not compute agree.* for a reciprocal pair");
    cmd->add_option("--fail", args->tol.fail, "A pixel fails when |d| exceeds this (default 1e-6)");
    cmd->add_option("--fail-relative", args->tol.failRelative,
                    "... and also exceeds this times max(|a|,|b|) (default 0: off)");
    cmd->add_option("--fail-percent", args->tol.failPercent,
                    "The comparison fails when more than this % of pixels fail (default 0)");
    cmd->add_option("--hardfail", args->tol.hardFail,
                    "Any pixel with |d| above this fails the comparison (default 0: off)");
    cmd->add_option("--max-segments", args->maxSegments,
                    "Most segments kept per algorithm for agree.* (default 2^24)");
    cmd->add_option("--image-metrics", args->imageMetrics,
                    "ssim, flip, ssim,flip or none (default): SSIM and FLIP of a against b on "
                    "the images over --background (layers ssim.R/G/B, flip.error)");
    cmd->add_option("--background", args->background,
                    "Background R,G,B in [0,1] the images are composited over for "
                    "--image-metrics (default 0,0,0)")
        ->delimiter(',')
        ->expected(3);
    return [args, &g]() { return runCompare(*args, g); };
}

} // namespace dvrx::app
