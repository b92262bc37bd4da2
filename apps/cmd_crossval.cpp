// `dvrx crossval SCENE [--pair NAME]`: every reciprocal pair of SPEC §4 rendered on the scene,
// compared segment by segment (agree.* layers) and judged against the documented tolerances
// (docs/crossval.md). A failure names the worst pixel and cell and prints the command that
// replays that pixel alone (STYLE point 8). --a/--b runs any pair, so that a test can show the
// validator fails on a pair that is not reciprocal.

#include <cstdio>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

#include "apps/cli_common.h"
#include "apps/commands.h"
#include "apps/interrupt.h"
#include "core/error.h"
#include "core/layered_image.h"
#include "core/progress.h"
#include "crossval/comparison.h"
#include "io/exr.h"
#include "io/output_set.h"
#include "io/reproduction.h"
#include "report/report.h"

namespace dvrx::app {
namespace {

struct CrossvalArgs {
    CommonOptions common;
    std::string pair;      ///< "" (all), a pair name or a member's name
    std::string a, b;      ///< an explicit pair
    std::string output;    ///< optional EXR
    std::string reportDir; ///< optional: DIR/index.html and one report per pair under it
    double rgbaTolerance = 1e-5;
    double depthTolerance = 1e-6;
    int64_t maxSegments = int64_t(1) << 24;
    bool emptySkip = false; ///< --empty-skip: compare contributing segments only
};

using crossval::pairName;

std::vector<std::pair<std::string, std::string>> selectPairs(const CrossvalArgs& args) {
    if (!args.a.empty() || !args.b.empty()) {
        if (args.a.empty() || args.b.empty())
            throw InputError("", args.a.empty() ? "--a" : "--b", "",
                             "--a and --b name the two algorithms of one pair; give both");
        if (!args.pair.empty())
            throw InputError("", "--pair", args.pair, "give either --pair or --a/--b");
        requireAlgorithm(args.a, "--a");
        requireAlgorithm(args.b, "--b");
        return {{args.a, args.b}};
    }
    std::vector<std::pair<std::string, std::string>> out;
    std::string names;
    for (const auto& [a, b] : reciprocalPairs()) {
        const std::string n = pairName(a, b);
        names += (names.empty() ? "" : ", ") + n;
        if (args.pair.empty() || args.pair == n || args.pair == a || args.pair == b)
            out.push_back({a, b});
    }
    if (out.empty())
        throw InputError("", "--pair", args.pair, "not a reciprocal pair (one of: " + names + ")");
    for (const auto& [a, b] : out) {
        requireAlgorithm(a, "--pair");
        requireAlgorithm(b, "--pair");
    }
    return out;
}

std::string cellText(const Grid& grid, int64_t cell) {
    if (cell < 0 || cell >= grid.cellCount())
        return "none (the list had ended)";
    const glm::ivec3 c = grid.cellCoords(cell);
    return std::to_string(cell) + " (" + std::to_string(c.x) + "," + std::to_string(c.y) + "," +
           std::to_string(c.z) + ")";
}

struct PairPage {
    std::string folder, title;
    bool pass = false;
};

/// DIR/index.html of `crossval --report`: one line per pair, its verdict and a link to its report.
void writeCrossvalIndex(const std::filesystem::path& page, const std::string& sceneName,
                        const std::vector<PairPage>& pairs) {
    auto esc = [](const std::string& t) {
        std::string o;
        for (char ch : t)
            o += ch == '<' ? "&lt;" : ch == '>' ? "&gt;" : ch == '&' ? "&amp;" : std::string(1, ch);
        return o;
    };
    std::string html = "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
                       "<title>dvrx crossval: " +
                       esc(sceneName) +
                       "</title><style>body{font-family:sans-serif;margin:2em}td{padding:.3em "
                       "1em}.pass{color:#1a7f37}.fail{color:#cf222e;font-weight:bold}</style>"
                       "</head><body>\n<h1>dvrx crossval on " +
                       esc(sceneName) + "</h1>\n<table>\n";
    for (const PairPage& p : pairs)
        html += "<tr><td><a href=\"" + esc(p.folder) + "/index.html\">" + esc(p.title) +
                "</a></td><td class=\"" + (p.pass ? "pass\">agree" : "fail\">DISAGREE") +
                "</td></tr>\n";
    html += "</table>\n<p>Each pair's page: both images, their difference, the agree.* layers "
            "and, for a disagreement, the segment lists of the worst pixel.</p>\n</body></html>\n";
    writeFileAtomically(page, [&](const std::filesystem::path& tmp) {
        std::ofstream f(tmp, std::ios::binary);
        f << html;
        if (!f)
            throw InputError("", "--report", page.string(), "write failed");
    });
}

/// Everything checked before the scene is loaded.
void checkArgs(const CrossvalArgs& args) {
    if (!(args.rgbaTolerance >= 0))
        throw InputError("", "--rgba-tolerance", std::to_string(args.rgbaTolerance),
                         "must be >= 0");
    if (!(args.depthTolerance >= 0))
        throw InputError("", "--depth-tolerance", std::to_string(args.depthTolerance),
                         "must be >= 0");
    if (args.maxSegments < 1)
        throw InputError("", "--max-segments", std::to_string(args.maxSegments), "must be >= 1");
    if (!args.output.empty())
        checkOutputPath(args.output, "-o", ".exr");
    if (!args.reportDir.empty())
        checkOutputFolder(args.reportDir, "--report");
}

/// The replay line of a failing pair: the same scene and options, the worst pixel alone, one
/// thread, no early exit and no skipping (as crossval renders).
std::string replayLine(const CrossvalArgs& args, const crossval::PairVerdict& v) {
    const crossval::AgreementSummary& s = *v.result.agreement;
    CommonOptions rc = args.common;
    rc.noEarlyExit = true;
    rc.noSkip = !args.emptySkip;
    return "dvrx probe " + shellQuote(args.common.scenePath) + " --a " + v.a + " --b " + v.b +
           " --pixel " + std::to_string(s.worstX) + "," + std::to_string(s.worstY) +
           " --threads 1" + renderOptionsText(rc) + " --json";
}

void printPair(const CrossvalArgs& args, const Scene& scene, const crossval::PairVerdict& v,
               const std::string& replay) {
    const crossval::AgreementSummary& s = *v.result.agreement;
    const crossval::CompareResult& r = v.result;
    std::printf("%s <-> %s on %s (%dx%d): %s\n", v.a.c_str(), v.b.c_str(), scene.name.c_str(),
                scene.width, scene.height, s.pass() ? "PASS" : "FAIL");
    std::printf("  cell sequences agree on %lld of %lld pixels (%lld ties)\n",
                (long long)s.cellsAgree, (long long)s.pixels, (long long)s.ties);
    std::printf("  max |dRGBA| %.3g (tolerance %.3g), max |dt| %.3g (tolerance %.3g)\n", s.maxRgba,
                args.rgbaTolerance, s.maxDepth, s.depthTolerance);
    if (r.footprints)
        std::printf("  footprints agree for %lld of %lld cells\n",
                    (long long)r.footprints->cellsAgree, (long long)r.footprints->cells);
    if (s.pass())
        return;
    std::printf("  %lld pixels fail; worst pixel (%d,%d): %s differs at segment %d: "
                "%s cell %s, %s cell %s; |dRGBA| there %.3g\n",
                (long long)s.failing, s.worstX, s.worstY, crossval::disagreementName(s.worst.first),
                s.worst.index, v.a.c_str(), cellText(scene.grid, s.worst.cellA).c_str(),
                v.b.c_str(), cellText(scene.grid, s.worst.cellB).c_str(),
                double(r.layers.at("agree.rgba", s.worstX, s.worstY)));
    std::printf("  replay: %s\n", replay.c_str());
}

/// The pair's EXR (several pairs: OUT.<pair>.exr), with the pair's JSON as an attribute.
std::filesystem::path writePairExr(const CrossvalArgs& args, size_t pairCount,
                                   crossval::PairVerdict& v, const nlohmann::json& pj,
                                   OutputSet& outputs) {
    std::filesystem::path file = args.output;
    if (pairCount > 1)
        file = file.parent_path() /
               (file.stem().string() + "." + v.pairName + file.extension().string());
    v.result.layers.attributes()["dvrx:crossval"] = pj.dump();
    writeExr(v.result.layers, outputs.file(file));
    return file;
}

int runCrossval(const CrossvalArgs& args, const GlobalOptions& g) {
    const auto& c = args.common;
    // Validate everything before any work.
    const SceneOverrides overrides = makeOverrides(c);
    const auto pairs = selectPairs(args);
    checkArgs(args);
    const Scene scene = loadSceneNoticed(c, overrides);
    crossval::CompareRequest req;
    req.options = makeRenderOptions(c, scene);
    req.agreementSkipping = args.emptySkip;
    req.agreementTolerances.rgba = args.rgbaTolerance;
    req.agreementTolerances.depthRelative = args.depthTolerance;
    req.maxSegments = args.maxSegments;
    req.probePixel = !args.reportDir.empty(); // the worst pixel of a failing pair, for its page

    nlohmann::json report = {{"scene", scene.path.string()},
                             {"width", scene.width},
                             {"height", scene.height},
                             {"rgba_tolerance", args.rgbaTolerance},
                             {"depth_tolerance_relative", args.depthTolerance},
                             {"pairs", nlohmann::json::array()}};
    // Every output under a temporary name (the report in a temporary folder), renamed together
    // at the end: an error or a Ctrl-C leaves nothing partial and the previous outputs as they
    // were (io/output_set.h).
    OutputSet outputs(&interruptToken());
    const std::filesystem::path reportDir =
        args.reportDir.empty() ? std::filesystem::path() : outputs.folder(args.reportDir);
    std::vector<std::string> written;
    bool allPass = true;
    std::vector<PairPage> pairPages;
    for (const auto& [a, b] : pairs) {
        Progress progress("crossval " + a + " / " + b, 2 * int64_t(scene.width) * scene.height,
                          progressWanted(c));
        req.options.progress = &progress;
        crossval::PairVerdict v = crossval::validatePair(registry(), scene, a, b, req);
        progress.done();
        addCommandAttribute(v.result.layers, g.argc, g.argv);
        allPass = allPass && v.pass();
        const std::string replay = v.pass() ? "" : replayLine(args, v);
        nlohmann::json pj = crossval::toJson(v);
        if (!v.pass())
            pj["replay"] = replay;
        report["pairs"].push_back(pj);
        if (!c.json && !c.quiet)
            printPair(args, scene, v, replay);
        if (!args.reportDir.empty()) {
            written.push_back(outputs
                                  .finalPathOf(report::writePairReport(reportDir / v.pairName, v,
                                                                       pj, replay, scene.json))
                                  .string());
            pairPages.push_back({v.pairName, a + " vs " + b, v.pass()});
        }
        if (!args.output.empty()) {
            written.push_back(writePairExr(args, pairs.size(), v, pj, outputs).string());
        }
    }
    if (!args.reportDir.empty()) {
        writeCrossvalIndex(reportDir / "index.html", scene.name, pairPages);
        written.push_back((std::filesystem::path(args.reportDir) / "index.html").string());
    }
    outputs.commit();
    report["pass"] = allPass;
    report["outputs"] = written;
    if (c.json)
        std::cout << report.dump(2) << "\n";
    else if (!c.quiet) {
        std::printf("crossval: %s\n", allPass ? "every pair agrees" : "DISAGREEMENT");
        for (const auto& w : written)
            std::printf("Wrote %s\n", w.c_str());
    }
    return allPass ? 0 : 1;
}

} // namespace

Command addCrossvalCommand(CLI::App& app, const GlobalOptions& g) {
    auto* cmd = app.add_subcommand(
        "crossval", "Check that every reciprocal pair produces the same segments and colours");
    auto args = std::make_shared<CrossvalArgs>();
    addCommonOptions(*cmd, args->common);
    cmd->add_option("--pair", args->pair,
                    "One pair: face-data, face-color, regular-color (or a member's name)");
    cmd->add_option("--a", args->a, "First algorithm of an explicit pair (with --b)");
    cmd->add_option("--b", args->b, "Second algorithm of an explicit pair (with --a)");
    cmd->add_option("--report", args->reportDir,
                    "Folder for DIR/index.html and one HTML report per pair (with the worst "
                    "pixel's probe when a pair disagrees)");
    cmd->add_option("-o,--output", args->output,
                    "EXR with a.*, b.*, diff.*, agree.* (several pairs: OUT.<pair>.exr)");
    cmd->add_option("--rgba-tolerance", args->rgbaTolerance,
                    "Largest |dR|,|dG|,|dB|,|dA| per pixel (default 1e-5)");
    cmd->add_option("--depth-tolerance", args->depthTolerance,
                    "Largest |dt| per segment, relative to the volume diagonal (default 1e-6)");
    cmd->add_option("--max-segments", args->maxSegments,
                    "Most segments kept per algorithm (default 2^24)");
    cmd->add_flag("--empty-skip", args->emptySkip,
                  "Keep empty-space skipping on and compare only segments with alpha > 0 "
                  "(fast on large volumes; transparent cells unchecked)");
    args->common.metrics = "none";
    return [args, &g]() { return runCrossval(*args, g); };
}

} // namespace dvrx::app
