#include "raycast/exact_trace.h"

#include "raycast/exact_walk.h"

namespace dvrx::raycast {
namespace {

/// traceExactRay for one stopping condition, compiled once per kind: the opacity loop carries
/// nothing of the intensity condition.
template <StopKind kStop>
ExactRayResult traceExactRayAs(const Grid& grid, const ExactSegmentIntegrator& integrator,
                               const Ray& ray, const RenderOptions& opt, ExactScratch& scratch,
                               std::vector<Segment>* segmentsOut, const CellWindow* window,
                               const double* front) {
    ExactRayResult out;
    // Geometry relative to the grid origin: origins of 1e6 are normal input (SPEC §4).
    const glm::dvec3 o = ray.origin - grid.origin();
    ExactCellWalk walk(grid, o, ray.dir);
    if (!walk.hit())
        return out;
    out.hit = true;
    MetricAccumulator acc(opt.threshold, kStop);
    acc.beginRay(walk.tEntry());
    if (front)
        acc.setFront(front[0], front[1]);
    constexpr bool kIntensity = kStop == StopKind::Intensity;
    scratch.luminance = kIntensity;
    const double chord = walk.tExit() - walk.tEntry();
    const glm::dvec3 invSpacing = 1.0 / grid.spacing();

    ExactCellStep step;
    bool firstSegment = true;
    while (walk.next(step)) {
        if (window && !window->contains(step.cell)) {
            firstSegment = false; // another region's cell (a distributed render's partial)
            continue;
        }
        // The field along the segment as a cubic in s = t − tIn, from the cell's local coords.
        const double len = step.tOut - step.tIn;
        const glm::dvec3 local0 = (o + ray.dir * step.tIn) * invSpacing - glm::dvec3(step.cell);
        const Cubic f =
            trilinearAlongLine(grid.corners<double>(step.cell), local0, ray.dir * invSpacing);
        // The segment's share of the colour budget, relaxed by what is already hidden.
        const double aBefore = out.rgba.alpha;
        const double tol = kExactColorTolerance * (len / chord) / (1.0 - aBefore);
        const ExactSegmentResult seg = integrator.integrate(f, len, tol, scratch);
        ++out.segments;
        out.quadratureEvals += seg.quadratureEvals;

        // nsamples: the entry and exit faces of the first segment, one new face per further
        // segment, plus the interior split points (extrema, TF crossings).
        SegmentMetricInput in;
        in.tIn = step.tIn;
        in.tOut = step.tOut;
        in.alpha = seg.alpha;
        if constexpr (kIntensity)
            in.luminance = luminance(seg.color);
        in.vMin = seg.vMin;
        in.vMax = seg.vMax;
        in.samples = (firstSegment ? 2 : 1) + seg.interiorSplits;
        firstSegment = false;
        acc.addSegmentAs<kStop>(in, aBefore, [&](StopKind kind, double x) {
            return step.tIn + (kind == StopKind::Opacity
                                   ? ExactSegmentIntegrator::depthAtOpacity(scratch.pieces, x)
                                   : ExactSegmentIntegrator::depthAtLuminance(scratch.pieces,
                                                                              scratch.lums, x));
        });
        compositeFrontToBack(out.rgba, seg.alpha, seg.color);
        if (segmentsOut)
            segmentsOut->push_back(Segment{grid.cellId(step.cell), step.tIn, step.tOut, f(0.0),
                                           f(len), seg.alpha, seg.color});

        // Colour needs the whole ray, metrics only up to the condition.
        if (opt.earlyExit && out.rgba.alpha >= 1.0 - kExactOpaqueEpsilon &&
            (opt.metrics.empty() || acc.conditionHeld())) {
            out.terminatedEarly = step.tOut < walk.tExit();
            break;
        }
    }
    out.metrics = acc.finish(walk.tExit());
    return out;
}

} // namespace

ExactRayResult traceExactRay(const Grid& grid, const ExactSegmentIntegrator& integrator,
                             const Ray& ray, const RenderOptions& opt, ExactScratch& scratch,
                             std::vector<Segment>* segmentsOut, const CellWindow* window,
                             const double* front) {
    // The intensity condition only where a metric is measured.
    return opt.stop == StopKind::Intensity && !opt.metrics.empty()
               ? traceExactRayAs<StopKind::Intensity>(grid, integrator, ray, opt, scratch,
                                                      segmentsOut, window, front)
               : traceExactRayAs<StopKind::Opacity>(grid, integrator, ray, opt, scratch,
                                                    segmentsOut, window, front);
}

} // namespace dvrx::raycast
