#pragma once
/// \file comparison.h
/// Two algorithms on one scene, compared (SPEC §5–§7): both are rendered through the shared
/// algorithm interface (core/algorithm.h — crossval never sees raycast/ or projection/), their
/// segment streams are reduced as they arrive (SegmentStreams), and the result is one layered
/// image with the SPEC §7 names plus the numbers the CLI and the report print.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/algorithm.h"
#include "core/camera.h"
#include "core/layered_image.h"
#include "crossval/image_compare.h"
#include "crossval/pair_metrics.h"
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
    bool reference = false;          ///< a.err, b.err: max |ΔRGBA| against ray-exact
    AgreementTolerances agreementTolerances;
    /// The most segments a kept ray basis may hold (per algorithm); above it the comparison is
    /// refused with InputError (field "--size") before rendering.
    int64_t maxSegments = int64_t(1) << 24;
};

/// One algorithm's run inside a comparison.
struct AlgorithmRun {
    std::string name;
    RenderOptions options; ///< as rendered (visitor cleared)
    RenderResult result;
    std::unique_ptr<SegmentStreams> streams; ///< what its stream was reduced to
};

struct CompareResult {
    LayeredImage layers; ///< a.*, b.*, diff.*, <metric>.a/.b/.diff, sim.*, agree.*, err.*
    AlgorithmRun a, b;
    std::optional<RenderResult> reference;     ///< ray-exact, with CompareRequest::reference
    std::optional<AgreementSummary> agreement; ///< with CompareRequest::agreement
    std::optional<FootprintAgreement> footprints;
};

/// Run both algorithms and build every requested layer. Throws InputError (field "--a"/"--b")
/// for an unknown or unbuilt algorithm.
CompareResult runComparison(const AlgorithmRegistry& registry, const Scene& scene,
                            const Camera& camera, const CompareRequest& request);

/// The summary table of SPEC §6: one ChannelDiff per compared layer — diff.R … diff.A (a
/// against b), diff.<metric> for every metric present, a.err / b.err (against 0) when present.
std::vector<ChannelDiff> summarize(const LayeredImage& layers, const MetricSet& metrics,
                                   const Tolerances& tolerances);

/// Pass when every colour channel (diff.R, diff.G, diff.B, diff.A) passes `judge`.
Verdict judgeImage(const std::vector<ChannelDiff>& summary, const Tolerances& tolerances);

} // namespace dvrx::crossval
