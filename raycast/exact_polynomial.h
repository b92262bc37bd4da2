#pragma once
/// \file exact_polynomial.h
/// Small float64 polynomial tools for ray-exact (internal to raycast/): the cubic that the
/// trilinear field becomes along a ray, the real roots of its derivative, and a safeguarded
/// Newton–bisection solver for a root bracketed on a monotone interval.

#include <array>
#include <cmath>

#include <glm/glm.hpp>

#include "core/grid.h"

namespace dvrx::raycast {

/// p(s) = c[0] + c[1]·s + c[2]·s² + c[3]·s³.
struct Cubic {
    std::array<double, 4> c{};

    double operator()(double s) const { return ((c[3] * s + c[2]) * s + c[1]) * s + c[0]; }
    double derivative(double s) const { return (3.0 * c[3] * s + 2.0 * c[2]) * s + c[1]; }
    /// The same cubic in r = s − s0 (Taylor shift), so that a piece starting at s0 is evaluated
    /// near r = 0 without cancellation between large terms.
    Cubic shifted(double s0) const {
        Cubic r;
        r.c[0] = (*this)(s0);
        r.c[1] = derivative(s0);
        r.c[2] = c[2] + 3.0 * c[3] * s0;
        r.c[3] = c[3];
        return r;
    }
};

/// The trilinear interpolant of cell corners `k` (order c[ix + 2·iy + 4·iz]) along the local
/// line (u, v, w) = local0 + s·localDir, expanded exactly into a cubic in s.
///
/// f = k000 + ax·u + ay·v + az·w + axy·uv + axz·uw + ayz·vw + axyz·uvw with the usual finite
/// differences; each product of linear factors is multiplied out coefficient by coefficient.
inline Cubic trilinearAlongLine(const CellCorners<double>& k, glm::dvec3 local0,
                                glm::dvec3 localDir) {
    const double ax = k[1] - k[0], ay = k[2] - k[0], az = k[4] - k[0];
    const double axy = k[3] - k[2] - k[1] + k[0];
    const double axz = k[5] - k[4] - k[1] + k[0];
    const double ayz = k[6] - k[4] - k[2] + k[0];
    const double axyz = k[7] - k[6] - k[5] - k[3] + k[4] + k[2] + k[1] - k[0];
    const double u0 = local0.x, du = localDir.x;
    const double v0 = local0.y, dv = localDir.y;
    const double w0 = local0.z, dw = localDir.z;
    // Products of two linear factors: (a0 + a1 s)(b0 + b1 s) = a0b0 + (a0b1 + a1b0)s + a1b1 s².
    const double uv0 = u0 * v0, uv1 = u0 * dv + du * v0, uv2 = du * dv;
    const double uw0 = u0 * w0, uw1 = u0 * dw + du * w0, uw2 = du * dw;
    const double vw0 = v0 * w0, vw1 = v0 * dw + dv * w0, vw2 = dv * dw;
    // uvw = uv · w.
    const double uvw0 = uv0 * w0, uvw1 = uv0 * dw + uv1 * w0, uvw2 = uv1 * dw + uv2 * w0,
                 uvw3 = uv2 * dw;
    Cubic f;
    f.c[0] = k[0] + ax * u0 + ay * v0 + az * w0 + axy * uv0 + axz * uw0 + ayz * vw0 + axyz * uvw0;
    f.c[1] = ax * du + ay * dv + az * dw + axy * uv1 + axz * uw1 + ayz * vw1 + axyz * uvw1;
    f.c[2] = axy * uv2 + axz * uw2 + ayz * vw2 + axyz * uvw2;
    f.c[3] = axyz * uvw3;
    return f;
}

/// Roots of p'(s) strictly inside (lo, hi), ascending, written to out; returns how many (0–2).
/// Uses the cancellation-free form of the quadratic formula.
inline int derivativeRootsInside(const Cubic& p, double lo, double hi, double out[2]) {
    const double a = 3.0 * p.c[3], b = 2.0 * p.c[2], c = p.c[1];
    double r[2];
    int n = 0;
    if (a == 0.0) {
        if (b != 0.0)
            r[n++] = -c / b;
    } else {
        const double disc = b * b - 4.0 * a * c;
        if (disc >= 0.0) {
            const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
            if (q != 0.0) {
                r[n++] = q / a;
                r[n++] = c / q;
            } else {
                r[n++] = 0.0; // b = 0 and c = 0: a double root at 0
            }
        }
    }
    int m = 0;
    for (int i = 0; i < n; ++i)
        if (std::isfinite(r[i]) && r[i] > lo && r[i] < hi)
            out[m++] = r[i];
    if (m == 2) {
        if (out[0] > out[1])
            std::swap(out[0], out[1]);
        if (out[0] == out[1])
            m = 1;
    }
    return m;
}

/// The root of g on [lo, hi] where g(lo) and g(hi) have opposite signs (strictly) and g is
/// monotone: Newton steps while they stay inside the shrinking bracket and at least halve the
/// previous step, bisection otherwise (the safeguarded Newton of "rtsafe"). Ends when a step is
/// below a few ulps of x, or after 200 iterations, so it cannot hang. `g(s, &dg)` returns g and
/// writes g'.
template <class Fn> double solveBracketed(Fn&& g, double lo, double hi, double gLo) {
    const bool rising = gLo < 0.0; // g(lo) < 0 < g(hi)
    double x = 0.5 * (lo + hi);
    double step = hi - lo, prevStep = step;
    double dg = 0.0;
    double gx = g(x, &dg);
    for (int it = 0; it < 200; ++it) {
        if (gx == 0.0)
            return x;
        if ((gx < 0.0) == rising)
            lo = x;
        else
            hi = x;
        const double newton = dg != 0.0 ? x - gx / dg : lo - 1.0;
        const bool useNewton =
            newton > lo && newton < hi && std::abs(2.0 * gx) <= std::abs(prevStep * dg);
        prevStep = step;
        const double next = useNewton ? newton : 0.5 * (lo + hi);
        step = next - x;
        const double tol = 4.0 * 2.220446049250313e-16 * std::abs(x) + 1e-300;
        if (std::abs(step) <= tol || !(hi > lo))
            return next;
        x = next;
        gx = g(x, &dg);
    }
    return x;
}

} // namespace dvrx::raycast
