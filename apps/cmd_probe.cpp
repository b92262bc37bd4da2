// `dvrx probe SCENE --a X --b Y --pixel x,y`: both algorithms' segment lists for one pixel
// (JSON on stdout with --json, -o FILE.json, an SVG plot beside it or at --svg).
// `dvrx probe SCENE --a X --b Y --cell i,j,k -o OUT.exr`: the data probe — that cell's
// contribution w to every pixel per algorithm (layers a.w, b.w, diff.w) and a PNG per layer
// through a colour map with a colour bar (SPEC §6).

#include <cstdio>
#include <fstream>
#include <iostream>
#include <regex>

#include <nlohmann/json.hpp>

#include "apps/cli_common.h"
#include "apps/commands.h"
#include "apps/interrupt.h"
#include "core/error.h"
#include "crossval/probe.h"
#include "io/exr.h"
#include "io/output_set.h"
#include "io/png_preview.h"
#include "io/reproduction.h"
#include "report/probe_plot.h"

namespace dvrx::app {
namespace {

struct ProbeArgs {
    CommonOptions common;
    std::string a, b;   ///< default: the scene's compare pair
    std::string pixel;  ///< "x,y"
    std::string cell;   ///< "i,j,k"
    std::string output; ///< .json (pixel) or .exr (cell)
    std::string svg;    ///< pixel probe plot (default: beside -o)
    double tolerance = 1e-9;
};

void writeTextFile(const std::filesystem::path& path, const std::string& text) {
    writeFileAtomically(path, [&](const std::filesystem::path& tmp) {
        std::ofstream f(tmp, std::ios::binary);
        f << text;
        if (!f)
            throw InputError("", "-o", path.string(), "write failed");
    });
}

/// Both segment lists, one row per segment with the accumulated A and the weight w.
void printProbes(const std::vector<crossval::PixelProbe>& probes, int x, int y) {
    for (const auto& p : probes) {
        std::printf("%s, pixel (%d,%d): %zu segments\n", p.algorithm.c_str(), x, y, p.rows.size());
        std::printf("  %4s %10s %12s %14s %14s %12s %12s %12s %12s %12s\n", "#", "cell", "i,j,k",
                    "t_in", "t_out", "s_in", "s_out", "alpha_k", "A", "w");
        for (size_t k = 0; k < p.rows.size(); ++k) {
            const auto& r = p.rows[k];
            const std::string ijk = std::to_string(r.ijk.x) + "," + std::to_string(r.ijk.y) + "," +
                                    std::to_string(r.ijk.z);
            std::printf("  %4zu %10lld %12s %14.9g %14.9g %12.6g %12.6g %12.6g %12.6g %12.6g\n", k,
                        (long long)r.segment.cell, ijk.c_str(), r.segment.tIn, r.segment.tOut,
                        r.segment.sIn, r.segment.sOut, r.segment.alpha, r.alphaAfter, r.w);
        }
    }
}

/// "n cells only in X (m with alpha > 0: 12 (1,2,3), ...)".
std::string unmatchedText(const std::vector<crossval::ProbeListComparison::Unmatched>& rows,
                          const std::string& algorithm) {
    size_t withAlpha = 0;
    std::string cells;
    for (const auto& u : rows)
        if (u.alpha > 0 && ++withAlpha <= 8)
            cells += (cells.empty() ? "" : ", ") + std::to_string(u.cell) + " (" +
                     std::to_string(u.ijk.x) + "," + std::to_string(u.ijk.y) + "," +
                     std::to_string(u.ijk.z) + ")";
    std::string t = std::to_string(rows.size()) + " segment" + (rows.size() == 1 ? "" : "s") +
                    " only in " + algorithm;
    if (rows.empty())
        return t;
    if (withAlpha == 0)
        return t + " (all with alpha = 0)";
    return t + " (" + std::to_string(withAlpha) + " with alpha > 0: " + cells +
           (withAlpha > 8 ? ", ..." : "") + ")";
}

/// What the two lists have in common: the same cells (then how far apart), or which cells
/// differ and whether any of them has alpha > 0 (crossval::compareProbeLists).
void printListComparison(const crossval::ProbeListComparison& c,
                         const std::vector<crossval::PixelProbe>& probes, double tolerance) {
    const std::string& a = probes[0].algorithm;
    const std::string& b = probes[1].algorithm;
    if (c.sameCells) {
        std::printf("segment lists: the same %zu cells in the same order; max difference of t, "
                    "s, alpha, colour %.3g (%s tolerance %.3g): %s\n",
                    probes[0].rows.size(), *c.maxDifference,
                    *c.maxDifference <= tolerance ? "within" : "over", tolerance,
                    c.identical ? "identical" : "not identical");
        return;
    }
    std::printf("segment lists: different cells: %s; %s\n", unmatchedText(c.onlyA, a).c_str(),
                unmatchedText(c.onlyB, b).c_str());
    if (c.onlyA.empty() && c.onlyB.empty())
        std::printf("  the same cells in another order\n");
    if (c.firstDifference)
        std::printf("  first difference at segment %zu: cell %lld in %s, cell %lld in %s (-1: the "
                    "list has ended)\n",
                    *c.firstDifference, (long long)c.firstCellA, a.c_str(), (long long)c.firstCellB,
                    b.c_str());
    if (c.sameCellsWithAlpha)
        std::printf("  without their alpha = 0 segments the lists hold the same cells; max "
                    "difference there %.3g (%s tolerance %.3g)\n",
                    *c.maxDifferenceWithAlpha,
                    *c.maxDifferenceWithAlpha <= tolerance ? "within" : "over", tolerance);
    else if (!c.unmatchedHaveAlpha)
        std::printf("  the cells with alpha > 0 are the same, but their segments differ in number "
                    "or order\n");
    else
        std::printf("  they differ also in cells with alpha > 0\n");
}

int runPixelProbe(const ProbeArgs& args, const GlobalOptions&) {
    const auto& c = args.common;
    const SceneOverrides overrides = makeOverrides(c);
    const auto xy = parseInts(args.pixel, 2, "--pixel", "x,y");
    std::filesystem::path json = args.output, svg = args.svg;
    if (!json.empty())
        checkOutputPath(json, "-o", ".json");
    if (svg.empty() && !json.empty())
        svg = json.parent_path() / (json.stem().string() + ".svg");
    if (!svg.empty())
        checkOutputPath(svg, "--svg", ".svg");

    const Scene scene = loadSceneNoticed(c, overrides);
    const std::string a = args.a.empty() ? scene.compareA : args.a;
    const std::string b = args.b.empty() ? scene.compareB : args.b;
    requireAlgorithm(a, "--a");
    requireAlgorithm(b, "--b");
    if (xy[0] < 0 || xy[0] >= scene.width || xy[1] < 0 || xy[1] >= scene.height)
        throw InputError("", "--pixel", args.pixel,
                         "outside the image (" + std::to_string(scene.width) + "x" +
                             std::to_string(scene.height) + ")");
    const int x = int(xy[0]), y = int(xy[1]);
    const Camera camera = scene.makeCamera();
    const RenderOptions ro = makeRenderOptions(c, scene);
    std::vector<crossval::PixelProbe> probes = {
        crossval::probePixel(registry(), a, scene, camera, ro, x, y),
        crossval::probePixel(registry(), b, scene, camera, ro, x, y)};
    nlohmann::json j = crossval::pixelProbeJson(probes, args.tolerance);
    j["scene"] = scene.path.string();
    j["threshold"] = ro.threshold;
    j["stop"] = stopJson(StopCondition{ro.stop, ro.threshold});

    OutputSet outputs(&interruptToken()); // atomic: nothing partial (io/output_set.h)
    std::vector<std::string> written;
    if (!json.empty()) {
        writeTextFile(outputs.file(json, "-o"), j.dump(2) + "\n");
        written.push_back(json.string());
    }
    if (!svg.empty()) {
        report::writePixelProbeSvg(probes,
                                   a + " vs " + b + " at pixel (" + std::to_string(x) + "," +
                                       std::to_string(y) + ") of " + scene.name,
                                   outputs.file(svg, "--svg"));
        written.push_back(svg.string());
    }
    outputs.commit();

    if (c.json) {
        j["outputs"] = written;
        std::cout << j.dump(2) << "\n";
    } else if (!c.quiet) {
        printProbes(probes, x, y);
        printListComparison(crossval::compareProbeLists(probes[0], probes[1], args.tolerance),
                            probes, args.tolerance);
        for (const auto& w : written)
            std::printf("Wrote %s\n", w.c_str());
    }
    return 0;
}

int runCellProbe(const ProbeArgs& args, const GlobalOptions& g) {
    const auto& c = args.common;
    const SceneOverrides overrides = makeOverrides(c);
    const auto ijk = parseInts(args.cell, 3, "--cell", "i,j,k");
    const std::filesystem::path out = args.output;
    checkOutputPath(out, "-o", ".exr");

    const Scene scene = loadSceneNoticed(c, overrides);
    const std::string a = args.a.empty() ? scene.compareA : args.a;
    const std::string b = args.b.empty() ? scene.compareB : args.b;
    requireAlgorithm(a, "--a");
    requireAlgorithm(b, "--b");
    const int64_t cell = cellIdOption(args.cell, scene.grid);
    const Camera camera = scene.makeCamera();
    const RenderOptions ro = makeRenderOptions(c, scene);

    LayeredImage img(scene.width, scene.height);
    img.addChannel("a.w") = crossval::probeCell(registry(), a, scene, camera, ro, cell);
    img.addChannel("b.w") = crossval::probeCell(registry(), b, scene, camera, ro, cell);
    std::vector<float>& d = img.addChannel("diff.w");
    const auto& wa = img.channel("a.w");
    const auto& wb = img.channel("b.w");
    double sumA = 0, sumB = 0;
    for (size_t i = 0; i < d.size(); ++i) {
        d[i] = wa[i] - wb[i];
        sumA += wa[i];
        sumB += wb[i];
    }
    addSceneAttributes(img, scene, camera);
    img.attributes()["dvrx:a.algorithm"] = a;
    img.attributes()["dvrx:b.algorithm"] = b;
    img.attributes()["dvrx:probe.cell"] = nlohmann::json({ijk[0], ijk[1], ijk[2], cell}).dump();
    addCommandAttribute(img, g.argc, g.argv);

    OutputSet outputs(&interruptToken()); // atomic: nothing partial (io/output_set.h)
    std::vector<std::string> written;
    writeExr(img, outputs.file(out));
    written.push_back(out.string());
    const auto stem = (out.parent_path() / out.stem()).string();
    std::vector<std::pair<std::string, MetricPngOptions>> pngs; // one width for all three
    for (const char* layer : {"a.w", "b.w", "diff.w"}) {
        MetricPngOptions mo;
        mo.map = std::string(layer) == "diff.w" ? ColorMapKind::Diverging : ColorMapKind::Viridis;
        mo.title = std::string(layer) + " cell " + args.cell;
        pngs.emplace_back(layer, mo);
    }
    alignMetricPngWidths(img, pngs);
    for (const auto& [layer, mo] : pngs) {
        const std::string png = stem + "." + layer + ".png";
        writeMetricPng(img, layer, outputs.file(png), mo);
        written.push_back(png);
    }
    outputs.commit();
    if (c.json) {
        nlohmann::json j = {{"cell", {ijk[0], ijk[1], ijk[2]}},
                            {"cell_id", cell},
                            {"a", a},
                            {"b", b},
                            {"sum_w_a", sumA},
                            {"sum_w_b", sumB},
                            {"outputs", written}};
        std::cout << j.dump(2) << "\n";
    } else if (!c.quiet) {
        std::printf("cell %s (id %lld): sum of w over pixels %s %.6g, %s %.6g\n", args.cell.c_str(),
                    (long long)cell, a.c_str(), sumA, b.c_str(), sumB);
        for (const auto& w : written)
            std::printf("Wrote %s\n", w.c_str());
    }
    return 0;
}

int runProbe(const ProbeArgs& args, const GlobalOptions& g) {
    if (args.pixel.empty() == args.cell.empty())
        throw InputError("", "--pixel/--cell", "",
                         "give exactly one of --pixel x,y or --cell i,j,k");
    return args.pixel.empty() ? runCellProbe(args, g) : runPixelProbe(args, g);
}

} // namespace

Command addProbeCommand(CLI::App& app, const GlobalOptions& g) {
    auto* cmd = app.add_subcommand(
        "probe", "Segment lists of one pixel (--pixel) or one cell's contribution (--cell)");
    auto args = std::make_shared<ProbeArgs>();
    addCommonOptions(*cmd, args->common);
    cmd->add_option("--a", args->a, "First algorithm (default: the scene's compare.a)");
    cmd->add_option("--b", args->b, "Second algorithm (default: the scene's compare.b)");
    cmd->add_option("--pixel", args->pixel, "Pixel probe at x,y (y = 0 is the top row)");
    cmd->add_option("--cell", args->cell, "Data probe of cell i,j,k");
    cmd->add_option("-o,--output", args->output,
                    "Pixel probe: FILE.json (and FILE.svg beside it); cell probe: OUT.exr (and "
                    "OUT.<layer>.png)");
    cmd->add_option("--svg", args->svg, "Pixel probe plot (default: beside -o)");
    cmd->add_option("--tolerance", args->tolerance,
                    "Largest difference for 'identical' segment lists (default 1e-9)");
    args->common.metrics = "none";
    return [args, &g]() { return runProbe(*args, g); };
}

} // namespace dvrx::app
