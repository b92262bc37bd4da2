// `dvrx inspect FILE.exr`: what is inside any OpenEXR file (SPEC §8) — parts, layers and
// channels grouped as tev and OpenImageIO group them, header attributes, per-channel min, max,
// mean and NaN/Inf counts; `--pixel x,y` prints every channel's value at one pixel; `--layer L
// --png OUT.png` writes one channel through a colour map with a colour bar (the diverging map
// for diff.*), or a colour layer over black. dvrx's channel names before 2026-12 are shown
// under today's names with a note. The work is io/exr_inspect.h's; this file presents it.

#include <cmath>
#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "apps/cli_common.h"
#include "apps/commands.h"
#include "core/error.h"
#include "io/colormap.h"
#include "io/exr_inspect.h"
#include "io/png_preview.h"

namespace dvrx::app {
namespace {

struct InspectArgs {
    std::string file;
    int part = 0;
    std::string pixel; ///< "x,y"
    std::string layer;
    std::string png;
    std::string colormap = "viridis";
    int64_t maxPixels = int64_t(1) << 26;
    bool noStats = false;
    bool json = false;
    bool quiet = false;
};

std::string valueText(double v, const std::string& type) {
    if (std::isnan(v))
        return "NaN";
    if (std::isinf(v))
        return v > 0 ? "+Inf" : "-Inf";
    char b[40];
    if (type == "uint")
        std::snprintf(b, sizeof b, "%.0f", v);
    else
        std::snprintf(b, sizeof b, "%.9g", v);
    return b;
}

std::string statText(double v) {
    if (std::isnan(v))
        return "-";
    char b[40];
    std::snprintf(b, sizeof b, "%.6g", v);
    return b;
}

std::string windowText(const ExrWindow& w) {
    return "(" + std::to_string(w.minX) + "," + std::to_string(w.minY) + ")-(" +
           std::to_string(w.maxX) + "," + std::to_string(w.maxY) +
           ") = " + std::to_string(w.width()) + "x" + std::to_string(w.height());
}

void printPart(const ExrPart& p, bool stats) {
    std::printf("part %d%s (%s, %s compression): data window %s", p.index,
                p.name.empty() ? "" : (" \"" + p.name + "\"").c_str(), p.type.c_str(),
                p.compression.c_str(), windowText(p.dataWindow).c_str());
    if (p.displayWindow.minX != p.dataWindow.minX || p.displayWindow.minY != p.dataWindow.minY ||
        p.displayWindow.maxX != p.dataWindow.maxX || p.displayWindow.maxY != p.dataWindow.maxY)
        std::printf(", display window %s", windowText(p.displayWindow).c_str());
    std::printf("\n");

    std::printf("  %zu channels in %zu layers:\n", p.channels.size(), p.layers.size());
    for (const ExrLayer& l : p.layers) {
        std::string line;
        if (!l.colour.empty()) {
            for (const std::string& c : l.colour)
                line += (line.empty() ? "" : ",") + c;
            line += " (colour)";
        }
        for (const std::string& c : l.others)
            line += (line.empty() ? "" : ", ") + c;
        std::printf("    %-12s %s\n", l.name.empty() ? "(base)" : l.name.c_str(), line.c_str());
    }
    if (stats) {
        std::printf("  %-22s %-6s %13s %13s %13s %9s %9s\n", "channel", "type", "min", "max",
                    "mean", "NaN", "Inf");
        for (const ExrLayer& l : p.layers)
            for (const auto* group : {&l.colour, &l.others})
                for (const std::string& name : *group) {
                    const ExrChannel* c = p.findChannel(name);
                    if (!c->read) {
                        std::printf("  %-22s %-6s %13s (sampling %dx%d: not read)\n", name.c_str(),
                                    c->type.c_str(), "", c->xSampling, c->ySampling);
                        continue;
                    }
                    std::printf("  %-22s %-6s %13s %13s %13s %9lld %9lld\n", name.c_str(),
                                c->type.c_str(), statText(c->min).c_str(), statText(c->max).c_str(),
                                statText(c->mean).c_str(), (long long)c->nan, (long long)c->inf);
                }
    }
    std::printf("  %zu attributes:\n", p.attributes.size());
    for (const ExrAttribute& a : p.attributes) {
        if (a.type == "string")
            std::printf("    %s (string): \"%s\"\n", a.name.c_str(), a.value.c_str());
        else if (a.value.empty())
            std::printf("    %s (%s)\n", a.name.c_str(), a.type.c_str());
        else
            std::printf("    %s (%s): %s\n", a.name.c_str(), a.type.c_str(), a.value.c_str());
    }
    for (const std::string& n : p.notes)
        std::printf("  note: %s\n", n.c_str());
}

/// --layer L --png OUT.png: one channel through a colour map, or a colour layer over black.
std::string writeLayerPng(const InspectArgs& args, const ExrPart& part) {
    const ExrSelection sel = selectExrLayer(part, args.layer);
    LayeredImage img = readExrChannels(args.file, part, sel.channels, args.maxPixels);
    if (sel.colour) {
        if (!img.find(sel.prefix + "A"))
            img.addChannel(sel.prefix + "A", 1.0f); // no alpha: opaque
        writeImagePng(img, args.png, {0.0, 0.0, 0.0}, sel.prefix);
        return "colour layer " + (sel.prefix.empty() ? std::string("RGBA") : args.layer);
    }
    const std::string& name = sel.channels.front()->canonical;
    MetricPngOptions mo;
    mo.map = name.rfind("diff.", 0) == 0 ? ColorMapKind::Diverging : parseColorMap(args.colormap);
    mo.title = name;
    writeMetricPng(img, name, args.png, mo);
    return "channel " + name + " (" + colorMapName(mo.map) + ")";
}

int runInspect(const InspectArgs& args) {
    // Everything that needs no file, first.
    if (!args.png.empty())
        checkOutputPath(args.png, "--png", ".png");
    if (args.png.empty() != args.layer.empty())
        throw InputError("", args.png.empty() ? "--layer" : "--png",
                         args.png.empty() ? args.layer : args.png,
                         "--layer L and --png OUT.png go together (the channel or colour layer "
                         "to write, and where)");
    parseColorMap(args.colormap);
    if (args.maxPixels < 1)
        throw InputError("", "--max-pixels", std::to_string(args.maxPixels), "must be >= 1");
    std::optional<std::array<int, 2>> pixel;
    if (!args.pixel.empty()) {
        const auto xy = parseInts(args.pixel, 2, "--pixel", "x,y");
        if (xy[0] < INT32_MIN || xy[0] > INT32_MAX || xy[1] < INT32_MIN || xy[1] > INT32_MAX)
            throw InputError("", "--pixel", args.pixel, "outside the image");
        pixel = std::array<int, 2>{int(xy[0]), int(xy[1])};
    }

    // Statistics only for the listing (not for a pixel or a PNG) and unless --no-stats.
    const bool listing = !pixel && args.png.empty();
    const ExrInspection info = inspectExr(args.file, listing && !args.noStats);
    if (args.part < 0 || args.part >= int(info.parts.size()))
        throw InputError(args.file, "--part", std::to_string(args.part),
                         "the file has " + std::to_string(info.parts.size()) + " part(s)");
    const ExrPart& part = info.parts[size_t(args.part)];

    nlohmann::json j = toJson(info);
    std::vector<ExrPixelValue> values;
    if (pixel) {
        // In the order of the listing: layer by layer, R, G, B, A first.
        std::vector<ExrPixelValue> stored =
            readExrPixel(args.file, args.part, (*pixel)[0], (*pixel)[1]);
        for (const ExrLayer& l : part.layers)
            for (const auto* group : {&l.colour, &l.others})
                for (const std::string& name : *group)
                    for (const ExrPixelValue& pv : stored)
                        if (pv.canonical == name)
                            values.push_back(pv);
        nlohmann::json v = nlohmann::json::array();
        for (const ExrPixelValue& pv : values) {
            nlohmann::json e = {{"name", pv.canonical}, {"type", pv.type}};
            e["value"] = pv.sampled && std::isfinite(pv.value)
                             ? nlohmann::json(pv.value)
                             : nlohmann::json(pv.sampled ? valueText(pv.value, pv.type) : "");
            if (pv.canonical != pv.name)
                e["stored_as"] = pv.name;
            v.push_back(e);
        }
        j["pixel"] = {{"part", args.part}, {"x", (*pixel)[0]}, {"y", (*pixel)[1]}, {"values", v}};
    }
    std::vector<std::string> written;
    std::string what;
    if (!args.png.empty()) {
        what = writeLayerPng(args, part);
        written.push_back(args.png);
    }
    j["outputs"] = written;

    if (args.json) {
        std::cout << j.dump(2) << "\n";
        return 0;
    }
    if (args.quiet)
        return 0;
    if (listing) {
        std::printf("%s: %zu part%s\n", info.file.c_str(), info.parts.size(),
                    info.parts.size() == 1 ? "" : "s");
        for (const ExrPart& p : info.parts)
            printPart(p, !args.noStats);
    }
    if (pixel) {
        std::printf("%s, part %d, pixel (%d,%d):\n", info.file.c_str(), args.part, (*pixel)[0],
                    (*pixel)[1]);
        for (const ExrPixelValue& pv : values) {
            const std::string stored =
                pv.canonical != pv.name ? "  (stored as " + pv.name + ")" : "";
            std::printf("  %-22s %-6s %s%s\n", pv.canonical.c_str(), pv.type.c_str(),
                        pv.sampled ? valueText(pv.value, pv.type).c_str()
                                   : "(subsampled: not read)",
                        stored.c_str());
        }
    }
    for (const auto& w : written)
        std::printf("Wrote %s: %s\n", w.c_str(), what.c_str());
    return 0;
}

} // namespace

Command addInspectCommand(CLI::App& app, const GlobalOptions&) {
    auto* cmd = app.add_subcommand(
        "inspect", "Layers, attributes, statistics and pixel values of any OpenEXR file");
    auto args = std::make_shared<InspectArgs>();
    cmd->add_option("file", args->file, "The EXR file")->required();
    cmd->add_option("--part", args->part, "The part that --pixel and --png read");
    cmd->add_option("--pixel", args->pixel,
                    "Print every channel's value at pixel x,y (OpenEXR pixel space: the data "
                    "window's coordinates; y = 0 is the top row of dvrx's images)");
    cmd->add_option("--layer", args->layer,
                    "What --png writes: a channel (e.g. metrics.ncells, diff.A) or a colour layer "
                    "(e.g. a, b; RGBA for the base layer)");
    cmd->add_option("--png", args->png, "Write --layer as a PNG (a colour map with a colour bar)");
    cmd->add_option("--colormap", args->colormap,
                    "rainbow, grey, viridis or diverging (diff.* channels always diverging)");
    cmd->add_option("--max-pixels", args->maxPixels, "Largest image --png may read (pixels)");
    cmd->add_flag("--no-stats", args->noStats, "List layers and attributes without statistics");
    cmd->add_flag("--json", args->json, "Machine-readable output on stdout");
    cmd->add_flag("--quiet", args->quiet, "No text output");
    return [args]() { return runInspect(*args); };
}

} // namespace dvrx::app
