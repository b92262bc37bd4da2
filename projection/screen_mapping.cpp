#include "projection/screen_mapping.h"

#include <cmath>
#include <numbers>

namespace dvrx::projection {

ScreenMapping::ScreenMapping(const Camera& camera, glm::dvec3 gridOrigin)
    : m_camera(&camera), m_origin(gridOrigin),
      m_persp(camera.projection() == Projection::Perspective), m_w(camera.imageWidth()),
      m_h(camera.imageHeight()), m_eye(camera.eye() - gridOrigin), m_f(camera.forward()),
      m_r(camera.right()), m_u(camera.up()) {
    m_viewW = camera.viewWidth();
    m_viewH = m_viewW * double(m_h) / double(m_w);
    // The same expressions as core/camera.cpp, so both mappings round alike.
    m_tanHalf = std::tan(camera.fovYDeg() * std::numbers::pi / 360.0);
    m_aspect = double(m_w) / double(m_h);
    m_offset = camera.pixelOffset();
}

glm::dvec2 ScreenMapping::toScreen(glm::dvec3 rel) const {
    const glm::dvec3 q = rel - m_eye;
    const double pr = glm::dot(q, m_r), pu = glm::dot(q, m_u);
    if (!m_persp)
        return glm::dvec2((pr / m_viewW + 0.5) * m_w, (0.5 - pu / m_viewH) * m_h) - m_offset;
    const double z = glm::dot(q, m_f);
    const double a = pr / z, b = pu / z;
    return glm::dvec2((a / (m_tanHalf * m_aspect) + 1.0) * 0.5 * m_w,
                      (1.0 - b / m_tanHalf) * 0.5 * m_h) -
           m_offset;
}

Ray ScreenMapping::rayRel(double sx, double sy) const {
    Ray ray = m_camera->rayAt(sx, sy);
    ray.origin -= m_origin;
    return ray;
}

void ScreenMapping::spanRays(int x0, int y, glm::dvec3& o0, glm::dvec3& dOrigin, glm::dvec3& d0,
                             glm::dvec3& dDir) const {
    const double sx = x0 + 0.5 + m_offset.x, sy = y + 0.5 + m_offset.y;
    if (!m_persp) {
        const double px = (sx / m_w - 0.5) * m_viewW;
        const double py = (0.5 - sy / m_h) * m_viewH;
        o0 = m_eye + px * m_r + py * m_u;
        dOrigin = (m_viewW / m_w) * m_r;
        d0 = m_f;
        dDir = glm::dvec3(0.0);
    } else {
        const double a = (2.0 * sx / m_w - 1.0) * m_tanHalf * m_aspect;
        const double b = (1.0 - 2.0 * sy / m_h) * m_tanHalf;
        o0 = m_eye;
        dOrigin = glm::dvec3(0.0);
        d0 = m_f + a * m_r + b * m_u;
        dDir = (2.0 / m_w * m_tanHalf * m_aspect) * m_r;
    }
}

} // namespace dvrx::projection
