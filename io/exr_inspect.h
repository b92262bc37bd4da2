#pragma once
/// \file exr_inspect.h
/// What is inside any OpenEXR file (`dvrx inspect`, SPEC §8): its parts, their channels grouped
/// as viewers group them, header attributes, per-channel statistics, the values at one pixel,
/// and one channel or colour layer read as a LayeredImage for a PNG. Reads files of any
/// writer, not only dvrx's: HALF, FLOAT and UINT channels, scanline and tiled parts (level 0 of
/// a tiled part), several parts. Deep parts are listed with a note and not read; subsampled
/// channels (xSampling or ySampling ≠ 1) are listed without statistics.
///
/// dvrx's channel names before 2026-12 (`ncells`, `ncells.a`, ...) are mapped to today's
/// (io/exr_names.h): every channel has its stored name and its `canonical` one, and a note
/// says which were renamed. Lookups by name accept either.
///
/// Pixel coordinates are OpenEXR's pixel space: the data window runs from (minX, minY) to
/// (maxX, maxY) inclusive, y growing downwards (dvrx's files: (0, 0) to (width−1, height−1)).
/// Every failure is an InputError naming the file.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/layered_image.h"

namespace dvrx {

/// An inclusive pixel rectangle (OpenEXR's Box2i).
struct ExrWindow {
    int minX = 0, minY = 0, maxX = -1, maxY = -1;
    int64_t width() const { return int64_t(maxX) - minX + 1; }
    int64_t height() const { return int64_t(maxY) - minY + 1; }
    bool contains(int x, int y) const { return x >= minX && x <= maxX && y >= minY && y <= maxY; }
};

/// One channel of a part and its statistics over the data window.
struct ExrChannel {
    std::string name;      ///< as stored in the file
    std::string canonical; ///< today's dvrx name (== name unless a legacy dvrx name)
    std::string type;      ///< "half", "float" or "uint"
    int xSampling = 1, ySampling = 1;
    bool read = false;   ///< statistics computed (false: subsampled, deep, or not asked for)
    int64_t samples = 0; ///< values read
    int64_t nan = 0, inf = 0;
    /// Smallest, largest and mean value over the finite samples; NaN when there are none.
    double min = 0, max = 0, mean = 0;
};

/// Channels of one layer as tev and OpenImageIO group them: the layer is the text before the
/// last '.' of the (canonical) name, "" for none; its R, G, B, A (those present, in that order)
/// are one colour group and its other channels follow, sorted by name.
struct ExrLayer {
    std::string name;
    std::vector<std::string> colour; ///< full canonical names ("a.R", ...), in R, G, B, A order
    std::vector<std::string> others; ///< full canonical names
};

/// One header attribute.
struct ExrAttribute {
    std::string name;
    std::string type;  ///< OpenEXR's type name: "string", "box2i", "float", "compression", ...
    std::string value; ///< strings in full; numbers, vectors, boxes, matrices and the standard
                       ///< enums written out; "" for other types (the type says what it is)
};

struct ExrPart {
    int index = 0;
    std::string name; ///< the part's name attribute, "" when it has none
    std::string type; ///< "scanlineimage", "tiledimage", "deepscanline" or "deeptile"
    ExrWindow dataWindow, displayWindow;
    std::string compression;
    std::vector<ExrAttribute> attributes; ///< every header attribute, sorted by name
    std::vector<ExrChannel> channels;     ///< sorted by stored name (the file's order)
    std::vector<ExrLayer> layers;         ///< sorted by layer name ("" first)
    bool legacyNames = false;             ///< some channel has a legacy dvrx name
    std::vector<std::string> notes;       ///< what was not read and why; renamed channels

    /// The channel whose stored or canonical name is `name`, or nullptr.
    const ExrChannel* findChannel(const std::string& name) const;
};

struct ExrInspection {
    std::string file;
    std::vector<ExrPart> parts;
};

/// Read the headers of every part and, with `statistics`, every channel's min, max, mean, NaN
/// and Inf counts, read in bands of rows of at most `bandBytes` of buffers (at least one row),
/// so memory stays small for any image size (tests make it small to read many bands).
ExrInspection inspectExr(const std::filesystem::path& file, bool statistics = true,
                         int64_t bandBytes = int64_t(64) << 20);

/// Group channel names into layers (ExrLayer), in layer-name order.
std::vector<ExrLayer> groupChannels(const std::vector<std::string>& names);

/// The value of one channel at one pixel.
struct ExrPixelValue {
    std::string name, canonical, type;
    double value = 0;
    bool sampled = true; ///< false for a subsampled channel with no sample at this pixel
};

/// Every channel's value at pixel (x, y) of part `part` (stored-name order). Throws InputError
/// (field "--pixel") when the pixel lies outside the data window, ("--part") for a part that
/// does not exist or is deep.
std::vector<ExrPixelValue> readExrPixel(const std::filesystem::path& file, int part, int x, int y);

/// What `--layer L` names in a part: one channel (stored or canonical name), or a layer whose
/// R, G, B (and A) are present — a colour image. Throws InputError (field "--layer") naming the
/// layers and channels there are.
struct ExrSelection {
    bool colour = false; ///< a colour layer: channels are its R, G, B[, A]
    std::string prefix;  ///< colour: "a." for layer "a", "" for the base layer
    std::vector<const ExrChannel*> channels;
};
ExrSelection selectExrLayer(const ExrPart& part, const std::string& layer);

/// The selected channels of part `part` as a LayeredImage of the data window's size, channels
/// under their canonical names (UINT and HALF converted to float). Throws InputError when the
/// data window holds more than `maxPixels` pixels or a channel is subsampled.
LayeredImage readExrChannels(const std::filesystem::path& file, const ExrPart& part,
                             const std::vector<const ExrChannel*>& channels, int64_t maxPixels);

/// {"file", "parts": [{"index", "name", "type", "data_window": [minX, minY, maxX, maxY],
/// "display_window", "compression", "channels": [{"name", "stored_as" (legacy only), "type",
/// "sampling", "samples", "min", "max", "mean" (null when no finite sample), "nan", "inf"}],
/// "layers": [{"name", "colour", "channels"}], "attributes": [{"name", "type", "value"}],
/// "legacy_names", "notes"}]}.
nlohmann::json toJson(const ExrInspection& inspection);

} // namespace dvrx
