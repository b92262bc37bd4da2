#pragma once
/// \file pair_metrics.h
/// Pair metrics of SPEC §6 for two algorithms a, b on one scene: per-pixel differences of the
/// image and of every metric (each metric computed per algorithm first, then a − b), the
/// similarity of the contributing cells (sim.*), and the agreement of reciprocal pairs
/// (agree.*). docs/crossval.md defines each layer.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/algorithm.h"
#include "core/layered_image.h"
#include "core/metrics.h"
#include "core/segment.h"
#include "crossval/streams.h"

namespace dvrx::crossval {

// The reciprocal pairs (the cross-validation basis) come from the catalogue:
// dvrx::reciprocalPairs() and dvrx::isReciprocal() in core/algorithm.h.

/// Copy the images and metrics of both runs into `out` under the SPEC §7 names: a.R a.G a.B
/// a.A, b.*, diff.* (a − b), and <metric>.a, <metric>.b, <metric>.diff for every metric in
/// `metrics` (a.ncells, b.ncells, diff.ncells, ... read from each render's metrics.ncells, ...).
/// Both images must have the same size and hold those channels.
void addPairLayers(LayeredImage& out, const LayeredImage& a, const LayeredImage& b,
                   const MetricSet& metrics);

/// sim.* of one pixel: the two sets of contributing cells (w > 0) compared.
struct CellSimilarity {
    double jaccard = 1; ///< |A ∩ B| / |A ∪ B|; 1 when both are empty
    double corr = 1;    ///< Pearson correlation of w_a, w_b over A ∪ B (0 where absent);
                        ///< where one side does not vary (one cell, constant weights) the
                        ///< uncentred correlation Σab/√(Σa²Σb²); 1 when both are equal
    double std = 0;     ///< population standard deviation of w_a − w_b over A ∪ B
};
CellSimilarity cellSimilarity(const std::vector<CellWeight>& a, const std::vector<CellWeight>& b);

/// Add sim.jaccard, sim.corr, sim.std from the contribution lists of both streams.
void addSimilarityLayers(LayeredImage& out, const SegmentStreams& a, const SegmentStreams& b);

/// When two segment lists agree (docs/crossval.md, "Tolerances").
struct AgreementTolerances {
    double rgba = 1e-5;          ///< |ΔR|, |ΔG|, |ΔB|, |ΔA| per pixel, and |Δα_k|, |ΔC_k|
    double depthRelative = 1e-6; ///< |Δt| ≤ depthRelative · the volume's diagonal
};

/// Why two lists disagree first (front to back).
enum class Disagreement { None, Cell, Count, Depth, Value };
const char* disagreementName(Disagreement d);

/// Agreement of one pixel's two segment lists.
struct PixelAgreement {
    bool cells = true; ///< the cell sequences match (ties counted as matching)
    bool tie = false;  ///< matched only through a tie: other ids with the same values,
                       ///< or a segment shorter than the depth tolerance on one side only
    double depth = 0;  ///< largest |Δt_in|, |Δt_out| over matched segments
    Disagreement first = Disagreement::None; ///< the first thing that differs
    int index = -1;                          ///< its segment index in a's list (−1: none)
    int64_t cellA = -1, cellB = -1;          ///< the cells there (−1: the list had ended)
};
/// Compare front-to-back lists. `depthTolerance` is absolute (world units).
PixelAgreement compareSegmentLists(const std::vector<Segment>& a, const std::vector<Segment>& b,
                                   double depthTolerance, double valueTolerance);

/// Per-pair agreement over a whole image, with the agree.* layers.
struct AgreementSummary {
    int64_t pixels = 0;
    int64_t cellsAgree = 0;       ///< pixels with agree.cells = 1 (ties included)
    int64_t ties = 0;             ///< pixels with agree.tie = 1
    int64_t failing = 0;          ///< pixels that fail any tolerance
    double maxDepth = 0;          ///< largest agree.depth
    double maxRgba = 0;           ///< largest agree.rgba
    double depthTolerance = 0;    ///< absolute, as used
    int worstX = -1, worstY = -1; ///< the failing pixel with the largest disagreement
    PixelAgreement worst;         ///< what happened there
    bool pass() const { return failing == 0; }
};

/// Compare two ray bases pixel by pixel and the two images (a.R…, b.* in `layers`); add
/// agree.cells, agree.tie, agree.depth, agree.rgba to `layers`.
AgreementSummary addAgreementLayers(LayeredImage& layers, const RayBasis& a, const RayBasis& b,
                                    double volumeDiagonal, const AgreementTolerances& tol);

/// The per-cell agreement in the projection basis: how many cells have the same footprint
/// (same pixels, depths within tolerance) under both algorithms.
struct FootprintAgreement {
    int64_t cells = 0;      ///< cells in either basis
    int64_t cellsAgree = 0; ///< cells whose footprints match
    int64_t worstCell = -1; ///< a cell whose footprints differ most (−1: none)
};
FootprintAgreement compareFootprints(const Footprints& a, const Footprints& b,
                                     double depthTolerance, double valueTolerance);

} // namespace dvrx::crossval
