#pragma once
/// \file image_metrics.h
/// Image metrics people already trust, for images as a viewer sees them: SSIM (Wang et al.
/// 2004, with the border handling of scikit-image) and LDR-FLIP (Andersson et al. 2020).
/// `dvrx compare --image-metrics ssim,flip` and `dvrx judge` use them; docs/crossval.md
/// ("Image metrics: SSIM and FLIP") says what is composited, the parameters and the borders.
///
/// Both take display colour: the renders' premultiplied linear RGBA composited over a
/// background and clamped to [0, 1] (compositeOver). Both are deterministic and give identical
/// results for every thread count (each output row is computed on its own, in a fixed order).

#include <array>
#include <string>
#include <vector>

#include "core/layered_image.h"

namespace dvrx::crossval {

/// Display colour: premultiplied RGBA composited over `background`, clamped to [0, 1], planar
/// (c[0] = R, c[1] = G, c[2] = B, each row-major width × height, y = 0 the top row).
struct RgbImage {
    int width = 0, height = 0;
    std::array<std::vector<float>, 3> c;
};

/// Channels prefix+"R", prefix+"G", prefix+"B", prefix+"A" of `img` ("" → R,G,B,A; "a." →
/// a.R ...), composited in linear light as C + (1 − A)·background (A clamped to [0, 1]) and
/// clamped to [0, 1]; NaN counts as 0 — the colour io/png_preview.h encodes as sRGB.
/// Throws InputError (field "channel") naming a missing channel.
RgbImage compositeOver(const LayeredImage& img, const std::string& prefix,
                       std::array<double, 3> background);

/// The SSIM window: a normalised Gaussian of sigma 1.5 truncated at radius 5 (11 taps), as
/// scikit-image builds it (truncate 3.5: radius = int(3.5·1.5 + 0.5)).
inline constexpr double kSsimSigma = 1.5;
inline constexpr int kSsimRadius = 5;

struct SsimResult {
    /// Per channel, width × height: SSIM at every pixel. Near the border (closer than
    /// kSsimRadius) the window reads the image mirrored half-sample-symmetrically (scipy's
    /// mode "reflect": … c b a | a b c …), as scikit-image does.
    std::array<std::vector<float>, 3> map;
    /// Per channel: the mean of the map over the interior only, without the kSsimRadius pixels
    /// at each side (scikit-image's crop(S, pad).mean()).
    std::array<double, 3> mean{};
    double meanAll = 0; ///< the mean of the three channel means (scikit-image's channel_axis)
};

/// Wang et al. 2004: 11x11 Gaussian window sigma 1.5, K1 0.01, K2 0.03, L = 1, per channel,
/// population (co)variances — scikit-image's structural_similarity(a, b, gaussian_weights=True,
/// sigma=1.5, use_sample_covariance=False, data_range=1.0, channel_axis=-1). Throws InputError
/// when the sizes differ or an image is smaller than the window (11 × 11). `threads`: 0 = all.
SsimResult ssim(const RgbImage& a, const RgbImage& b, int threads = 0);

/// The observer of the paper's and the reference implementation's default: a 0.7 m wide
/// 3840-pixel monitor seen from 0.7 m, 0.7·(3840/0.7)·π/180 = 67.02 pixels per degree
/// (docs/crossval.md says why dvrx keeps it); the filter radii (colour 10 px, features 9 px)
/// are the same for 67 and 67.02.
inline constexpr double kFlipDefaultPixelsPerDegree = 67.0;

struct FlipResult {
    std::vector<float> map; ///< width × height, per-pixel error in [0, 1]
    double mean = 0;        ///< the mean of the map over every pixel (no border is left out)
    double pixelsPerDegree = 0;
};

/// LDR-FLIP (Andersson et al. 2020), implemented from the paper. reference first. The inputs
/// are linear display colour; FLIP's first step decodes sRGB to linear, so dvrx enters after it
/// (the same as encoding as sRGB without 8-bit rounding and running LDR-FLIP). Values outside
/// [0, 1] are clamped. Throws InputError when the sizes differ or pixelsPerDegree is not a
/// positive number. Symmetric: flip(a, b) and flip(b, a) give the same map (see the .cpp).
FlipResult flip(const RgbImage& reference, const RgbImage& test,
                double pixelsPerDegree = kFlipDefaultPixelsPerDegree, int threads = 0);

/// The filter radii flip() uses at `pixelsPerDegree`, in pixels: a one-pixel change of an input
/// changes the map only within max(colour, feature) pixels of it (Chebyshev distance).
struct FlipRadii {
    int colour = 0;  ///< the contrast sensitivity filters
    int feature = 0; ///< the edge and point detectors
};
FlipRadii flipRadii(double pixelsPerDegree);

} // namespace dvrx::crossval
