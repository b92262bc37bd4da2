#pragma once
/// \file regular_samples.h
/// The regular sample placement of SPEC §4 (`ray-regular`, `ray-regular-color`,
/// `proj-texture`): one implementation for the ray caster and the cell projector, so that the
/// reciprocal pair `ray-regular-color ↔ proj-texture` places every sample at the same t, bit
/// for bit.
///
/// Contract, for one ray o + t·d (world units, d unit length) with the camera's view direction
/// f, the step h > 0 and the ray's chord [tEntry, tExit] through the vertex box:
///  - The shared planes are (x − eye)·f = m·h. Plane m (a half-integer m is a mid-plane) is
///    crossed at t = (m·h − q)/(d·f) with q = (o − eye)·f, always evaluated as exactly this
///    float64 expression (planeT): both renderers must get the same bits. Requires d·f > 0.
///  - Sample m stands for its *part* of the ray: the part between the mid-planes m ± ½ that lies
///    inside [tEntry, tExit], i.e. [max(tEntry, t_{m−½}), min(tExit, t_{m+½})]. The parts of
///    first() … last() are ordered and tile [tEntry, tExit] without gaps or overlaps (the first
///    begins at tEntry, each begins where the previous one ends, the last ends at tExit); every
///    other m has an empty part and no sample. (An interior part has zero length only when h is
///    below the float64 resolution of m·h − q.)
///  - The sample is taken at point(m) = t_m when t_m lies in its part, else (a part cut by
///    tEntry or tExit) at the part's midpoint. Points are nondecreasing in m.
///  - Ownership: when the chord is cut into contiguous fragments [tIn, tOut) (the cells of a walk
///    or the fragments of a pixel), a fragment owns the samples whose point lies in [tIn, tOut);
///    the last fragment (tOut = tExit) also owns a point at tExit. Every sample thus belongs to
///    exactly one fragment. forEachOwned() applies the rule to one fragment; a caller that walks
///    the fragments in order may instead take first() … and stop at the first point ≥ tOut
///    (firstAtOrAfter() jumps over a gap), which assigns the same samples.

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/grid.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace dvrx {

/// Default regular-sampling step when RenderOptions::step is 0: half the smallest grid spacing
/// (world units). Both ray-regular* and proj-texture use it, so the reciprocal pair agrees.
double defaultRegularStep(const Grid& grid);

/// The samples of one ray (see the file comment for the contract). A value type, no allocation.
class RegularSamples {
public:
    /// No samples.
    RegularSamples() = default;
    /// `step` = h, `q` = (ray origin − eye)·f, `dirDotForward` = d·f (> 0), [tEntry, tExit] the
    /// chord through the volume.
    RegularSamples(double step, double q, double dirDotForward, double tEntry, double tExit);

    /// t where the ray crosses plane m (m may be a half-integer): (m·h − q)/(d·f).
    double planeT(double m) const { return (m * m_h - m_q) / m_df; }

    /// The samples with a non-empty part (first() > last() when there are none).
    int64_t first() const { return m_first; }
    int64_t last() const { return m_last; }
    double step() const { return m_h; }
    double offset() const { return m_q; }         ///< q = (ray origin − eye)·f
    double dirDotForward() const { return m_df; } ///< d·f
    double tEntry() const { return m_t0; }
    double tExit() const { return m_t1; }

    /// The part [lo, hi] of the ray that sample m stands for.
    void part(int64_t m, double& lo, double& hi) const {
        lo = std::max(m_t0, planeT(double(m) - 0.5));
        hi = std::min(m_t1, planeT(double(m) + 0.5));
    }
    /// Where sample m is taken: t_m when it lies in the part [lo, hi], else the part's midpoint.
    static double pointIn(double tm, double lo, double hi) {
        return (tm >= lo && tm <= hi) ? tm : 0.5 * (lo + hi);
    }
    double point(int64_t m) const {
        double lo, hi;
        part(m, lo, hi);
        return pointIn(planeT(double(m)), lo, hi);
    }

    /// Sample m's part and point, for walking the samples in order: advance() moves to m + 1
    /// computing one new mid-plane and one sample plane (part() and point() compute three
    /// and five); the values are the same bits as part() and point() give.
    struct Cursor {
        int64_t m = 0;
        double lo = 0, hi = 0, point = 0;
        double upperPlane = 0; ///< planeT(m + ½), unclamped
    };
    Cursor cursor(int64_t m) const {
        Cursor c;
        c.m = m;
        c.upperPlane = planeT(double(m) + 0.5);
        c.lo = std::max(m_t0, planeT(double(m) - 0.5));
        c.hi = std::min(m_t1, c.upperPlane);
        c.point = pointIn(planeT(double(m)), c.lo, c.hi);
        return c;
    }
    void advance(Cursor& c) const {
        ++c.m;
        c.lo = std::max(m_t0, c.upperPlane); // double(m) − 0.5 == double(m − 1) + 0.5 exactly
        const double m = double(c.m);
#if defined(__SSE2__) && !defined(__FMA__)
        // planeT(m + ½) and planeT(m): the same operations, two lanes, one division. (Not where
        // the compiler may fuse the scalar planeT's multiply and subtract: the projector's
        // planes must stay these very bits.)
        const __m128d t = _mm_div_pd(
            _mm_sub_pd(_mm_mul_pd(_mm_set_pd(m, m + 0.5), _mm_set1_pd(m_h)), _mm_set1_pd(m_q)),
            _mm_set1_pd(m_df));
        c.upperPlane = _mm_cvtsd_f64(t);
        const double tm = _mm_cvtsd_f64(_mm_unpackhi_pd(t, t));
#else
        c.upperPlane = planeT(m + 0.5);
        const double tm = planeT(m);
#endif
        c.hi = std::min(m_t1, c.upperPlane);
        c.point = pointIn(tm, c.lo, c.hi);
    }

    /// The first sample index ≥ m whose point is ≥ t (last() + 1 when none).
    int64_t firstAtOrAfter(int64_t m, double t) const {
        int64_t k = std::max(m, std::min(m_last + 1, int64_t(std::ceil((t * m_df + m_q) / m_h))));
        while (k > m && point(k - 1) >= t)
            --k;
        while (k <= m_last && point(k) < t)
            ++k;
        return k;
    }

    /// The ownership rule: does the fragment [tIn, tOut) own a sample taken at `point`?
    /// `lastFragment`: the fragment ends at tExit and also owns a point at tOut.
    static bool owns(double point, double tIn, double tOut, bool lastFragment) {
        return point >= tIn && (point < tOut || (lastFragment && point <= tOut));
    }

    /// fn(point, lo, hi) for every sample the fragment [tIn, tOut) owns, in order, with the
    /// sample's part [lo, hi]. Only the planes near the fragment are visited.
    template <class Fn>
    void forEachOwned(double tIn, double tOut, bool lastFragment, Fn&& fn) const {
        // Candidates: the planes floor(x(tIn)) … ceil(x(tOut)), x(t) = (t·(d·f) + q)/h the
        // plane coordinate of t. An owned sample's point lies in its part, so the part meets
        // [tIn, tOut] and its plane m lies within ½ of [x(tIn), x(tOut)]: ceil(x(tIn) − ½) ≤ m
        // ≤ floor(x(tOut) + ½), inside the range even where rounding moves x by up to ¼ (it
        // moves it by some ULP). Each mid-plane's t is computed once, as the upper bound of
        // one part and the lower bound of the next (m + ½ and (m + 1) − ½ are the same
        // double).
        const double mLo = std::floor((tIn * m_df + m_q) / m_h);
        const double mHi = std::ceil((tOut * m_df + m_q) / m_h);
        double below = planeT(mLo - 0.5);
        for (double m = mLo; m <= mHi; m += 1.0) {
            const double above = planeT(m + 0.5);
            const double lo = std::max(below, m_t0), hi = std::min(above, m_t1);
            below = above;
            if (!(hi > lo))
                continue;
            const double pos = pointIn(planeT(m), lo, hi);
            if (owns(pos, tIn, tOut, lastFragment))
                fn(pos, lo, hi);
        }
    }

    /// How many samples the fragment [tIn, tOut) owns.
    int countOwned(double tIn, double tOut, bool lastFragment) const {
        int n = 0;
        forEachOwned(tIn, tOut, lastFragment, [&](double, double, double) { ++n; });
        return n;
    }

private:
    double m_h = 1, m_q = 0, m_df = 1, m_t0 = 0, m_t1 = 0;
    int64_t m_first = 0, m_last = -1;
};

} // namespace dvrx
