#pragma once
/// \file segment_models.h
/// The segment models of SPEC §4, shared by the ray caster (raycast/) and the cell projector
/// (projection/) so that reciprocal pairs integrate a segment with the very same code.
/// All in float64 (SPEC §4: "float64 inside one segment is fine").
///
/// A segment of world length L is parametrised by its distance d ∈ [0, L] from the entry face.

#include <glm/glm.hpp>

#include "core/transfer_function.h"

namespace dvrx {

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

/// ray-face-color / proj-face-color: colour and σ classified at the vertices and interpolated
/// (bilinear on faces), linear between entry and exit: one linear piece.
SegmentColor integrateColorSegment(double length, const TfSample& in, const TfSample& out);

/// Regular sampling (ray-regular, ray-regular-color, proj-texture): one sample standing for a
/// piece of length `length` with colour c and extinction σ: α = 1 − e^{−σ·L}, C = c·α.
SegmentColor sampleSegment(double length, const TfSample& s);

/// Depth d ∈ [0, L] inside a data segment where its own opacity reaches x ∈ (0, α]
/// (for the pdepth metric under the data model).
double dataSegmentDepthAtOpacity(const TransferFunction& tf, double length, double sIn, double sOut,
                                 double x);

/// The same for a linear-σ piece (colour model).
double linearSigmaDepthAtOpacity(double length, double sigma0, double sigma1, double x);

} // namespace dvrx
