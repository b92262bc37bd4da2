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

} // namespace dvrx::projection
