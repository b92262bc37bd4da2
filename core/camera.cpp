#include "core/camera.h"

#include <cmath>
#include <numbers>
#include <sstream>

#include "core/error.h"

namespace dvrx {
namespace {

std::string num(double v) {
    std::ostringstream os;
    os.precision(17);
    os << v;
    return os.str();
}
std::string vec(glm::dvec3 v) {
    return "[" + num(v.x) + ", " + num(v.y) + ", " + num(v.z) + "]";
}

/// Rotate v about the unit axis k by `deg` degrees, right-hand rule (Rodrigues).
glm::dvec3 rotate(glm::dvec3 v, glm::dvec3 k, double deg) {
    const double c = cosDeg(deg), s = sinDeg(deg);
    return v * c + glm::cross(k, v) * s + k * glm::dot(k, v) * (1.0 - c);
}

} // namespace

double sinDeg(double deg) {
    const double q = deg / 90.0;
    if (std::abs(q) < 1e15 && q == std::floor(q)) {
        const long long n = ((static_cast<long long>(q) % 4) + 4) % 4;
        static const double table[4] = {0.0, 1.0, 0.0, -1.0};
        return table[n];
    }
    return std::sin(deg * std::numbers::pi / 180.0);
}

double cosDeg(double deg) {
    const double q = deg / 90.0;
    if (std::abs(q) < 1e15 && q == std::floor(q)) {
        const long long n = ((static_cast<long long>(q) % 4) + 4) % 4;
        static const double table[4] = {1.0, 0.0, -1.0, 0.0};
        return table[n];
    }
    return std::cos(deg * std::numbers::pi / 180.0);
}

Camera Camera::fromExplicit(Projection proj, const ExplicitView& view, int width, int height) {
    if (width <= 0)
        throw InputError("", "image.width", std::to_string(width), "image size must be >= 1");
    if (height <= 0)
        throw InputError("", "image.height", std::to_string(height), "image size must be >= 1");
    for (int a = 0; a < 3; ++a)
        if (!std::isfinite(view.eye[a]) || !std::isfinite(view.center[a]) ||
            !std::isfinite(view.up[a]))
            throw InputError("", "camera", vec(view.eye),
                             "eye, center and up must be finite numbers");
    const glm::dvec3 d = view.center - view.eye;
    if (glm::length(d) == 0.0)
        throw InputError("", "camera.center", vec(view.center),
                         "center equals eye: no view direction");
    Camera c;
    c.m_proj = proj;
    c.m_w = width;
    c.m_h = height;
    c.m_eye = view.eye;
    c.m_center = view.center;
    c.m_f = glm::normalize(d);
    const glm::dvec3 side = glm::cross(c.m_f, view.up);
    const double upLen = glm::length(view.up);
    if (upLen == 0.0 || glm::length(side) <= 1e-12 * upLen)
        throw InputError("", "camera.up", vec(view.up),
                         "up is zero or parallel to the view direction (degenerate camera)");
    c.m_r = glm::normalize(side);
    c.m_u = glm::cross(c.m_r, c.m_f);
    if (proj == Projection::Orthographic) {
        if (!(view.width > 0) || !std::isfinite(view.width))
            throw InputError("", "camera.width", num(view.width),
                             "orthographic view width must be > 0");
        c.m_viewW = view.width;
    } else {
        if (!(view.fovYDeg > 0 && view.fovYDeg < 180))
            throw InputError("", "camera.fov_y", num(view.fovYDeg),
                             "field of view must lie in (0, 180) degrees");
        c.m_fovY = view.fovYDeg;
        c.m_tanHalf = std::tan(view.fovYDeg * std::numbers::pi / 360.0);
    }
    return c;
}

Camera Camera::fromOrbit(Projection proj, const OrbitView& view, glm::dvec3 lower, glm::dvec3 upper,
                         int width, int height) {
    if (!(view.zoom > 0) || !std::isfinite(view.zoom))
        throw InputError("", "camera.zoom", num(view.zoom), "zoom must be a finite number > 0");
    for (double a : {view.azimuth, view.elevation, view.roll})
        if (!std::isfinite(a))
            throw InputError("", "camera", num(a), "angles must be finite");
    const glm::dvec3 c = 0.5 * (lower + upper);
    const double R = 0.5 * glm::length(upper - lower);
    const double sa = sinDeg(view.azimuth), ca = cosDeg(view.azimuth);
    const double se = sinDeg(view.elevation), ce = cosDeg(view.elevation);
    const glm::dvec3 out(ce * sa, se, ce * ca); // from the centre towards the eye
    glm::dvec3 up(-se * sa, ce, -se * ca);
    ExplicitView ev;
    ev.center = c;
    double D;
    if (proj == Projection::Orthographic) {
        D = 2.0 * R;
        ev.width = 2.0 * R / view.zoom;
    } else {
        ev.fovYDeg = 30.0;
        D = R / sinDeg(15.0) / view.zoom;
    }
    ev.eye = c + D * out;
    // Roll about f = −out by the right-hand rule.
    up = rotate(up, -out, view.roll);
    ev.up = up;
    return fromExplicit(proj, ev, width, height);
}

Camera Camera::withPixelOffset(double dx, double dy) const {
    Camera c = *this;
    c.m_dx = m_dx + dx;
    c.m_dy = m_dy + dy;
    return c;
}

Ray Camera::rayAt(double sx, double sy) const {
    sx += m_dx;
    sy += m_dy;
    Ray ray;
    if (m_proj == Projection::Orthographic) {
        const double h = m_viewW * double(m_h) / double(m_w);
        const double px = (sx / m_w - 0.5) * m_viewW;
        const double py = (0.5 - sy / m_h) * h;
        ray.origin = m_eye + px * m_r + py * m_u;
        ray.dir = m_f;
    } else {
        const double aspect = double(m_w) / double(m_h);
        const double a = (2.0 * sx / m_w - 1.0) * m_tanHalf * aspect;
        const double b = (1.0 - 2.0 * sy / m_h) * m_tanHalf;
        ray.origin = m_eye;
        ray.dir = glm::normalize(m_f + a * m_r + b * m_u);
    }
    return ray;
}

bool Camera::screenPosition(glm::dvec3 world, double& sx, double& sy) const {
    const glm::dvec3 q = world - m_eye;
    if (m_proj == Projection::Orthographic) {
        const double h = m_viewW * double(m_h) / double(m_w);
        sx = (glm::dot(q, m_r) / m_viewW + 0.5) * m_w;
        sy = (0.5 - glm::dot(q, m_u) / h) * m_h - m_dy;
        sx -= m_dx;
        return true;
    }
    const double z = glm::dot(q, m_f);
    if (!(z > 0.0))
        return false;
    const double aspect = double(m_w) / double(m_h);
    sx = (glm::dot(q, m_r) / z / (m_tanHalf * aspect) + 1.0) * 0.5 * m_w;
    sy = (1.0 - glm::dot(q, m_u) / z / m_tanHalf) * 0.5 * m_h - m_dy;
    sx -= m_dx;
    return true;
}

} // namespace dvrx
