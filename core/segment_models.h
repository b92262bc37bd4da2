#pragma once
/// \file segment_models.h
/// The segment models of SPEC §4, shared by the ray caster (raycast/) and the cell projector
/// (projection/) so that reciprocal pairs integrate a segment with the very same code.
/// All in float64 (SPEC §4: "float64 inside one segment is fine").
///
/// A segment of world length L is parametrised by its distance d ∈ [0, L] from the entry face.

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>

#include <glm/glm.hpp>

#include "core/lanes.h"
#include "core/transfer_function.h"

namespace dvrx {

/// How an algorithm approximates a segment's (C_k, α_k) (SPEC §4): the one enum both renderer
/// families use. Reciprocal algorithms share their model and differ only in basis
/// (core/algorithm.h), which is why they must give the same segments and colours.
enum class SegmentModel : uint8_t {
    Exact,        ///< ray-exact: the trilinear field along the ray (a cubic), adaptive float64
    FaceData,     ///< data bilinear on the entry/exit faces, linear between, TF pre-integrated
    FaceColor,    ///< colour and σ classified at the vertices, bilinear on faces, linear between
    Regular,      ///< samples on the shared view-aligned planes; data trilinear, then classified
    RegularColor, ///< samples on the shared planes; pre-classified colour and σ trilinear
    Gouraud,      ///< (C, α) integrated at polygon vertices, Gouraud-interpolated on the screen
};

/// Opacity and premultiplied colour of a segment alone.
struct SegmentColor {
    double alpha = 0;
    glm::dvec3 color{0.0};
    /// Optical depth ∫σ over the segment (α = 1 − e^{−τ}); kept for exact depth queries.
    double tau = 0;
};

/// Emission–absorption through a piece where σ and the colour are linear in d:
/// σ(d) = σ0 + (σ1−σ0)·d/L, c(d) = c0 + (c1−c0)·d/L. τ is quadratic in d (closed form); the
/// emission ∫ c·σ·e^{−τ} is integrated to ≤ 1e-12 relative (see docs/segment_models.md).
SegmentColor integrateLinearPiece(double length, glm::dvec3 c0, double sigma0, glm::dvec3 c1,
                                  double sigma1);

/// ray-face-data / proj-face-data: the data value is linear from sIn to sOut; the
/// piecewise-linear TF is integrated exactly along it (split at every control value crossed).
SegmentColor integrateDataSegment(const TransferFunction& tf, double length, double sIn,
                                  double sOut);

/// Data segments integrated several at a time: after finish(), (*this)[i] is
/// integrateDataSegment(tf, length, sIn, sOut) of the i-th add() that kept its segment, bit for
/// bit (add() keeps none whose result is sure to be {}: no length, or values in the TF's
/// transparent ends). finish() integrates the kept segments in eight vector lanes at once —
/// the TF piece of each, its samples, the small-optical-depth series, where one alone is a
/// chain of dependent multiply-adds — and gives the few the lanes do not take (several TF
/// pieces, larger optical depths, TFs of more than 32 points) to integrateDataSegment
/// (core/lanes.h, docs/segment_models.md "Batches"). For a caller holding many independent
/// segments: the ray caster's image renders, the projector's fragments. No allocation.
/// `Capacity` segments at most (several register groups per finish(): fewer calls, the same
/// bits); DataSegmentBatch holds one group of eight.
template <int Capacity> class SegmentBatch {
public:
    static constexpr int kCapacity = Capacity;
    explicit SegmentBatch(const TransferFunction& tf) : m_tf(&tf), m_pieces(tf) {}

    int size() const { return m_size; }
    bool full() const { return m_size == kCapacity; }
    /// False, and nothing stored, when the result is {} for want of length or of σ > 0 over the
    /// values (TransferFunction::clearOver): compositing it would change nothing.
    bool add(double length, double sIn, double sOut) {
        assert(!full());
        const double lo = std::min(sIn, sOut), hi = std::max(sIn, sOut);
        if (!(length > 0.0) || m_tf->clearOver(lo, hi))
            return false;
        const size_t i = size_t(m_size++);
        m_length[i] = length;
        m_sIn[i] = sIn;
        m_sOut[i] = sOut;
        return true;
    }
    /// Integrate what add() kept; then every result is in place.
    void finish() {
        if (m_size > 0)
            detail::integrateDataLanes(*m_tf, m_pieces, m_size, m_length.data(), m_sIn.data(),
                                       m_sOut.data(), m_out.data());
    }
    const SegmentColor& operator[](int i) const { return m_out[size_t(i)]; }
    /// Empty again (results are gone).
    void clear() { m_size = 0; }

private:
    const TransferFunction* m_tf;
    detail::DataPieceLanes m_pieces;
    int m_size = 0;
    std::array<double, kCapacity> m_length{}, m_sIn{}, m_sOut{};
    std::array<SegmentColor, kCapacity> m_out{};
};
using DataSegmentBatch = SegmentBatch<8>;

/// Below this optical depth a linear piece is integrated by its power series
/// (integrateLinearPiece).
inline constexpr double kSeriesTau = 0.5;

/// Whether integrateLinearPiece takes the series for a piece with σ > 0 somewhere.
inline bool usesSeries(glm::dvec3 c0, glm::dvec3 c1, double tau) {
    return c0 != c1 && tau <= kSeriesTau;
}

/// How many segments DataSegmentBatch::finish integrates side by side in one register: 8
/// (AVX-512F), 4 (AVX2) or 2 (the baseline, SSE2 on x86-64); by default the widest the CPU has
/// (detected at run time; detail::dataLanesWidth). The same bits at every width.
/// setBatchSeriesLanes(n) picks the widest of 2, 4, 8 not above n that the CPU has. For tests that
/// check each; not thread-safe (set it while nothing renders).
int batchSeriesLanes();
void setBatchSeriesLanes(int lanes);

/// Classified samples interpolated channel by channel, a + (b − a)·w.
inline TfSample lerp(const TfSample& a, const TfSample& b, double w) {
    return {a.r + (b.r - a.r) * w, a.g + (b.g - a.g) * w, a.b + (b.b - a.b) * w,
            a.sigma + (b.sigma - a.sigma) * w};
}

/// The colour models' classification of a cell's eight corner values, c[ix + 2·iy + 4·iz]
/// (built in place: no zeroed array first).
inline std::array<TfSample, 8> classifyCorners(const TransferFunction& tf,
                                               const std::array<double, 8>& v) {
    return {tf(v[0]), tf(v[1]), tf(v[2]), tf(v[3]), tf(v[4]), tf(v[5]), tf(v[6]), tf(v[7])};
}

/// Trilinear interpolation of classified corners at local p ∈ [0,1]³, in the order of
/// core/grid.h's trilinear (x, then y, then z), so a colour-model sample is the same bits in
/// the ray caster and the projector.
inline TfSample trilinearSample(const std::array<TfSample, 8>& c, glm::dvec3 p) {
    const TfSample x00 = lerp(c[0], c[1], p.x), x10 = lerp(c[2], c[3], p.x);
    const TfSample x01 = lerp(c[4], c[5], p.x), x11 = lerp(c[6], c[7], p.x);
    return lerp(lerp(x00, x10, p.y), lerp(x01, x11, p.y), p.z);
}

/// ray-face-color / proj-face-color: colour and σ classified at the vertices and interpolated
/// (bilinear on faces), linear between entry and exit: one linear piece.
SegmentColor integrateColorSegment(double length, const TfSample& in, const TfSample& out);

/// The Taylor terms of oneMinusExpNeg, cₖ = 1/(k+1)!: shared with its vector lanes
/// (core/lanes_kernel.inc, raycast/sample_packets_kernel.inc), which must take the same ones.
inline constexpr double kOneMinusExpNegTerms[12] = {1.0,
                                                    1.0 / 2.0,
                                                    1.0 / 6.0,
                                                    1.0 / 24.0,
                                                    1.0 / 120.0,
                                                    1.0 / 720.0,
                                                    1.0 / 5040.0,
                                                    1.0 / 40320.0,
                                                    1.0 / 362880.0,
                                                    1.0 / 3628800.0,
                                                    1.0 / 39916800.0,
                                                    1.0 / 479001600.0};

/// 1 − e^{−τ} for τ ≥ 0, to about one rounding: up to τ = 1/16 the Taylor polynomial of nine
/// terms, evaluated by Estrin's scheme (four multiply-adds deep instead of nine), up to 1/4 of
/// twelve terms (Horner), above −expm1(−τ); truncation < 1e-17 relative (docs/segment_models.md,
/// "The sample's opacity"). Inline: the regular models call it once per sample.
inline double oneMinusExpNeg(double tau) {
    // 1 − e^{−τ} = τ·Σ_{k≥0} cₖ·xᵏ with x = −τ and cₖ = 1/(k+1)! (kOneMinusExpNegTerms).
    constexpr const auto& c = kOneMinusExpNegTerms;
    const double x = -tau;
    if (tau <= 0.0625) {
        const double x2 = x * x, x4 = x2 * x2;
        const double p01 = c[0] + c[1] * x, p23 = c[2] + c[3] * x;
        const double p45 = c[4] + c[5] * x, p67 = c[6] + c[7] * x;
        const double p03 = p01 + p23 * x2, p47 = p45 + p67 * x2;
        return tau * ((p03 + p47 * x4) + c[8] * (x4 * x4));
    }
    if (tau <= 0.25) {
        double r = c[11];
        for (int k = 10; k >= 0; --k)
            r = c[k] + x * r;
        return tau * r;
    }
    return -std::expm1(-tau);
}

/// Regular sampling (ray-regular, ray-regular-color, proj-texture): one sample standing for a
/// piece of length `length` with colour c and extinction σ: α = 1 − e^{−σ·L}, C = c·α.
/// Inline (once per sample); one definition for both renderer families.
inline SegmentColor sampleSegment(double length, const TfSample& s) {
    SegmentColor out;
    if (!(length > 0.0) || s.sigma <= 0.0)
        return out;
    out.tau = s.sigma * length;
    out.alpha = oneMinusExpNeg(out.tau);
    out.color = glm::dvec3(s.r, s.g, s.b) * out.alpha;
    return out;
}

/// TransferFunction::operator() with the linear piece of the last value remembered: the same
/// result bit for bit (the same piece, the same expression), without the search while values
/// stay inside one piece — as the samples along a ray mostly do. Not thread-safe (one per ray
/// or per thread); keeps a pointer to the TF, which must outlive it.
class TfCursor {
public:
    explicit TfCursor(const TransferFunction& tf) : m_tf(&tf) {}
    TfSample operator()(double v) {
        if (!(v >= m_lo && v < m_hi))
            select(v);
        if (m_constant)
            return m_a;
        const double f = (v - m_av) / m_width;
        return {m_a.r + f * m_d.r, m_a.g + f * m_d.g, m_a.b + f * m_d.b, m_a.sigma + f * m_d.sigma};
    }

    // The piece last selected, for a caller that evaluates it for several values at once in
    // vector lanes (the ray caster's sample pairs) with operator()'s operations: where
    // holds(v) and !constantPiece(), operator()(v) is base() + f·slope() channel by channel,
    // f = (v − start()) / width(), without selecting anew.
    bool holds(double v) const { return v >= m_lo && v < m_hi; }
    double pieceLo() const { return m_lo; } ///< the piece is [pieceLo, pieceHi)
    double pieceHi() const { return m_hi; }
    bool constantPiece() const { return m_constant; }
    double start() const { return m_av; }
    double width() const { return m_width; }
    const TfSample& base() const { return m_a; }
    const TfSample& slope() const { return m_d; }

private:
    void select(double v);
    const TransferFunction* m_tf;
    // The piece [m_lo, m_hi): constant m_a, or m_a + f·m_d with f = (v − m_av) / m_width.
    double m_lo = std::numeric_limits<double>::infinity(), m_hi = -m_lo;
    double m_av = 0, m_width = 1;
    bool m_constant = true;
    TfSample m_a, m_d;
};

/// classifyCorners through a cursor (the same bits as tf(v)): a cell's values mostly share a
/// TF piece, which the cursor keeps from value to value and from cell to cell.
inline std::array<TfSample, 8> classifyCorners(TfCursor& tf, const std::array<double, 8>& v) {
    return {tf(v[0]), tf(v[1]), tf(v[2]), tf(v[3]), tf(v[4]), tf(v[5]), tf(v[6]), tf(v[7])};
}

/// Depth d ∈ [0, L] inside a data segment where its own opacity reaches x ∈ (0, α]
/// (for the pdepth metric under the data model).
double dataSegmentDepthAtOpacity(const TransferFunction& tf, double length, double sIn, double sOut,
                                 double x);

/// The same for a linear-σ piece (colour model).
double linearSigmaDepthAtOpacity(double length, double sigma0, double sigma1, double x);

// Depth queries of the intensity condition (SPEC §6, `--stop intensity:T`): the d ∈ [0, L]
// inside a segment where the luminance of its own partial colour — the premultiplied colour of
// its part from the entry to d, C(d) = ∫₀ᵈ c·σ·e^{−τ} — reaches x ∈ (0, luminance(C(L))].
// Luminance is linear, so luminance(C(d)) is the same integral with c replaced by its
// luminance; it is non-decreasing in d (c, σ ≥ 0). Closed forms where the colour is constant,
// else a safeguarded Newton iteration on the model's own integral (docs/segment_models.md).

/// The d ∈ [0, L] where the partial luminance of a linear piece reaches x: σ and the colour's
/// luminance linear in d, lum0 → lum1 and sigma0 → sigma1. Closed form for lum0 == lum1
/// (lum0·(1 − e^{−τ(d)})); otherwise Newton on integrateLinearPiece of the piece [0, d] (itself
/// a linear piece), derivative lum(d)·σ(d)·e^{−τ(d)}, kept inside a shrinking bracket.
double linearPieceDepthAtLuminance(double length, double lum0, double sigma0, double lum1,
                                   double sigma1, double x);

/// ray-face-color / proj-face-color: linearPieceDepthAtLuminance of the classified ends.
double colorSegmentDepthAtLuminance(double length, const TfSample& in, const TfSample& out,
                                    double x);

/// ray-face-data / proj-face-data: the partial colour of [0, d] is integrateDataSegment of the
/// data segment from sIn to s(d) = sIn + (sOut − sIn)·d/L (the same parts, cut at the same
/// control values); Newton with derivative luminance(c(s(d)))·σ(s(d))·e^{−τ(d)}.
double dataSegmentDepthAtLuminance(const TransferFunction& tf, double length, double sIn,
                                   double sOut, double x);

/// The root d ∈ [lo, hi] of a non-decreasing f with f(lo) < x < f(hi): safeguarded Newton
/// ("rtsafe": a step that leaves the bracket or does not halve the previous one is a
/// bisection), until a step is below 1e-13·(hi − lo) or after 200 steps. `f(d, slope)` returns
/// f(d) and writes f'(d) ≥ 0 (0 when unknown: bisection).
template <class Fn> double solveNonDecreasing(Fn&& f, double lo, double hi, double x) {
    const double tol = 1e-13 * (hi - lo);
    double d = 0.5 * (lo + hi), step = hi - lo, prevStep = step;
    for (int it = 0; it < 200; ++it) {
        double slope = 0.0;
        const double g = f(d, slope) - x;
        if (g == 0.0)
            return d;
        if (g < 0.0)
            lo = d;
        else
            hi = d;
        const double newton = slope > 0.0 ? d - g / slope : lo - 1.0;
        const bool useNewton =
            newton > lo && newton < hi && std::abs(2.0 * g) <= std::abs(prevStep * slope);
        prevStep = step;
        const double next = useNewton ? newton : 0.5 * (lo + hi);
        step = next - d;
        if (std::abs(step) <= tol || !(hi > lo))
            return next;
        d = next;
    }
    return d;
}

} // namespace dvrx
