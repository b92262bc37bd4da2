#pragma once
/// \file ray_exact.h
/// `ray-exact`, the reference of SPEC §4: for each pixel, the float64 ray is clipped to the
/// vertex bounding box and cut at every cell face (an exact cell walk in float64). Inside a
/// cell the trilinear field along the ray is a cubic in t; it is split further at its extrema
/// and wherever it crosses a TF control value, so that on each piece σ and c·σ are polynomials
/// in t. The optical depth is integrated in closed form and the emission by adaptive
/// Gauss–Kronrod quadrature to ≤ 1e-9 absolute per channel. All §6 metrics are accumulated
/// with the exact penetration depth. See docs/ray_exact.md.

#include "core/algorithm.h"
#include "core/volume.h"

namespace dvrx::raycast {

/// Render `volume` through `camera` with ray-exact. TBB-parallel over 16×16 tiles; the result
/// does not depend on the thread count.
RenderResult renderRayExact(const Volume& volume, const Camera& camera, const RenderOptions& opt);

} // namespace dvrx::raycast
