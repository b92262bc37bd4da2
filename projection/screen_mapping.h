#pragma once
/// \file screen_mapping.h
/// The inverse of Camera::rayAt (SPEC §3): world → screen in pixel units, for orthographic and
/// perspective views, with geometry relative to the grid origin (SPEC §4 Precision).
///
/// Screen space: x to the right, y down, pixel (x, y) covers [x, x+1) × [y, y+1) and is sampled
/// at its centre (x + 0.5, y + 0.5). For a point p, toScreen(p) is the screen position whose
/// ray Camera::rayAt passes through p (up to rounding): orthographic
/// sx = ((p−eye)·r / w + ½)·W, sy = (½ − (p−eye)·u / h)·H; perspective with z = (p−eye)·f,
/// sx = ((p−eye)·r / (z·tan(φ/2)·W/H) + 1)·W/2, sy = (1 − (p−eye)·u / (z·tan(φ/2)))·H/2.

#include <glm/glm.hpp>

#include "core/camera.h"

namespace dvrx::projection {

class ScreenMapping {
public:
    /// `gridOrigin`: world position of vertex (0,0,0); every point below is relative to it.
    ScreenMapping(const Camera& camera, glm::dvec3 gridOrigin);

    bool perspective() const { return m_persp; }
    /// Eye (perspective) or eye-plane origin (orthographic), relative to the grid origin.
    glm::dvec3 eyeRel() const { return m_eye; }
    glm::dvec3 forward() const { return m_f; }

    /// Depth of a relative point along the view direction, (p − eye)·f (> 0 in front).
    double depth(glm::dvec3 rel) const { return glm::dot(rel - m_eye, m_f); }
    /// Screen position (pixel units) of a relative point; perspective needs depth(rel) > 0.
    glm::dvec2 toScreen(glm::dvec3 rel) const;

    /// The ray of screen position (sx, sy) with its origin relative to the grid origin: the same
    /// expression as Camera::rayAt, so the result equals rayAt(sx, sy).origin − gridOrigin.
    Ray rayRel(double sx, double sy) const;

private:
    const Camera* m_camera;
    glm::dvec3 m_origin;
    bool m_persp;
    int m_w, m_h;
    glm::dvec3 m_eye, m_f, m_r, m_u;
    double m_viewW = 1, m_viewH = 1; ///< orthographic w, h
    double m_tanHalf = 0, m_aspect = 1;
    glm::dvec2 m_offset{0.0}; ///< Camera::pixelOffset()
};

} // namespace dvrx::projection
