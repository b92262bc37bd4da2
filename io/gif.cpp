#include "io/gif.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>

#include <gif_lib.h>

#include "core/error.h"
#include "io/exr.h"

namespace dvrx {

namespace {

uint32_t colorKey(RgbBytes c) {
    return (uint32_t(c[0]) << 16) | (uint32_t(c[1]) << 8) | uint32_t(c[2]);
}

struct WeightedColor {
    RgbBytes color{};
    int64_t count = 0;
};

/// A box of median cut: the colours [begin, end) of the working list.
struct ColorBox {
    size_t begin = 0, end = 0;
    int longestAxis = 0;
    int longestSide = 0; ///< max − min along longestAxis
};

ColorBox measureBox(const std::vector<WeightedColor>& colors, size_t begin, size_t end) {
    ColorBox box{begin, end, 0, -1};
    for (int a = 0; a < 3; ++a) {
        int lo = 255, hi = 0;
        for (size_t i = begin; i < end; ++i) {
            lo = std::min(lo, int(colors[i].color[size_t(a)]));
            hi = std::max(hi, int(colors[i].color[size_t(a)]));
        }
        if (hi - lo > box.longestSide) {
            box.longestSide = hi - lo;
            box.longestAxis = a;
        }
    }
    return box;
}

RgbBytes boxMean(const std::vector<WeightedColor>& colors, const ColorBox& box) {
    double sum[3] = {0, 0, 0};
    double total = 0;
    for (size_t i = box.begin; i < box.end; ++i) {
        for (int a = 0; a < 3; ++a)
            sum[a] += double(colors[i].count) * double(colors[i].color[size_t(a)]);
        total += double(colors[i].count);
    }
    RgbBytes out{};
    for (int a = 0; a < 3; ++a)
        out[size_t(a)] = static_cast<unsigned char>(std::clamp(sum[a] / total + 0.5, 0.0, 255.0));
    return out;
}

} // namespace

Palette medianCutPalette(const std::vector<const RgbPicture*>& frames,
                         const PaletteRequest& request) {
    DVRX_CHECK(request.maxColors >= 2 && request.maxColors <= kGifMaxColors);
    DVRX_CHECK(request.maxSamples >= 1);

    // Count the sampled colours: every k-th pixel of every frame, k chosen so that at most
    // maxSamples pixels are counted.
    int64_t pixels = 0;
    for (const RgbPicture* f : frames)
        pixels += int64_t(f->width) * f->height;
    const int64_t stride =
        std::max<int64_t>(1, (pixels + request.maxSamples - 1) / request.maxSamples);
    std::unordered_map<uint32_t, int64_t> counts;
    Palette out;
    for (const RgbPicture* f : frames) {
        const int64_t n = int64_t(f->width) * f->height;
        DVRX_CHECK_EQ(f->rgb.size(), size_t(3 * n));
        for (int64_t i = 0; i < n; i += stride) {
            const unsigned char* p = &f->rgb[size_t(3 * i)];
            ++counts[colorKey({p[0], p[1], p[2]})];
            ++out.samples;
        }
    }
    std::vector<WeightedColor> colors;
    colors.reserve(counts.size());
    for (const auto& [key, count] : counts)
        colors.push_back({RgbBytes{static_cast<unsigned char>(key >> 16),
                                   static_cast<unsigned char>((key >> 8) & 0xff),
                                   static_cast<unsigned char>(key & 0xff)},
                          count});
    // A deterministic start: the distinct colours in key order.
    std::sort(colors.begin(), colors.end(), [](const WeightedColor& a, const WeightedColor& b) {
        return colorKey(a.color) < colorKey(b.color);
    });
    out.distinctColors = int64_t(colors.size());
    if (colors.size() <= size_t(request.maxColors)) {
        out.exact = true;
        for (const WeightedColor& c : colors)
            out.colors.push_back(c.color);
        return out;
    }

    // Median cut: split the box with the longest side (ties: the first box) at the weighted
    // median along that side, until there are maxColors boxes or none can be split.
    std::vector<ColorBox> boxes = {measureBox(colors, 0, colors.size())};
    while (boxes.size() < size_t(request.maxColors)) {
        size_t pick = boxes.size();
        for (size_t b = 0; b < boxes.size(); ++b)
            if (boxes[b].end - boxes[b].begin > 1 &&
                (pick == boxes.size() || boxes[b].longestSide > boxes[pick].longestSide))
                pick = b;
        if (pick == boxes.size())
            break;
        const ColorBox box = boxes[pick];
        const size_t axis = size_t(box.longestAxis);
        std::sort(colors.begin() + std::ptrdiff_t(box.begin),
                  colors.begin() + std::ptrdiff_t(box.end),
                  [axis](const WeightedColor& a, const WeightedColor& b) {
                      if (a.color[axis] != b.color[axis])
                          return a.color[axis] < b.color[axis];
                      return colorKey(a.color) < colorKey(b.color);
                  });
        int64_t total = 0;
        for (size_t i = box.begin; i < box.end; ++i)
            total += colors[i].count;
        // The first colour at which half the box's count is reached goes to the lower half;
        // both halves keep at least one colour.
        size_t split = box.begin;
        for (int64_t acc = 0; split < box.end; ++split) {
            acc += colors[split].count;
            if (2 * acc >= total)
                break;
        }
        split = std::clamp(split + 1, box.begin + 1, box.end - 1);
        boxes[pick] = measureBox(colors, box.begin, split);
        boxes.push_back(measureBox(colors, split, box.end));
    }
    for (const ColorBox& b : boxes)
        out.colors.push_back(boxMean(colors, b));
    std::sort(out.colors.begin(), out.colors.end(),
              [](RgbBytes a, RgbBytes b) { return colorKey(a) < colorKey(b); });
    out.colors.erase(std::unique(out.colors.begin(), out.colors.end()), out.colors.end());
    return out;
}

PaletteMapper::PaletteMapper(const std::vector<RgbBytes>& palette) : m_palette(palette) {
    DVRX_CHECK(!palette.empty() && palette.size() <= size_t(kGifMaxColors));
}

uint8_t PaletteMapper::nearest(RgbBytes color) {
    const uint32_t key = colorKey(color);
    if (const auto it = m_cache.find(key); it != m_cache.end())
        return it->second;
    int best = 0;
    int bestDistance = std::numeric_limits<int>::max();
    for (size_t i = 0; i < m_palette.size(); ++i) {
        int d = 0;
        for (size_t a = 0; a < 3; ++a) {
            const int diff = int(color[a]) - int(m_palette[i][a]);
            d += diff * diff;
        }
        if (d < bestDistance) { // strictly smaller: ties keep the lowest index
            bestDistance = d;
            best = int(i);
        }
    }
    m_cache.emplace(key, uint8_t(best));
    return uint8_t(best);
}

std::vector<uint8_t> PaletteMapper::map(const RgbPicture& picture) {
    const size_t n = size_t(picture.width) * size_t(picture.height);
    DVRX_CHECK_EQ(picture.rgb.size(), 3 * n);
    std::vector<uint8_t> out(n);
    for (size_t i = 0; i < n; ++i)
        out[i] = nearest({picture.rgb[3 * i], picture.rgb[3 * i + 1], picture.rgb[3 * i + 2]});
    return out;
}

namespace {

int appendToString(GifFileType* gif, const GifByteType* data, int length) {
    static_cast<std::string*>(gif->UserData)
        ->append(reinterpret_cast<const char*>(data), size_t(length));
    return length;
}

[[noreturn]] void gifFailed(const char* step, int error) {
    throw std::runtime_error(std::string("GIF encoding failed at ") + step + ": " +
                             (GifErrorString(error) ? GifErrorString(error) : "unknown error"));
}

} // namespace

std::string encodeGif(const GifAnimation& animation) {
    const int w = animation.width, h = animation.height;
    DVRX_CHECK(w >= 1 && h >= 1 && w <= 65535 && h <= 65535);
    DVRX_CHECK(!animation.palette.empty() && animation.palette.size() <= size_t(kGifMaxColors));
    DVRX_CHECK(!animation.frames.empty());
    DVRX_CHECK(animation.delayCentiseconds >= 0 && animation.delayCentiseconds <= 65535);
    DVRX_CHECK(animation.loopCount >= 0 && animation.loopCount <= 65535);
    for (const auto& f : animation.frames) {
        DVRX_CHECK_EQ(f.size(), size_t(w) * size_t(h));
        for (uint8_t i : f)
            DVRX_CHECK(size_t(i) < animation.palette.size());
    }

    // The global colour table: the palette padded with black to a power of two (GIF's rule).
    int tableSize = 2;
    while (tableSize < int(animation.palette.size()))
        tableSize *= 2;
    std::vector<GifColorType> table(size_t(tableSize), GifColorType{0, 0, 0});
    for (size_t i = 0; i < animation.palette.size(); ++i)
        table[i] = {animation.palette[i][0], animation.palette[i][1], animation.palette[i][2]};

    std::string bytes;
    int error = 0;
    GifFileType* gif = EGifOpen(&bytes, appendToString, &error);
    if (!gif)
        gifFailed("open", error);
    // From here on every failure closes the handle first.
    ColorMapObject* map = GifMakeMapObject(tableSize, table.data());
    auto fail = [&](const char* step) {
        const int code = gif->Error;
        GifFreeMapObject(map);
        int ignored = 0;
        EGifCloseFile(gif, &ignored);
        gifFailed(step, code);
    };
    if (!map)
        fail("colour table");
    EGifSetGifVersion(gif, true); // GIF89a: the loop and graphics control extensions
    if (EGifPutScreenDesc(gif, w, h, 8, 0, map) == GIF_ERROR)
        fail("screen descriptor");

    // NETSCAPE2.0 application extension: sub-block 1 holds the loop count (little-endian).
    const unsigned char loop[3] = {1, static_cast<unsigned char>(animation.loopCount & 0xff),
                                   static_cast<unsigned char>(animation.loopCount >> 8)};
    if (EGifPutExtensionLeader(gif, APPLICATION_EXT_FUNC_CODE) == GIF_ERROR ||
        EGifPutExtensionBlock(gif, 11, "NETSCAPE2.0") == GIF_ERROR ||
        EGifPutExtensionBlock(gif, 3, loop) == GIF_ERROR ||
        EGifPutExtensionTrailer(gif) == GIF_ERROR)
        fail("loop extension");

    std::vector<GifPixelType> row(static_cast<size_t>(w));
    for (const auto& frame : animation.frames) {
        // Each frame replaces the whole picture: no transparency, disposal "leave in place".
        GraphicsControlBlock gcb{};
        gcb.DisposalMode = DISPOSE_DO_NOT;
        gcb.UserInputFlag = false;
        gcb.DelayTime = animation.delayCentiseconds;
        gcb.TransparentColor = NO_TRANSPARENT_COLOR;
        GifByteType ext[4];
        const size_t extLength = EGifGCBToExtension(&gcb, ext);
        if (EGifPutExtension(gif, GRAPHICS_EXT_FUNC_CODE, int(extLength), ext) == GIF_ERROR)
            fail("graphics control extension");
        if (EGifPutImageDesc(gif, 0, 0, w, h, false, nullptr) == GIF_ERROR)
            fail("image descriptor");
        for (int y = 0; y < h; ++y) {
            std::memcpy(row.data(), frame.data() + size_t(y) * size_t(w), size_t(w));
            if (EGifPutLine(gif, row.data(), w) == GIF_ERROR)
                fail("image data");
        }
    }
    GifFreeMapObject(map);
    map = nullptr;
    if (EGifCloseFile(gif, &error) == GIF_ERROR)
        gifFailed("close", error);
    return bytes;
}

void writeGif(const GifAnimation& animation, const std::filesystem::path& path,
              const std::string& option) {
    const std::string bytes = encodeGif(animation);
    writeFileAtomically(path, [&](const std::filesystem::path& tmp) {
        std::FILE* f = std::fopen(tmp.c_str(), "wb");
        if (!f)
            throw InputError("", option, path.string(), "cannot create the file");
        const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
        if (std::fclose(f) != 0 || !ok)
            throw InputError("", option, path.string(), "write failed");
    });
}

} // namespace dvrx
