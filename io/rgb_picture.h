#pragma once
/// \file rgb_picture.h
/// An 8-bit sRGB picture as the previews draw it: what a PNG preview holds (io/png_preview.h)
/// and what an animated GIF's frames are quantised from (io/gif.h).

#include <array>
#include <cstddef>
#include <vector>

namespace dvrx {

using RgbBytes = std::array<unsigned char, 3>; ///< one sRGB colour, R, G, B

/// Row-major, top row first, 3 bytes (R, G, B) per pixel.
struct RgbPicture {
    int width = 0, height = 0;
    std::vector<unsigned char> rgb; ///< width · height · 3 bytes

    RgbBytes at(int x, int y) const {
        const size_t i = 3 * (size_t(y) * size_t(width) + size_t(x));
        return {rgb[i], rgb[i + 1], rgb[i + 2]};
    }
};

} // namespace dvrx
