#pragma once
/// \file gif.h
/// Animated GIFs (SPEC §8 `dvrx turntable`; the paper's §7 delivered its results as GIF images):
/// one palette for a whole animation, chosen by median cut over the colours of every frame, each
/// frame mapped to its nearest palette colour, and the file written through giflib's EGif* API
/// (GIF89a, one global colour table, the NETSCAPE2.0 loop extension, a graphics control block
/// with the delay before every frame).
///
/// One palette per animation, not per frame: a colour that appears in two frames gets the same
/// palette entry in both, so the animation does not flicker.

#include <cstdint>
#include <filesystem>
#include <string>
#include <unordered_map>
#include <vector>

#include "io/rgb_picture.h"

namespace dvrx {

/// The most colours a GIF colour table holds.
inline constexpr int kGifMaxColors = 256;

struct PaletteRequest {
    int maxColors = kGifMaxColors; ///< 2 ... 256
    /// At most this many pixels (spread evenly over all frames, every k-th pixel of each) are
    /// counted; every pixel when the frames hold fewer.
    int64_t maxSamples = int64_t(1) << 22;
};

struct Palette {
    std::vector<RgbBytes> colors; ///< at most maxColors, in a deterministic order
    /// True when the sampled pixels hold at most maxColors distinct colours: the palette is
    /// exactly those colours, and (when every pixel was sampled) every frame is reproduced
    /// without loss.
    bool exact = false;
    int64_t distinctColors = 0; ///< distinct colours among the sampled pixels
    int64_t samples = 0;        ///< pixels counted
};

/// The palette of a set of frames (all of one size or not): the distinct sampled colours when
/// there are at most maxColors; otherwise Heckbert's median cut — the colour box (over the
/// count-weighted distinct colours) with the longest side is split at the weighted median of that
/// side until there are maxColors boxes; each box's colour is its count-weighted mean, rounded.
/// Deterministic: the same pixels give the same palette, whatever their order of frames.
Palette medianCutPalette(const std::vector<const RgbPicture*>& frames,
                         const PaletteRequest& request = {});

/// Maps colours to their nearest palette entry: the smallest squared distance in sRGB bytes,
/// (ΔR² + ΔG² + ΔB²), ties to the lowest index. No dithering, so a frame's pixel depends on
/// that pixel alone. Caches what it looked up; one mapper per thread.
class PaletteMapper {
public:
    explicit PaletteMapper(const std::vector<RgbBytes>& palette);
    uint8_t nearest(RgbBytes color);
    /// Every pixel of `picture`, row-major.
    std::vector<uint8_t> map(const RgbPicture& picture);

private:
    std::vector<RgbBytes> m_palette;
    std::unordered_map<uint32_t, uint8_t> m_cache; ///< 0xRRGGBB → index
};

/// An animation ready to encode: frames of palette indices.
struct GifAnimation {
    int width = 0, height = 0;
    std::vector<RgbBytes> palette;            ///< 1 ... 256 colours (padded to a power of 2)
    std::vector<std::vector<uint8_t>> frames; ///< width · height indices each, row-major
    int delayCentiseconds = 10;               ///< shown before the next frame (GIF: 1/100 s)
    int loopCount = 0;                        ///< NETSCAPE2.0 loop count; 0 = forever
};

/// The GIF file's bytes. Throws std::runtime_error with giflib's message when encoding fails,
/// and DVRX_CHECK fails on an animation that breaks the contract above.
std::string encodeGif(const GifAnimation& animation);

/// encodeGif, written atomically (writeFileAtomically: no partial file). InputError (field
/// `option`) when the file cannot be written.
void writeGif(const GifAnimation& animation, const std::filesystem::path& path,
              const std::string& option = "-o");

} // namespace dvrx
