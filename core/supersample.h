#pragma once
/// \file supersample.h
/// Supersampling, the option on top of SPEC §3's one primary ray per pixel (`--spp N`): N×N
/// stratified sub-pixel rays per pixel, box-filtered. One harness for every algorithm: the
/// registry wraps each render function with it (AlgorithmRegistry::provide), so no renderer
/// knows about it (docs/conventions.md, "Supersampling").
///
/// What a supersampled render returns:
/// - R, G, B, A: the mean of the N² sub-pixel renders (premultiplied, a box filter over the
///   pixel). Sub-pixel (i, j), i, j = 0 … N−1, is the whole image rendered through
///   Camera::withPixelOffset((i + ½)/N − ½, (j + ½)/N − ½): every ray, and the projector's
///   screen mapping, shifted by that fraction of a pixel.
/// - the metric channels, the segment stream (RenderOptions::segmentVisitor), the stats: those of
///   the primary render through the pixel centres, exactly as without supersampling (the
///   metrics are per ray: SPEC §6). For odd N the centre sub-pixel is that primary render.
/// - seconds: the whole (every render); stats["spp"] = N. Cancellation is checked before every
///   render and inside each; the progress bar follows the primary render only (the front ends
///   size it for one image).

#include "core/algorithm.h"

namespace dvrx {

/// The largest N of `--spp N` (N² renders of the image).
inline constexpr int kMaxSpp = 16;

/// The sub-pixel offset (in pixels, from the pixel centre) of stratum k ∈ [0, N) along one axis.
inline double sppOffset(int k, int n) {
    return (double(k) + 0.5) / double(n) - 0.5;
}

/// Render with options.spp × options.spp stratified rays per pixel (above); options.spp ≤ 1 is
/// exactly `render(volume, camera, options)`.
RenderResult renderSupersampled(const RenderFunction& render, const Volume& volume,
                                const Camera& camera, const RenderOptions& options);

} // namespace dvrx
