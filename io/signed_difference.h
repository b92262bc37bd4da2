#pragma once
/// \file signed_difference.h
/// The paper's difference image (§2, Figure 2.1: "Intensity indicates amount of difference,
/// while hues are determined by the signed difference in each color bank"): one RGB picture of
/// a − b in which every colour bank shows the signed difference of that bank, beside the
/// per-channel diverging maps of the report.
///
/// The code, per pixel and bank c ∈ {R, G, B}, with d_c = (a − b)_c and a scale s > 0:
///
///     bank c of the picture = 128 + round(127 · clamp(d_c / s, −1, 1))        (bytes, 1 … 255)
///
/// so no difference is neutral grey (128, 128, 128); a positive d_c moves bank c up (towards the
/// bank's own hue: red, green, blue) and a negative one down (towards its complement: cyan,
/// magenta, yellow); the amount of difference is the distance from the grey — white is a brighter
/// in every bank by s or more, black-ish (1, 1, 1) b brighter. Each bank keeps its sign whatever
/// the others do, and the code is inverted exactly by d_c = s·(byte − 128)/127 (to the rounding).
///
/// Why not black for "no difference", as the paper's wording suggests: a map that sends zero to
/// black and is continuous cannot keep three signs apart (its image would have to hold a
/// neighbourhood of black inside the colour cube), so "a brighter in all banks" and "b brighter
/// in all banks" — the commonest difference between two renderers — would share one colour.
/// Centred on grey, the paper's rule (hue from the sign of each bank, more difference = more
/// intense) holds with every sign readable. NaN (never produced by dvrx's layers) is drawn black
/// (0, 0, 0), which the code never uses.
///
/// The picture carries its legend: a panel right of the image with the title, s, one swatch per
/// bank and sign at ±s, "all ±s" and "0".

#include <filesystem>
#include <string>
#include <vector>

#include "core/layered_image.h"
#include "io/rgb_picture.h"

namespace dvrx {

/// The code above for one pixel; s must be > 0.
RgbBytes signedDifferenceColor(double dR, double dG, double dB, double s);

struct SignedDifferenceOptions {
    std::string prefix = "diff."; ///< the channels prefix + R, G, B (a − b)
    /// The scale s that maps to full intensity; 0: the largest |d| over the three banks and every
    /// pixel (1 when they are all 0).
    double scale = 0;
    std::string title = "a - b, R G B"; ///< first line of the legend (printable ASCII)
    bool legend = true;
};

/// One swatch of the legend: the colour it shows, what it means, where it is.
struct SignedDifferenceSwatch {
    std::string label; ///< "R +s", "R -s", ..., "all +s", "all -s", "0"
    double d[3] = {0, 0, 0};
    RgbBytes color{};
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0; ///< [x0, x1) × [y0, y1) in the picture
};

/// Where things are: the image at the top left (its pixels are the image's), the legend panel
/// right of it; the picture is at least as tall as the legend.
struct SignedDifferenceLayout {
    int width = 0, height = 0;
    int textScale = 1; ///< 2 for images of 256 px or more
    double scale = 1;  ///< the s used
    std::vector<SignedDifferenceSwatch> swatches;
};

/// The layout for these layers (throws InputError naming the channel when one is missing).
SignedDifferenceLayout signedDifferenceLayout(const LayeredImage& layers,
                                              const SignedDifferenceOptions& options = {});
/// The picture itself.
RgbPicture signedDifferencePicture(const LayeredImage& layers,
                                   const SignedDifferenceOptions& options = {});
/// ... as PNG bytes, and written atomically (InputError field "-o" when it cannot be).
std::string encodeSignedDifferencePng(const LayeredImage& layers,
                                      const SignedDifferenceOptions& options = {});
SignedDifferenceLayout writeSignedDifferencePng(const LayeredImage& layers,
                                                const std::filesystem::path& path,
                                                const SignedDifferenceOptions& options = {});

} // namespace dvrx
