#include "io/png_preview.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <tuple>

#include <stb_image_write.h>

#include "core/error.h"
#include "io/font_easy.h"

namespace dvrx {

namespace {

using detail::Rgb8;
using detail::RgbCanvas;

constexpr Rgb8 kPanelColor = {48, 48, 48};
constexpr Rgb8 kTextColor = {255, 255, 255};
constexpr Rgb8 kFrameColor = {160, 160, 160};
constexpr Rgb8 kNanColor = {255, 0, 255};

const std::vector<float>& requireChannel(const LayeredImage& image, const std::string& name) {
    const std::vector<float>* values = image.find(name);
    if (!values)
        throw InputError("", "channel", name,
                         "the image has no channel '" + name + "' to write a PNG preview of");
    DVRX_CHECK_EQ(values->size(), image.pixelCount());
    return *values;
}

void requireNonEmpty(const LayeredImage& image, const std::filesystem::path& path) {
    if (image.width() <= 0 || image.height() <= 0)
        throw InputError("", "-o", path.string(),
                         "cannot write an empty image (" + std::to_string(image.width()) + "x" +
                             std::to_string(image.height()) + ") as PNG");
}

/// Linear [0, 1] → sRGB-encoded byte (IEC 61966-2-1 transfer curve). NaN counts as 0.
unsigned char encodeSrgb(double linear) {
    if (!(linear > 0.0))
        return 0;
    linear = std::min(linear, 1.0);
    const double encoded =
        linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1.0 / 2.4) - 0.055;
    return static_cast<unsigned char>(std::lround(std::clamp(encoded, 0.0, 1.0) * 255.0));
}

std::string canvasPngBytes(const RgbCanvas& canvas) {
    std::string out;
    stbi_write_png_to_func(
        [](void* ctx, void* data, int size) {
            static_cast<std::string*>(ctx)->append(static_cast<const char*>(data), size_t(size));
        },
        &out, canvas.width, canvas.height, 3, canvas.rgb.data(), canvas.width * 3);
    if (out.empty())
        throw std::runtime_error("PNG encoding failed");
    return out;
}

void writeCanvasPng(const RgbCanvas& canvas, const std::filesystem::path& path) {
    writeFileAtomically(path, [&](const std::filesystem::path& tmp) {
        if (!stbi_write_png(tmp.c_str(), canvas.width, canvas.height, 3, canvas.rgb.data(),
                            canvas.width * 3))
            throw InputError("", "-o", path.string(), "cannot write PNG file");
    });
}

/// Tick label text: 4 significant digits, no "-0".
std::string labelText(double value) {
    if (value == 0.0)
        return "0";
    char buffer[32];
    std::snprintf(buffer, sizeof(buffer), "%.4g", value);
    return buffer;
}

/// The value range a metric map uses: the options' when given, else the finite data's
/// (symmetric around 0 for Diverging). A constant channel maps v to [v, v + 1].
std::pair<double, double> resolveRange(const std::vector<float>& values,
                                       const MetricPngOptions& options) {
    if (options.lo != options.hi && std::isfinite(options.lo) && std::isfinite(options.hi))
        return {options.lo, options.hi};
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (float v : values)
        if (std::isfinite(v)) {
            lo = std::min(lo, double(v));
            hi = std::max(hi, double(v));
        }
    if (lo > hi) // no finite value at all
        lo = hi = 0.0;
    if (options.map == ColorMapKind::Diverging) {
        const double m = std::max(std::abs(lo), std::abs(hi));
        return m > 0.0 ? std::pair{-m, m} : std::pair{-1.0, 1.0};
    }
    return hi > lo ? std::pair{lo, hi} : std::pair{lo, lo + 1.0};
}

/// Everything the drawing needs besides the data: the public layout plus label texts and
/// the panel's text positions.
struct Layout {
    MetricPngLayout pub;
    std::string labels[3]; ///< hi (top), mid, lo (bottom)
    int panelX = 0;        ///< first column of the panel
    int pad = 0, labelX = 0, tickLength = 0;
};

Layout computeLayout(const LayeredImage& image, const std::vector<float>& values,
                     const MetricPngOptions& options) {
    Layout l;
    MetricPngLayout& p = l.pub;
    std::tie(p.lo, p.hi) = resolveRange(values, options);
    p.width = image.width();
    p.height = image.height();
    p.scale = std::max(image.width(), image.height()) >= 256 ? 2 : 1;
    if (!options.colorBar)
        return l;

    // Panel, left to right: pad, bar, tick, gap, labels, pad; top to bottom: pad, title line,
    // pad, half a label (the top label is centred on the bar's top row), bar, half a label, pad.
    const int s = p.scale;
    l.pad = 6 * s;
    l.tickLength = 3 * s;
    const int barWidth = 12 + 8 * s;
    const int labelHalf = (detail::textCapHeight(s) + 1) / 2;
    const int titleBlock = options.title.empty() ? 0 : 9 * s + l.pad;
    constexpr int kMinBarHeight = 128;

    l.labels[0] = labelText(p.hi);
    l.labels[1] = labelText(
        options.map == ColorMapKind::Diverging && p.lo == -p.hi ? 0.0 : p.lo + 0.5 * (p.hi - p.lo));
    l.labels[2] = labelText(p.lo);
    int labelWidth = 0;
    for (const std::string& label : l.labels)
        labelWidth = std::max(labelWidth, detail::textWidth(label, s));

    l.panelX = image.width();
    p.barX0 = l.panelX + l.pad;
    p.barX1 = p.barX0 + barWidth;
    l.labelX = p.barX1 + 1 + l.tickLength + 3 * s; // a gap so a tick never reads as a minus
    const int panelWidth =
        std::max({l.labelX + labelWidth + l.pad - l.panelX,
                  2 * l.pad + detail::textWidth(options.title, s), options.minPanelWidth});
    p.barY0 = l.pad + titleBlock + labelHalf;
    const int bottomMargin = labelHalf + l.pad;
    p.width = image.width() + panelWidth;
    p.height = std::max(image.height(), p.barY0 + kMinBarHeight + bottomMargin);
    p.barY1 = p.height - bottomMargin;
    return l;
}

} // namespace

namespace {

/// The image of writeImagePng, drawn.
RgbCanvas imageCanvas(const LayeredImage& image, const std::array<double, 3>& background,
                      const std::string& prefix) {
    const std::vector<float>* rgba[4] = {
        &requireChannel(image, prefix + "R"), &requireChannel(image, prefix + "G"),
        &requireChannel(image, prefix + "B"), &requireChannel(image, prefix + "A")};

    // Premultiplied colour over the background, in linear light: out = C + (1 − A)·bg.
    RgbCanvas canvas(image.width(), image.height(), {0, 0, 0});
    for (int y = 0; y < image.height(); ++y)
        for (int x = 0; x < image.width(); ++x) {
            const size_t i = size_t(y) * size_t(image.width()) + size_t(x);
            double alpha = (*rgba[3])[i];
            alpha = std::isfinite(alpha) ? std::clamp(alpha, 0.0, 1.0) : 0.0;
            Rgb8 out;
            for (int c = 0; c < 3; ++c)
                out[c] = encodeSrgb(double((*rgba[c])[i]) + (1.0 - alpha) * background[c]);
            canvas.set(x, y, out);
        }
    return canvas;
}

RgbCanvas metricCanvas(const LayeredImage& image, const std::string& channel,
                       const MetricPngOptions& options);

} // namespace

void writeImagePng(const LayeredImage& image, const std::filesystem::path& path,
                   const std::array<double, 3>& background, const std::string& prefix) {
    requireNonEmpty(image, path);
    writeCanvasPng(imageCanvas(image, background, prefix), path);
}

std::string encodeImagePng(const LayeredImage& image, const std::array<double, 3>& background,
                           const std::string& prefix) {
    requireNonEmpty(image, "");
    return canvasPngBytes(imageCanvas(image, background, prefix));
}

MetricPngLayout metricPngLayout(const LayeredImage& image, const std::string& channel,
                                const MetricPngOptions& options) {
    return computeLayout(image, requireChannel(image, channel), options).pub;
}

void alignMetricPngWidths(const LayeredImage& image,
                          std::vector<std::pair<std::string, MetricPngOptions>>& pngs) {
    int widest = 0;
    for (auto& [channel, options] : pngs) {
        MetricPngOptions natural = options;
        natural.minPanelWidth = 0;
        widest = std::max(widest, metricPngLayout(image, channel, natural).width - image.width());
    }
    for (auto& [channel, options] : pngs)
        options.minPanelWidth = widest;
}

namespace {

/// The picture of writeMetricPng, drawn.
RgbCanvas metricCanvas(const LayeredImage& image, const std::string& channel,
                       const MetricPngOptions& options) {
    const std::vector<float>& values = requireChannel(image, channel);
    const Layout layout = computeLayout(image, values, options);
    const MetricPngLayout& p = layout.pub;
    RgbCanvas canvas(p.width, p.height, kPanelColor);

    // The metric through the colour map; NaN in magenta so it cannot pass for a value.
    const double span = p.hi - p.lo;
    for (int y = 0; y < image.height(); ++y)
        for (int x = 0; x < image.width(); ++x) {
            const float v = values[size_t(y) * size_t(image.width()) + size_t(x)];
            canvas.set(x, y,
                       std::isnan(v) ? kNanColor
                                     : colorMapLookup(options.map, (double(v) - p.lo) / span));
        }

    if (options.colorBar) {
        const int s = p.scale;
        // Title, top left of the panel.
        detail::drawText(canvas, layout.panelX + layout.pad, layout.pad, options.title, s,
                         kTextColor);

        // The bar with a thin frame: top row colour map at 1, bottom row at 0.
        canvas.fillRect(p.barX0 - 1, p.barY0 - 1, p.barX1 + 1, p.barY1 + 1, kFrameColor);
        const int lastRow = p.barY1 - 1;
        for (int y = p.barY0; y < p.barY1; ++y) {
            const double f = double(lastRow - y) / double(lastRow - p.barY0);
            canvas.fillRect(p.barX0, y, p.barX1, y + 1, colorMapLookup(options.map, f));
        }

        // Ticks and labels for hi (top), mid and lo (bottom), each centred on its row.
        const int rows[3] = {p.barY0, (p.barY0 + lastRow) / 2, lastRow};
        for (int k = 0; k < 3; ++k) {
            canvas.fillRect(p.barX1 + 1, rows[k] - (s - 1) / 2, p.barX1 + 1 + layout.tickLength,
                            rows[k] - (s - 1) / 2 + s, kTextColor);
            detail::drawText(canvas, layout.labelX, rows[k] - detail::textCapHeight(s) / 2,
                             layout.labels[k], s, kTextColor);
        }
    }
    return canvas;
}

} // namespace

void writeMetricPng(const LayeredImage& image, const std::string& channel,
                    const std::filesystem::path& path, const MetricPngOptions& options) {
    requireNonEmpty(image, path);
    writeCanvasPng(metricCanvas(image, channel, options), path);
}

std::string encodeMetricPng(const LayeredImage& image, const std::string& channel,
                            const MetricPngOptions& options) {
    requireNonEmpty(image, "");
    return canvasPngBytes(metricCanvas(image, channel, options));
}

namespace {
RgbPicture toPicture(RgbCanvas&& canvas) {
    RgbPicture p;
    p.width = canvas.width;
    p.height = canvas.height;
    p.rgb = std::move(canvas.rgb);
    return p;
}
} // namespace

RgbPicture imagePicture(const LayeredImage& image, const std::array<double, 3>& background,
                        const std::string& prefix) {
    requireNonEmpty(image, "");
    return toPicture(imageCanvas(image, background, prefix));
}

RgbPicture metricPicture(const LayeredImage& image, const std::string& channel,
                         const MetricPngOptions& options) {
    requireNonEmpty(image, "");
    return toPicture(metricCanvas(image, channel, options));
}

} // namespace dvrx
