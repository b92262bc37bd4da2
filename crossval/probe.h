#pragma once
/// \file probe.h
/// The probes of SPEC §6: the pixel probe (both algorithms' segment lists for one pixel, with
/// accumulated A and C after each segment, as JSON and as an SVG plot) and the data probe (one
/// cell's contribution w to every pixel, per algorithm). STYLE point 8: every crossval failure
/// names a pixel whose probe replays it.

#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "core/algorithm.h"
#include "core/camera.h"
#include "core/grid.h"
#include "core/layered_image.h"
#include "core/segment.h"
#include "io/scene.h"

namespace dvrx::crossval {

/// One row of a pixel probe.
struct ProbeRow {
    Segment segment;
    glm::ivec3 ijk{-1};         ///< cell (i, j, k)
    double w = 0;               ///< T_before·α_k
    double alphaAfter = 0;      ///< accumulated A after this segment
    glm::dvec3 colorAfter{0.0}; ///< accumulated premultiplied C after it
};

/// One algorithm's segment list for one pixel.
struct PixelProbe {
    std::string algorithm;
    int x = 0, y = 0;
    std::vector<ProbeRow> rows;
};

/// Render with `algorithm` and keep the segments of pixel (x, y) only (front to back). The
/// whole image is rendered; the options' thread count applies (1 for a replay).
PixelProbe probePixel(const AlgorithmRegistry& registry, const std::string& algorithm,
                      const Scene& scene, const Camera& camera, const RenderOptions& options, int x,
                      int y);

/// Fill ijk, w, accumulated A and C from a front-to-back list.
PixelProbe makePixelProbe(const Grid& grid, const std::string& algorithm, int x, int y,
                          const std::vector<Segment>& segments);

/// {"pixel": [x, y], "algorithms": [{"name", "segments": [{cell, i, j, k, t_in, t_out, s_in,
/// s_out, alpha, w, color, A, C}]}], "identical": bool} — identical: same cells, and t, s, α,
/// C equal to `tolerance`.
nlohmann::json pixelProbeJson(const std::vector<PixelProbe>& probes, double tolerance);

/// The data probe: w of cell `cell` to every pixel for `algorithm` (row-major).
std::vector<float> probeCell(const AlgorithmRegistry& registry, const std::string& algorithm,
                             const Scene& scene, const Camera& camera, const RenderOptions& options,
                             int64_t cell);

} // namespace dvrx::crossval
