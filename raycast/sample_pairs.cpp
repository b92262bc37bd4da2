// ray-regular's dense loop (RayCaster::traceSamples where no brick is empty or uniform), in
// its own translation unit outside the unity batch: in one unit with the one-at-a-time loop it
// spent GCC's unit inlining budget that loop's helpers had (docs/raycast.md, "The unit's
// inlining budget").
#include "raycast/sample_pairs.h"

#if defined(__SSE2__)

#include <emmintrin.h>

#include "core/segment.h"
#include "core/segment_models.h"
#include "raycast/sample_cells.h"

namespace dvrx::raycast::detail {

namespace {

/// Two samples' classification and opacity in SSE2 lanes (ray-regular): TfCursor's and
/// sampleSegment's operations per lane, in the same order, so each lane is the one-sample
/// result bit for bit. `sigma`, `alpha` and the premultiplied colour per lane (lane 0 the first
/// sample); where σ ≤ 0 the caller composites nothing, as sampleSegment gives {} there.
struct SamplePair {
    __m128d sigma, alpha, r, g, b;
};
inline SamplePair classifyPair(TfCursor& cursor, double v0, double v1, double len0, double len1) {
    SamplePair p;
    if (cursor.holds(v0) && cursor.holds(v1) && !cursor.constantPiece()) {
        // One linear piece for both: f = (v − start)/width, base + f·slope per channel.
        const TfSample &a = cursor.base(), &k = cursor.slope();
        const __m128d f = _mm_div_pd(_mm_sub_pd(_mm_set_pd(v1, v0), _mm_set1_pd(cursor.start())),
                                     _mm_set1_pd(cursor.width()));
        p.r = _mm_add_pd(_mm_set1_pd(a.r), _mm_mul_pd(f, _mm_set1_pd(k.r)));
        p.g = _mm_add_pd(_mm_set1_pd(a.g), _mm_mul_pd(f, _mm_set1_pd(k.g)));
        p.b = _mm_add_pd(_mm_set1_pd(a.b), _mm_mul_pd(f, _mm_set1_pd(k.b)));
        p.sigma = _mm_add_pd(_mm_set1_pd(a.sigma), _mm_mul_pd(f, _mm_set1_pd(k.sigma)));
    } else {
        const TfSample a = cursor(v0), b = cursor(v1);
        p.r = _mm_set_pd(b.r, a.r);
        p.g = _mm_set_pd(b.g, a.g);
        p.b = _mm_set_pd(b.b, a.b);
        p.sigma = _mm_set_pd(b.sigma, a.sigma);
    }
    // sampleSegment: τ = σ·L, α = oneMinusExpNeg(τ) (its first range, Estrin's scheme, in
    // lanes when both τ lie in it), C = c·α. A lane with L = 0 gets τ = 0, α = 0, C = 0: what
    // sampleSegment's {} composites to.
    const __m128d tau = _mm_mul_pd(p.sigma, _mm_set_pd(len1, len0));
    if (_mm_movemask_pd(_mm_cmple_pd(tau, _mm_set1_pd(0.0625))) == 3) {
        auto c = [](double k) { return _mm_set1_pd(k); };
        const __m128d x = _mm_xor_pd(tau, _mm_set1_pd(-0.0));
        const __m128d x2 = _mm_mul_pd(x, x), x4 = _mm_mul_pd(x2, x2);
        const __m128d p01 = _mm_add_pd(c(1.0), _mm_mul_pd(c(1.0 / 2.0), x));
        const __m128d p23 = _mm_add_pd(c(1.0 / 6.0), _mm_mul_pd(c(1.0 / 24.0), x));
        const __m128d p45 = _mm_add_pd(c(1.0 / 120.0), _mm_mul_pd(c(1.0 / 720.0), x));
        const __m128d p67 = _mm_add_pd(c(1.0 / 5040.0), _mm_mul_pd(c(1.0 / 40320.0), x));
        const __m128d p03 = _mm_add_pd(p01, _mm_mul_pd(p23, x2));
        const __m128d p47 = _mm_add_pd(p45, _mm_mul_pd(p67, x2));
        p.alpha = _mm_mul_pd(tau, _mm_add_pd(_mm_add_pd(p03, _mm_mul_pd(p47, x4)),
                                             _mm_mul_pd(c(1.0 / 362880.0), _mm_mul_pd(x4, x4))));
    } else {
        const double t0 = _mm_cvtsd_f64(tau), t1 = _mm_cvtsd_f64(_mm_unpackhi_pd(tau, tau));
        p.alpha = _mm_set_pd(oneMinusExpNeg(t1), oneMinusExpNeg(t0));
    }
    p.r = _mm_mul_pd(p.r, p.alpha);
    p.g = _mm_mul_pd(p.g, p.alpha);
    p.b = _mm_mul_pd(p.b, p.alpha);
    return p;
}

} // namespace

CasterRayResult denseSamplePairs(const Grid& grid, const TransferFunction& tf, glm::dvec3 o,
                                 glm::dvec3 d, const RegularSamples& planes, bool earlyExit) {
    // ray-regular where no brick is empty or uniform: the samples' cells followed and their
    // values interpolated one after the other, then two at a time classified and their
    // opacities evaluated in SSE2 lanes (classifyPair: the same bits as one at a time), and
    // composited in order with the early-termination test after each, so the ray stops at the
    // sample the one-at-a-time loop stops at (the second sample's work is then discarded).
    // The per-ray state is built here, as traceSamples builds it, and stays local.
    const glm::dvec3 invSpacing = 1.0 / grid.spacing();
    const glm::dvec3 oIndex = o * invSpacing;
    const float* values = grid.values().data();
    const size_t rowStride = grid.rowStride(), sliceStride = grid.sliceStride();
    CellInterpolant field;
    field.setDirection(d * invSpacing);
    TfCursor classify(tf);
    SampleCells cells(grid, o, d, oIndex);
    RegularSamples::Cursor s = planes.cursor(planes.first());
    CasterRayResult out;
    out.hit = true;
    const int64_t last = planes.last();
    if (s.m > last)
        return out;
    cells.restart((o + d * s.point) * invSpacing);
    cells.moveTo(s.point); // as the one-at-a-time loop: restart, then move
    auto load = [&] {
        field.set(values + cells.vertex, rowStride, sliceStride, cells.base);
        ++out.cellsVisited;
    };
    load();
    // The next sample's value and part length; advances the cursor. True when its cell is new.
    auto take = [&](double& v, double& len) {
        const bool moved = cells.moveToInline(s.point);
        if (moved)
            load();
        v = field.at(s.point);
        len = s.hi - s.lo;
        planes.advance(s);
        return moved;
    };
    auto composite = [&](double sigma, double alpha, double r, double g, double b) {
        ++out.samples;
        if (!(sigma > 0.0))
            return false;
        compositeFrontToBack(out.rgba, alpha, glm::dvec3(r, g, b));
        return earlyExit && out.rgba.alpha >= 1.0 - kOpaqueEpsilon;
    };
    auto high = [](__m128d x) { return _mm_cvtsd_f64(_mm_unpackhi_pd(x, x)); };
    // The first sample's cell is loaded: its value needs no move.
    double v0 = field.at(s.point), len0 = s.hi - s.lo;
    int64_t m0 = s.m;
    planes.advance(s);
    for (;;) {
        if (s.m > last) {
            // One sample left.
            const TfSample ts = classify(v0);
            const SegmentColor sc = sampleSegment(len0, ts);
            composite(ts.sigma, sc.alpha, sc.color.r, sc.color.g, sc.color.b);
            return out; // (stopped early or not, at the last sample: not "before the exit")
        }
        double v1, len1;
        const int64_t m1 = s.m;
        const bool newCell1 = take(v1, len1);
        const SamplePair p = classifyPair(classify, v0, v1, len0, len1);
        if (composite(_mm_cvtsd_f64(p.sigma), _mm_cvtsd_f64(p.alpha), _mm_cvtsd_f64(p.r),
                      _mm_cvtsd_f64(p.g), _mm_cvtsd_f64(p.b))) {
            out.terminatedEarly = m0 < last;
            out.cellsVisited -= newCell1 ? 1 : 0; // the second sample's cell was not reached
            return out;
        }
        if (composite(high(p.sigma), high(p.alpha), high(p.r), high(p.g), high(p.b))) {
            out.terminatedEarly = m1 < last;
            return out;
        }
        if (s.m > last)
            return out;
        m0 = s.m;
        take(v0, len0);
    }
}

} // namespace dvrx::raycast::detail

#endif
