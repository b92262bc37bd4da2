// `dvrx judge SCENE IMAGE [IMAGE...] [--reference ALGO] -o judge.exr [--report DIR] [--json]`:
// an outside renderer's image(s) against dvrx's exact reference (SPEC §11, docs/judge.md): the
// error before any fit, the conventions fitted and the residual after them, the residual
// explained by the reference's data-level layers, and an idiff-style gate (exit 0 pass, 1 fail,
// 2 bad input).

#include <cmath>
#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "apps/cli_common.h"
#include "apps/commands.h"
#include "apps/interrupt.h"
#include "core/error.h"
#include "crossval/judge.h"
#include "io/exr.h"
#include "io/output_set.h"
#include "io/outside_image.h"
#include "io/reproduction.h"
#include "report/judge_report.h"

namespace dvrx::app {
namespace {

struct JudgeArgs {
    CommonOptions common;
    std::vector<std::string> images;
    std::string reference = "ray-exact";
    std::string output;
    std::string reportDir;
    std::string fromVtk;
    std::string layer;
    bool linear = false, srgb = false, straightAlpha = false, noFit = false;
    std::vector<double> background; ///< --background R,G,B (empty: none)
    std::optional<double> failRms, failFlip, failMax, failResidual, failPercent;
    double failPixel = 1e-6;
    double ppd = 67.0;
    int worst = 10;
};

std::string judgeFmt(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4g", v);
    return buf;
}

/// judge.exr for one image; judge-<stem>.exr beside it for each of several.
std::filesystem::path judgeOutputFor(const JudgeArgs& args, size_t i) {
    std::filesystem::path out(args.output);
    if (args.images.size() == 1)
        return out;
    const std::string stem = std::filesystem::path(args.images[i]).stem().string();
    return out.parent_path() / (out.stem().string() + "-" + stem + out.extension().string());
}

void checkJudgeArgs(const JudgeArgs& args) {
    if (!args.output.empty())
        checkOutputPath(args.output, "-o", ".exr");
    if (!args.reportDir.empty())
        checkOutputFolder(args.reportDir, "--report");
    if (args.linear && args.srgb)
        throw InputError("", "--linear", "--srgb", "give one of --linear and --srgb");
    for (const auto& [name, v] :
         {std::pair{"--fail-rms", args.failRms}, std::pair{"--fail-flip", args.failFlip},
          std::pair{"--fail-max", args.failMax}, std::pair{"--fail-residual", args.failResidual},
          std::pair{"--fail-percent", args.failPercent}})
        if (v && !(*v >= 0 && std::isfinite(*v)))
            throw InputError("", name, judgeFmt(*v), "tolerances must be finite and >= 0");
    if (!(args.failPixel >= 0 && std::isfinite(args.failPixel)))
        throw InputError("", "--fail", judgeFmt(args.failPixel), "must be finite and >= 0");
    if (!(args.ppd > 0 && std::isfinite(args.ppd)))
        throw InputError("", "--ppd", judgeFmt(args.ppd), "pixels per degree must be > 0");
    if (args.worst < 0)
        throw InputError("", "--worst", std::to_string(args.worst), "must be >= 0");
}

Scene loadJudgeScene(const JudgeArgs& args) {
    const SceneOverrides ov = makeOverrides(args.common);
    if (args.fromVtk.empty())
        return loadSceneNoticed(args.common, ov);
    const std::filesystem::path path(args.common.scenePath);
    nlohmann::json j = readSceneJson(path);
    return parseScene(applyVtkConventions(std::move(j), args.fromVtk), path, ov);
}

void printJudgeSummary(const crossval::JudgeResult& r, const std::vector<std::string>& written) {
    std::printf("%s against %s (%dx%d): %s\n", r.image.c_str(), r.reference.c_str(), r.width,
                r.height, r.pass ? "PASS" : "FAIL");
    std::printf("  before any fit: RMS %s, max |d| %s, PSNR %s dB, SSIM %s, FLIP %s\n",
                judgeFmt(r.rms).c_str(), judgeFmt(r.maxAbs).c_str(), judgeFmt(r.psnr).c_str(),
                judgeFmt(r.ssim).c_str(), judgeFmt(r.flip).c_str());
    if (!r.fit.empty()) {
        std::printf("  %-32s %-22s %11s %11s\n", "convention", "fitted", "RMS before", "after");
        for (const auto& s : r.fit)
            std::printf("  %-32s %-22s %11s %11s%s\n", s.convention.c_str(), s.value.c_str(),
                        judgeFmt(s.rmsBefore).c_str(), judgeFmt(s.rmsAfter).c_str(),
                        s.accepted ? "  kept" : "");
        std::printf("  residual RMS after the fit: %s\n", judgeFmt(r.residualRms).c_str());
    }
    std::printf("  verdict: %s\n", r.summary.c_str());
    for (const auto& f : r.failures)
        std::printf("  over tolerance: %s\n", f.c_str());
    if (!r.worst.empty()) {
        std::printf("  worst pixel (%d,%d): residual %s; see its segments with\n    %s\n",
                    r.worst[0].x, r.worst[0].y, judgeFmt(r.worst[0].error).c_str(),
                    r.worst[0].probeCommand.c_str());
    }
    std::printf("Wrote:\n");
    for (const auto& w : written)
        std::printf("  %s\n", w.c_str());
}

int runJudge(const JudgeArgs& args, const GlobalOptions& g) {
    const auto& c = args.common;
    checkJudgeArgs(args);
    const auto background = backgroundOption(args.background);
    requireAlgorithm(args.reference, "--reference");
    const Scene scene = loadJudgeScene(args);

    OutsideImageOptions io;
    io.layer = args.layer;
    io.linear = args.linear;
    io.srgb = args.srgb;
    io.straightAlpha = args.straightAlpha;
    io.background = background;
    io.maxPixels = c.maxPixels;
    std::vector<crossval::JudgedImage> images;
    for (const auto& path : args.images) {
        crossval::JudgedImage j = crossval::judgedImage(readOutsideImage(path, io), path);
        crossval::checkJudgedSize(scene, j);
        images.push_back(std::move(j));
    }
    crossval::JudgeRequest req;
    req.reference = args.reference;
    req.options = makeRenderOptions(c, scene);
    req.fit = !args.noFit;
    if (background)
        req.background = *background;
    req.pixelsPerDegree = args.ppd;
    req.failRms = args.failRms;
    req.failFlip = args.failFlip;
    req.failMaxAbs = args.failMax;
    req.failResidualRms = args.failResidual;
    req.failPercent = args.failPercent;
    req.failPixel = args.failPixel;
    req.worstPixels = args.worst;
    req.probeArgs = shellQuote(c.scenePath) + renderOptionsText(c);
    const bool chatty = progressWanted(c);
    if (chatty)
        req.log = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };

    std::vector<crossval::JudgeResult> results;
    nlohmann::json all = nlohmann::json::array();
    for (const auto& image : images) {
        crossval::JudgeResult r = crossval::judge(registry(), scene, image, req);
        addCommandAttribute(r.layers, g.argc, g.argv);
        r.layers.attributes()["dvrx:judgeReference"] = r.reference;
        r.layers.attributes()["dvrx:judgeImage"] = r.image;
        r.layers.attributes()["dvrx:judgeVerdict"] = r.summary;
        all.push_back(crossval::toJson(r));
        results.push_back(std::move(r));
    }
    // Every output under a temporary name, renamed together at the end (io/output_set.h): an
    // error or a Ctrl-C leaves no partial output and the previous outputs as they were.
    OutputSet outputs(&interruptToken());
    std::vector<std::string> written;
    if (!args.output.empty())
        for (size_t i = 0; i < results.size(); ++i) {
            const auto out = judgeOutputFor(args, i);
            writeExr(results[i].layers, outputs.file(out));
            written.push_back(out.string());
        }
    if (!args.reportDir.empty())
        for (const auto& p :
             report::writeJudgeReport(outputs.folder(args.reportDir), results, scene.json))
            written.push_back(outputs.finalPathOf(p).string());
    outputs.commit();

    bool pass = true;
    for (const auto& r : results)
        pass = pass && r.pass;
    if (c.json) {
        nlohmann::json j = all.size() == 1 ? all[0] : nlohmann::json{{"images", all}};
        if (all.size() != 1)
            j["verdict"] = pass ? "pass" : "fail";
        j["outputs"] = written;
        std::cout << j.dump(2) << "\n";
    } else if (!c.quiet) {
        for (size_t i = 0; i < results.size(); ++i)
            printJudgeSummary(results[i],
                              i + 1 == results.size() ? written : std::vector<std::string>{});
    }
    return pass ? 0 : 1;
}

} // namespace

Command addJudgeCommand(CLI::App& app, const GlobalOptions& g) {
    auto* cmd = app.add_subcommand(
        "judge", "Judge an outside renderer's image(s) against the exact reference (SPEC 11)");
    auto args = std::make_shared<JudgeArgs>();
    addCommonOptions(*cmd, args->common);
    cmd->add_option("images", args->images,
                    "Outside images: .exr (R,G,B,A or --layer), .png, .pfm, .npy (H,W,4 float32)")
        ->required();
    cmd->add_option("--reference", args->reference, "Reference algorithm (default ray-exact)");
    cmd->add_option(
        "-o,--output", args->output,
        "Output EXR: ref.*, test.*, diff.*, errors, ssim.*, flip.error, fit.*, resid.*");
    cmd->add_option("--report", args->reportDir, "Folder for the HTML report");
    cmd->add_option("--from-vtk", args->fromVtk,
                    "VTK camera and TF (JSON: camera, transfer_function, image) replacing the "
                    "scene's");
    cmd->add_option("--layer", args->layer, "EXR: read LAYER.R, LAYER.G, LAYER.B, LAYER.A");
    cmd->add_flag("--linear", args->linear, "PNG values are linear (default: sRGB-encoded)");
    cmd->add_flag("--srgb", args->srgb, "The image's colour is sRGB-encoded (any format)");
    cmd->add_flag("--straight-alpha", args->straightAlpha,
                  "The image's colour is not premultiplied by alpha");
    cmd->add_option("--background", args->background,
                    "R,G,B: the image is composited over this colour; SSIM and FLIP composite "
                    "over it (default 0,0,0)")
        ->delimiter(',')
        ->expected(3);
    cmd->add_flag("--no-fit", args->noFit, "Measure only; do not fit the conventions");
    cmd->add_option("--fail-rms", args->failRms, "Fail when the RMS before any fit exceeds this");
    cmd->add_option("--fail-flip", args->failFlip, "Fail when the mean FLIP exceeds this");
    cmd->add_option("--fail-max", args->failMax, "Fail when the largest |d| exceeds this");
    cmd->add_option("--fail-residual", args->failResidual,
                    "Fail when the RMS after the fit exceeds this");
    cmd->add_option("--fail-percent", args->failPercent,
                    "Fail when more than this % of pixels have |d| > --fail on any channel");
    cmd->add_option("--fail", args->failPixel, "Per-pixel tolerance of --fail-percent (1e-6)");
    cmd->add_option("--ppd", args->ppd, "FLIP: pixels per degree of visual angle (67)");
    cmd->add_option("--worst", args->worst, "Worst pixels listed with a probe line (10)");
    return [args, &g]() { return runJudge(*args, g); };
}

} // namespace dvrx::app
