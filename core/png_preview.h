#pragma once
/// \file png_preview.h
/// PNG previews people look at (SPEC §7): the rendered image over a background, and metric
/// maps through a colour map with a labelled colour bar.

#include <filesystem>
#include <string>
#include <vector>

#include "core/colormap.h"
#include "core/layered_image.h"

namespace dvrx {

/// Composite premultiplied R,G,B,A over `background` (linear values, clamped to [0,1], written
/// as sRGB-encoded 8-bit) and write a PNG. Atomic like writeExr.
void writeImagePng(const LayeredImage& image, const std::filesystem::path& path,
                   const std::array<double, 3>& background = {0.0, 0.0, 0.0},
                   const std::string& prefix = "");

struct MetricPngOptions {
    ColorMapKind map = ColorMapKind::Rainbow;
    /// Value range mapped to the colour map ends; when lo == hi it is taken from the data
    /// (for Diverging: symmetric ±max|v|).
    double lo = 0.0, hi = 0.0;
    std::string title;    ///< printed above the colour bar, e.g. "ncells"
    bool colorBar = true; ///< append a vertical colour bar with min/max labels
};

/// Write one channel through a colour map, with a colour bar and labels, as PNG.
void writeMetricPng(const LayeredImage& image, const std::string& channel,
                    const std::filesystem::path& path, const MetricPngOptions& options);

} // namespace dvrx
