#pragma once
/// \file outside_image.h
/// Images from outside renderers for `dvrx judge` (SPEC §11): OpenEXR, PNG, PFM and `.npy`,
/// decoded to premultiplied linear RGBA in dvrx's pixel order (row 0 the top row, SPEC §3).
///
/// Decoding order (docs/inputs.md, "Outside images"):
///  1. the file's values as numbers (PNG: /255 or /65535); NaN or ±Inf is an error;
///  2. alpha checked: it must lie in [0, 1] up to kAlphaTolerance, and is clamped into [0, 1];
///  3. colour sRGB-decoded: PNG unless `linear`, any format with `srgb` (alpha never is);
///  4. `straightAlpha`: C = rgb·A;
///  5. `background`: the colour channels are composited over it (T = C + (1 − A)·bg, as in a
///     screenshot). With an alpha channel they are un-composited to premultiplied colour,
///     C = T − (1 − A)·bg; without one (RGB or grey) they stay as composited and A is 1. A
///     file without alpha needs a background (there is no other way to read it); `straightAlpha`
///     and `background` exclude each other (composited colour is neither).
/// Every failure is an InputError naming the file, the field (header key or channel) and the
/// value; nothing is read past a buffer and nothing of a header's promised size is allocated
/// before the file is known to hold it.

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "io/volume_io.h"

namespace dvrx {

struct OutsideImageOptions {
    std::string layer;   ///< EXR: read "<layer>.R" ... "<layer>.A"; "" → R,G,B,A
    bool linear = false; ///< PNG: the values are linear (default: sRGB-encoded, decoded here)
    bool srgb = false;   ///< any format: the colour channels are sRGB-encoded (decode them)
    bool straightAlpha = false; ///< colour is not premultiplied: C = rgb·A after decoding
    std::optional<std::array<double, 3>> background; ///< the image is composited over this colour
    /// Pixels one image may have (ResourceLimits::maxPixels, `--max-pixels`).
    int64_t maxPixels = ResourceLimits{}.maxPixels;
};

struct OutsideImage {
    std::filesystem::path path;
    std::string format; ///< "exr", "png", "pfm", "npy"
    int width = 0, height = 0;
    int fileChannels = 0; ///< 1-4 as found in the file (EXR: how many of R, G, B, A)
    int bits = 0;         ///< bits per stored value: 8, 16 (PNG, EXR half), 32 or 64 (npy float64)
    bool hasAlpha = false;
    /// Premultiplied linear R, G, B, A after decoding, planar, row 0 the top row (SPEC §3).
    /// Without alpha (`hasAlpha` false, only with `background`): the RGB as composited over the
    /// background and A = 1.
    std::array<std::vector<float>, 4> rgba;

    size_t pixelCount() const { return size_t(width) * size_t(height); }
};

/// How far alpha may lie outside [0, 1] before it is an error (float rounding in the writer);
/// values within it are clamped into [0, 1].
inline constexpr double kAlphaTolerance = 1e-5;

/// Read an outside renderer's image; the format comes from the extension (case-insensitive):
/// `.exr`, `.png`, `.pfm`, `.npy`. Throws InputError.
OutsideImage readOutsideImage(const std::filesystem::path& path,
                              const OutsideImageOptions& options);

/// The same decoding (steps 1-5 above) for values already in memory: `values` holds
/// height × width × channels floats, interleaved, row 0 the top row, channels 3 (RGB, needs a
/// background) or 4 (RGBA). `name` stands for the file in messages (Python: "array").
OutsideImage outsideImageFromArray(const std::string& name, int width, int height, int channels,
                                   const float* values, const OutsideImageOptions& options);

/// The sRGB transfer curve of IEC 61966-2-1: v/12.92 up to 0.04045, else ((v+0.055)/1.055)^2.4.
double srgbToLinear(double v);
/// Its inverse: 12.92·v up to 0.0031308, else 1.055·v^(1/2.4) − 0.055.
double linearToSrgb(double v);

} // namespace dvrx
