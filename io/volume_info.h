#pragma once
/// \file volume_info.h
/// What a volume holds, for choosing a transfer function without another program (`dvrx info`,
/// SPEC §8): dims, stored type, spacing, origin, value range and mean, a histogram; for a
/// scene also how much of that range and of the voxels its TF makes non-transparent (σ > 0),
/// and a suggested preset with the scene line to paste. The histogram as a PNG with axes and
/// labels (stb, io/font_easy.h like the metric PNGs).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/grid.h"
#include "core/transfer_function.h"

namespace dvrx {

/// Voxel counts in `counts.size()` bins of equal width over [lo, hi]: bin b holds the values
/// v with lo + b·w ≤ v < lo + (b+1)·w (w = (hi − lo)/bins); the last bin also holds v = hi.
/// A constant volume (lo == hi) has every voxel in bin 0.
struct Histogram {
    double lo = 0, hi = 0;
    std::vector<int64_t> counts;
    double binWidth() const { return counts.empty() ? 0.0 : (hi - lo) / double(counts.size()); }
    /// The bin of a value in [lo, hi] (values outside are clamped to the end bins).
    size_t binOf(double v) const;
};

struct VolumeInfo {
    std::string source; ///< file path or "generator:NAME"
    std::string dtype;  ///< as stored in the file (uint8, int16, float32, ...)
    std::string sha256; ///< of the payload as stored
    glm::ivec3 dims{0};
    glm::dvec3 spacing{1.0}, origin{0.0};
    int64_t voxels = 0;
    double min = 0, max = 0, mean = 0; ///< over every sample (float32 as read, mean in float64)
    Histogram histogram;
};

/// Dims, type, geometry, range, mean and a histogram of `bins` bins (bins ≥ 1; InputError
/// naming "--bins" otherwise).
VolumeInfo volumeInfo(const Grid& grid, int bins);

/// How much of [lo, hi] a TF makes non-transparent.
struct TfCoverage {
    double lo = 0, hi = 0;
    /// The share of [lo, hi] where σ(v) > 0 (its length over hi − lo; for lo == hi, 1 when
    /// σ(lo) > 0, else 0). Exact: σ is linear between control values.
    double rangeShare = 0;
    double voxelShare = 0; ///< the share of the voxels whose value has σ > 0
    double sigmaMax = 0;   ///< the largest σ over [lo, hi]
    /// The maximal intervals of [lo, hi] where σ > 0 (ends included or not, as σ says).
    std::vector<std::pair<double, double>> intervals;
};

/// The coverage of `tf` over the grid's value range and its voxels.
TfCoverage tfCoverage(const TransferFunction& tf, const Grid& grid);

/// A preset TF for this volume and why, with the scene's `transfer_function` object to paste.
struct PresetSuggestion {
    std::string preset; ///< one of TransferFunction::presetNames()
    double lo = 0, hi = 0;
    std::string reason;
    nlohmann::json sceneTf; ///< {"preset": NAME, "range": [lo, hi]}
    /// Every preset over [lo, hi] and the share of the voxels it makes non-transparent.
    std::vector<std::pair<std::string, double>> voxelShares;
};

/// `grey-ramp` (the default of the web workbench and Python) over the value range, or — when
/// the lowest bin of the histogram holds at least a quarter of the voxels (a background: air,
/// empty space) — over [that bin's upper edge, max], so that the background is transparent
/// (a preset's σ is 0 below its range). The range's ends are rounded to 4 significant digits.
PresetSuggestion suggestPreset(const VolumeInfo& info, const Grid& grid);

/// {"source", "dtype", "sha256", "dims", "spacing", "origin", "voxels", "min", "max", "mean",
/// "histogram": {"lo", "hi", "bin_width", "counts"}}.
nlohmann::json toJson(const VolumeInfo& info);
/// {"range": [lo, hi], "range_share", "voxel_share", "sigma_max", "intervals": [[a, b], ...]}.
nlohmann::json toJson(const TfCoverage& coverage);
/// {"preset", "range", "reason", "transfer_function", "voxel_shares": {NAME: share}}.
nlohmann::json toJson(const PresetSuggestion& suggestion);

/// Where writeHistogramPng puts things (pixels, origin top left).
struct HistogramPngLayout {
    int width = 0, height = 0;
    /// The plot area [plotX0, plotX1) × [plotY0, plotY1): bin b covers the columns
    /// [plotX0 + b·(plotX1 − plotX0)/bins, plotX0 + (b+1)·(plotX1 − plotX0)/bins) (integer
    /// division); a bar of count c rises from the row plotY1 − 1 up ceil(c / countMax ·
    /// (plotY1 − plotY0)) rows (with `logScale`: log(1 + c) / log(1 + countMax)).
    int plotX0 = 0, plotY0 = 0, plotX1 = 0, plotY1 = 0;
    int64_t countMax = 0; ///< the count at the top of the plot (the largest bin)
};

struct HistogramPngOptions {
    std::string title;
    bool logScale = false;
    /// With a TF: its σ(v)/σ_max drawn over the bars as a line, and the bins where σ = 0
    /// shaded darker.
    const TransferFunction* tf = nullptr;
};

HistogramPngLayout histogramPngLayout(const Histogram& h, const HistogramPngOptions& options);

/// The histogram as a PNG of 640×400 pixels: bars, the value axis (lo, middle, hi), the count
/// axis (0, half, the largest count), axis names and the title. Atomic like writeExr.
void writeHistogramPng(const Histogram& h, const std::filesystem::path& path,
                       const HistogramPngOptions& options);

} // namespace dvrx
