#pragma once
/// \file exact_trace.h
/// One ray of ray-exact (internal to raycast/): walk, integrate, composite and measure. Kept
/// apart from the image loop so that a single pixel can be replayed with its whole segment
/// list (STYLE point 8) and tested on its own.

#include <cstdint>
#include <vector>

#include "core/algorithm.h"
#include "core/camera.h"
#include "core/grid.h"
#include "core/metrics.h"
#include "core/segment.h"
#include "core/volume.h"
#include "raycast/exact_segment.h"

namespace dvrx::raycast {

/// Early termination: a ray stops once A ≥ 1 − kExactOpaqueEpsilon (and the metric condition
/// has held, when metrics are measured). What is left can add at most ε·max colour.
inline constexpr double kExactOpaqueEpsilon = 1e-12;
/// Absolute colour error allowed per channel and pixel for the quadrature (SPEC §4: ≤ 1e-9);
/// half of it, the other half is left for rounding.
inline constexpr double kExactColorTolerance = 0.5e-9;

// A ray is traced with the render's own RenderOptions (core/algorithm.h): its threshold, its
// earlyExit, and its metrics (none: no metric is measured, and early exit need not wait for the
// condition). There is no per-ray copy of those settings.

struct ExactRayResult {
    Rgba rgba;
    PixelMetrics metrics = PixelMetrics::miss();
    bool hit = false;
    bool terminatedEarly = false; ///< stopped before the volume exit
    int64_t segments = 0;
    int64_t quadratureEvals = 0;
};

/// Trace one ray (world origin, unit direction). When `segmentsOut` is given, every segment
/// walked is appended to it (cell id, t, s at the ends, α_k, C_k). With a `window`
/// (core/volume.h) only the segments of its cells are integrated, composited and measured; the
/// walk is the whole grid's. `front` (may be null): the pixel's A and I in front of the window
/// (RenderOptions::metricFront).
ExactRayResult traceExactRay(const Grid& grid, const ExactSegmentIntegrator& integrator,
                             const Ray& ray, const RenderOptions& opt, ExactScratch& scratch,
                             std::vector<Segment>* segmentsOut = nullptr,
                             const CellWindow* window = nullptr, const double* front = nullptr);

} // namespace dvrx::raycast
