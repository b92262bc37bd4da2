#pragma once
/// \file font_easy.h
/// Internal to the PNG previews: a tiny RGB canvas and text drawn with stb_easy_font's
/// segment font (upright ASCII, 7 px cap height at scale 1, up to 9 px with descenders).

#include <array>
#include <string>
#include <vector>

namespace dvrx::detail {

using Rgb8 = std::array<unsigned char, 3>;

/// An 8-bit RGB image, row-major, top row first (the layout stbi_write_png takes).
struct RgbCanvas {
    int width = 0, height = 0;
    std::vector<unsigned char> rgb; ///< width * height * 3 bytes

    RgbCanvas(int w, int h, Rgb8 fill);
    void set(int x, int y, Rgb8 color);
    Rgb8 get(int x, int y) const;
    /// Fill the pixels [x0, x1) × [y0, y1), clipped to the canvas.
    void fillRect(int x0, int y0, int x1, int y1, Rgb8 color);
};

/// Cap height of text in pixels at `scale` (the font is 7 units tall above the baseline).
constexpr int textCapHeight(int scale) {
    return 7 * scale;
}
/// Advance width of `text` in pixels at `scale` (without the trailing letter gap).
int textWidth(const std::string& text, int scale);
/// Draw one line of `text` with its top-left corner at (x, y), each font unit `scale` pixels.
/// Characters outside printable ASCII are drawn as '?'.
void drawText(RgbCanvas& canvas, int x, int y, const std::string& text, int scale, Rgb8 color);

} // namespace dvrx::detail
