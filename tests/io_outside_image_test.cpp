// Outside renderers' images (SPEC §11, io/outside_image.h): every format written with known
// values by an independent writer (io/exr.h's writeExr, stb_image_write, and hand-written EXR
// half, 16-bit PNG, PFM and .npy files) and read back; the decoding order (sRGB, straight
// alpha, background); and every class of bad input with its file, field and value.

#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <stb/stb_image_write.h>
#include <zlib.h>

#include "core/error.h"
#include "core/layered_image.h"
#include "io/exr.h"
#include "io/outside_image.h"
#include "tests/catch_support.h"
#include "tests/test_support.h"

namespace fs = std::filesystem;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;
using dvrx::InputError;
using dvrx::OutsideImage;
using dvrx::OutsideImageOptions;
using dvrx::readOutsideImage;
using dvrx::test::catchInputError;

namespace {

// ---------------------------------------------------------------------------------------------
// Writers

fs::path scratch(const std::string& name) {
    return dvrx::test::scratchDir("outside") / name;
}

void writeBytes(const fs::path& p, const std::string& bytes) {
    dvrx::test::writeText(p, bytes);
}

template <class T> void putLE(std::string& out, T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T)); // the test hosts are little-endian (checked below)
    out.append(b, sizeof(T));
}
template <class T> void putBE(std::string& out, T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    for (size_t i = sizeof(T); i-- > 0;)
        out.push_back(b[i]);
}

bool littleEndianHost() {
    const uint16_t one = 1;
    uint8_t first = 0;
    std::memcpy(&first, &one, 1);
    return first == 1;
}

/// float → IEEE half bits, for values a half holds exactly (and NaN, ±Inf).
uint16_t toHalf(float f) {
    if (std::isnan(f))
        return 0x7e00;
    uint32_t b = 0;
    std::memcpy(&b, &f, 4);
    const uint16_t sign = uint16_t((b >> 16) & 0x8000);
    if (std::isinf(f))
        return uint16_t(sign | 0x7c00);
    if (f == 0.0f)
        return sign;
    const int exponent = int((b >> 23) & 0xff) - 127 + 15;
    REQUIRE(exponent >= 1);
    REQUIRE(exponent <= 30);
    REQUIRE((b & 0x1fff) == 0); // exactly representable
    return uint16_t(sign | (exponent << 10) | ((b >> 13) & 0x3ff));
}

/// A single-part scanline OpenEXR file, uncompressed, written by hand from the OpenEXR file
/// layout (magic, version, header attributes, line offset table, one block a scan line).
struct ExrChannelSpec {
    std::string name;
    bool half = false;
    std::vector<float> values; ///< data-window pixels, row-major
};
std::string handExr(std::vector<ExrChannelSpec> channels, std::array<int, 4> dataWindow,
                    std::array<int, 4> displayWindow) {
    std::sort(channels.begin(), channels.end(),
              [](const auto& a, const auto& b) { return a.name < b.name; });
    auto attribute = [](std::string& out, const std::string& name, const std::string& type,
                        const std::string& value) {
        out += name + '\0' + type + '\0';
        putLE(out, int32_t(value.size()));
        out += value;
    };
    auto box = [](const std::array<int, 4>& b) {
        std::string s;
        for (int v : b)
            putLE(s, int32_t(v));
        return s;
    };
    std::string out;
    putLE(out, int32_t(20000630)); // magic 76 2f 31 01
    putLE(out, int32_t(2));        // version 2, single-part scanline
    std::string chlist;
    for (const auto& c : channels) {
        chlist += c.name + '\0';
        putLE(chlist, int32_t(c.half ? 1 : 2));
        chlist += std::string(4, '\0'); // pLinear, reserved
        putLE(chlist, int32_t(1));
        putLE(chlist, int32_t(1));
    }
    chlist += '\0';
    std::string f1, v2f;
    putLE(f1, 1.0f);
    putLE(v2f, 0.0f);
    putLE(v2f, 0.0f);
    attribute(out, "channels", "chlist", chlist);
    attribute(out, "compression", "compression", std::string(1, '\0'));
    attribute(out, "dataWindow", "box2i", box(dataWindow));
    attribute(out, "displayWindow", "box2i", box(displayWindow));
    attribute(out, "lineOrder", "lineOrder", std::string(1, '\0'));
    attribute(out, "pixelAspectRatio", "float", f1);
    attribute(out, "screenWindowCenter", "v2f", v2f);
    attribute(out, "screenWindowWidth", "float", f1);
    out += '\0';

    const int w = dataWindow[2] - dataWindow[0] + 1, h = dataWindow[3] - dataWindow[1] + 1;
    std::vector<std::string> blocks;
    for (int row = 0; row < h; ++row) {
        std::string data;
        for (const auto& c : channels)
            for (int x = 0; x < w; ++x) {
                const float v = c.values[size_t(row * w + x)];
                if (c.half)
                    putLE(data, toHalf(v));
                else
                    putLE(data, v);
            }
        std::string block;
        putLE(block, int32_t(dataWindow[1] + row));
        putLE(block, int32_t(data.size()));
        blocks.push_back(block + data);
    }
    uint64_t offset = out.size() + 8 * size_t(h);
    for (const auto& b : blocks) {
        putLE(out, offset);
        offset += b.size();
    }
    for (const auto& b : blocks)
        out += b;
    return out;
}

/// A 16-bit PNG written by hand (signature, IHDR, one zlib IDAT of filter-0 rows, IEND).
std::string handPng16(int w, int h, int colorType, int channels,
                      const std::vector<uint16_t>& samples) {
    auto chunk = [](std::string& out, const char* type, const std::string& data) {
        putBE(out, uint32_t(data.size()));
        const std::string body = std::string(type, 4) + data;
        out += body;
        putBE(out,
              uint32_t(crc32(0, reinterpret_cast<const Bytef*>(body.data()), uInt(body.size()))));
    };
    std::string out = "\x89PNG\r\n\x1a\n";
    std::string ihdr;
    putBE(ihdr, uint32_t(w));
    putBE(ihdr, uint32_t(h));
    ihdr += char(16);
    ihdr += char(colorType);
    ihdr += std::string(3, '\0');
    chunk(out, "IHDR", ihdr);
    std::string raw;
    for (int y = 0; y < h; ++y) {
        raw += '\0';
        for (int i = 0; i < w * channels; ++i)
            putBE(raw, samples[size_t(y * w * channels + i)]);
    }
    uLongf size = compressBound(uLong(raw.size()));
    std::string z(size, '\0');
    REQUIRE(compress2(reinterpret_cast<Bytef*>(z.data()), &size,
                      reinterpret_cast<const Bytef*>(raw.data()), uLong(raw.size()), 6) == Z_OK);
    z.resize(size);
    chunk(out, "IDAT", z);
    chunk(out, "IEND", "");
    return out;
}

/// A PFM file: header text, then float32 values as given (the caller orders the rows).
std::string pfm(const std::string& header, const std::vector<float>& values, bool bigEndian) {
    std::string out = header;
    for (float v : values) {
        if (bigEndian)
            putBE(out, v);
        else
            putLE(out, v);
    }
    return out;
}

/// An .npy file with the dict text as given, padded with spaces to a multiple of 64 bytes.
std::string npy(const std::string& dict, const std::string& data, int major = 1) {
    const size_t lengthBytes = major == 1 ? 2 : 4;
    std::string header = dict;
    while ((6 + 2 + lengthBytes + header.size() + 1) % 64 != 0)
        header += ' ';
    header += '\n';
    std::string out = std::string("\x93") + "NUMPY";
    out += char(major);
    out += char(0);
    if (major == 1)
        putLE(out, uint16_t(header.size()));
    else
        putLE(out, uint32_t(header.size()));
    return out + header + data;
}
template <class T> std::string npyData(const std::vector<T>& values) {
    std::string s;
    for (T v : values)
        putLE(s, v);
    return s;
}

/// The value of channel c at pixel (x, y) of the decoded image.
float at(const OutsideImage& img, int c, int x, int y) {
    return img.rgba[size_t(c)][size_t(y) * size_t(img.width) + size_t(x)];
}

OutsideImageOptions withBackground(double r, double g, double b) {
    OutsideImageOptions o;
    o.background = std::array<double, 3>{r, g, b};
    return o;
}

/// The error reading `p` must raise; it names the file.
InputError readError(const fs::path& p, const OutsideImageOptions& o = {}) {
    const InputError e = catchInputError([&] { readOutsideImage(p, o); });
    INFO(e.message());
    CHECK(e.file() == p.string());
    return e;
}

bool contains(const std::string& s, const std::string& part) {
    return s.find(part) != std::string::npos;
}

/// A 5×3 RGBA test pattern: distinct values that float and half hold exactly, A in [0, 1].
float pattern(int c, int x, int y) {
    return c == 3 ? float(x + 5 * y) / 16.0f
                  : float(c + 1) * 0.125f + float(x) * 0.0625f + float(y) * 0.25f;
}

} // namespace

TEST_CASE("sRGB curve: both pieces against IEC 61966-2-1, continuity at the knee, round trip",
          "[io][outside]") {
    using dvrx::linearToSrgb;
    using dvrx::srgbToLinear;
    // Reference values of the closed form (computed independently, Python floats).
    CHECK_THAT(srgbToLinear(0.5), WithinAbs(0.21404114048223255, 1e-15));
    CHECK_THAT(srgbToLinear(128.0 / 255.0), WithinAbs(0.21586050011389926, 1e-15));
    CHECK_THAT(srgbToLinear(0.9), WithinAbs(0.7874122893956174, 1e-15));
    CHECK_THAT(srgbToLinear(0.02), WithinAbs(0.02 / 12.92, 1e-17)); // the linear piece
    CHECK_THAT(linearToSrgb(0.2), WithinAbs(0.48452920448170694, 1e-15));
    CHECK_THAT(linearToSrgb(0.75), WithinAbs(0.8808250210902997, 1e-15));
    CHECK_THAT(linearToSrgb(0.001), WithinAbs(0.01292, 1e-17));
    CHECK(srgbToLinear(0.0) == 0.0);
    CHECK(srgbToLinear(1.0) == 1.0);
    CHECK_THAT(linearToSrgb(1.0), WithinAbs(1.0, 1e-15));

    // At the knee both pieces meet to within the standard's rounding of its constants.
    const double knee = 0.04045;
    CHECK_THAT(knee / 12.92, WithinAbs(std::pow((knee + 0.055) / 1.055, 2.4), 1e-7));
    CHECK_THAT(srgbToLinear(std::nextafter(knee, 1.0)), WithinAbs(srgbToLinear(knee), 1e-7));
    const double linKnee = 0.0031308;
    CHECK_THAT(linearToSrgb(std::nextafter(linKnee, 1.0)), WithinAbs(linearToSrgb(linKnee), 1e-7));

    // Round trip and monotonicity over [0, 1].
    double previous = -1.0;
    for (int i = 0; i <= 1000; ++i) {
        const double v = i / 1000.0;
        INFO(v);
        CHECK_THAT(linearToSrgb(srgbToLinear(v)), WithinAbs(v, 1e-12));
        CHECK_THAT(srgbToLinear(linearToSrgb(v)), WithinAbs(v, 1e-12));
        CHECK(srgbToLinear(v) > previous);
        previous = srgbToLinear(v);
    }
}

TEST_CASE("outside EXR: float RGBA written by writeExr reads back exactly", "[io][outside]") {
    REQUIRE(littleEndianHost());
    dvrx::LayeredImage img(5, 3);
    for (int c = 0; c < 4; ++c) {
        auto& ch = img.addChannel(std::string(1, "RGBA"[c]));
        for (int y = 0; y < 3; ++y)
            for (int x = 0; x < 5; ++x)
                ch[size_t(y * 5 + x)] = pattern(c, x, y);
    }
    auto& other = img.addChannel("beauty.R", 0.5f);
    img.addChannel("beauty.G", 0.25f);
    img.addChannel("beauty.B", 0.125f);
    img.addChannel("beauty.A", 1.0f);
    other[7] = 0.75f;
    const fs::path p = scratch("rgba.exr");
    dvrx::writeExr(img, p);

    const OutsideImage out = readOutsideImage(p, {});
    CHECK(out.format == "exr");
    CHECK(out.width == 5);
    CHECK(out.height == 3);
    CHECK(out.fileChannels == 4);
    CHECK(out.bits == 32);
    CHECK(out.hasAlpha);
    for (int c = 0; c < 4; ++c)
        for (int y = 0; y < 3; ++y)
            for (int x = 0; x < 5; ++x)
                CHECK(at(out, c, x, y) == pattern(c, x, y));

    SECTION("a named layer") {
        OutsideImageOptions o;
        o.layer = "beauty";
        const OutsideImage b = readOutsideImage(p, o);
        CHECK(at(b, 0, 2, 1) == 0.75f);
        CHECK(at(b, 0, 0, 0) == 0.5f);
        CHECK(at(b, 1, 0, 0) == 0.25f);
        CHECK(at(b, 2, 4, 2) == 0.125f);
        CHECK(at(b, 3, 4, 2) == 1.0f);
    }
    SECTION("a missing layer lists the layers present") {
        OutsideImageOptions o;
        o.layer = "diffuse";
        const InputError e = readError(p, o);
        CHECK(e.field() == "diffuse.R");
        CHECK(contains(e.reason(), "(top level) A B G R"));
        CHECK(contains(e.reason(), "beauty: A B G R"));
    }
}

TEST_CASE("outside EXR: half channels, RGB without alpha, data window inside the display window",
          "[io][outside]") {
    REQUIRE(littleEndianHost());
    std::vector<ExrChannelSpec> ch;
    for (int c = 0; c < 4; ++c) {
        ExrChannelSpec s{std::string(1, "RGBA"[c]), true, {}};
        for (int y = 0; y < 3; ++y)
            for (int x = 0; x < 5; ++x)
                s.values.push_back(pattern(c, x, y));
        ch.push_back(s);
    }
    SECTION("half RGBA") {
        const fs::path p = scratch("half.exr");
        writeBytes(p, handExr(ch, {0, 0, 4, 2}, {0, 0, 4, 2}));
        const OutsideImage out = readOutsideImage(p, {});
        CHECK(out.bits == 16);
        CHECK(out.fileChannels == 4);
        for (int c = 0; c < 4; ++c)
            for (int y = 0; y < 3; ++y)
                for (int x = 0; x < 5; ++x)
                    CHECK(at(out, c, x, y) == pattern(c, x, y));
    }
    SECTION("half NaN names the pixel and channel") {
        ch[1].values[size_t(2 * 5 + 3)] = std::numeric_limits<float>::quiet_NaN(); // (3, 2), G
        const fs::path p = scratch("nan.exr");
        writeBytes(p, handExr(ch, {0, 0, 4, 2}, {0, 0, 4, 2}));
        const InputError e = readError(p);
        CHECK(e.field() == "G");
        CHECK(e.value() == "nan");
        CHECK(contains(e.reason(), "(3, 2)"));
    }
    SECTION("RGB only: refused without a background, composited colour and A = 1 with one") {
        ch.pop_back();
        const fs::path p = scratch("rgb.exr");
        writeBytes(p, handExr(ch, {0, 0, 4, 2}, {0, 0, 4, 2}));
        const InputError e = readError(p);
        CHECK(e.field() == "A");
        CHECK(contains(e.reason(), "--background R,G,B"));
        const OutsideImage out = readOutsideImage(p, withBackground(0.5, 0.5, 0.5));
        CHECK_FALSE(out.hasAlpha);
        CHECK(out.fileChannels == 3);
        CHECK(at(out, 0, 4, 2) == pattern(0, 4, 2));
        CHECK(at(out, 3, 4, 2) == 1.0f);
    }
    SECTION("the image is the display window; outside the data window it is 0") {
        // Data window (1, 1)-(5, 3) in a display window (0, 0)-(4, 3): a 5×4 image whose row 0
        // and column 0 are empty and whose data column x = 5 is cut off.
        const fs::path p = scratch("window.exr");
        writeBytes(p, handExr(ch, {1, 1, 5, 3}, {0, 0, 4, 3}));
        const OutsideImage out = readOutsideImage(p, {});
        CHECK(out.width == 5);
        CHECK(out.height == 4);
        for (int c = 0; c < 4; ++c)
            for (int y = 0; y < 4; ++y)
                for (int x = 0; x < 5; ++x) {
                    INFO(c << " " << x << " " << y);
                    const float want = x == 0 || y == 0 ? 0.0f : pattern(c, x - 1, y - 1);
                    CHECK(at(out, c, x, y) == want);
                }
    }
    SECTION("a UINT channel is refused") {
        std::string bytes = handExr(ch, {0, 0, 4, 2}, {0, 0, 4, 2});
        // Turn "A"'s type (HALF, 1) into UINT (0): the first channel of the sorted list.
        const size_t at = bytes.find(std::string("A\0", 2));
        REQUIRE(at != std::string::npos);
        bytes[at + 2] = 0;
        const fs::path p = scratch("uint.exr");
        writeBytes(p, bytes);
        const InputError e = readError(p);
        CHECK(e.field() == "A");
        CHECK(e.value() == "UINT");
    }
    SECTION("a truncated file") {
        const std::string bytes = handExr(ch, {0, 0, 4, 2}, {0, 0, 4, 2});
        const fs::path p = scratch("cut.exr");
        writeBytes(p, bytes.substr(0, bytes.size() - 20));
        CHECK(contains(readError(p).reason(), "OpenEXR"));
        writeBytes(p, bytes.substr(0, 30));
        CHECK(contains(readError(p).reason(), "OpenEXR"));
        writeBytes(p, "not an exr file at all");
        CHECK(contains(readError(p).reason(), "not a valid OpenEXR file"));
    }
}

TEST_CASE("outside PNG: 8-bit through stb_image_write, sRGB decoded within the quantisation bound",
          "[io][outside]") {
    // Linear values encoded to sRGB bytes, as a renderer writing a PNG does.
    const int w = 4, h = 3;
    std::vector<double> linear;
    std::vector<uint8_t> bytes;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 4; ++c) {
                const double v = c == 3 ? (x + w * y) / 11.0 : (x + w * y + c) / 14.0;
                linear.push_back(v);
                const double stored = c == 3 ? v : dvrx::linearToSrgb(v);
                bytes.push_back(uint8_t(std::lround(stored * 255.0)));
            }
    const fs::path p = scratch("rgba8.png");
    REQUIRE(stbi_write_png(p.c_str(), w, h, 4, bytes.data(), w * 4) != 0);

    const OutsideImage out = readOutsideImage(p, {});
    CHECK(out.format == "png");
    CHECK(out.bits == 8);
    CHECK(out.fileChannels == 4);
    CHECK(out.hasAlpha);
    // Half a step of 1/255 in the encoded value, times the curve's largest slope
    // d/dv ((v + 0.055)/1.055)^2.4 ≤ 2.4/1.055 on [0, 1].
    const double colourBound = 0.5 / 255.0 * 2.4 / 1.055;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 4; ++c) {
                const size_t i = size_t((y * w + x) * 4 + c);
                INFO(x << " " << y << " " << c);
                CHECK_THAT(at(out, c, x, y),
                           WithinAbs(linear[i], c == 3 ? 0.5 / 255 : colourBound));
                // And exactly the closed form of the byte.
                const double want =
                    c == 3 ? bytes[i] / 255.0 : dvrx::srgbToLinear(bytes[i] / 255.0);
                CHECK_THAT(at(out, c, x, y), WithinAbs(want, 1e-7));
            }

    SECTION("--linear: the bytes / 255") {
        OutsideImageOptions o;
        o.linear = true;
        const OutsideImage lin = readOutsideImage(p, o);
        for (int c = 0; c < 4; ++c)
            CHECK_THAT(at(lin, c, 2, 1),
                       WithinAbs(bytes[size_t((1 * w + 2) * 4 + c)] / 255.0, 1e-7));
    }
    SECTION("--straight-alpha: colour times alpha after decoding") {
        OutsideImageOptions o;
        o.straightAlpha = true;
        const OutsideImage s = readOutsideImage(p, o);
        for (int c = 0; c < 3; ++c)
            CHECK_THAT(at(s, c, 3, 2), WithinAbs(at(out, c, 3, 2) * at(out, 3, 3, 2), 1e-7));
        CHECK(at(s, 3, 3, 2) == at(out, 3, 3, 2));
    }
    SECTION("--background with alpha: un-composited to premultiplied colour") {
        const OutsideImage b = readOutsideImage(p, withBackground(0.25, 0.5, 1.0));
        const double bg[3] = {0.25, 0.5, 1.0};
        for (int c = 0; c < 3; ++c)
            CHECK_THAT(at(b, c, 1, 2),
                       WithinAbs(at(out, c, 1, 2) - (1.0 - at(out, 3, 1, 2)) * bg[c], 1e-7));
        CHECK(at(b, 3, 1, 2) == at(out, 3, 1, 2));
        CHECK(b.hasAlpha);
    }
}

TEST_CASE("outside PNG: grey, grey + alpha, RGB, and 16-bit written by hand", "[io][outside]") {
    const uint8_t grey[6] = {0, 51, 102, 153, 204, 255};
    const fs::path g = scratch("grey.png");
    REQUIRE(stbi_write_png(g.c_str(), 3, 2, 1, grey, 3) != 0);
    const InputError e = readError(g);
    CHECK(contains(e.reason(), "--background"));
    OutsideImageOptions lin = withBackground(0, 0, 0);
    lin.linear = true;
    const OutsideImage gi = readOutsideImage(g, lin);
    CHECK(gi.fileChannels == 1);
    CHECK_FALSE(gi.hasAlpha);
    for (int c = 0; c < 3; ++c)
        CHECK_THAT(at(gi, c, 1, 1), WithinAbs(204.0 / 255.0, 1e-7));
    CHECK(at(gi, 3, 1, 1) == 1.0f);

    const uint8_t greyAlpha[4] = {255, 128, 64, 255}; // (255, A 128/255), (64, A 1)
    const fs::path ga = scratch("grey-alpha.png");
    REQUIRE(stbi_write_png(ga.c_str(), 2, 1, 2, greyAlpha, 4) != 0);
    const OutsideImage gai = readOutsideImage(ga, {});
    CHECK(gai.fileChannels == 2);
    CHECK(gai.hasAlpha);
    CHECK_THAT(at(gai, 1, 0, 0), WithinAbs(1.0, 1e-7));
    CHECK_THAT(at(gai, 3, 0, 0), WithinAbs(128.0 / 255.0, 1e-7)); // alpha is not sRGB-decoded
    CHECK_THAT(at(gai, 2, 1, 0), WithinAbs(dvrx::srgbToLinear(64.0 / 255.0), 1e-7));

    const uint8_t rgb[6] = {10, 20, 30, 40, 50, 60};
    const fs::path r = scratch("rgb.png");
    REQUIRE(stbi_write_png(r.c_str(), 2, 1, 3, rgb, 6) != 0);
    const OutsideImage ri = readOutsideImage(r, withBackground(1, 1, 1));
    CHECK(ri.fileChannels == 3);
    CHECK_THAT(at(ri, 2, 1, 0), WithinAbs(dvrx::srgbToLinear(60.0 / 255.0), 1e-7));

    // 16-bit RGBA and grey: the samples / 65535, within float rounding.
    std::vector<uint16_t> s16;
    for (int i = 0; i < 2 * 3 * 4; ++i)
        s16.push_back(uint16_t(i * 2731 + 7));
    const fs::path p16 = scratch("rgba16.png");
    writeBytes(p16, handPng16(2, 3, 6, 4, s16));
    OutsideImageOptions linear;
    linear.linear = true;
    const OutsideImage i16 = readOutsideImage(p16, linear);
    CHECK(i16.bits == 16);
    CHECK(i16.fileChannels == 4);
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 2; ++x)
            for (int c = 0; c < 4; ++c)
                CHECK_THAT(at(i16, c, x, y),
                           WithinRel(s16[size_t((y * 2 + x) * 4 + c)] / 65535.0, 1e-7));
    const OutsideImage srgb16 = readOutsideImage(p16, {});
    CHECK_THAT(at(srgb16, 0, 1, 2),
               WithinAbs(dvrx::srgbToLinear(s16[size_t((2 * 2 + 1) * 4)] / 65535.0), 1e-7));

    const fs::path g16 = scratch("grey16.png");
    writeBytes(g16, handPng16(3, 1, 0, 1, {0, 32768, 65535}));
    const OutsideImage gi16 = readOutsideImage(g16, lin);
    CHECK(gi16.bits == 16);
    CHECK_THAT(at(gi16, 1, 1, 0), WithinAbs(32768.0 / 65535.0, 1e-7));
    CHECK(at(gi16, 2, 2, 0) == 1.0f);
}

TEST_CASE("outside PNG: bad files", "[io][outside]") {
    const fs::path p = scratch("bad.png");
    writeBytes(p, "GIF89a not a png");
    CHECK(contains(readError(p).reason(), "PNG signature"));
    std::vector<uint16_t> s16(16, 1000);
    const std::string good = handPng16(2, 2, 6, 4, s16);
    writeBytes(p, good.substr(0, good.size() / 2));
    CHECK(contains(readError(p).reason(), "PNG"));
    // A JPEG renamed .png is not decoded as a JPEG.
    writeBytes(p, std::string("\xff\xd8\xff\xe0", 4) + std::string(100, '\0'));
    CHECK(contains(readError(p).reason(), "PNG signature"));
    // More pixels than the limit: refused before decoding.
    writeBytes(p, good);
    OutsideImageOptions o;
    o.maxPixels = 3;
    const InputError e = readError(p, o);
    CHECK(e.value() == "2x2");
    CHECK(contains(e.reason(), "--max-pixels"));
}

TEST_CASE("outside PFM: rows bottom to top, both byte orders, grey", "[io][outside]") {
    REQUIRE(littleEndianHost());
    // A 3×2 RGB image; the file stores the bottom row (y = 1) first.
    auto value = [](int c, int x, int y) {
        return float(c) + 10.0f * float(x) + 100.0f * float(y);
    };
    std::vector<float> fileOrder;
    for (int y = 1; y >= 0; --y)
        for (int x = 0; x < 3; ++x)
            for (int c = 0; c < 3; ++c)
                fileOrder.push_back(value(c, x, y));
    for (const bool big : {false, true}) {
        INFO("big-endian " << big);
        const fs::path p = scratch(big ? "big.pfm" : "little.pfm");
        writeBytes(p, pfm(big ? "PF\n3 2\n1.0\n" : "PF\n3 2\n-1.0\n", fileOrder, big));
        const InputError e = readError(p);
        CHECK(contains(e.reason(), "--background"));
        const OutsideImage out = readOutsideImage(p, withBackground(0, 0, 0));
        CHECK(out.format == "pfm");
        CHECK(out.fileChannels == 3);
        CHECK(out.bits == 32);
        for (int y = 0; y < 2; ++y)
            for (int x = 0; x < 3; ++x)
                for (int c = 0; c < 3; ++c)
                    CHECK(at(out, c, x, y) == value(c, x, y));
        CHECK(at(out, 3, 0, 0) == 1.0f);
    }
    // Grey, with the header on one line and a scale magnitude other than 1 (ignored).
    const fs::path g = scratch("grey.pfm");
    writeBytes(g, pfm("Pf 2 2 -0.5\n", {0.25f, 0.5f, 1.5f, 2.0f}, false));
    const OutsideImage gi = readOutsideImage(g, withBackground(0, 0, 0));
    CHECK(gi.fileChannels == 1);
    CHECK(at(gi, 0, 0, 0) == 1.5f); // top row = the file's second row
    CHECK(at(gi, 2, 1, 1) == 0.5f);
    // --srgb decodes any format.
    OutsideImageOptions s = withBackground(0, 0, 0);
    s.srgb = true;
    CHECK_THAT(at(readOutsideImage(g, s), 1, 1, 0), WithinAbs(dvrx::srgbToLinear(2.0), 1e-6));
}

TEST_CASE("outside PFM: bad headers and sizes", "[io][outside]") {
    const fs::path p = scratch("bad.pfm");
    const OutsideImageOptions o = withBackground(0, 0, 0);
    auto check = [&](const std::string& bytes, const std::string& field, const std::string& part) {
        INFO(field << ": " << part);
        writeBytes(p, bytes);
        const InputError e = readError(p, o);
        CHECK(e.field() == field);
        CHECK(contains(e.reason(), part));
    };
    const std::string data(2 * 2 * 3 * 4, '\0');
    check("P6\n2 2\n255\n" + data, "magic", "not a PFM file");
    check("PF\nx 2\n-1\n" + data, "width", "positive integer");
    check("PF\n2 -2\n-1\n" + data, "height", "positive integer");
    check("PF\n0 2\n-1\n", "width x height", "no pixels");
    check("PF\n2 2\n0\n" + data, "scale", "non-zero");
    check("PF\n2 2\nnan\n" + data, "scale", "non-zero");
    check("PF\n2 2\n-1\n" + data.substr(7), "width x height", "truncated");
    check("PF\n2 2\n-1\n" + data + "xx", "width x height", "trailing");
    check("PF\n2 2", "header", "incomplete");
    check("PF\n2 2\n-1" + std::string(300, '0') + "\n", "header", "incomplete");
    check("PF\n100000 100000\n-1\n", "width x height", "--max-pixels");
    // NaN and Inf name the pixel in dvrx's order and the row in the file's.
    std::vector<float> v(12, 0.5f);
    v[3 * 1 + 2] = std::numeric_limits<float>::infinity(); // file row 0 (bottom), x 1, B
    writeBytes(p, pfm("PF\n2 2\n-1\n", v, false));
    const InputError e = readError(p, o);
    CHECK(e.field() == "B");
    CHECK(e.value() == "inf");
    CHECK(contains(e.reason(), "(1, 1)"));
    CHECK(contains(e.reason(), "file row 0 from the bottom"));
}

TEST_CASE("outside npy: float32 and float64, (H, W, 4) and (H, W, 3), header variants",
          "[io][outside]") {
    REQUIRE(littleEndianHost());
    auto value = [](int c, int x, int y) { return float(c) * 0.25f + float(x) + 8.0f * float(y); };
    std::vector<float> v4;
    std::vector<double> v3;
    for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 3; ++x) {
            for (int c = 0; c < 4; ++c)
                v4.push_back(c == 3 ? 0.5f : value(c, x, y));
            for (int c = 0; c < 3; ++c)
                v3.push_back(value(c, x, y));
        }
    const std::string dict4 = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3, 4), }";
    struct Variant {
        const char* name;
        std::string bytes;
    };
    const std::vector<Variant> variants = {
        {"numpy 1.0", npy(dict4, npyData(v4))},
        {"numpy 2.0", npy(dict4, npyData(v4), 2)},
        {"numpy 3.0", npy(dict4, npyData(v4), 3)},
        {"keys reordered, double quotes, no trailing comma",
         npy(R"({"shape":(2,3,4),"fortran_order":False,"descr":"<f4"})", npyData(v4))},
    };
    for (const auto& variant : variants) {
        INFO(variant.name);
        const fs::path p = scratch("a.npy");
        writeBytes(p, variant.bytes);
        const OutsideImage out = readOutsideImage(p, {});
        CHECK(out.format == "npy");
        CHECK(out.width == 3);
        CHECK(out.height == 2);
        CHECK(out.bits == 32);
        CHECK(out.fileChannels == 4);
        for (int y = 0; y < 2; ++y)
            for (int x = 0; x < 3; ++x)
                for (int c = 0; c < 3; ++c)
                    CHECK(at(out, c, x, y) == value(c, x, y)); // row 0 of the array on top
        CHECK(at(out, 3, 2, 1) == 0.5f);
    }
    const fs::path p3 = scratch("rgb.npy");
    writeBytes(p3,
               npy("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3, 3), }", npyData(v3)));
    CHECK(contains(readError(p3).reason(), "--background"));
    const OutsideImage out = readOutsideImage(p3, withBackground(0.5, 0.5, 0.5));
    CHECK(out.bits == 64);
    CHECK(out.fileChannels == 3);
    CHECK_FALSE(out.hasAlpha);
    CHECK(at(out, 2, 2, 1) == value(2, 2, 1));
    CHECK(at(out, 3, 2, 1) == 1.0f);
}

TEST_CASE("outside npy: bad headers, dtypes, shapes and sizes", "[io][outside]") {
    const fs::path p = scratch("bad.npy");
    auto check = [&](const std::string& bytes, const std::string& field, const std::string& part) {
        INFO(field << ": " << part);
        writeBytes(p, bytes);
        const InputError e = readError(p);
        CHECK(e.field() == field);
        CHECK(contains(e.reason(), part));
    };
    auto dict = [](const std::string& descr, const std::string& fortran, const std::string& shape) {
        return "{'descr': '" + descr + "', 'fortran_order': " + fortran + ", 'shape': " + shape +
               ", }";
    };
    const std::string data(2 * 2 * 4 * 4, '\0');
    check(npy(dict("<f4", "True", "(2, 2, 4)"), data), "fortran_order", "Fortran");
    check(npy(dict("<i4", "False", "(2, 2, 4)"), data), "descr", "float32");
    check(npy(dict("|u1", "False", "(2, 2, 4)"), data), "descr", "float32");
    check(npy(dict(">f4", "False", "(2, 2, 4)"), data), "descr", "big-endian");
    check(npy(dict("<f4", "False", "(2, 2)"), data), "shape", "(H, W, 4)");
    check(npy(dict("<f4", "False", "(2, 2, 2)"), data), "shape", "(H, W, 4)");
    check(npy(dict("<f4", "False", "(1, 2, 2, 4)"), data), "shape", "(H, W, 4)");
    check(npy(dict("<f4", "False", "(0, 2, 4)"), ""), "shape", "no pixels");
    check(npy(dict("<f4", "False", "(2, 2, 4)"), data.substr(5)), "shape", "truncated");
    check(npy(dict("<f4", "False", "(2, 2, 4)"), data + "x"), "shape", "trailing");
    check(npy(dict("<f4", "False", "(99999, 99999, 4)"), data), "shape", "--max-pixels");
    check(npy(dict("<f4", "False", "(2, 2, 99999999999)"), data), "header", "below 2^31");
    check(npy("{'descr': '<f4', 'shape': (2, 2, 4)}", data), "header", "fortran_order");
    check(npy("{'descr': '<f4', 'descr': '<f4', 'fortran_order': False, 'shape': (2, 2, 4)}", data),
          "header", "duplicate");
    check(npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2, 4), 'x': 1}", data),
          "header", "unknown header key");
    check(npy("{'descr': '<f4', 'fortran_order': Maybe, 'shape': (2, 2, 4)}", data), "header",
          "True or False");
    check(npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2, 4)} junk", data), "header",
          "after the header");
    check(npy("{'descr': '<f4\\n', 'fortran_order': False, 'shape': (2, 2, 4)}", data), "header",
          "escapes");
    check(npy("{'descr': '<f4", ""), "header", "unterminated");
    check("\x93NUMPX" + std::string(100, ' '), "magic", "not an .npy file");
    check(std::string("\x93") + "NUMPY\x04" + std::string(1, '\0') + std::string(100, ' '),
          "version", "unsupported");
    // A header length past the end of the file.
    std::string cut = npy(dict("<f4", "False", "(2, 2, 4)"), "");
    check(cut.substr(0, 40), "header", "ends inside the header");
    std::string huge = std::string("\x93") + "NUMPY" + char(2) + char(0);
    putLE(huge, uint32_t(1) << 30);
    check(huge + "{}", "header", "longer than");

    // NaN names the pixel and the array index; float64 beyond float32 is refused.
    std::vector<float> v(16, 0.25f);
    v[size_t((1 * 2 + 0) * 4 + 1)] = std::numeric_limits<float>::quiet_NaN(); // [1, 0, 1]
    writeBytes(p, npy(dict("<f4", "False", "(2, 2, 4)"), npyData(v)));
    InputError e = readError(p);
    CHECK(e.field() == "G");
    CHECK(contains(e.reason(), "(0, 1)"));
    CHECK(contains(e.reason(), "array index [1, 0, 1]"));
    std::vector<double> d(16, 0.25);
    d[5] = 1e300;
    writeBytes(p, npy(dict("<f8", "False", "(2, 2, 4)"), npyData(d)));
    e = readError(p);
    CHECK(e.field() == "G");
    CHECK(contains(e.reason(), "float32 range"));
}

TEST_CASE("outside images: alpha range, options and files", "[io][outside]") {
    auto rgbaNpy = [](float alpha) {
        std::vector<float> v(2 * 2 * 4, 0.25f);
        v[size_t((1 * 2 + 1) * 4 + 3)] = alpha; // pixel (1, 1)
        return npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2, 4), }", npyData(v));
    };
    const fs::path p = scratch("alpha.npy");
    SECTION("alpha within the tolerance is clamped, beyond it refused") {
        writeBytes(p, rgbaNpy(1.0f + 5e-6f));
        CHECK(at(readOutsideImage(p, {}), 3, 1, 1) == 1.0f);
        writeBytes(p, rgbaNpy(-5e-6f));
        CHECK(at(readOutsideImage(p, {}), 3, 1, 1) == 0.0f);
        writeBytes(p, rgbaNpy(1.5f));
        InputError e = readError(p);
        CHECK(e.field() == "A");
        CHECK(e.value() == "1.5");
        CHECK(contains(e.reason(), "(1, 1)"));
        writeBytes(p, rgbaNpy(-0.01f));
        e = readError(p);
        CHECK(e.field() == "A");
        CHECK(contains(e.reason(), "[0, 1]"));
    }
    SECTION("contradicting options") {
        writeBytes(p, rgbaNpy(0.5f));
        OutsideImageOptions o;
        o.linear = true;
        o.srgb = true;
        CHECK(catchInputError([&] { readOutsideImage(p, o); }).field() == "--srgb");
        OutsideImageOptions s = withBackground(0, 0, 0);
        s.straightAlpha = true;
        CHECK(catchInputError([&] { readOutsideImage(p, s); }).field() == "--straight-alpha");
        OutsideImageOptions n = withBackground(0, std::nan(""), 0);
        CHECK(catchInputError([&] { readOutsideImage(p, n); }).field() == "--background");
    }
    SECTION("missing, folder, unknown extension") {
        const fs::path missing = scratch("missing.exr");
        CHECK(contains(readError(missing).reason(), "no such file"));
        const fs::path dir = dvrx::test::scratchDir("outside-dir") / "d.png";
        fs::create_directories(dir);
        CHECK(contains(readError(dir).reason(), "not a regular file"));
        const fs::path tif = scratch("image.tif");
        writeBytes(tif, "II*");
        const InputError e = readError(tif);
        CHECK(e.value() == ".tif");
        CHECK(contains(e.reason(), ".npy"));
        const fs::path upper = scratch("UPPER.NPY");
        writeBytes(upper, rgbaNpy(0.5f));
        CHECK(readOutsideImage(upper, {}).format == "npy");
    }
}
