#pragma once
/// \file comparison.h
/// Two algorithms on one scene, compared (SPEC §5–§7): both are rendered through the shared
/// algorithm interface (core/algorithm.h — crossval never sees raycast/ or projection/), their
/// segment streams are reduced as they arrive (SegmentStreams), and the result is one layered
/// image with the SPEC §7 names plus the numbers the CLI and the report print.

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/algorithm.h"
#include "core/camera.h"
#include "core/layered_image.h"
#include "crossval/image_compare.h"
#include "crossval/image_metrics.h"
#include "crossval/pair_metrics.h"
#include "crossval/probe.h"
#include "crossval/streams.h"
#include "io/scene.h"

namespace dvrx::crossval {

struct CompareRequest {
    std::string a, b;       ///< algorithm names (SPEC §4)
    RenderOptions options;  ///< shared by both runs (metrics, threshold, threads, ...)
    bool similarity = true; ///< sim.jaccard, sim.corr, sim.std
    /// agree.* (reciprocal pairs): keeps both ray bases in memory, and renders both without
    /// early ray termination and without empty-space skipping so that the whole cell sequence
    /// of every ray is compared.
    bool agreement = false;
    /// With agreement: keep empty-space skipping on (each algorithm skips its own transparent
    /// bricks) and compare only the segments with α_k > 0 — much faster on large volumes, but
    /// the geometry of transparent cells is then not checked.
    bool agreementSkipping = false;
    bool footprints = false;         ///< also compare in the projection basis (needs agreement)
    bool contributionVolume = false; ///< Σw per cell per algorithm
    /// Σ w_c = T_before·C_k,c per cell and channel R, G, B per algorithm (SegmentStreams::
    /// contributionColorVolume): three more volumes of the grid's cells.
    bool contributionColor = false;
    bool reference = false; ///< a.err, b.err: max |ΔRGBA| against ray-exact
    AgreementTolerances agreementTolerances;
    /// The most segments a kept ray basis may hold (per algorithm); above it the comparison is
    /// refused with InputError (field "--size") before rendering.
    int64_t maxSegments = int64_t(1) << 24;

    // What compare() adds to runComparison (`dvrx compare`, the web workbench, Python):
    Tolerances tolerances; ///< per-layer pass/fail of the summary (idiff-style)
    /// agree.* whenever {a, b} is a reciprocal pair and both ray bases fit in maxSegments
    /// (otherwise a note says why it was skipped); `agreement` then need not be set.
    bool agreementIfReciprocal = false;
    /// Pixel probe: both segment lists of one pixel (`probeXY` alone also asks for it). With
    /// `probeXY` unset, the pixel of the largest |ΔA| (the image centre when the images agree).
    bool probePixel = false;
    std::optional<std::array<int, 2>> probeXY;
    std::optional<int64_t> probeCell; ///< data probe: this cell's w to every pixel, per algorithm
    /// Image metrics of a (the reference) against b on their display colour, both composited
    /// over `background` (crossval/image_metrics.h): "ssim" → ssim.R, ssim.G, ssim.B; "flip" →
    /// flip.error. They do not change the verdict. Unknown names: InputError "--image-metrics".
    std::vector<std::string> imageMetrics;
    std::array<double, 3> background{0.0, 0.0, 0.0};
    double flipPixelsPerDegree = kFlipDefaultPixelsPerDegree;
};

/// Both algorithms' segment lists at one pixel (crossval/probe.h).
struct PixelProbePair {
    int x = -1, y = -1;
    bool atLargestDiff = false;     ///< chosen as the pixel of the largest |ΔA|
    std::vector<PixelProbe> probes; ///< a, then b
};

/// One cell's contribution w to every pixel (row-major), per algorithm.
struct CellProbePair {
    int64_t cell = -1;
    glm::ivec3 ijk{-1};
    std::vector<float> a, b;
};

/// One algorithm's run inside a comparison.
struct AlgorithmRun {
    std::string name;
    RenderOptions options; ///< as rendered (visitor cleared)
    RenderResult result;
    std::unique_ptr<SegmentStreams> streams; ///< what its stream was reduced to
};

struct CompareResult {
    /// a.R … a.A, a.<metric>, b.*, diff.*, sim.*, agree.*, a.err, b.err (SPEC §7); after
    /// compare() also the scene's and both runs' reproduction attributes.
    LayeredImage layers;
    AlgorithmRun a, b;
    std::optional<RenderResult> reference;     ///< ray-exact, with CompareRequest::reference
    std::optional<AgreementSummary> agreement; ///< with CompareRequest::agreement
    std::optional<FootprintAgreement> footprints;

    // Filled by compare():
    std::string scene; ///< the scene file
    std::string sceneName;
    Tolerances tolerances;
    std::vector<ChannelDiff> summary; ///< one row per compared layer (summarize())
    Verdict verdict = Verdict::Pass;  ///< judgeImage() of the summary
    std::vector<std::string> notes;   ///< what was skipped and why
    std::optional<PixelProbePair> pixelProbe;
    std::optional<CellProbePair> cellProbe;
    // Image metrics (CompareRequest::imageMetrics), when asked:
    std::optional<SsimResult> ssim; ///< means only (its maps are the ssim.* layers)
    std::optional<FlipResult> flip; ///< mean only (its map is the flip.error layer)
    std::array<double, 3> background{0.0, 0.0, 0.0}; ///< what both were composited over
};

/// Run both algorithms and build every requested layer. Throws InputError (field "--a"/"--b")
/// for an unknown or unbuilt algorithm.
CompareResult runComparison(const AlgorithmRegistry& registry, const Scene& scene,
                            const Camera& camera, const CompareRequest& request);

/// The request `dvrx compare SCENE` makes when given no option: the scene's pair (its
/// compare.a / compare.b), its RenderOptions (threshold or stop, step), sim.* on, agree.* for a
/// reciprocal pair (agreementIfReciprocal), the default tolerances. `dvrx compare` and
/// `dvrx sweep` start from it and change what their options say.
CompareRequest defaultCompareRequest(const Scene& scene);

/// Everything a comparison of two algorithms on a scene produces, as one call: both renders and
/// their pair layers (runComparison), agree.* for reciprocal pairs when asked, the summary and
/// verdict, the probes asked for, and the reproduction attributes (scene and both runs). The
/// front ends (dvrx compare, the web workbench, Python) parse, call this, and present. Throws
/// InputError for an unknown algorithm, a probe outside the image or grid.
CompareResult compare(const AlgorithmRegistry& registry, const Scene& scene,
                      const CompareRequest& request);

/// The one JSON form of a comparison (`dvrx compare --json`, the report's JSON, the web API):
/// a, b, scene, width, height, pass, tolerances, seconds {a, b[, reference]}, layers (toJson of
/// each ChannelDiff), channels, agreement {pixels, cells_agree, ties, max_rgba, max_depth, pass},
/// notes, probe_pixel; with image metrics `ssim` and `flip` (the means, as numbers) and
/// image_metrics {background, ssim {R, G, B, mean, window, sigma, border}, flip {mean,
/// pixels_per_degree}}.
nlohmann::json toJson(const CompareResult& result);

/// One reciprocal (or explicit) pair cross-validated: both ray bases compared segment by
/// segment (agree.*) and, where asked, their footprints (SPEC §5). `dvrx crossval`.
struct PairVerdict {
    std::string a, b;
    std::string pairName;   ///< the catalogue's pair name, or "A_vs_B" for a non-reciprocal pair
    bool compareAll = true; ///< every segment compared (false: only those with α > 0)
    CompareResult result;   ///< agreement and footprints set
    bool pass() const { return result.agreement && result.agreement->pass(); }
};

/// The pair name used for --pair and per-pair files: the catalogue's pair name of a reciprocal
/// pair, else "A_vs_B".
std::string pairName(const std::string& a, const std::string& b);

/// Cross-validate {a, b}: runComparison with agreement and footprints on, the other settings of
/// `request` (options, tolerances, agreementSkipping, maxSegments) as given; the reproduction
/// attributes of the scene and both runs are added to the layers. With `request.probePixel`, a
/// pair that disagrees also gets both segment lists of its worst pixel (result.pixelProbe),
/// rendered as crossval renders (its run options).
PairVerdict validatePair(const AlgorithmRegistry& registry, const Scene& scene,
                         const std::string& a, const std::string& b, const CompareRequest& request);

/// The JSON of one pair: a, b, reciprocal, compared, pass, pixels, cells_agree, ties,
/// failing_pixels, max_rgba, max_depth, depth_tolerance, segments_a/_b, seconds_a/_b,
/// footprints {cells, cells_agree}, worst {pixel, reason, segment, cell_a, cell_b} when failing.
nlohmann::json toJson(const PairVerdict& verdict);

/// The summary table of SPEC §6: one ChannelDiff per compared layer — diff.R … diff.A (a
/// against b), diff.<metric> for every metric present, a.err / b.err (against 0) when present.
std::vector<ChannelDiff> summarize(const LayeredImage& layers, const MetricSet& metrics,
                                   const Tolerances& tolerances);

/// Pass when every colour channel (diff.R, diff.G, diff.B, diff.A) passes `judge`.
Verdict judgeImage(const std::vector<ChannelDiff>& summary, const Tolerances& tolerances);

} // namespace dvrx::crossval
