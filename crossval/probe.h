#pragma once
/// \file probe.h
/// The probes of SPEC §6: the pixel probe (both algorithms' segment lists for one pixel, with
/// accumulated A and C after each segment, as JSON and as an SVG plot) and the data probe (one
/// cell's contribution w to every pixel, per algorithm). STYLE point 8: every crossval failure
/// names a pixel whose probe replays it.

#include <filesystem>
#include <optional>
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

/// How two segment lists of one pixel compare. A difference of t, s, α or colour is measured
/// only between segments of the same cell: when the cell lists differ, what is reported is
/// which cells differ and whether any of them has α > 0 (a list that skips transparent cells
/// the other one walks differs only in cells with α = 0).
struct ProbeListComparison {
    bool sameCells = false; ///< the same cells in the same order
    bool identical = false; ///< sameCells and every difference ≤ the tolerance
    /// The largest |Δ| of t_in, t_out, s_in, s_out, α, colour over the segments; only when
    /// sameCells.
    std::optional<double> maxDifference;

    /// A segment of one list without a segment of the same cell in the other (counted: a cell
    /// met twice on one side and once on the other leaves one unmatched).
    struct Unmatched {
        size_t segment = 0; ///< its index in its own list
        int64_t cell = -1;
        glm::ivec3 ijk{-1};
        double alpha = 0;
    };
    std::vector<Unmatched> onlyA, onlyB; ///< empty when sameCells
    bool unmatchedHaveAlpha = false;     ///< some unmatched segment has α > 0
    /// The first index where the cell lists differ, with both cells (−1: that list has ended).
    std::optional<size_t> firstDifference;
    int64_t firstCellA = -1, firstCellB = -1;
    /// The lists again, without their segments of α = 0: the same cells then, and the largest
    /// |Δ| over those segments (only when they are the same cells).
    bool sameCellsWithAlpha = false;
    std::optional<double> maxDifferenceWithAlpha;
};

ProbeListComparison compareProbeLists(const PixelProbe& a, const PixelProbe& b, double tolerance);

/// {"pixel": [x, y], "algorithms": [{"name", "segments": [{cell, i, j, k, t_in, t_out, s_in,
/// s_out, alpha, w, color, A, C}]}], "identical", "same_cells", "max_difference" (null unless
/// same_cells), "tolerance"}, and when the cell lists differ "cell_differences": {"only_a",
/// "only_b": [{segment, cell, ijk, alpha}], "any_alpha", "first": {segment, cell_a, cell_b},
/// "same_cells_with_alpha", "max_difference_with_alpha" (null unless same_cells_with_alpha)}
/// (compareProbeLists).
nlohmann::json pixelProbeJson(const std::vector<PixelProbe>& probes, double tolerance);

/// The data probe: w of cell `cell` to every pixel for `algorithm` (row-major).
std::vector<float> probeCell(const AlgorithmRegistry& registry, const std::string& algorithm,
                             const Scene& scene, const Camera& camera, const RenderOptions& options,
                             int64_t cell);

} // namespace dvrx::crossval
