#include "core/segment_models.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <cmath>

#include "core/metrics.h"
#include "core/segment_series.h"

namespace dvrx {
namespace {

/// Gauss–Legendre rules on [−1, 1]: nodes and weights of the 4- and 8-point rules.
struct GaussRule {
    int n;
    double x[8], w[8];
};
constexpr GaussRule kGauss4 = {
    4,
    {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563, 0.8611363115940526},
    {0.3478548451374538, 0.6521451548625461, 0.6521451548625461, 0.3478548451374538}};
constexpr GaussRule kGauss8 = {
    8,
    {-0.9602898564975363, -0.7966664774136267, -0.5255324099163290, -0.1834346424956498,
     0.1834346424956498, 0.5255324099163290, 0.7966664774136267, 0.9602898564975363},
    {0.1012285362903763, 0.2223810344533745, 0.3137066458778873, 0.3626837833783620,
     0.3626837833783620, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763}};

/// The cheapest rule whose remainder stays below 1e-12 relative for an optical depth growing by
/// at most Δτ over one sub-interval. With τ(d) quadratic, H^{2n}·|f^{(2n)}| ≲ (2n)!/n!·Δτ^n for
/// f = e^{−τ}, so the n-point remainder is about (n!)³/((2n+1)·((2n)!)²)·Δτ^n·H, relative to
/// integrals of size ≈ H·Δτ/2: 1.9e-6·Δτ³ for n = 4, 1.8e-14·Δτ⁷ for n = 8
/// (docs/segment_models.md).
const GaussRule& ruleFor(double dTau) {
    return dTau <= 0.008 ? kGauss4 : kGauss8;
}

/// Mean of 1 − e^{−τ} over a linear piece, and 1 − e^{−τ} at its end, for
/// τ(u) = x·u + y·u², u = d/L ∈ [0, 1].
struct SeriesResult {
    double mean = 0;  ///< (1/L)·∫₀ᴸ (1 − e^{−τ(d)}) dd
    double alpha = 0; ///< 1 − e^{−τ(L)}
};

/// Both from the Taylor series about the piece's midpoint. With w = u − ½ ∈ [−½, ½],
/// τ(u) = τ½ + p·w + y·w², τ½ = x/2 + y/4, p = x + y, and e^{−p·w − y·w²} = Σ cₙ·(2w)ⁿ, where
/// the cₙ follow from f' = −(p' + 2y'·v)·f in v = 2w (p' = p/2, y' = y/4):
/// c₀ = 1, c₁ = −p', (n+1)·cₙ₊₁ = −p'·cₙ − 2y'·cₙ₋₁. Three sums of the same cₙ give
///   F₊ − 1 = Σ_{n≥1} cₙ          (the factor at u = 1: e^{−τ(1)} = e^{−τ½}·F₊),
///   F₋ − 1 = Σ_{n≥1} (−1)ⁿ·cₙ    (at u = 0: e^{−τ(0)} = 1 = e^{−τ½}·F₋, so e^{−τ½} = 1/F₋),
///   J = Σ_{even n≥2} cₙ/(n+1)     (∫₀¹ e^{−τ} du = e^{−τ½}·(1 + J)),
/// with e^{−τ½} − 1 = E = −(F₋ − 1)/F₋, α = −E − (F₊ − 1) − E·(F₊ − 1) and
/// mean = −E − J − E·J: no transcendental call, and the ones that cancel against 1 are never
/// added. Every part is ≥ 0 or bounded by the others for σ ≥ 0 (docs/segment_models.md), so
/// nothing cancels. About the midpoint the terms fall like (τ/2)ⁿ/n! rather than τⁿ/n!, so a
/// typical cell needs a third fewer terms than the series from u = 0 (used before). With
/// τ(1) ≤ 0.5, |p'| ≤ 1/4 and |y'| ≤ 1/8: thirty-two terms leave < 1e-30; the loop stops once
/// a pair of consecutive terms is below 1e-17·(x + y)/4, a lower bound of both results
/// (mean ≥ τ(1)/3·(1 − τ(1)/2)).
constexpr int kRounds = detail::kSeriesRounds;
constexpr const auto& kInvFact = detail::kSeriesInvFact;

SeriesResult seriesOneMinusTransmittance(double x, double y) {
    // dₙ = n!·cₙ: d₀ = 1, d₁ = −p', dₙ₊₁ = −p'·dₙ − 2y'·n·dₙ₋₁ (no division on the chain);
    // cₙ = dₙ/n! and cₙ/(n+1) = dₙ/(n+1)! from a table.
    const double tiny = 1e-17 * 0.25 * std::abs(x + y);
    const double p = 0.5 * (x + y), minus2y = -0.5 * y; // p', −2y'
    double dPrev = 1.0, d = -p;                         // d₀, d₁
    double sOdd = d, sEven = 0.0, j = 0.0;
    // Two terms (an even and an odd one) per round; k (odd) counts in double, exactly.
    // The odd term is computed from d and dPrev too (the recurrence applied twice:
    // dₖ₊₂ = (p'² − 2y'·(k+1))·dₖ + 2y'·p'·k·dₖ₋₁), so a round's two terms are one
    // multiply-add deep on the dependency chain, not two.
    const double pp = p * p, pm = p * minus2y;
    double k = 1.0;
    for (size_t r = 0; r < size_t(kRounds); ++r) {
        const size_t i = 2 * r + 1; // == k
        const double even = -p * d + minus2y * k * dPrev;
        const double odd = (pp + minus2y * (k + 1.0)) * d - pm * k * dPrev;
        const double cEven = even * kInvFact[i + 1], cOdd = odd * kInvFact[i + 2];
        sEven += cEven;
        j += even * kInvFact[i + 2];
        sOdd += cOdd;
        dPrev = even;
        d = odd;
        k += 2.0;
        if (std::abs(cEven) <= tiny && std::abs(cOdd) <= tiny)
            break;
    }
    const double fPlus = sEven + sOdd, fMinus = sEven - sOdd; // F₊ − 1, F₋ − 1
    const double e = -fMinus / (1.0 + fMinus);                // e^{−τ½} − 1
    return {-e - j - e * j, -e - fPlus - e * fPlus};
}

/// Beyond this optical depth what is left of a linear piece is below e^{−40} of its light.
constexpr double kTauCut = 40.0;

/// d ≥ 0 where σ0·d + (σ1−σ0)·d²/(2L) = tauTarget (the optical depth of a linear-σ piece).
double depthAtTau(double length, double sigma0, double sigma1, double tauTarget) {
    if (tauTarget <= 0.0)
        return 0.0;
    const double a = 0.5 * (sigma1 - sigma0) / length, b = sigma0;
    const double disc = std::max(0.0, b * b + 4.0 * a * tauTarget);
    const double den = b + std::sqrt(disc);
    if (den <= 0.0)
        return length;
    // Stable root of a·d² + b·d − τ = 0: d = 2τ / (b + √(b² + 4aτ)).
    return std::clamp(2.0 * tauTarget / den, 0.0, length);
}

/// The TF's linear piece i (as TransferFunction::pieceIndex numbers them) evaluated at v,
/// without the step rule: used at the ends of a part of a segment that lies inside piece i.
[[gnu::always_inline]] inline TfSample evalPiece(const std::vector<TfPoint>& p, int i, double v) {
    const int n = int(p.size());
    auto sample = [](const TfPoint& q) { return TfSample{q.r, q.g, q.b, q.sigma}; };
    if (i < 0)
        return sample(p.front());
    if (i >= n - 1)
        return sample(p.back());
    const TfPoint &a = p[size_t(i)], &b = p[size_t(i) + 1];
    const double w = b.v > a.v ? std::clamp((v - a.v) / (b.v - a.v), 0.0, 1.0) : 1.0;
    return TfSample{a.r + (b.r - a.r) * w, a.g + (b.g - a.g) * w, a.b + (b.b - a.b) * w,
                    a.sigma + (b.sigma - a.sigma) * w};
}

glm::dvec3 rgb(const TfSample& s) {
    return {s.r, s.g, s.b};
}

} // namespace

namespace {

/// The series case's result from the series' mean and α: C = (c0·I0 + c1·I1)/L with
/// I0 = L·mean and I1 = L·α − I0 (no cancellation: both are about L·τ/2), so L drops out.
SegmentColor fromSeries(double tau, glm::dvec3 c0, glm::dvec3 c1, double mean, double alpha) {
    SegmentColor out;
    out.tau = tau;
    out.alpha = alpha;
    out.color = c0 * mean + c1 * (alpha - mean);
    return out;
}

enum class DataShape { Clear, OnePiece, Pieces };

/// integrateDataSegment's first decision: Clear (the result is {}), OnePiece (the TF is one
/// linear piece over the segment's values; the result is integrateLinearPiece between the
/// samples `a` and `b` at its ends), or Pieces (control values lie strictly inside).
DataShape dataSegmentShape(const TransferFunction& tf, double length, double sIn, double sOut,
                           TfSample& a, TfSample& b) {
    const std::vector<TfPoint>& p = tf.points();
    if (!(length > 0.0) || p.empty())
        return DataShape::Clear;
    const double lo = std::min(sIn, sOut), hi = std::max(sIn, sOut);
    // Values where σ = 0 (the TF's transparent ends): the general integral gives exactly {}.
    if (tf.clearOver(lo, hi))
        return DataShape::Clear;
    if (sIn == sOut) {
        a = b = tf(sIn);
        return DataShape::OnePiece;
    }
    // One linear piece holds the whole segment (the common case): no control value strictly
    // between sIn and sOut (the general loop would make one part of it).
    const int n = int(p.size());
    const int first = tf.pieceIndex(lo);
    if (first + 1 >= n || p[size_t(first) + 1].v >= hi) {
        a = evalPiece(p, first, sIn);
        b = evalPiece(p, first, sOut);
        return DataShape::OnePiece;
    }
    return DataShape::Pieces;
}

} // namespace

SegmentColor integrateLinearPiece(double length, glm::dvec3 c0, double sigma0, glm::dvec3 c1,
                                  double sigma1) {
    SegmentColor out;
    if (!(length > 0.0) || (sigma0 <= 0.0 && sigma1 <= 0.0))
        return out;
    out.tau = 0.5 * (sigma0 + sigma1) * length;
    if (usesSeries(c0, c1, out.tau)) {
        // Small optical depth (the common cell): the power series gives α and I0, no
        // transcendental calls.
        const SeriesResult s =
            seriesOneMinusTransmittance(sigma0 * length, 0.5 * (sigma1 - sigma0) * length);
        return fromSeries(out.tau, c0, c1, s.mean, s.alpha);
    }
    out.alpha = oneMinusExpNeg(out.tau);
    if (c0 == c1) {
        out.color = c0 * out.alpha; // ∫c·σ·e^{−τ} = c·(1 − e^{−τ}) exactly
        return out;
    }
    // With c linear, integration by parts gives C = (c0·I0 + c1·I1)/L where
    // I0 = ∫(1 − e^{−τ(d)}) dd and I1 = ∫(e^{−τ(d)} − e^{−τ(L)}) dd, both with positive
    // integrands (no cancellation); I0 + I1 = L·α. Gauss–Legendre on sub-intervals over which
    // τ grows by ≤ 2 (docs/segment_models.md: relative error < 1e-13).
    double cut = length, tail = 0.0;
    if (out.tau > kTauCut) {
        cut = depthAtTau(length, sigma0, sigma1, kTauCut);
        tail = length - cut; // there 1 − e^{−τ} = 1 and e^{−τ} − e^{−τL} = 0 to e^{−40}
    }
    const double tauCut = std::min(out.tau, kTauCut);
    const int pieces = std::max(1, int(std::ceil(2.0 * tauCut))); // Δτ ≤ 1 per piece
    const double em1L = std::expm1(-out.tau);
    const double slope = 0.5 * (sigma1 - sigma0) / length;
    const double h = cut / pieces;
    const GaussRule& rule = ruleFor(2.0 * tauCut / pieces);
    double i0 = 0.0, i1 = 0.0;
    for (int p = 0; p < pieces; ++p) {
        const double mid = (p + 0.5) * h, half = 0.5 * h;
        for (int k = 0; k < rule.n; ++k) {
            const double d = mid + rule.x[k] * half;
            const double tau = d * (sigma0 + slope * d);
            const double em1 = std::expm1(-tau); // e^{−τ} − 1
            i0 += rule.w[k] * (-em1);
            i1 += rule.w[k] * (em1 - em1L); // e^{−τ} − e^{−τL}
        }
    }
    i0 = i0 * 0.5 * h + tail;
    i1 *= 0.5 * h;
    out.color = (c0 * i0 + c1 * i1) / length;
    return out;
}

namespace {

/// integrateDataSegment's cut of a segment over several TF pieces: [sIn, sOut] cut at every
/// control value strictly inside, so that on each part the TF is one linear piece and σ and c
/// are linear in d; `part(length, a, b)` for each part front to back, with its samples at its
/// ends. Parts of no length are left out.
template <class F>
void forEachPart(const TransferFunction& tf, double length, double sIn, double sOut, F&& part) {
    const std::vector<TfPoint>& p = tf.points();
    const int n = int(p.size());
    const double dv = sOut - sIn;
    auto addPart = [&](double va, double vb) {
        const double da = (va - sIn) / dv * length, db = (vb - sIn) / dv * length;
        if (!(db > da))
            return;
        const int piece = tf.pieceIndex(0.5 * (va + vb));
        part(db - da, evalPiece(p, piece, va), evalPiece(p, piece, vb));
    };
    double v = sIn;
    if (dv > 0.0) {
        for (int i = 0; i < n; ++i)
            if (p[size_t(i)].v > v && p[size_t(i)].v < sOut) {
                addPart(v, p[size_t(i)].v);
                v = p[size_t(i)].v;
            }
    } else {
        for (int i = n - 1; i >= 0; --i)
            if (p[size_t(i)].v < v && p[size_t(i)].v > sOut) {
                addPart(v, p[size_t(i)].v);
                v = p[size_t(i)].v;
            }
    }
    addPart(v, sOut);
}

/// Parts composited front to back: the transmittance before a part is the product of the
/// earlier parts' 1 − α (no exp call); τ is their sum.
struct PartSum {
    SegmentColor out;
    double tauBefore = 0.0;
    void add(const SegmentColor& part) {
        const double transmittance = 1.0 - out.alpha;
        out.color += transmittance * part.color;
        out.alpha += transmittance * part.alpha;
        tauBefore += part.tau;
    }
    SegmentColor result() {
        out.tau = tauBefore;
        return out;
    }
};

} // namespace

SegmentColor integrateDataSegment(const TransferFunction& tf, double length, double sIn,
                                  double sOut) {
    TfSample atIn, atOut;
    switch (dataSegmentShape(tf, length, sIn, sOut, atIn, atOut)) {
    case DataShape::Clear:
        return {};
    case DataShape::OnePiece:
        return integrateLinearPiece(length, rgb(atIn), atIn.sigma, rgb(atOut), atOut.sigma);
    case DataShape::Pieces:
        break;
    }
    PartSum sum;
    forEachPart(tf, length, sIn, sOut,
                [&](double partLength, const TfSample& a, const TfSample& b) {
                    sum.add(integrateLinearPiece(partLength, rgb(a), a.sigma, rgb(b), b.sigma));
                });
    return sum.result();
}

int batchSeriesLanes() {
    return detail::dataLanesWidth();
}

void setBatchSeriesLanes(int lanes) {
    detail::setDataLanesWidth(lanes);
}

SegmentColor integrateColorSegment(double length, const TfSample& in, const TfSample& out) {
    return integrateLinearPiece(length, rgb(in), in.sigma, rgb(out), out.sigma);
}

void TfCursor::select(double v) {
    // TransferFunction::operator()'s piece: below the first point and at or above the last
    // one constant, else [p[i].v, p[i+1].v) with p[i].v < p[i+1].v (pieceIndex never returns
    // the empty piece of a step).
    const std::vector<TfPoint>& p = m_tf->points();
    const int n = int(p.size());
    constexpr double inf = std::numeric_limits<double>::infinity();
    if (n == 0) {
        m_lo = -inf;
        m_hi = inf;
        m_constant = true;
        m_a = {};
        return;
    }
    const int i = m_tf->pieceIndex(v);
    if (i < 0 || i >= n - 1) {
        const TfPoint& q = i < 0 ? p.front() : p.back();
        m_lo = i < 0 ? -inf : q.v;
        m_hi = i < 0 ? q.v : inf;
        m_constant = true;
        m_a = {q.r, q.g, q.b, q.sigma};
        return;
    }
    const TfPoint &a = p[size_t(i)], &b = p[size_t(i) + 1];
    m_lo = a.v;
    m_hi = b.v;
    m_constant = false;
    m_av = a.v;
    m_width = b.v - a.v;
    m_a = {a.r, a.g, a.b, a.sigma};
    m_d = {b.r - a.r, b.g - a.g, b.b - a.b, b.sigma - a.sigma};
}

double linearSigmaDepthAtOpacity(double length, double sigma0, double sigma1, double x) {
    if (!(x > 0.0))
        return 0.0;
    return depthAtTau(length, sigma0, sigma1, -std::log1p(-std::min(x, 1.0 - 1e-300)));
}

double dataSegmentDepthAtOpacity(const TransferFunction& tf, double length, double sIn, double sOut,
                                 double x) {
    const std::vector<TfPoint>& p = tf.points();
    if (!(x > 0.0) || !(length > 0.0) || p.empty())
        return 0.0;
    const double target = -std::log1p(-std::min(x, 1.0 - 1e-300));
    if (sIn == sOut) {
        const double sigma = tf(sIn).sigma;
        return sigma > 0.0 ? std::min(length, target / sigma) : length;
    }
    // Walk the same parts as integrateDataSegment until their optical depth reaches the target.
    const double dv = sOut - sIn;
    double tauBefore = 0.0, result = length;
    bool found = false;
    auto part = [&](double va, double vb) {
        if (found)
            return;
        const double da = (va - sIn) / dv * length, db = (vb - sIn) / dv * length;
        if (!(db > da))
            return;
        const int piece = tf.pieceIndex(0.5 * (va + vb));
        const double sa = evalPiece(p, piece, va).sigma, sb = evalPiece(p, piece, vb).sigma;
        const double tau = 0.5 * (sa + sb) * (db - da);
        if (tauBefore + tau >= target) {
            result = da + depthAtTau(db - da, sa, sb, target - tauBefore);
            found = true;
        }
        tauBefore += tau;
    };
    double v = sIn;
    const int n = int(p.size());
    if (dv > 0.0) {
        for (int i = 0; i < n; ++i)
            if (p[size_t(i)].v > v && p[size_t(i)].v < sOut) {
                part(v, p[size_t(i)].v);
                v = p[size_t(i)].v;
            }
    } else {
        for (int i = n - 1; i >= 0; --i)
            if (p[size_t(i)].v < v && p[size_t(i)].v > sOut) {
                part(v, p[size_t(i)].v);
                v = p[size_t(i)].v;
            }
    }
    part(v, sOut);
    return std::clamp(result, 0.0, length);
}

double linearPieceDepthAtLuminance(double length, double lum0, double sigma0, double lum1,
                                   double sigma1, double x) {
    if (!(x > 0.0) || !(length > 0.0))
        return 0.0;
    if (lum0 == lum1) // constant colour: the partial luminance is lum0·(1 − e^{−τ(d)})
        return lum0 > 0.0 ? linearSigmaDepthAtOpacity(length, sigma0, sigma1, x / lum0) : length;
    // The piece [0, d] is a linear piece of its own, from (lum0, σ0) to (lum(d), σ(d)).
    auto partial = [&](double d, double& slope) {
        const double u = d / length;
        const double lumD = lum0 + (lum1 - lum0) * u, sigmaD = sigma0 + (sigma1 - sigma0) * u;
        const SegmentColor c =
            integrateLinearPiece(d, glm::dvec3(lum0), sigma0, glm::dvec3(lumD), sigmaD);
        slope = std::max(0.0, lumD * sigmaD * (1.0 - c.alpha));
        return c.color.x;
    };
    double slope = 0.0;
    if (!(x < partial(length, slope)))
        return length;
    return std::clamp(solveNonDecreasing(partial, 0.0, length, x), 0.0, length);
}

double colorSegmentDepthAtLuminance(double length, const TfSample& in, const TfSample& out,
                                    double x) {
    return linearPieceDepthAtLuminance(length, luminance(in.r, in.g, in.b), in.sigma,
                                       luminance(out.r, out.g, out.b), out.sigma, x);
}

double dataSegmentDepthAtLuminance(const TransferFunction& tf, double length, double sIn,
                                   double sOut, double x) {
    if (!(x > 0.0) || !(length > 0.0) || tf.points().empty())
        return 0.0;
    if (sIn == sOut) { // one constant sample: lum·(1 − e^{−σd})
        const TfSample c = tf(sIn);
        const double lum = luminance(c.r, c.g, c.b);
        if (!(lum > 0.0) || !(c.sigma > 0.0) || !(x < lum))
            return length;
        return std::min(length, -std::log1p(-x / lum) / c.sigma);
    }
    auto partial = [&](double d, double& slope) {
        const double sD = d >= length ? sOut : sIn + (sOut - sIn) * (d / length);
        const SegmentColor c = integrateDataSegment(tf, d, sIn, sD);
        const TfSample at = tf(sD);
        slope = std::max(0.0, luminance(at.r, at.g, at.b) * at.sigma * (1.0 - c.alpha));
        return luminance(c.color);
    };
    double slope = 0.0;
    if (!(x < partial(length, slope)))
        return length;
    return std::clamp(solveNonDecreasing(partial, 0.0, length, x), 0.0, length);
}

} // namespace dvrx
