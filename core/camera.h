#pragma once
/// \file camera.h
/// The one world↔screen mapping every algorithm uses (SPEC §3), in float64.
///
/// Pixel (x, y), y = 0 the top row, is sampled at its centre (x + 0.5, y + 0.5). Orthographic
/// rays start on the eye plane, perspective rays at the eye; both start at t = 0 and have unit
/// direction, so t is a world distance.

#include <optional>
#include <string>

#include <glm/glm.hpp>

namespace dvrx {

enum class Projection { Orthographic, Perspective };

struct Ray {
    glm::dvec3 origin{0.0};
    glm::dvec3 dir{0.0, 0.0, -1.0}; ///< unit length
};

/// The orbit form of SPEC §3: angles in degrees about the centre of the vertex bounding box.
struct OrbitView {
    double azimuth = 0, elevation = 0, roll = 0, zoom = 1;
};

/// The explicit form: eye, centre, up; `width` (orthographic view width, world units) or
/// `fovYDeg` (perspective vertical field of view).
struct ExplicitView {
    glm::dvec3 eye{0.0}, center{0.0, 0.0, -1.0}, up{0.0, 1.0, 0.0};
    double width = 1.0;
    double fovYDeg = 30.0;
};

/// sin and cos of an angle in degrees, exact (0, ±1) at whole multiples of 90°.
double sinDeg(double deg);
double cosDeg(double deg);

class Camera {
public:
    /// Explicit form. Throws InputError (field "camera.up") when up is parallel to the view
    /// direction or zero, ("camera.center") when eye == center, ("camera.width"/"camera.fov_y")
    /// when not positive / not in (0, 180), ("image.width"/"image.height") when the size is 0.
    static Camera fromExplicit(Projection proj, const ExplicitView& view, int width, int height);
    /// Orbit form about the box [lower, upper] (SPEC §3: D = 2R, w = 2R/zoom orthographic;
    /// φ = 30°, D = R/sin(φ/2)/zoom perspective).
    static Camera fromOrbit(Projection proj, const OrbitView& view, glm::dvec3 lower,
                            glm::dvec3 upper, int width, int height);

    /// The same camera with its pixel grid moved by (dx, dy) pixels: pixel (x, y) is then sampled
    /// at (x + 0.5 + dx, y + 0.5 + dy) of this camera's screen, and every ray, screen position
    /// and the projector's screen mapping move with it (supersampling, the judge's shift fit).
    /// An offset of (0, 0) is this camera, bit for bit.
    Camera withPixelOffset(double dx, double dy) const;
    glm::dvec2 pixelOffset() const { return {m_dx, m_dy}; }
    /// Primary ray through the pixel centre (x + 0.5, y + 0.5).
    Ray pixelRay(int x, int y) const { return rayAt(x + 0.5, y + 0.5); }
    /// Ray through an arbitrary screen position in pixel units (for supersampling), after the
    /// pixel offset.
    Ray rayAt(double sx, double sy) const;
    /// The inverse: the screen position (pixel units, as rayAt takes them) whose ray passes
    /// through `world`. False for perspective when the point is not in front of the eye
    /// ((world − eye)·f ≤ 0), where no ray of the camera reaches it.
    bool screenPosition(glm::dvec3 world, double& sx, double& sy) const;

    Projection projection() const { return m_proj; }
    int imageWidth() const { return m_w; }
    int imageHeight() const { return m_h; }
    glm::dvec3 eye() const { return m_eye; }
    glm::dvec3 center() const { return m_center; }
    glm::dvec3 forward() const { return m_f; }
    glm::dvec3 right() const { return m_r; }
    glm::dvec3 up() const { return m_u; }
    double viewWidth() const { return m_viewW; }              ///< orthographic w
    double viewHeight() const { return m_viewW * m_h / m_w; } ///< orthographic h = w·H/W
    double fovYDeg() const { return m_fovY; }

private:
    Projection m_proj = Projection::Orthographic;
    int m_w = 1, m_h = 1;
    glm::dvec3 m_eye{0.0}, m_center{0.0}, m_f{0, 0, -1}, m_r{1, 0, 0}, m_u{0, 1, 0};
    double m_viewW = 1.0, m_fovY = 30.0, m_tanHalf = 0.0;
    double m_dx = 0.0, m_dy = 0.0; ///< pixel offset (withPixelOffset)
};

} // namespace dvrx
