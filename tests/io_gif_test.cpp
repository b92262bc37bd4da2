// Animated GIFs (io/gif.h): the median-cut palette against its closed form, nearest-colour
// mapping with its tie rule, and the encoded file read back with giflib's own decoder (DGif*):
// size, frame count, one global colour table and no local ones, the NETSCAPE2.0 loop extension,
// the delay of every frame, and every pixel.

#include <catch2/catch.hpp>

#include <cstring>
#include <string>
#include <vector>

#include <gif_lib.h>

#include "core/error.h"
#include "io/gif.h"
#include "tests/test_support.h"

using namespace dvrx;

namespace {

/// giflib reading from memory.
struct MemoryReader {
    const std::string* bytes;
    size_t at = 0;
};

int readFromMemory(GifFileType* gif, GifByteType* out, int n) {
    auto* r = static_cast<MemoryReader*>(gif->UserData);
    const size_t k = std::min(size_t(n), r->bytes->size() - r->at);
    std::memcpy(out, r->bytes->data() + r->at, k);
    r->at += k;
    return int(k);
}

/// The decoded file: DGifSlurp's result, closed by the destructor.
struct Decoded {
    GifFileType* gif = nullptr;
    MemoryReader reader;
    explicit Decoded(const std::string& bytes) : reader{&bytes} {
        int error = 0;
        gif = DGifOpen(&reader, readFromMemory, &error);
        REQUIRE(gif != nullptr);
        REQUIRE(DGifSlurp(gif) == GIF_OK);
    }
    ~Decoded() {
        int error = 0;
        DGifCloseFile(gif, &error);
    }
    /// The loop count of the NETSCAPE2.0 extension, −1 when there is none.
    int loopCount() const {
        // giflib attaches extensions to the image that follows them.
        for (int i = 0; i < gif->ImageCount; ++i) {
            const SavedImage& s = gif->SavedImages[i];
            for (int e = 0; e + 1 < s.ExtensionBlockCount; ++e) {
                const ExtensionBlock& b = s.ExtensionBlocks[e];
                if (b.Function == APPLICATION_EXT_FUNC_CODE && b.ByteCount == 11 &&
                    std::memcmp(b.Bytes, "NETSCAPE2.0", 11) == 0) {
                    const ExtensionBlock& sub = s.ExtensionBlocks[e + 1];
                    REQUIRE(sub.ByteCount == 3);
                    CHECK(sub.Bytes[0] == 1);
                    return sub.Bytes[1] | (sub.Bytes[2] << 8);
                }
            }
        }
        return -1;
    }
};

RgbPicture gifTestPicture(int w, int h, const std::function<RgbBytes(int, int)>& fn) {
    RgbPicture p;
    p.width = w;
    p.height = h;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const RgbBytes c = fn(x, y);
            p.rgb.insert(p.rgb.end(), c.begin(), c.end());
        }
    return p;
}

} // namespace

TEST_CASE("gif: a palette of few colours is exactly those colours", "[io][gif]") {
    const RgbPicture a = gifTestPicture(5, 4, [](int x, int) {
        return x < 2 ? RgbBytes{255, 0, 0} : RgbBytes{0, 0, 255};
    });
    const RgbPicture b = gifTestPicture(5, 4, [](int, int y) {
        return y == 0 ? RgbBytes{0, 255, 0} : RgbBytes{0, 0, 255};
    });
    const Palette p = medianCutPalette({&a, &b});
    CHECK(p.exact);
    CHECK(p.distinctColors == 3);
    CHECK(p.samples == 40);
    // In key order 0xRRGGBB.
    REQUIRE(p.colors.size() == 3);
    CHECK(p.colors[0] == RgbBytes{0, 0, 255});
    CHECK(p.colors[1] == RgbBytes{0, 255, 0});
    CHECK(p.colors[2] == RgbBytes{255, 0, 0});
}

TEST_CASE("gif: median cut of a uniform grey ramp splits at the median", "[io][gif]") {
    // 256 greys, each once: two boxes [0, 127] and [128, 255] with means 63.5 and 191.5
    // (rounded half up); four boxes: quarters with means 31.5, 95.5, 159.5, 223.5.
    const RgbPicture ramp = gifTestPicture(256, 1, [](int x, int) {
        return RgbBytes{uint8_t(x), uint8_t(x), uint8_t(x)};
    });
    PaletteRequest two;
    two.maxColors = 2;
    Palette p = medianCutPalette({&ramp}, two);
    CHECK_FALSE(p.exact);
    CHECK(p.distinctColors == 256);
    REQUIRE(p.colors.size() == 2);
    CHECK(p.colors[0] == RgbBytes{64, 64, 64});
    CHECK(p.colors[1] == RgbBytes{192, 192, 192});
    PaletteRequest four;
    four.maxColors = 4;
    p = medianCutPalette({&ramp}, four);
    REQUIRE(p.colors.size() == 4);
    for (int k = 0; k < 4; ++k)
        CHECK(int(p.colors[size_t(k)][0]) == 32 + 64 * k);
    // Frame order does not matter.
    const RgbPicture left = gifTestPicture(128, 1, [](int x, int) {
        return RgbBytes{uint8_t(x), uint8_t(x), uint8_t(x)};
    });
    const RgbPicture right = gifTestPicture(128, 1, [](int x, int) {
        return RgbBytes{uint8_t(x + 128), uint8_t(x + 128), uint8_t(x + 128)};
    });
    CHECK(medianCutPalette({&left, &right}, four).colors ==
          medianCutPalette({&right, &left}, four).colors);
    CHECK(medianCutPalette({&left, &right}, four).colors == p.colors);
}

TEST_CASE("gif: more than 256 colours give 256, sampled within the limit", "[io][gif]") {
    const RgbPicture many = gifTestPicture(64, 64, [](int x, int y) {
        return RgbBytes{uint8_t(4 * x), uint8_t(4 * y), uint8_t((x * y) & 0xff)};
    });
    Palette p = medianCutPalette({&many});
    CHECK(p.colors.size() == 256);
    CHECK(p.samples == 64 * 64);
    PaletteRequest r;
    r.maxSamples = 1000; // every 5th pixel: ceil(4096 / 1000)
    p = medianCutPalette({&many}, r);
    CHECK(p.samples == (4096 + 4) / 5);
    CHECK(p.colors.size() <= 256);
}

TEST_CASE("gif: nearest palette colour, ties to the lowest index", "[io][gif]") {
    PaletteMapper m({{0, 0, 0}, {2, 0, 0}, {10, 10, 10}});
    CHECK(m.nearest({1, 0, 0}) == 0); // distance 1 to both
    CHECK(m.nearest({2, 1, 0}) == 1);
    CHECK(m.nearest({7, 7, 7}) == 2);
    CHECK(m.nearest({255, 255, 255}) == 2);
    CHECK(m.nearest({1, 0, 0}) == 0); // from the cache
}

TEST_CASE("gif: the file reads back with the giflib decoder", "[io][gif]") {
    GifAnimation anim;
    anim.width = 7;
    anim.height = 5;
    anim.palette = {{0, 0, 0}, {255, 0, 0}, {0, 255, 0}, {12, 34, 56}, {255, 255, 255}};
    anim.delayCentiseconds = 8;
    for (int f = 0; f < 3; ++f) {
        std::vector<uint8_t> idx;
        for (int i = 0; i < 35; ++i)
            idx.push_back(uint8_t((i + f) % 5));
        anim.frames.push_back(idx);
    }
    const std::string bytes = encodeGif(anim);
    CHECK(bytes.substr(0, 6) == "GIF89a");
    const Decoded d(bytes);
    CHECK(d.gif->SWidth == 7);
    CHECK(d.gif->SHeight == 5);
    REQUIRE(d.gif->ImageCount == 3);
    // One global colour table: the palette padded with black to 8 entries.
    REQUIRE(d.gif->SColorMap != nullptr);
    CHECK(d.gif->SColorMap->ColorCount == 8);
    for (size_t i = 0; i < 8; ++i) {
        const GifColorType c = d.gif->SColorMap->Colors[i];
        const RgbBytes want = i < anim.palette.size() ? anim.palette[i] : RgbBytes{0, 0, 0};
        CHECK(RgbBytes{c.Red, c.Green, c.Blue} == want);
    }
    CHECK(d.loopCount() == 0);
    for (int f = 0; f < 3; ++f) {
        INFO("frame " << f);
        const SavedImage& s = d.gif->SavedImages[f];
        CHECK(s.ImageDesc.ColorMap == nullptr); // no local table
        CHECK(s.ImageDesc.Width == 7);
        CHECK(s.ImageDesc.Height == 5);
        GraphicsControlBlock gcb;
        REQUIRE(DGifSavedExtensionToGCB(d.gif, f, &gcb) == GIF_OK);
        CHECK(gcb.DelayTime == 8);
        CHECK(gcb.TransparentColor == NO_TRANSPARENT_COLOR);
        CHECK(std::vector<uint8_t>(s.RasterBits, s.RasterBits + 35) == anim.frames[size_t(f)]);
    }

    // A finite loop count; written atomically to a file.
    anim.loopCount = 3;
    const auto dir = test::scratchDir("gif");
    writeGif(anim, dir / "a.gif");
    CHECK(Decoded(test::readText(dir / "a.gif")).loopCount() == 3);
    CHECK(std::distance(std::filesystem::directory_iterator(dir),
                        std::filesystem::directory_iterator()) == 1);
    CHECK_THROWS_AS(writeGif(anim, dir / "missing" / "a.gif"), InputError);
}
