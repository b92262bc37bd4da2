#include "io/outside_image.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <string_view>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <stb_image.h>

#include "core/error.h"
#include "io/format_common.h"

namespace dvrx {

namespace fs = std::filesystem;

namespace {

/// The file's values before any decoding: up to 4 planes (grey files use plane 0 for all three
/// colour channels), row 0 the top row.
struct StoredImage {
    int width = 0, height = 0;
    int channels = 0; ///< as found in the file, 1-4
    int bits = 0;
    bool grey = false;  ///< plane 0 is grey (Y): copied to G and B after decoding
    bool alpha = false; ///< plane 3 is alpha
    std::array<std::vector<float>, 4> planes;
    std::array<std::string, 4> names = {"R", "G", "B", "A"}; ///< channel names for messages
    /// Where pixel (x, y) lies in the file, for messages ("" when (x, y) says it all).
    std::string (*where)(int x, int y, int c, const StoredImage& image) = nullptr;
};

[[noreturn]] void fail(const fs::path& path, const std::string& field, const std::string& value,
                       const std::string& reason) {
    throw InputError(path.string(), field, value, reason);
}

std::string pixelText(int x, int y) {
    return "pixel (x, y) = (" + std::to_string(x) + ", " + std::to_string(y) +
           ") (y = 0 the top row)";
}

std::string sizeText(int64_t w, int64_t h) {
    return std::to_string(w) + "x" + std::to_string(h);
}

/// Width and height at least 1 and at most maxPixels pixels, before anything is allocated.
void checkSize(const fs::path& path, const std::string& field, int64_t w, int64_t h,
               int64_t maxPixels) {
    if (w < 1 || h < 1)
        fail(path, field, sizeText(w, h), "the image has no pixels");
    // At most 2^56 pixels whatever the limit, so that byte counts (32 a pixel) fit in 64 bits.
    if (w > std::numeric_limits<int>::max() || h > std::numeric_limits<int>::max() ||
        w > maxPixels / h || w * h > (int64_t(1) << 56))
        fail(path, field, sizeText(w, h),
             "more than " + std::to_string(maxPixels) +
                 " pixels, the limit (raise it with --max-pixels N; see docs/inputs.md)");
}

void allocatePlanes(StoredImage& s, int count) {
    for (int c = 0; c < count; ++c)
        s.planes[size_t(c)].assign(size_t(s.width) * size_t(s.height), 0.0f);
}

// ---------------------------------------------------------------------------------------------
// OpenEXR

/// "layers in the file: (top level) A B G R; a: A B G R ncells ...", for a missing channel.
std::string exrLayerList(const Imf::ChannelList& channels) {
    std::map<std::string, std::vector<std::string>> layers;
    for (auto it = channels.begin(); it != channels.end(); ++it) {
        const std::string name = it.name();
        const auto dot = name.rfind('.');
        if (dot == std::string::npos)
            layers[""].push_back(name);
        else
            layers[name.substr(0, dot)].push_back(name.substr(dot + 1));
    }
    std::string out = "layers in the file:";
    int shown = 0;
    for (const auto& [layer, names] : layers) {
        if (++shown > 12) {
            out += " ... (" + std::to_string(layers.size()) + " layers)";
            break;
        }
        out += (shown > 1 ? "; " : " ") + (layer.empty() ? std::string("(top level)") : layer);
        out += layer.empty() ? "" : ":";
        for (size_t i = 0; i < names.size() && i < 8; ++i)
            out += " " + names[i];
        if (names.size() > 8)
            out += " ...";
    }
    return layers.empty() ? "the file has no channels" : out;
}

StoredImage readExrImage(const fs::path& path, const OutsideImageOptions& options) {
    (void)io::regularFileSize(path);
    StoredImage s;
    try {
        Imf::InputFile file(path.c_str());
        const Imf::Header& header = file.header();
        const Imath::Box2i data = header.dataWindow();
        const Imath::Box2i display = header.displayWindow();
        const int64_t dataW = int64_t(data.max.x) - data.min.x + 1;
        const int64_t dataH = int64_t(data.max.y) - data.min.y + 1;
        const int64_t dispW = int64_t(display.max.x) - display.min.x + 1;
        const int64_t dispH = int64_t(display.max.y) - display.min.y + 1;
        checkSize(path, "dataWindow", dataW, dataH, options.maxPixels);
        checkSize(path, "displayWindow", dispW, dispH, options.maxPixels);

        // The four channels of the layer: R, G, B required, A optional.
        const std::string prefix = options.layer.empty() ? "" : options.layer + ".";
        const Imf::ChannelList& list = header.channels();
        for (int c = 0; c < 4; ++c) {
            const std::string name = prefix + "RGBA"[c];
            s.names[size_t(c)] = name;
            const Imf::Channel* ch = list.findChannel(name);
            if (!ch) {
                if (c == 3)
                    break;
                fail(path, name, "",
                     "channel not found" +
                         std::string(options.layer.empty()
                                         ? " (no --layer given: R, G, B, A are read)"
                                         : " (layer '" + options.layer + "')") +
                         "; " + exrLayerList(list));
            }
            if (ch->type != Imf::HALF && ch->type != Imf::FLOAT)
                fail(path, name, "UINT", "colour and alpha channels must be HALF or FLOAT");
            if (ch->xSampling != 1 || ch->ySampling != 1)
                fail(path, name, "", "subsampled channels are not supported");
            s.bits = std::max(s.bits, ch->type == Imf::HALF ? 16 : 32);
            s.channels = c + 1;
        }
        s.alpha = s.channels == 4;

        // Read the data window (OpenEXR converts HALF to FLOAT), row data.min.y first: EXR's
        // y grows downwards, so that is the top row.
        StoredImage dataPart;
        dataPart.width = int(dataW);
        dataPart.height = int(dataH);
        allocatePlanes(dataPart, s.channels);
        Imf::FrameBuffer frame;
        for (int c = 0; c < s.channels; ++c)
            frame.insert(s.names[size_t(c)],
                         Imf::Slice::Make(Imf::FLOAT, dataPart.planes[size_t(c)].data(), data,
                                          sizeof(float), sizeof(float) * size_t(dataW)));
        file.setFrameBuffer(frame);
        file.readPixels(data.min.y, data.max.y);

        // The image is the display window; pixels outside the data window are 0 (transparent),
        // and data outside the display window is cut off, as viewers show it.
        s.width = int(dispW);
        s.height = int(dispH);
        if (data == display) {
            s.planes = std::move(dataPart.planes);
            return s;
        }
        allocatePlanes(s, s.channels);
        const int x0 = std::max(data.min.x, display.min.x),
                  x1 = std::min(data.max.x, display.max.x);
        const int y0 = std::max(data.min.y, display.min.y),
                  y1 = std::min(data.max.y, display.max.y);
        for (int c = 0; c < s.channels; ++c)
            for (int y = y0; y <= y1; ++y)
                for (int x = x0; x <= x1; ++x)
                    s.planes[size_t(c)][size_t(y - display.min.y) * size_t(dispW) +
                                        size_t(x - display.min.x)] =
                        dataPart.planes[size_t(c)][size_t(y - data.min.y) * size_t(dataW) +
                                                   size_t(x - data.min.x)];
        return s;
    } catch (const InputError&) {
        throw;
    } catch (const std::exception& e) {
        fail(path, "", "", std::string("not a valid OpenEXR file: ") + e.what());
    }
}

// ---------------------------------------------------------------------------------------------
// PNG (stb_image)

std::string stbReason() {
    const char* reason = stbi_failure_reason();
    return reason ? reason : "unknown error";
}

StoredImage readPngImage(const fs::path& path, const OutsideImageOptions& options) {
    // A PNG holds at most 8 bytes a pixel plus deflate's framing; ancillary chunks (text, ICC
    // profiles) get 64 MiB. stb takes the length as an int.
    const int64_t size = io::regularFileSize(path);
    const int64_t cap = std::min<int64_t>(std::numeric_limits<int>::max(),
                                          options.maxPixels * 9 + (int64_t(64) << 20));
    if (size > cap)
        fail(path, "", std::to_string(size) + " bytes",
             "too large for a PNG of at most " + std::to_string(options.maxPixels) +
                 " pixels (raise --max-pixels N)");
    const std::vector<uint8_t> bytes = io::readFileRange(path, 0, size);
    static const uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (bytes.size() < 8 || std::memcmp(bytes.data(), kSignature, 8) != 0)
        fail(path, "", "", "not a PNG file (it does not start with the PNG signature)");

    const int len = int(bytes.size());
    int w = 0, h = 0, comp = 0;
    if (!stbi_info_from_memory(bytes.data(), len, &w, &h, &comp))
        fail(path, "", "", "not a valid PNG file: " + stbReason());
    checkSize(path, "IHDR", w, h, options.maxPixels);
    const bool is16 = stbi_is_16_bit_from_memory(bytes.data(), len) != 0;

    StoredImage s;
    void* pixels =
        is16 ? static_cast<void*>(stbi_load_16_from_memory(bytes.data(), len, &w, &h, &comp, 0))
             : static_cast<void*>(stbi_load_from_memory(bytes.data(), len, &w, &h, &comp, 0));
    if (!pixels)
        fail(path, "", "", "cannot decode the PNG file: " + stbReason());
    const std::unique_ptr<void, void (*)(void*)> owner(pixels, stbi_image_free);
    checkSize(path, "IHDR", w, h, options.maxPixels);
    if (comp < 1 || comp > 4)
        fail(path, "IHDR", std::to_string(comp), "unexpected channel count");

    s.width = w;
    s.height = h;
    s.channels = comp;
    s.bits = is16 ? 16 : 8;
    s.grey = comp <= 2;
    s.alpha = comp == 2 || comp == 4;
    if (s.grey)
        s.names = {"Y", "Y", "Y", "A"};
    allocatePlanes(s, 4);
    const double scale = is16 ? 1.0 / 65535.0 : 1.0 / 255.0;
    const size_t n = s.planes[0].size();
    for (size_t i = 0; i < n; ++i)
        for (int c = 0; c < comp; ++c) {
            const size_t at = i * size_t(comp) + size_t(c);
            const double v = is16 ? static_cast<const uint16_t*>(pixels)[at]
                                  : static_cast<const uint8_t*>(pixels)[at];
            // Grey + alpha: the second value is alpha.
            const int plane = s.grey && c == 1 ? 3 : c;
            s.planes[size_t(plane)][i] = float(v * scale);
        }
    return s;
}

// ---------------------------------------------------------------------------------------------
// Small helpers of the hand-written parsers

float decodeFloat32(const uint8_t* p, bool bigEndian) {
    uint8_t b[4];
    std::memcpy(b, p, 4);
    if (bigEndian != io::hostBigEndian())
        std::reverse(b, b + 4);
    float v;
    std::memcpy(&v, b, 4);
    return v;
}

double decodeFloat64(const uint8_t* p, bool bigEndian) {
    uint8_t b[8];
    std::memcpy(b, p, 8);
    if (bigEndian != io::hostBigEndian())
        std::reverse(b, b + 8);
    double v;
    std::memcpy(&v, b, 8);
    return v;
}

/// A decimal integer of digits only ("0012" is 12), nullopt when empty, not digits or > max.
std::optional<int64_t> parseCount(std::string_view s, int64_t max) {
    if (s.empty() || s.size() > 19)
        return std::nullopt;
    int64_t v = 0;
    for (char ch : s) {
        if (ch < '0' || ch > '9')
            return std::nullopt;
        v = v * 10 + (ch - '0');
        if (v > max)
            return std::nullopt;
    }
    return v;
}

/// "expected N bytes of pixel data after the H-byte header (...), the file has M"
void checkPayloadSize(const fs::path& path, const std::string& field, const std::string& value,
                      int64_t headerBytes, int64_t payloadBytes, int64_t fileBytes,
                      const std::string& what) {
    if (fileBytes - headerBytes == payloadBytes)
        return;
    fail(path, field, value,
         "expected " + std::to_string(payloadBytes) + " bytes of pixel data (" + what +
             ") after the " + std::to_string(headerBytes) + "-byte header, the file has " +
             std::to_string(fileBytes - headerBytes) +
             (fileBytes - headerBytes < payloadBytes ? " (truncated)" : " (trailing bytes)"));
}

// ---------------------------------------------------------------------------------------------
// PFM: "PF" (RGB) or "Pf" (grey), whitespace, width, height, scale (its sign is the byte order:
// negative little-endian), one whitespace character, then float32 rows from the bottom up.

constexpr size_t kMaxPfmHeader = 256;

std::string pfmWhere(int x, int y, int, const StoredImage& s) {
    return "file row " + std::to_string(s.height - 1 - y) + " from the bottom, column " +
           std::to_string(x);
}

StoredImage readPfmImage(const fs::path& path, const OutsideImageOptions& options) {
    const int64_t fileBytes = io::regularFileSize(path);
    const std::string head = io::readFilePrefix(path, kMaxPfmHeader);
    size_t pos = 0;
    auto isSpace = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
    // The next whitespace-separated token; "" when the header ends first.
    auto token = [&]() -> std::string_view {
        while (pos < head.size() && isSpace(head[pos]))
            ++pos;
        const size_t start = pos;
        while (pos < head.size() && !isSpace(head[pos]))
            ++pos;
        if (pos == head.size()) // a token must be followed by whitespace inside the header
            return {};
        return std::string_view(head).substr(start, pos - start);
    };
    const std::string_view magic = token();
    if (magic != "PF" && magic != "Pf")
        fail(path, "magic", std::string(magic.substr(0, 8)),
             "not a PFM file (it must start with \"PF\" for RGB or \"Pf\" for grey)");
    const bool grey = magic == "Pf";
    const std::string_view wText = token(), hText = token(), scaleText = token();
    if (scaleText.empty())
        fail(path, "header", "",
             "the PFM header (magic, width, height, scale) is incomplete or longer than " +
                 std::to_string(kMaxPfmHeader) + " bytes");
    const auto w = parseCount(wText, std::numeric_limits<int>::max());
    if (!w)
        fail(path, "width", std::string(wText), "must be a positive integer");
    const auto h = parseCount(hText, std::numeric_limits<int>::max());
    if (!h)
        fail(path, "height", std::string(hText), "must be a positive integer");
    const std::string scaleString(scaleText);
    char* end = nullptr;
    errno = 0;
    const double scale = std::strtod(scaleString.c_str(), &end);
    if (end != scaleString.c_str() + scaleString.size() || errno == ERANGE ||
        !std::isfinite(scale) || scale == 0.0)
        fail(path, "scale", scaleString,
             "must be a non-zero finite number (negative: little-endian, positive: big-endian)");
    const bool bigEndian = scale > 0;
    const int64_t headerBytes = int64_t(pos) + 1; // the one whitespace after the scale
    checkSize(path, "width x height", *w, *h, options.maxPixels);

    StoredImage s;
    s.width = int(*w);
    s.height = int(*h);
    s.channels = grey ? 1 : 3;
    s.bits = 32;
    s.grey = grey;
    if (grey)
        s.names = {"Y", "Y", "Y", "A"};
    s.where = pfmWhere;
    const int64_t values = *w * *h * s.channels;
    checkPayloadSize(path, "width x height", sizeText(*w, *h), headerBytes, values * 4, fileBytes,
                     std::to_string(*w) + " x " + std::to_string(*h) + " x " +
                         std::to_string(s.channels) + " float32");
    const std::vector<uint8_t> bytes = io::readFileRange(path, headerBytes, values * 4);
    allocatePlanes(s, grey ? 1 : 3);
    for (int row = 0; row < s.height; ++row) {
        const int y = s.height - 1 - row; // rows are stored from the bottom up
        for (int x = 0; x < s.width; ++x)
            for (int c = 0; c < s.channels; ++c) {
                const size_t at =
                    ((size_t(row) * size_t(s.width) + size_t(x)) * size_t(s.channels) + size_t(c)) *
                    4;
                s.planes[size_t(c)][size_t(y) * size_t(s.width) + size_t(x)] =
                    decodeFloat32(bytes.data() + at, bigEndian);
            }
    }
    return s;
}

// ---------------------------------------------------------------------------------------------
// NumPy .npy: "\x93NUMPY", version major.minor (1.0, 2.0, 3.0), header length (uint16 LE for
// 1.0, uint32 LE after), then a Python dict literal {'descr': '<f4', 'fortran_order': False,
// 'shape': (H, W, 4), } padded with spaces and '\n', then the array in C order.

constexpr size_t kMaxNpyHeader = size_t(1) << 16;

/// The header dict, parsed strictly: string keys, and string, True/False or integer-tuple
/// values; no escapes, nothing after the closing brace but whitespace.
struct NpyHeader {
    std::optional<std::string> descr;
    std::optional<bool> fortranOrder;
    std::optional<std::vector<int64_t>> shape;
};

class NpyHeaderParser {
public:
    NpyHeaderParser(const fs::path& path, std::string_view text) : m_path(path), m_text(text) {}

    NpyHeader parse() {
        NpyHeader h;
        expect('{');
        for (;;) {
            skipSpace();
            if (peek() == '}') {
                ++m_pos;
                break;
            }
            const std::string key = stringLiteral();
            expect(':');
            skipSpace();
            if (key == "descr") {
                once(h.descr.has_value(), key);
                h.descr = stringLiteral();
            } else if (key == "fortran_order") {
                once(h.fortranOrder.has_value(), key);
                h.fortranOrder = boolean();
            } else if (key == "shape") {
                once(h.shape.has_value(), key);
                h.shape = tuple();
            } else {
                bad(key, "unknown header key (an .npy header has descr, fortran_order, shape)");
            }
            skipSpace();
            if (peek() == ',') {
                ++m_pos;
                continue;
            }
            expect('}');
            break;
        }
        skipSpace();
        if (m_pos != m_text.size())
            bad(std::string(m_text.substr(m_pos, 16)), "unexpected text after the header dict");
        return h;
    }

private:
    [[noreturn]] void bad(const std::string& value, const std::string& reason) const {
        fail(m_path, "header", value, reason + " (at byte " + std::to_string(m_pos) + ")");
    }
    void once(bool seen, const std::string& key) const {
        if (seen)
            bad(key, "duplicate header key");
    }
    char peek() const { return m_pos < m_text.size() ? m_text[m_pos] : '\0'; }
    void skipSpace() {
        while (m_pos < m_text.size() && (m_text[m_pos] == ' ' || m_text[m_pos] == '\t' ||
                                         m_text[m_pos] == '\n' || m_text[m_pos] == '\r'))
            ++m_pos;
    }
    void expect(char c) {
        skipSpace();
        if (peek() != c)
            bad(std::string(m_text.substr(m_pos, 16)), std::string("expected '") + c + "'");
        ++m_pos;
    }
    std::string stringLiteral() {
        skipSpace();
        const char quote = peek();
        if (quote != '\'' && quote != '"')
            bad(std::string(m_text.substr(m_pos, 16)), "expected a quoted string");
        const size_t start = ++m_pos;
        while (m_pos < m_text.size() && m_text[m_pos] != quote) {
            if (m_text[m_pos] == '\\')
                bad(std::string(m_text.substr(start, 16)), "escapes are not supported here");
            ++m_pos;
        }
        if (m_pos == m_text.size())
            bad(std::string(m_text.substr(start, 16)), "unterminated string");
        return std::string(m_text.substr(start, m_pos++ - start));
    }
    bool boolean() {
        for (const auto& [word, value] : {std::pair{"True", true}, std::pair{"False", false}})
            if (m_text.substr(m_pos, std::strlen(word)) == word) {
                m_pos += std::strlen(word);
                return value;
            }
        bad(std::string(m_text.substr(m_pos, 16)), "expected True or False");
    }
    std::vector<int64_t> tuple() {
        expect('(');
        std::vector<int64_t> out;
        for (;;) {
            skipSpace();
            if (peek() == ')') {
                ++m_pos;
                return out;
            }
            const size_t start = m_pos;
            while (m_pos < m_text.size() && m_text[m_pos] >= '0' && m_text[m_pos] <= '9')
                ++m_pos;
            const auto v =
                parseCount(m_text.substr(start, m_pos - start), std::numeric_limits<int>::max());
            if (!v)
                bad(std::string(m_text.substr(start, 16)),
                    "a shape entry must be a non-negative integer below 2^31");
            if (out.size() >= 8)
                bad(std::to_string(*v), "too many dimensions");
            out.push_back(*v);
            skipSpace();
            if (peek() == ',')
                ++m_pos;
            else if (peek() != ')')
                bad(std::string(m_text.substr(m_pos, 16)), "expected ',' or ')' in the shape");
        }
    }

    const fs::path& m_path;
    std::string_view m_text;
    size_t m_pos = 0;
};

std::string shapeText(const std::vector<int64_t>& shape) {
    std::string s = "(";
    for (size_t i = 0; i < shape.size(); ++i)
        s += (i ? ", " : "") + std::to_string(shape[i]);
    return s + (shape.size() == 1 ? ",)" : ")");
}

std::string npyWhere(int x, int y, int c, const StoredImage&) {
    return "array index [" + std::to_string(y) + ", " + std::to_string(x) + ", " +
           std::to_string(c) + "]";
}

StoredImage readNpyImage(const fs::path& path, const OutsideImageOptions& options) {
    const int64_t fileBytes = io::regularFileSize(path);
    const std::string head = io::readFilePrefix(path, 12 + kMaxNpyHeader);
    if (head.size() < 10 || head.compare(0, 6, "\x93NUMPY") != 0)
        fail(path, "magic", "", "not an .npy file (it must start with \\x93NUMPY)");
    const int major = uint8_t(head[6]), minor = uint8_t(head[7]);
    const std::string version = std::to_string(major) + "." + std::to_string(minor);
    if (major < 1 || major > 3 || minor != 0)
        fail(path, "version", version, "unsupported .npy version (1.0, 2.0 and 3.0 are read)");
    size_t headerLength = 0, start = 0;
    if (major == 1) {
        headerLength = size_t(uint8_t(head[8])) | size_t(uint8_t(head[9])) << 8;
        start = 10;
    } else {
        if (head.size() < 12)
            fail(path, "header", "", "the file ends inside the header length");
        for (int i = 0; i < 4; ++i)
            headerLength |= size_t(uint8_t(head[size_t(8 + i)])) << (8 * i);
        start = 12;
    }
    if (headerLength > kMaxNpyHeader)
        fail(path, "header", std::to_string(headerLength) + " bytes",
             "header longer than " + std::to_string(kMaxNpyHeader) + " bytes");
    if (start + headerLength > head.size())
        fail(path, "header", std::to_string(headerLength) + " bytes",
             "the file ends inside the header (it has " + std::to_string(fileBytes) + " bytes)");
    const NpyHeader h =
        NpyHeaderParser(path, std::string_view(head).substr(start, headerLength)).parse();
    if (!h.descr || !h.fortranOrder || !h.shape)
        fail(path, "header", "",
             std::string("missing key '") +
                 (!h.descr          ? "descr"
                  : !h.fortranOrder ? "fortran_order"
                                    : "shape") +
                 "'");

    // dtype, order, shape.
    const std::string& descr = *h.descr;
    int itemBytes = 0;
    if (descr == "<f4")
        itemBytes = 4;
    else if (descr == "<f8")
        itemBytes = 8;
    else if (descr == ">f4" || descr == ">f8")
        fail(path, "descr", descr,
             "big-endian data is not read; save it little-endian (arr.astype('<f4'))");
    else
        fail(path, "descr", descr,
             "the dtype must be float32 ('<f4') or float64 ('<f8'); convert with "
             "arr.astype('<f4')");
    if (*h.fortranOrder)
        fail(path, "fortran_order", "True",
             "Fortran-ordered arrays are not read; save np.ascontiguousarray(arr)");
    const std::vector<int64_t>& shape = *h.shape;
    if (shape.size() != 3 || (shape[2] != 3 && shape[2] != 4))
        fail(path, "shape", shapeText(shape), "must be (H, W, 4) or (H, W, 3)");
    checkSize(path, "shape", shape[1], shape[0], options.maxPixels);

    StoredImage s;
    s.height = int(shape[0]);
    s.width = int(shape[1]);
    s.channels = int(shape[2]);
    s.bits = itemBytes * 8;
    s.alpha = s.channels == 4;
    s.where = npyWhere;
    const int64_t headerBytes = int64_t(start + headerLength);
    const int64_t values = shape[0] * shape[1] * shape[2];
    checkPayloadSize(path, "shape", shapeText(shape), headerBytes, values * itemBytes, fileBytes,
                     shapeText(shape) + " of " + descr);
    const std::vector<uint8_t> bytes = io::readFileRange(path, headerBytes, values * itemBytes);
    allocatePlanes(s, s.channels);
    for (int64_t i = 0; i < values; ++i) {
        const uint8_t* p = bytes.data() + i * itemBytes;
        const size_t pixel = size_t(i / s.channels);
        const int c = int(i % s.channels);
        if (itemBytes == 4) {
            s.planes[size_t(c)][pixel] = decodeFloat32(p, false);
            continue;
        }
        const double v = decodeFloat64(p, false);
        if (std::isfinite(v) && std::fabs(v) > double(std::numeric_limits<float>::max())) {
            const int x = int(pixel % size_t(s.width)), y = int(pixel / size_t(s.width));
            fail(path, s.names[size_t(c)], io::numberText(v),
                 "outside the float32 range at " + pixelText(x, y) + ", " + npyWhere(x, y, c, s));
        }
        s.planes[size_t(c)][pixel] = float(v);
    }
    return s;
}

// ---------------------------------------------------------------------------------------------
// Decoding shared by every format

enum class Format { Exr, Png, Pfm, Npy };

Format formatOf(const fs::path& path) {
    const std::string ext = io::lowerCase(path.extension().string());
    if (ext == ".exr")
        return Format::Exr;
    if (ext == ".png")
        return Format::Png;
    if (ext == ".pfm")
        return Format::Pfm;
    if (ext == ".npy")
        return Format::Npy;
    fail(path, "", path.extension().string(),
         "unknown image format; known: .exr (OpenEXR), .png, .pfm (Portable Float Map), .npy "
         "(NumPy float32/float64, shape (H, W, 4) or (H, W, 3))");
}

const char* formatName(Format f) {
    switch (f) {
    case Format::Exr:
        return "exr";
    case Format::Png:
        return "png";
    case Format::Pfm:
        return "pfm";
    case Format::Npy:
        return "npy";
    }
    return "";
}

void checkOptions(const OutsideImageOptions& o) {
    if (o.linear && o.srgb)
        throw InputError("", "--srgb", "", "contradicts --linear: the values are one or the other");
    if (o.straightAlpha && o.background)
        throw InputError("", "--straight-alpha", "",
                         "contradicts --background: a colour composited over a background is "
                         "neither straight nor premultiplied (give one of them)");
    if (o.background)
        for (double v : *o.background)
            if (!std::isfinite(v))
                throw InputError("", "--background", io::numberText(v), "must be finite");
    if (o.maxPixels < 1)
        throw InputError("", "--max-pixels", std::to_string(o.maxPixels), "must be >= 1");
}

} // namespace

double srgbToLinear(double v) {
    return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
}

double linearToSrgb(double v) {
    return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
}

namespace {

/// Steps 1-5 of the decoding (outside_image.h) on the stored values of any source.
/// `srgbByDefault`: a PNG, whose colour is sRGB-encoded unless `linear`.
OutsideImage decodeStored(const fs::path& path, const char* format, StoredImage s,
                          bool srgbByDefault, const OutsideImageOptions& options) {

    // Without alpha the colour cannot be told from the background it was shown over.
    if (!s.alpha && !options.background)
        fail(path, s.names[3], "",
             "the image has no alpha channel (" + std::to_string(s.channels) +
                 (s.channels == 1 ? " channel" : " channels") +
                 "), so its background is unknown: pass --background R,G,B (linear values, "
                 "e.g. --background 0,0,0) to say what it was composited over");

    // 1. Every stored value finite; the first bad one, in reading order of the image.
    const int colourPlanes = s.grey ? 1 : 3;
    const size_t n = size_t(s.width) * size_t(s.height);
    for (size_t i = 0; i < n; ++i)
        for (int c = 0; c < 4; ++c) {
            if ((c >= colourPlanes && c < 3) || (c == 3 && !s.alpha))
                continue;
            const float v = s.planes[size_t(c)][i];
            if (std::isfinite(v))
                continue;
            const int x = int(i % size_t(s.width)), y = int(i / size_t(s.width));
            const int fileChannel = s.grey && c == 3 ? 1 : c;
            fail(path, s.names[size_t(c)], io::numberText(v),
                 "not a finite number at " + pixelText(x, y) +
                     (s.where ? ", " + s.where(x, y, fileChannel, s) : std::string()));
        }

    // 2. Alpha in [0, 1], up to the writer's rounding.
    if (s.alpha)
        for (size_t i = 0; i < n; ++i) {
            float& a = s.planes[3][i];
            if (a >= 0.0f && a <= 1.0f)
                continue;
            if (a < -kAlphaTolerance || a > 1.0 + kAlphaTolerance) {
                const int x = int(i % size_t(s.width)), y = int(i / size_t(s.width));
                fail(path, s.names[3], io::numberText(a),
                     "alpha must lie in [0, 1] (tolerance " + io::numberText(kAlphaTolerance) +
                         ") at " + pixelText(x, y) +
                         (s.where ? ", " + s.where(x, y, s.grey ? 1 : 3, s) : std::string()));
            }
            a = std::clamp(a, 0.0f, 1.0f);
        }

    // 3. sRGB decoding of the colour (never of alpha).
    const bool decodeSrgb = options.srgb || (srgbByDefault && !options.linear);
    if (decodeSrgb)
        for (int c = 0; c < colourPlanes; ++c)
            for (float& v : s.planes[size_t(c)])
                v = float(srgbToLinear(v));

    OutsideImage out;
    out.path = path;
    out.format = format;
    out.width = s.width;
    out.height = s.height;
    out.fileChannels = s.channels;
    out.bits = s.bits;
    out.hasAlpha = s.alpha;
    if (s.grey) {
        s.planes[1] = s.planes[0];
        s.planes[2] = s.planes[0];
    }
    if (!s.alpha)
        s.planes[3].assign(n, 1.0f);

    // 4. Straight alpha premultiplied.
    if (options.straightAlpha)
        for (int c = 0; c < 3; ++c)
            for (size_t i = 0; i < n; ++i)
                s.planes[size_t(c)][i] *= s.planes[3][i];
    // 5. Over a background: with alpha, un-composite T = C + (1 − A)·bg to premultiplied C (not
    // clamped: quantisation of T and A may leave it slightly below 0); without alpha the colour
    // stays composited and A is 1.
    if (options.background && s.alpha)
        for (int c = 0; c < 3; ++c) {
            const double bg = (*options.background)[size_t(c)];
            for (size_t i = 0; i < n; ++i)
                s.planes[size_t(c)][i] =
                    float(double(s.planes[size_t(c)][i]) - (1.0 - double(s.planes[3][i])) * bg);
        }
    out.rgba = std::move(s.planes);
    return out;
}

} // namespace

OutsideImage readOutsideImage(const fs::path& path, const OutsideImageOptions& options) {
    checkOptions(options);
    const Format format = formatOf(path);
    StoredImage s;
    switch (format) {
    case Format::Exr:
        s = readExrImage(path, options);
        break;
    case Format::Png:
        s = readPngImage(path, options);
        break;
    case Format::Pfm:
        s = readPfmImage(path, options);
        break;
    case Format::Npy:
        s = readNpyImage(path, options);
        break;
    }
    return decodeStored(path, formatName(format), std::move(s), format == Format::Png, options);
}

OutsideImage outsideImageFromArray(const std::string& name, int width, int height, int channels,
                                   const float* values, const OutsideImageOptions& options) {
    checkOptions(options);
    if (channels != 3 && channels != 4)
        fail(name, "image", std::to_string(channels) + " channels",
             "expected a (height, width, 4) RGBA or (height, width, 3) RGB array");
    checkSize(name, "shape", width, height, options.maxPixels);
    StoredImage s;
    s.width = width;
    s.height = height;
    s.channels = channels;
    s.bits = 32;
    s.alpha = channels == 4;
    s.where = npyWhere;
    allocatePlanes(s, channels);
    const size_t n = size_t(width) * size_t(height);
    for (size_t i = 0; i < n; ++i)
        for (int c = 0; c < channels; ++c)
            s.planes[size_t(c)][i] = values[i * size_t(channels) + size_t(c)];
    return decodeStored(name, "array", std::move(s), false, options);
}

} // namespace dvrx
