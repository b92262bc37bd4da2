#pragma once
/// \file png_preview.h
/// PNG previews people look at (SPEC §7): the rendered image over a background, and metric
/// maps through a colour map with a labelled colour bar.

#include <array>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "core/layered_image.h"
#include "io/colormap.h"
#include "io/exr.h"
#include "io/rgb_picture.h"

namespace dvrx {

/// Composite premultiplied R,G,B,A over `background` (linear values, clamped to [0,1], written
/// as sRGB-encoded 8-bit) and write a PNG. Atomic like writeExr.
void writeImagePng(const LayeredImage& image, const std::filesystem::path& path,
                   const std::array<double, 3>& background = {0.0, 0.0, 0.0},
                   const std::string& prefix = "");

/// The same PNG as bytes (the web workbench sends them without a file).
std::string encodeImagePng(const LayeredImage& image,
                           const std::array<double, 3>& background = {0.0, 0.0, 0.0},
                           const std::string& prefix = "");

struct MetricPngOptions {
    ColorMapKind map = ColorMapKind::Rainbow;
    /// Value range mapped to the colour map ends; when lo == hi it is taken from the data
    /// (for Diverging: symmetric ±max|v|).
    double lo = 0.0, hi = 0.0;
    std::string title;    ///< printed above the colour bar, e.g. "ncells"
    bool colorBar = true; ///< append a vertical colour bar with min/max labels
    /// The panel right of the image is at least this wide (pixels; its labels and title set the
    /// natural width). alignMetricPngWidths sets it so that the PNGs of one run share a width.
    int minPanelWidth = 0;
};

/// Write one channel through a colour map, with a colour bar and labels, as PNG.
void writeMetricPng(const LayeredImage& image, const std::string& channel,
                    const std::filesystem::path& path, const MetricPngOptions& options);

/// The same PNG as bytes.
std::string encodeMetricPng(const LayeredImage& image, const std::string& channel,
                            const MetricPngOptions& options);

/// Where writeMetricPng puts things, in pixels of the PNG (origin top left), and the value
/// range it maps. The image sits at the top left; with `colorBar` a dark panel to its right
/// holds the title, the bar and its labels, and the PNG is at least tall enough for a 128 px
/// bar (rows below a shorter image are panel colour).
struct MetricPngLayout {
    int width = 0, height = 0; ///< the whole PNG
    int scale = 1;             ///< text scale: 2 for images of 256 px or more, else 1
    /// The colour bar covers [barX0, barX1) × [barY0, barY1): its top row shows `hi`
    /// (colour map at 1), its bottom row `lo` (colour map at 0). All 0 without a bar.
    int barX0 = 0, barY0 = 0, barX1 = 0, barY1 = 0;
    double lo = 0.0, hi = 1.0; ///< the values mapped to the colour map's ends
};

/// The layout and resolved range writeMetricPng uses for this channel and these options.
/// Throws InputError when the channel is missing.
MetricPngLayout metricPngLayout(const LayeredImage& image, const std::string& channel,
                                const MetricPngOptions& options);

/// The pixels writeImagePng and writeMetricPng write, as a picture (the frames of an animated
/// GIF, io/gif.h). Throws InputError when a channel is missing or the image is empty.
RgbPicture imagePicture(const LayeredImage& image,
                        const std::array<double, 3>& background = {0.0, 0.0, 0.0},
                        const std::string& prefix = "");
RgbPicture metricPicture(const LayeredImage& image, const std::string& channel,
                         const MetricPngOptions& options);

/// Several metric PNGs of one image (one run: `render --metric-pngs`, a data probe) made to
/// share one width: every entry's minPanelWidth becomes the widest natural panel among them.
/// Entries are {channel, options}. Throws InputError when a channel is missing.
void alignMetricPngWidths(const LayeredImage& image,
                          std::vector<std::pair<std::string, MetricPngOptions>>& pngs);

} // namespace dvrx
