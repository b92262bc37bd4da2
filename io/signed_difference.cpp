#include "io/signed_difference.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <stb_image_write.h>

#include "core/error.h"
#include "io/exr.h"
#include "io/font_easy.h"

namespace dvrx {

namespace {

constexpr detail::Rgb8 kLegendPanel = {48, 48, 48};
constexpr detail::Rgb8 kLegendText = {255, 255, 255};
constexpr detail::Rgb8 kLegendFrame = {160, 160, 160};
constexpr RgbBytes kNanCode = {0, 0, 0}; ///< no pixel of the code has a bank at 0

unsigned char bankByte(double d, double s) {
    const double f = std::clamp(d / s, -1.0, 1.0);
    return static_cast<unsigned char>(128 + std::lround(127.0 * f));
}

const std::vector<float>& requireDiffChannel(const LayeredImage& layers, const std::string& name) {
    const std::vector<float>* v = layers.find(name);
    if (!v)
        throw InputError("", "channel", name,
                         "the image has no channel '" + name +
                             "' for the signed difference picture (a comparison's diff.R, G, B)");
    return *v;
}

std::string signedScaleText(double s) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "s = %.4g", s);
    return buf;
}

/// The layout plus the text positions the drawing needs.
struct LegendLayout {
    SignedDifferenceLayout pub;
    int panelX = 0, pad = 0;
    int titleY = 0, scaleY = 0, headerY = 0;
    int plusX = 0, minusX = 0;                          ///< left edges of the two swatch columns
    std::vector<std::pair<std::string, int>> rowLabels; ///< text, top y
};

LegendLayout computeLegend(const LayeredImage& layers, const SignedDifferenceOptions& o) {
    const std::vector<float>* ch[3] = {&requireDiffChannel(layers, o.prefix + "R"),
                                       &requireDiffChannel(layers, o.prefix + "G"),
                                       &requireDiffChannel(layers, o.prefix + "B")};
    LegendLayout l;
    SignedDifferenceLayout& p = l.pub;
    p.scale = o.scale;
    if (!(p.scale > 0) || !std::isfinite(p.scale)) {
        double m = 0;
        for (const auto* c : ch)
            for (float v : *c)
                if (std::isfinite(v))
                    m = std::max(m, std::abs(double(v)));
        p.scale = m > 0 ? m : 1.0;
    }
    p.width = layers.width();
    p.height = layers.height();
    p.textScale = std::max(layers.width(), layers.height()) >= 256 ? 2 : 1;
    if (!o.legend)
        return l;

    // Panel, top to bottom: title, "s = ...", the column header "+s -s", one row per bank and
    // "all" with its two swatches, and "0" with one.
    const int sc = p.textScale;
    const int line = detail::textCapHeight(sc) + 5 * sc;
    const int swatchW = 14 + 6 * sc, swatchH = detail::textCapHeight(sc) + 4 * sc;
    l.pad = 6 * sc;
    l.panelX = layers.width();
    l.titleY = l.pad;
    l.scaleY = l.titleY + line;
    l.headerY = l.scaleY + line + 2 * sc;
    const int labelWidth = detail::textWidth("all", sc);
    l.plusX = l.panelX + l.pad + labelWidth + 4 * sc;
    l.minusX = l.plusX + swatchW + 4 * sc;
    int y = l.headerY + line;
    const char* banks[4] = {"R", "G", "B", "all"};
    for (int row = 0; row < 4; ++row) {
        l.rowLabels.emplace_back(banks[row], y + (swatchH - detail::textCapHeight(sc)) / 2);
        for (int sign : {+1, -1}) {
            SignedDifferenceSwatch s;
            s.label = std::string(banks[row]) + (sign > 0 ? " +s" : " -s");
            for (int c = 0; c < 3; ++c)
                s.d[c] = (row == 3 || row == c) ? sign * p.scale : 0.0;
            s.color = signedDifferenceColor(s.d[0], s.d[1], s.d[2], p.scale);
            s.x0 = sign > 0 ? l.plusX : l.minusX;
            s.x1 = s.x0 + swatchW;
            s.y0 = y;
            s.y1 = y + swatchH;
            p.swatches.push_back(s);
        }
        y += swatchH + 4 * sc;
    }
    l.rowLabels.emplace_back("0", y + (swatchH - detail::textCapHeight(sc)) / 2);
    SignedDifferenceSwatch zero;
    zero.label = "0";
    zero.color = signedDifferenceColor(0, 0, 0, p.scale);
    zero.x0 = l.plusX;
    zero.x1 = l.plusX + swatchW;
    zero.y0 = y;
    zero.y1 = y + swatchH;
    p.swatches.push_back(zero);
    y += swatchH;

    const int gridRight = l.minusX + swatchW;
    const int panelRight =
        std::max({gridRight, l.panelX + l.pad + detail::textWidth(o.title, sc),
                  l.panelX + l.pad + detail::textWidth(signedScaleText(p.scale), sc)}) +
        l.pad;
    p.width = panelRight;
    p.height = std::max(layers.height(), y + l.pad);
    return l;
}

std::string picturePngBytes(const RgbPicture& p) {
    std::string out;
    stbi_write_png_to_func(
        [](void* ctx, void* data, int size) {
            static_cast<std::string*>(ctx)->append(static_cast<const char*>(data), size_t(size));
        },
        &out, p.width, p.height, 3, p.rgb.data(), p.width * 3);
    if (out.empty())
        throw std::runtime_error("PNG encoding failed");
    return out;
}

} // namespace

RgbBytes signedDifferenceColor(double dR, double dG, double dB, double s) {
    DVRX_CHECK(s > 0);
    if (std::isnan(dR) || std::isnan(dG) || std::isnan(dB))
        return kNanCode;
    return {bankByte(dR, s), bankByte(dG, s), bankByte(dB, s)};
}

SignedDifferenceLayout signedDifferenceLayout(const LayeredImage& layers,
                                              const SignedDifferenceOptions& options) {
    return computeLegend(layers, options).pub;
}

RgbPicture signedDifferencePicture(const LayeredImage& layers,
                                   const SignedDifferenceOptions& options) {
    if (layers.width() <= 0 || layers.height() <= 0)
        throw InputError("", "-o", "", "cannot draw an empty image");
    const LegendLayout l = computeLegend(layers, options);
    const SignedDifferenceLayout& p = l.pub;
    const std::vector<float>& r = layers.channel(options.prefix + "R");
    const std::vector<float>& g = layers.channel(options.prefix + "G");
    const std::vector<float>& b = layers.channel(options.prefix + "B");
    detail::RgbCanvas canvas(p.width, p.height, kLegendPanel);
    for (int y = 0; y < layers.height(); ++y)
        for (int x = 0; x < layers.width(); ++x) {
            const size_t i = size_t(y) * size_t(layers.width()) + size_t(x);
            canvas.set(x, y, signedDifferenceColor(r[i], g[i], b[i], p.scale));
        }
    if (options.legend) {
        const int sc = p.textScale;
        detail::drawText(canvas, l.panelX + l.pad, l.titleY, options.title, sc, kLegendText);
        detail::drawText(canvas, l.panelX + l.pad, l.scaleY, signedScaleText(p.scale), sc,
                         kLegendText);
        detail::drawText(canvas, l.plusX, l.headerY, "+s", sc, kLegendText);
        detail::drawText(canvas, l.minusX, l.headerY, "-s", sc, kLegendText);
        for (const auto& [text, y] : l.rowLabels)
            detail::drawText(canvas, l.panelX + l.pad, y, text, sc, kLegendText);
        for (const SignedDifferenceSwatch& s : p.swatches) {
            canvas.fillRect(s.x0 - 1, s.y0 - 1, s.x1 + 1, s.y1 + 1, kLegendFrame);
            canvas.fillRect(s.x0, s.y0, s.x1, s.y1, s.color);
        }
    }
    RgbPicture out;
    out.width = canvas.width;
    out.height = canvas.height;
    out.rgb = std::move(canvas.rgb);
    return out;
}

std::string encodeSignedDifferencePng(const LayeredImage& layers,
                                      const SignedDifferenceOptions& options) {
    return picturePngBytes(signedDifferencePicture(layers, options));
}

SignedDifferenceLayout writeSignedDifferencePng(const LayeredImage& layers,
                                                const std::filesystem::path& path,
                                                const SignedDifferenceOptions& options) {
    const std::string bytes = encodeSignedDifferencePng(layers, options);
    writeFileAtomically(path, [&](const std::filesystem::path& tmp) {
        std::FILE* f = std::fopen(tmp.c_str(), "wb");
        if (!f)
            throw InputError("", "-o", path.string(), "cannot write PNG file");
        const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
        if (std::fclose(f) != 0 || !ok)
            throw InputError("", "-o", path.string(), "cannot write PNG file");
    });
    return signedDifferenceLayout(layers, options);
}

} // namespace dvrx
