// `dvrx info VOLUME|SCENE`: what a volume holds, to set a transfer function for one's own data
// (SPEC §8): dims, stored type, spacing, origin, value range, mean, a histogram (text bars;
// `--png` with axes and labels); for a scene also how much of that range and of the voxels its
// TF makes non-transparent; and a suggested preset with the scene line to paste. The work is
// io/volume_info.h's; this file parses, loads and presents.

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

#include "apps/cli_common.h"
#include "apps/commands.h"
#include "core/error.h"
#include "core/progress.h"
#include "io/volume_info.h"
#include "io/volume_io.h"

namespace dvrx::app {
namespace {

struct InfoArgs {
    std::string input;
    std::string dims;  ///< raw: "NX,NY,NZ"
    std::string dtype; ///< raw
    int bins = 32;
    bool logScale = false;
    std::string png;
    std::optional<double> nanAs;
    int64_t maxVoxels = int64_t(1) << 30;
    bool json = false;
    bool quiet = false;
};

std::string infoNum(double v) {
    char b[40];
    std::snprintf(b, sizeof b, "%.6g", v);
    return b;
}

std::string infoPercent(double share) {
    char b[40];
    std::snprintf(b, sizeof b, "%.1f%%", 100.0 * share);
    return b;
}

/// A scene is a JSON file with a "volume" key; any other input is a volume file.
bool isSceneFile(const std::filesystem::path& p) {
    if (p.extension() != ".json")
        return false;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(p, ec))
        throw InputError(p.string(), "", "", "file not found");
    std::ifstream f(p);
    const nlohmann::json j = nlohmann::json::parse(f, nullptr, false);
    if (j.is_discarded())
        return true; // loadScene names the JSON error
    if (!j.is_object() || !j.contains("volume"))
        throw InputError(p.string(), "", "",
                         "not a scene (no \"volume\" key); for a raw volume with this sidecar "
                         "give the data file itself (e.g. " +
                             p.stem().string() + ".raw)");
    return true;
}

Grid loadInfoVolume(const InfoArgs& args) {
    VolumeFileRequest req;
    req.file = args.input;
    if (!args.dims.empty()) {
        const auto d = parseInts(args.dims, 3, "--dims", "NX,NY,NZ");
        for (long long v : d)
            if (v < 2 || v > (1LL << 30))
                throw InputError("", "--dims", args.dims, "every dim must lie in 2 ... 2^30");
        req.dims = glm::ivec3(int(d[0]), int(d[1]), int(d[2]));
    }
    if (!args.dtype.empty())
        req.dtype = args.dtype;
    req.nanAs = args.nanAs;
    req.limits.maxVoxels = args.maxVoxels;
    try {
        return loadVolumeFile(req);
    } catch (const InputError& e) {
        // The reader speaks in scene terms (volume.dims); on the command line they are options.
        if (e.field() == "volume.dims" || e.field() == "volume.dtype")
            throw InputError(e.file(), e.field() == "volume.dims" ? "--dims" : "--dtype", e.value(),
                             e.value().empty()
                                 ? "a raw volume needs dims and dtype: give --dims NX,NY,NZ and "
                                   "--dtype T, or put a sidecar " +
                                       req.file.stem().string() + ".json next to it"
                                 : e.reason());
        throw;
    }
}

void printHistogram(const Histogram& h, int64_t voxels, bool logScale) {
    const int64_t top = *std::max_element(h.counts.begin(), h.counts.end());
    constexpr int kBar = 40;
    std::printf("histogram (%zu bins of width %s%s):\n", h.counts.size(),
                infoNum(h.binWidth()).c_str(), logScale ? ", bars on a log scale" : "");
    for (size_t b = 0; b < h.counts.size(); ++b) {
        const double v0 = h.lo + double(b) * h.binWidth();
        const double v1 = b + 1 == h.counts.size() ? h.hi : v0 + h.binWidth();
        const int64_t c = h.counts[b];
        const double f = top <= 0 || c <= 0 ? 0.0
                         : logScale         ? std::log1p(double(c)) / std::log1p(double(top))
                                            : double(c) / double(top);
        const int n = int(std::lround(f * kBar));
        std::string bar(size_t(n), '#');
        if (c > 0 && n == 0)
            bar = "."; // a few voxels, less than one character
        std::printf("  [%11s, %11s%c %10lld %6s  %s\n", infoNum(v0).c_str(), infoNum(v1).c_str(),
                    b + 1 == h.counts.size() ? ']' : ')', (long long)c,
                    infoPercent(voxels ? double(c) / double(voxels) : 0.0).c_str(), bar.c_str());
    }
}

int runInfo(const InfoArgs& args, const GlobalOptions&) {
    // Everything that needs no file, first.
    if (args.bins < 1 || args.bins > 4096)
        throw InputError("", "--bins", std::to_string(args.bins), "expected 1 ... 4096 bins");
    if (!args.png.empty())
        checkOutputPath(args.png, "--png", ".png");
    if (args.maxVoxels < 8)
        throw InputError("", "--max-voxels", std::to_string(args.maxVoxels), "must be >= 8");
    if (args.nanAs && !std::isfinite(*args.nanAs))
        throw InputError("", "--nan-as", std::to_string(*args.nanAs), "must be a finite number");

    const bool scene = isSceneFile(args.input);
    if (scene && (!args.dims.empty() || !args.dtype.empty()))
        throw InputError("", args.dims.empty() ? "--dtype" : "--dims",
                         args.dims.empty() ? args.dtype : args.dims,
                         "for a volume file; a scene gives them in volume.dims / volume.dtype");
    const bool notice = !args.json && !args.quiet;
    std::optional<Scene> s;
    Grid grid;
    {
        SlowStepNotice loading("dvrx: loading volume " + args.input, notice, slowNoticeDelay());
        if (scene) {
            SceneOverrides ov;
            ov.nanAs = args.nanAs;
            ov.limits.maxVoxels = args.maxVoxels;
            s = loadScene(args.input, ov);
        } else {
            grid = loadInfoVolume(args);
        }
    }
    const Grid& g = s ? s->grid : grid;
    const VolumeInfo info = volumeInfo(g, args.bins);
    const PresetSuggestion suggestion = suggestPreset(info, g);
    std::optional<TfCoverage> coverage;
    if (s)
        coverage = tfCoverage(s->tf, g);

    std::vector<std::string> written;
    if (!args.png.empty()) {
        HistogramPngOptions po;
        po.title = (s ? s->name : std::filesystem::path(args.input).filename().string()) + ": " +
                   std::to_string(args.bins) + " bins";
        po.logScale = args.logScale;
        po.tf = s ? &s->tf : nullptr;
        writeHistogramPng(info.histogram, args.png, po);
        written.push_back(args.png);
    }

    if (args.json) {
        nlohmann::json j = {{"input", args.input},
                            {"kind", scene ? "scene" : "volume"},
                            {"volume", toJson(info)},
                            {"suggested_preset", toJson(suggestion)},
                            {"outputs", written}};
        if (coverage)
            j["tf_coverage"] = toJson(*coverage);
        std::cout << j.dump(2) << "\n";
        return 0;
    }
    if (args.quiet)
        return 0;
    std::printf("%s (%s): %s\n", args.input.c_str(), scene ? "scene" : "volume",
                info.source.c_str());
    std::printf("  dims         %d x %d x %d (%lld voxels), stored as %s\n", info.dims.x,
                info.dims.y, info.dims.z, (long long)info.voxels, info.dtype.c_str());
    std::printf("  spacing      %s, %s, %s\n", infoNum(info.spacing.x).c_str(),
                infoNum(info.spacing.y).c_str(), infoNum(info.spacing.z).c_str());
    std::printf("  origin       %s, %s, %s\n", infoNum(info.origin.x).c_str(),
                infoNum(info.origin.y).c_str(), infoNum(info.origin.z).c_str());
    std::printf("  value range  %s ... %s (mean %s)\n", infoNum(info.min).c_str(),
                infoNum(info.max).c_str(), infoNum(info.mean).c_str());
    if (!info.sha256.empty())
        std::printf("  sha256       %s\n", info.sha256.c_str());
    printHistogram(info.histogram, info.voxels, args.logScale);
    if (coverage) {
        std::string where;
        for (const auto& [a, b] : coverage->intervals)
            where += (where.empty() ? "" : ", ") + infoNum(a) + " ... " + infoNum(b);
        std::printf("transfer function of the scene: sigma > 0 on %s of the value range%s, on "
                    "%s of the voxels; largest sigma %s\n",
                    infoPercent(coverage->rangeShare).c_str(),
                    where.empty() ? "" : (" (" + where + ")").c_str(),
                    infoPercent(coverage->voxelShare).c_str(), infoNum(coverage->sigmaMax).c_str());
        if (coverage->voxelShare == 0.0)
            std::printf("  every voxel is transparent under this TF: the image will be empty\n");
    }
    std::printf("suggested preset: %s over [%s, %s]: %s\n", suggestion.preset.c_str(),
                infoNum(suggestion.lo).c_str(), infoNum(suggestion.hi).c_str(),
                suggestion.reason.c_str());
    std::printf("  scene line:  \"transfer_function\": %s\n", suggestion.sceneTf.dump().c_str());
    std::string shares;
    for (const auto& [name, share] : suggestion.voxelShares)
        shares += (shares.empty() ? "" : ", ") + name + " " + infoPercent(share);
    std::printf("  voxels with sigma > 0 over that range: %s\n", shares.c_str());
    for (const auto& w : written)
        std::printf("Wrote %s\n", w.c_str());
    return 0;
}

} // namespace

Command addInfoCommand(CLI::App& app, const GlobalOptions& g) {
    auto* cmd = app.add_subcommand(
        "info", "Dims, type, spacing, value range and histogram of a volume or a scene's volume");
    auto args = std::make_shared<InfoArgs>();
    cmd->add_option("input", args->input,
                    "A volume file (any format of `dvrx list`) or a scene (JSON with a volume)")
        ->required();
    cmd->add_option("--dims", args->dims, "Raw volume without a sidecar: NX,NY,NZ");
    cmd->add_option("--dtype", args->dtype, "Raw volume without a sidecar: uint8, int16, ...");
    cmd->add_option("--bins", args->bins, "Histogram bins");
    cmd->add_flag("--log", args->logScale, "Histogram bars on a log scale");
    cmd->add_option("--png", args->png, "Write the histogram as a PNG with axes and labels");
    cmd->add_option("--nan-as", args->nanAs, "Map NaN/Inf samples in the data to this value");
    cmd->add_option("--max-voxels", args->maxVoxels, "Largest volume to read (samples)");
    cmd->add_flag("--json", args->json, "Machine-readable output on stdout");
    cmd->add_flag("--quiet", args->quiet, "No text output");
    return [args, &g]() { return runInfo(*args, g); };
}

} // namespace dvrx::app
