#include "raycast/exact_segment.h"

#include <algorithm>
#include <cmath>

#include "core/metrics.h"
#include "core/segment_models.h"
#include "raycast/exact_quadrature.h"

namespace dvrx::raycast {
namespace {

/// Relative distance below which two split points of a segment are one (see integrate()).
constexpr double kSplitTie = 1e-12;

/// One linear piece of the TF in v: σ(v) = sigma0 + sigmaSlope·(v − v0), likewise colour.
struct TfLinear {
    double v0 = 0;
    double sigma0 = 0, sigmaSlope = 0;
    glm::dvec3 color0{0.0}, colorSlope{0.0};
};

TfLinear linearPiece(const TransferFunction& tf, int index) {
    const auto& pts = tf.points();
    TfLinear l;
    // Below the first and above the last point the TF is constant (SPEC §2).
    if (index < 0 || index >= int(pts.size()) - 1) {
        const TfPoint& p = index < 0 ? pts.front() : pts.back();
        l.sigma0 = p.sigma;
        l.color0 = {p.r, p.g, p.b};
        return l;
    }
    const TfPoint& a = pts[size_t(index)];
    const TfPoint& b = pts[size_t(index) + 1];
    const double inv = 1.0 / (b.v - a.v); // pieceIndex never returns the zero-width step piece
    l.v0 = a.v;
    l.sigma0 = a.sigma;
    l.sigmaSlope = (b.sigma - a.sigma) * inv;
    l.color0 = {a.r, a.g, a.b};
    l.colorSlope = glm::dvec3(b.r - a.r, b.g - a.g, b.b - a.b) * inv;
    return l;
}

/// ∫_0^r σ for σ(r) = Σ q[i]·r^i.
double quarticIntegral(const std::array<double, 4>& q, double r) {
    return (((0.25 * q[3] * r + q[2] / 3.0) * r + 0.5 * q[1]) * r + q[0]) * r;
}
double cubicValue(const std::array<double, 4>& q, double r) {
    return ((q[3] * r + q[2]) * r + q[1]) * r + q[0];
}

} // namespace

ExactSegmentIntegrator::ExactSegmentIntegrator(const TransferFunction& tf)
    : m_tf(tf), m_controls(tf.controlValues()) {}

ExactSegmentResult ExactSegmentIntegrator::integrate(const Cubic& f, double len,
                                                     double colorTolerance,
                                                     ExactScratch& scratch) const {
    ExactSegmentResult res;
    auto& splits = scratch.splits;
    scratch.pieces.clear();
    scratch.lums.clear();
    splits.clear();

    // Monotone intervals: the ends and the extrema of f inside. Their values bound f exactly.
    // Split points closer than kSplitTie·len to another one are dropped: they only come from
    // rounding at a face (a control value met exactly at the segment's end), and the sliver
    // they would cut off cannot change any result beyond rounding.
    const double tie = kSplitTie * len;
    double extrema[2];
    const int nExtrema = derivativeRootsInside(f, tie, len - tie, extrema);
    double mono[4];
    int nMono = 0;
    mono[nMono++] = 0.0;
    for (int i = 0; i < nExtrema; ++i)
        mono[nMono++] = extrema[i];
    mono[nMono++] = len;
    res.vMin = res.vMax = f(0.0);
    for (int i = 1; i < nMono; ++i) {
        const double v = f(mono[i]);
        res.vMin = std::min(res.vMin, v);
        res.vMax = std::max(res.vMax, v);
    }
    res.interiorSplits = nExtrema;
    // Empty space costs nothing: no σ anywhere in the value range met.
    if (m_tf.transparentOver(res.vMin, res.vMax))
        return res;

    // Split each monotone interval where f crosses a control value, in ray order.
    for (int m = 0; m + 1 < nMono; ++m) {
        const double sa = mono[m], sb = mono[m + 1];
        splits.push_back(sa);
        const double fa = f(sa), fb = f(sb);
        const double lo = std::min(fa, fb), hi = std::max(fa, fb);
        const auto first = std::upper_bound(m_controls.begin(), m_controls.end(), lo);
        const auto last = std::lower_bound(m_controls.begin(), m_controls.end(), hi);
        const int count = int(last - first);
        for (int j = 0; j < count; ++j) {
            const double cv = fb > fa ? *(first + j) : *(last - 1 - j);
            const double root = solveBracketed(
                [&](double s, double* d) {
                    *d = f.derivative(s);
                    return f(s) - cv;
                },
                sa, sb, fa - cv);
            if (root > splits.back() + tie && root < sb - tie) {
                splits.push_back(root);
                ++res.interiorSplits;
            }
        }
    }
    splits.push_back(len);

    // Integrate piece by piece; each piece's contribution is attenuated by the optical depth of
    // the pieces before it.
    double tauAcc = 0.0;
    for (size_t p = 0; p + 1 < splits.size(); ++p) {
        const double sa = splits[p], l = splits[p + 1] - sa;
        if (!(l > 0.0))
            continue;
        // The TF piece from the midpoint value: on the piece f stays within one linear piece,
        // and the midpoint also resolves a step (the later point holds from the step on).
        const TfLinear tfl = linearPiece(m_tf, m_tf.pieceIndex(f(sa + 0.5 * l)));
        if (tfl.sigma0 == 0.0 && tfl.sigmaSlope == 0.0)
            continue;
        Cubic g = f.shifted(sa); // g(r) = f(sa + r) − v0
        g.c[0] -= tfl.v0;
        ExactPiece piece;
        piece.s0 = sa;
        piece.len = l;
        piece.tauBefore = tauAcc;
        piece.sigma = {tfl.sigma0 + tfl.sigmaSlope * g.c[0], tfl.sigmaSlope * g.c[1],
                       tfl.sigmaSlope * g.c[2], tfl.sigmaSlope * g.c[3]};
        piece.tau = std::max(0.0, quarticIntegral(piece.sigma, l));
        const double tBefore = std::exp(-tauAcc);
        const bool keepLuminance = scratch.luminance;
        const double lumBefore = keepLuminance ? luminance(res.color) : 0.0;
        // Constant part of the colour: ∫ c0·σ·e^{−τ} = c0·(1 − e^{−τ}) exactly.
        res.color += tBefore * -std::expm1(-piece.tau) * tfl.color0;
        // Colour-varying part by quadrature, scaled by the largest slope so that each channel's
        // error stays within the tolerance; tBefore relaxes it where the piece is hidden.
        double varying = 0.0; // ∫ g·σ·e^{−τ} over the piece
        const double kMax = std::max(
            {std::abs(tfl.colorSlope.x), std::abs(tfl.colorSlope.y), std::abs(tfl.colorSlope.z)});
        if (kMax > 0.0 && tBefore > 0.0) {
            const auto& q = piece.sigma;
            auto integrand = [&](double r) {
                const double sigma = std::max(0.0, cubicValue(q, r));
                return kMax * g(r) * sigma * std::exp(-quarticIntegral(q, r));
            };
            const double tol = colorTolerance * (l / len) / tBefore;
            const double h = gaussKronrod15(integrand, 0.0, l, tol, res.quadratureEvals);
            res.color += tBefore * h * (tfl.colorSlope / kMax);
            if (keepLuminance)
                varying = h / kMax;
        }
        if (keepLuminance)
            scratch.lums.push_back({g, luminance(tfl.color0), luminance(tfl.colorSlope), lumBefore,
                                    luminance(res.color) - lumBefore, varying});
        scratch.pieces.push_back(piece);
        tauAcc += piece.tau;
    }
    res.tau = tauAcc;
    res.alpha = -std::expm1(-tauAcc);
    return res;
}

double ExactSegmentIntegrator::depthAtOpacity(const std::vector<ExactPiece>& pieces, double x) {
    if (pieces.empty() || !(x > 0.0))
        return pieces.empty() ? 0.0 : pieces.front().s0;
    const double target = -std::log1p(-x);
    for (const ExactPiece& p : pieces) {
        const double rem = target - p.tauBefore;
        if (rem <= 0.0)
            return p.s0;
        if (p.tau < rem)
            continue;
        // τ_piece(r) − rem rises from −rem to ≥ 0 on [0, len]: σ ≥ 0 makes it monotone.
        const double gEnd = quarticIntegral(p.sigma, p.len) - rem;
        if (gEnd <= 0.0)
            return p.s0 + p.len;
        const double r = solveBracketed(
            [&](double s, double* d) {
                *d = std::max(0.0, cubicValue(p.sigma, s));
                return quarticIntegral(p.sigma, s) - rem;
            },
            0.0, p.len, -rem);
        return p.s0 + r;
    }
    // Rounding put x past the last piece's opacity: opacity stops growing where σ ends.
    return pieces.back().s0 + pieces.back().len;
}

double ExactSegmentIntegrator::depthAtLuminance(const std::vector<ExactPiece>& pieces,
                                                const std::vector<ExactPieceLuminance>& lums,
                                                double x) {
    if (pieces.empty() || lums.size() != pieces.size() || !(x > 0.0))
        return pieces.empty() ? 0.0 : pieces.front().s0;
    for (size_t i = 0; i < pieces.size(); ++i) {
        const ExactPiece& p = pieces[i];
        const ExactPieceLuminance& q = lums[i];
        const double rem = x - q.lumBefore;
        if (rem <= 0.0)
            return p.s0;
        if (!(q.lum >= rem))
            continue;
        const double tBefore = std::exp(-p.tauBefore);
        // The piece's partial luminance from its start: constant part in closed form, the
        // colour-varying part ∫₀ʳ g·σ·e^{−τ} by Gauss–Kronrod to 1e-13 of the whole piece's.
        const double tol = 1e-13 * std::abs(q.lumVarying) + 1e-300;
        auto partial = [&](double r, double& slope) {
            const double tau = quarticIntegral(p.sigma, r);
            const double sigma = std::max(0.0, cubicValue(p.sigma, r));
            slope =
                std::max(0.0, tBefore * (q.lum0 + q.lumSlope * q.g(r)) * sigma * std::exp(-tau));
            double varying = 0.0;
            if (q.lumSlope != 0.0 && r > 0.0) {
                int64_t evals = 0;
                varying = gaussKronrod15(
                    [&](double u) {
                        return q.g(u) * std::max(0.0, cubicValue(p.sigma, u)) *
                               std::exp(-quarticIntegral(p.sigma, u));
                    },
                    0.0, r, tol, evals);
            }
            return tBefore * (q.lum0 * -std::expm1(-tau) + q.lumSlope * varying);
        };
        double slope = 0.0;
        if (!(rem < partial(p.len, slope)))
            return p.s0 + p.len;
        return p.s0 + std::clamp(solveNonDecreasing(partial, 0.0, p.len, rem), 0.0, p.len);
    }
    // Rounding put x past the last piece's luminance.
    return pieces.back().s0 + pieces.back().len;
}

} // namespace dvrx::raycast
