#include "io/volume_info.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include <stb_image_write.h>

#include "core/error.h"
#include "io/exr.h"
#include "io/font_easy.h"

namespace dvrx {

size_t Histogram::binOf(double v) const {
    const size_t n = counts.size();
    if (n <= 1 || !(hi > lo))
        return 0;
    const double f = (v - lo) / (hi - lo) * double(n);
    if (!(f > 0.0))
        return 0;
    return std::min(n - 1, size_t(f));
}

VolumeInfo volumeInfo(const Grid& grid, int bins) {
    if (bins < 1 || bins > 4096)
        throw InputError("", "--bins", std::to_string(bins), "expected 1 ... 4096 bins");
    VolumeInfo info;
    info.source = grid.provenance().source;
    info.dtype = grid.provenance().dtype;
    info.sha256 = grid.provenance().sha256;
    info.dims = grid.dims();
    info.spacing = grid.spacing();
    info.origin = grid.origin();
    info.voxels = grid.vertexCount();
    const auto [lo, hi] = grid.valueRange();
    info.min = lo;
    info.max = hi;
    info.histogram.lo = lo;
    info.histogram.hi = hi;
    info.histogram.counts.assign(size_t(bins), 0);
    double sum = 0;
    for (float v : grid.values()) {
        sum += v;
        ++info.histogram.counts[info.histogram.binOf(v)];
    }
    info.mean = info.voxels ? sum / double(info.voxels) : 0.0;
    return info;
}

TfCoverage tfCoverage(const TransferFunction& tf, const Grid& grid) {
    TfCoverage c;
    const auto [lo, hi] = grid.valueRange();
    c.lo = lo;
    c.hi = hi;
    c.sigmaMax = tf.maxSigma(lo, hi);
    if (!(hi > lo)) {
        const bool on = tf(lo).sigma > 0.0;
        c.rangeShare = on ? 1.0 : 0.0;
        c.voxelShare = on ? 1.0 : 0.0;
        if (on)
            c.intervals.push_back({lo, hi});
        return c;
    }
    // Between two consecutive breakpoints (control values inside the range, and its ends) σ is
    // linear and ≥ 0, so it is > 0 on the whole open piece exactly when it is > 0 at the middle.
    std::vector<double> cuts = {c.lo};
    for (double v : tf.controlValues())
        if (v > c.lo && v < c.hi)
            cuts.push_back(v);
    cuts.push_back(c.hi);
    double covered = 0;
    for (size_t i = 0; i + 1 < cuts.size(); ++i) {
        const double a = cuts[i], b = cuts[i + 1];
        if (!(tf(0.5 * (a + b)).sigma > 0.0))
            continue;
        covered += b - a;
        if (!c.intervals.empty() && c.intervals.back().second == a)
            c.intervals.back().second = b;
        else
            c.intervals.push_back({a, b});
    }
    c.rangeShare = covered / (c.hi - c.lo);
    int64_t on = 0;
    for (float v : grid.values())
        on += tf(v).sigma > 0.0 ? 1 : 0;
    c.voxelShare = grid.vertexCount() ? double(on) / double(grid.vertexCount()) : 0.0;
    return c;
}

namespace {

double roundSignificant(double v, int digits) {
    char b[48];
    std::snprintf(b, sizeof b, "%.*g", digits, v);
    return std::strtod(b, nullptr);
}

} // namespace

PresetSuggestion suggestPreset(const VolumeInfo& info, const Grid& grid) {
    PresetSuggestion s;
    s.preset = "grey-ramp";
    s.lo = info.min;
    s.hi = info.max;
    const Histogram& h = info.histogram;
    const double lowShare =
        info.voxels && !h.counts.empty() ? double(h.counts.front()) / double(info.voxels) : 0.0;
    char share[32];
    std::snprintf(share, sizeof share, "%.0f%%", 100.0 * lowShare);
    if (h.counts.size() > 1 && info.max > info.min && lowShare >= 0.25) {
        s.lo = info.min + h.binWidth();
        s.reason = std::string("the lowest bin holds ") + share +
                   " of the voxels (a background); the range starts above it, so the "
                   "background stays transparent";
    } else {
        s.reason = "the whole value range (no bin at the low end dominates: lowest bin " +
                   std::string(share) + " of the voxels)";
    }
    // Four significant digits are plenty for a TF's range and read better in a scene file.
    s.lo = roundSignificant(s.lo, 4);
    s.hi = roundSignificant(s.hi, 4);
    s.sceneTf = {{"preset", s.preset}, {"range", {s.lo, s.hi}}};
    const double high = s.hi > s.lo ? s.hi : s.lo + 1.0;
    for (const std::string& name : TransferFunction::presetNames()) {
        const TransferFunction tf = TransferFunction::preset(name, s.lo, high, 1.0);
        s.voxelShares.emplace_back(name, tfCoverage(tf, grid).voxelShare);
    }
    return s;
}

nlohmann::json toJson(const VolumeInfo& i) {
    return {{"source", i.source},
            {"dtype", i.dtype},
            {"sha256", i.sha256},
            {"dims", {i.dims.x, i.dims.y, i.dims.z}},
            {"spacing", {i.spacing.x, i.spacing.y, i.spacing.z}},
            {"origin", {i.origin.x, i.origin.y, i.origin.z}},
            {"voxels", i.voxels},
            {"min", i.min},
            {"max", i.max},
            {"mean", i.mean},
            {"histogram",
             {{"lo", i.histogram.lo},
              {"hi", i.histogram.hi},
              {"bin_width", i.histogram.binWidth()},
              {"counts", i.histogram.counts}}}};
}

nlohmann::json toJson(const TfCoverage& c) {
    nlohmann::json intervals = nlohmann::json::array();
    for (const auto& [a, b] : c.intervals)
        intervals.push_back({a, b});
    return {{"range", {c.lo, c.hi}},
            {"range_share", c.rangeShare},
            {"voxel_share", c.voxelShare},
            {"sigma_max", c.sigmaMax},
            {"intervals", intervals}};
}

nlohmann::json toJson(const PresetSuggestion& s) {
    nlohmann::json shares = nlohmann::json::object();
    for (const auto& [name, share] : s.voxelShares)
        shares[name] = share;
    return {{"preset", s.preset},
            {"range", {s.lo, s.hi}},
            {"reason", s.reason},
            {"transfer_function", s.sceneTf},
            {"voxel_shares", shares}};
}

// --- The histogram PNG --------------------------------------------------------------------------

namespace {

using detail::Rgb8;
constexpr Rgb8 kHistBackground = {48, 48, 48};
constexpr Rgb8 kHistText = {255, 255, 255};
constexpr Rgb8 kHistAxis = {200, 200, 200};
constexpr Rgb8 kHistBar = {110, 170, 255};
constexpr Rgb8 kHistBarClear = {105, 105, 105};
constexpr Rgb8 kHistSigma = {255, 150, 40};
constexpr int kHistWidth = 640, kHistHeight = 400, kHistScale = 2;

std::string histLabel(double v) {
    if (v == 0.0)
        return "0";
    char b[32];
    std::snprintf(b, sizeof b, "%.4g", v);
    return b;
}

/// The bar height in rows of a bin of `count`.
int histBarRows(int64_t count, int64_t countMax, int plotRows, bool logScale) {
    if (count <= 0 || countMax <= 0)
        return 0;
    const double f = logScale ? std::log1p(double(count)) / std::log1p(double(countMax))
                              : double(count) / double(countMax);
    return std::clamp(int(std::ceil(f * double(plotRows) - 1e-9)), 1, plotRows);
}

int histBinX(const HistogramPngLayout& l, size_t b, size_t bins) {
    return l.plotX0 + int(int64_t(b) * (l.plotX1 - l.plotX0) / int64_t(bins));
}

} // namespace

HistogramPngLayout histogramPngLayout(const Histogram& h, const HistogramPngOptions&) {
    HistogramPngLayout l;
    l.width = kHistWidth;
    l.height = kHistHeight;
    l.plotX0 = 100;
    l.plotX1 = kHistWidth - 24;
    l.plotY0 = 72; // below the title (row 8) and the count axis's name (row 36)
    l.plotY1 = kHistHeight - 64;
    l.countMax = h.counts.empty() ? 0 : *std::max_element(h.counts.begin(), h.counts.end());
    return l;
}

void writeHistogramPng(const Histogram& h, const std::filesystem::path& path,
                       const HistogramPngOptions& options) {
    if (h.counts.empty())
        throw InputError("", "--bins", "0", "a histogram needs at least one bin");
    const HistogramPngLayout l = histogramPngLayout(h, options);
    const int s = kHistScale;
    detail::RgbCanvas canvas(l.width, l.height, kHistBackground);
    const size_t bins = h.counts.size();
    const int rows = l.plotY1 - l.plotY0;
    const double sigmaMax = options.tf ? options.tf->maxSigma(h.lo, h.hi) : 0.0;

    // Bars: grey where the TF is transparent over the whole bin, else blue.
    for (size_t b = 0; b < bins; ++b) {
        const int x0 = histBinX(l, b, bins), x1 = histBinX(l, b + 1, bins);
        const int n = histBarRows(h.counts[b], l.countMax, rows, options.logScale);
        const double v0 = h.lo + double(b) * h.binWidth(), v1 = v0 + h.binWidth();
        const bool clear = options.tf && options.tf->maxSigma(v0, v1) <= 0.0;
        // One column of gap between bars when they are wide enough to show it.
        canvas.fillRect(x0, l.plotY1 - n, x1 - (x1 - x0 > 3 ? 1 : 0), l.plotY1,
                        clear ? kHistBarClear : kHistBar);
    }
    // σ(v)/σ_max over the bars, one point per column joined vertically.
    if (options.tf && sigmaMax > 0.0) {
        int previous = -1;
        for (int x = l.plotX0; x < l.plotX1; ++x) {
            const double v =
                h.lo + (double(x - l.plotX0) + 0.5) / double(l.plotX1 - l.plotX0) * (h.hi - h.lo);
            const double f = std::clamp((*options.tf)(v).sigma / sigmaMax, 0.0, 1.0);
            const int y = l.plotY1 - 1 - int(std::lround(f * double(rows - 1)));
            const int from = previous < 0 ? y : std::min(previous, y);
            const int to = previous < 0 ? y : std::max(previous, y);
            canvas.fillRect(x, from - 1, x + 1, to + 2, kHistSigma);
            previous = y;
        }
    }
    // Axes, ticks and labels.
    canvas.fillRect(l.plotX0 - 2, l.plotY0, l.plotX0, l.plotY1 + 2, kHistAxis);
    canvas.fillRect(l.plotX0 - 2, l.plotY1, l.plotX1, l.plotY1 + 2, kHistAxis);
    const int cap = detail::textCapHeight(s);
    const double values[3] = {h.lo, 0.5 * (h.lo + h.hi), h.hi};
    const int valueX[3] = {l.plotX0, (l.plotX0 + l.plotX1) / 2, l.plotX1 - 1};
    for (int k = 0; k < 3; ++k) {
        canvas.fillRect(valueX[k], l.plotY1 + 2, valueX[k] + 2, l.plotY1 + 8, kHistAxis);
        const std::string t = histLabel(values[k]);
        const int w = detail::textWidth(t, s);
        const int x = std::clamp(valueX[k] - w / 2, 0, l.width - w);
        detail::drawText(canvas, x, l.plotY1 + 12, t, s, kHistText);
    }
    const std::string valueName = "value";
    detail::drawText(canvas, (l.plotX0 + l.plotX1 - detail::textWidth(valueName, s)) / 2,
                     l.plotY1 + 16 + 2 * cap, valueName, s, kHistText);
    const int64_t counts[3] = {0, l.countMax / 2, l.countMax};
    for (int k = 0; k < 3; ++k) {
        // With the log scale the middle tick is where log(1 + c) is half of the top's.
        int y = l.plotY1 - 1 - k * (rows - 1) / 2;
        std::string t = std::to_string(counts[k]);
        if (k == 1 && options.logScale) {
            const double mid = std::expm1(0.5 * std::log1p(double(l.countMax)));
            t = histLabel(std::round(mid));
        }
        canvas.fillRect(l.plotX0 - 8, y, l.plotX0 - 2, y + 2, kHistAxis);
        detail::drawText(canvas, l.plotX0 - 12 - detail::textWidth(t, s), y - cap / 2, t, s,
                         kHistText);
    }
    detail::drawText(canvas, 8, 8, options.title, s, kHistText);
    const std::string countName = options.logScale ? "voxels (log)" : "voxels";
    detail::drawText(canvas, 8, 36, countName, s, kHistText);
    if (options.tf) {
        const std::string legend = "sigma / max sigma";
        detail::drawText(canvas, l.width - 8 - detail::textWidth(legend, s), 36, legend, s,
                         kHistSigma);
    }

    writeFileAtomically(path, [&](const std::filesystem::path& tmp) {
        if (!stbi_write_png(tmp.c_str(), canvas.width, canvas.height, 3, canvas.rgb.data(),
                            canvas.width * 3))
            throw InputError("", "--png", path.string(), "cannot write PNG file");
    });
}

} // namespace dvrx
