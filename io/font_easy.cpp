#include "io/font_easy.h"

#include <algorithm>
#include <cmath>

// stb_easy_font is a header of static functions; this file is its only user.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#include <stb_easy_font.h>
#pragma GCC diagnostic pop

#include "core/error.h"

namespace dvrx::detail {

RgbCanvas::RgbCanvas(int w, int h, Rgb8 fill) : width(w), height(h) {
    DVRX_CHECK(w >= 0 && h >= 0);
    rgb.resize(size_t(w) * size_t(h) * 3);
    for (size_t i = 0; i < rgb.size(); i += 3)
        std::copy(fill.begin(), fill.end(), rgb.begin() + std::ptrdiff_t(i));
}

void RgbCanvas::set(int x, int y, Rgb8 color) {
    if (x < 0 || y < 0 || x >= width || y >= height)
        return;
    std::copy(color.begin(), color.end(),
              rgb.begin() + std::ptrdiff_t((size_t(y) * size_t(width) + size_t(x)) * 3));
}

Rgb8 RgbCanvas::get(int x, int y) const {
    DVRX_CHECK(x >= 0 && y >= 0 && x < width && y < height);
    const size_t i = (size_t(y) * size_t(width) + size_t(x)) * 3;
    return {rgb[i], rgb[i + 1], rgb[i + 2]};
}

void RgbCanvas::fillRect(int x0, int y0, int x1, int y1, Rgb8 color) {
    x0 = std::max(x0, 0), y0 = std::max(y0, 0);
    x1 = std::min(x1, width), y1 = std::min(y1, height);
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x)
            set(x, y, color);
}

namespace {

/// The text stb_easy_font can draw: it indexes its tables by `c - 32` without a range check.
std::string printable(const std::string& text) {
    std::string out = text;
    for (char& c : out)
        if (c < 32 || c > 126)
            c = '?';
    return out;
}

} // namespace

int textWidth(const std::string& text, int scale) {
    if (text.empty())
        return 0;
    std::string copy = printable(text);
    // stb's width includes the gap after the last letter (1 unit).
    return std::max(0, stb_easy_font_width(copy.data()) - 1) * scale;
}

void drawText(RgbCanvas& canvas, int x, int y, const std::string& text, int scale, Rgb8 color) {
    std::string copy = printable(text);
    // Each quad is 4 vertices of 16 bytes (x, y, z as float, then RGBA bytes); about 270
    // bytes per character. The buffer is float-aligned because stb writes floats into it.
    std::vector<float> vertices(copy.size() * 128 + 64);
    const int quads = stb_easy_font_print(0.0f, 0.0f, copy.data(), nullptr, vertices.data(),
                                          int(vertices.size() * sizeof(float)));
    // The quads are axis-aligned rectangles in font units: fill their bounding boxes scaled up.
    for (int q = 0; q < quads; ++q) {
        const float* v = vertices.data() + size_t(q) * 16;
        float qx0 = v[0], qy0 = v[1], qx1 = v[0], qy1 = v[1];
        for (int corner = 1; corner < 4; ++corner) {
            qx0 = std::min(qx0, v[corner * 4]), qx1 = std::max(qx1, v[corner * 4]);
            qy0 = std::min(qy0, v[corner * 4 + 1]), qy1 = std::max(qy1, v[corner * 4 + 1]);
        }
        canvas.fillRect(x + int(std::lround(qx0 * float(scale))),
                        y + int(std::lround(qy0 * float(scale))),
                        x + int(std::lround(qx1 * float(scale))),
                        y + int(std::lround(qy1 * float(scale))), color);
    }
}

} // namespace dvrx::detail
