#pragma once
/// \file exact_segment.h
/// The segment model of ray-exact (internal to raycast/): the emission–absorption integral of
/// one cell segment whose data value along the ray is a cubic f(s), s ∈ [0, L] measured from
/// the segment's entry.
///
/// The segment is cut into *pieces* at the extrema of f and wherever f crosses a TF control
/// value. On a piece the TF is one linear piece in v, so σ(s) and c(s) are cubics in s, the
/// optical depth τ is a quartic (integrated in closed form) and the emission ∫c·σ·e^{−τ} is
/// closed form for constant colour (c·(1 − e^{−τ})) and adaptive Gauss–Kronrod (G7–K15) for
/// the colour-varying part. docs/ray_exact.md gives the error budget.

#include <array>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "core/transfer_function.h"
#include "raycast/exact_polynomial.h"

namespace dvrx::raycast {

/// One piece of a segment, kept for the exact depth searches.
struct ExactPiece {
    double s0 = 0, len = 0;        ///< start (from the segment entry) and length, world units
    double tauBefore = 0;          ///< optical depth of the segment before this piece
    double tau = 0;                ///< optical depth of this piece
    std::array<double, 4> sigma{}; ///< σ(r) = Σ sigma[i]·r^i, r = s − s0 ∈ [0, len]
};

/// The luminance terms of a piece, for the intensity condition (kept only when asked:
/// ExactScratch::luminance): the colour's luminance along the piece is lum0 + lumSlope·g(r).
struct ExactPieceLuminance {
    Cubic g;              ///< the data value along the piece minus the TF piece's v0
    double lum0 = 0;      ///< luminance of the TF piece's colour at v0
    double lumSlope = 0;  ///< luminance of its colour slope (per unit value)
    double lumBefore = 0; ///< luminance of the segment's colour before this piece
    double lum = 0;       ///< luminance of this piece's contribution (attenuated)
    double lumVarying = 0; ///< ∫₀ᴸ g·σ·e^{−τ} of this piece (its colour-varying integral)
};

/// Reused per-thread buffers (no allocation per ray once warmed up).
struct ExactScratch {
    std::vector<double> splits;
    std::vector<ExactPiece> pieces; ///< pieces of the last integrated segment with σ ≠ 0
    /// Keep the pieces' luminance terms for depthAtLuminance (the intensity condition).
    bool luminance = false;
    std::vector<ExactPieceLuminance> lums; ///< lums[i] belongs to pieces[i] (luminance only)
};

/// The integral of one segment.
struct ExactSegmentResult {
    double tau = 0;              ///< optical depth ∫σ over the segment
    double alpha = 0;            ///< 1 − e^{−τ}
    glm::dvec3 color{0.0};       ///< premultiplied colour of the segment alone (from its entry)
    double vMin = 0, vMax = 0;   ///< exact extremes of f over [0, L]
    int interiorSplits = 0;      ///< split points strictly inside (extrema and TF crossings)
    int64_t quadratureEvals = 0; ///< integrand evaluations of the Gauss–Kronrod rule
};

class ExactSegmentIntegrator {
public:
    /// Keeps a reference to `tf`, which must outlive the integrator.
    explicit ExactSegmentIntegrator(const TransferFunction& tf);

    /// Integrate the segment f(s), s ∈ [0, len]. `colorTolerance` is the absolute error allowed
    /// for the colour-varying quadrature of this segment, per channel (shared among its pieces
    /// in proportion to their length). Fills scratch.pieces for depthAtOpacity().
    ExactSegmentResult integrate(const Cubic& f, double len, double colorTolerance,
                                 ExactScratch& scratch) const;

    /// The s (from the segment entry) at which the segment's own opacity reaches x ∈ (0, α]:
    /// solves τ(s) = −ln(1 − x) on the monotone piecewise quartic of the last integrate().
    static double depthAtOpacity(const std::vector<ExactPiece>& pieces, double x);

    /// The s at which the luminance of the segment's own partial colour (from its entry)
    /// reaches x ∈ (0, luminance(C)]: Newton (safeguarded) on the partial colour of the piece
    /// where it is reached, e^{−τ_before}·(lum0·(1 − e^{−τ(r)}) + lumSlope·∫₀ʳ g·σ·e^{−τ}), the
    /// integral by the same Gauss–Kronrod rule as the segment's colour.
    static double depthAtLuminance(const std::vector<ExactPiece>& pieces,
                                   const std::vector<ExactPieceLuminance>& lums, double x);

private:
    const TransferFunction& m_tf;
    std::vector<double> m_controls; ///< distinct control values, ascending
};

} // namespace dvrx::raycast
