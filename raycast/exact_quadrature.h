#pragma once
/// \file exact_quadrature.h
/// Adaptive Gauss–Kronrod quadrature (G7 embedded in K15, the QUADPACK QK15 pair) for the
/// colour integral of ray-exact (internal to raycast/).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace dvrx::raycast {

namespace gk15 {
/// Kronrod abscissae on [−1, 1] (positive half, descending); odd entries are the Gauss nodes.
inline constexpr std::array<double, 8> kNodes = {
    0.991455371120812639206854697526329, 0.949107912342758524526189684047851,
    0.864864423359769072789712788640926, 0.741531185599394439863864773280788,
    0.586087235467691130294144845693013, 0.405845151377397166906606412076961,
    0.207784955007898467600689403773245, 0.0};
inline constexpr std::array<double, 8> kKronrodWeights = {
    0.022935322010529224963732008058970, 0.063092092629978553290700663189204,
    0.104790010322250183839876322541518, 0.140653259715525918745189590510238,
    0.169004726639267902826583426598550, 0.190350578064785409913256402421014,
    0.204432940075298892414161999234649, 0.209482141084727828012999174891714};
/// Weights of the 7-point Gauss rule at kNodes[1], [3], [5] and the centre.
inline constexpr std::array<double, 4> kGaussWeights = {
    0.129484966168869693270611432679082, 0.279705391489276667901467771423780,
    0.381830050505118944950369775488975, 0.417959183673469387755102040816327};
inline constexpr int kMaxDepth = 40;
inline constexpr int kMaxPanels = 4096;
} // namespace gk15

/// One K15 panel on [a, b]; writes |K15 − G7| (the error estimate) to `err`.
template <class Fn> double kronrodPanel(Fn& fn, double a, double b, double& err) {
    const double c = 0.5 * (a + b), h = 0.5 * (b - a);
    const double fc = fn(c);
    double k = gk15::kKronrodWeights[7] * fc;
    double g = gk15::kGaussWeights[3] * fc;
    for (int i = 0; i < 7; ++i) {
        const double dx = h * gk15::kNodes[size_t(i)];
        const double pair = fn(c - dx) + fn(c + dx);
        k += gk15::kKronrodWeights[size_t(i)] * pair;
        if (i & 1)
            g += gk15::kGaussWeights[size_t(i / 2)] * pair;
    }
    err = std::abs((k - g) * h);
    return k * h;
}

/// ∫_a^b fn to absolute tolerance `tol`, or a relative 1e-14 of the panel's value where that
/// is larger (float64 cannot do better). Panels are halved depth first; each keeps a share of
/// the tolerance proportional to its width, so the accepted errors sum to ≤ tol. Halving stops
/// at kMaxDepth levels and after kMaxPanels panels, so the quadrature always ends. Adds the
/// integrand evaluations to `evals`.
template <class Fn> double gaussKronrod15(Fn&& fn, double a, double b, double tol, int64_t& evals) {
    struct Panel {
        double a, b;
        int depth;
    };
    std::array<Panel, gk15::kMaxDepth + 2> stack; // depth first: at most one pending per level
    int top = 0;
    stack[top++] = {a, b, 0};
    const double width = b - a;
    double sum = 0.0;
    int panels = 0;
    while (top > 0) {
        const Panel p = stack[--top];
        double err = 0.0;
        const double v = kronrodPanel(fn, p.a, p.b, err);
        evals += 15;
        ++panels;
        const double allowed = std::max(tol * (p.b - p.a) / width, 1e-14 * std::abs(v));
        if (err <= allowed || p.depth >= gk15::kMaxDepth || panels + top >= gk15::kMaxPanels) {
            sum += v;
            continue;
        }
        const double m = 0.5 * (p.a + p.b);
        // Right half first onto the stack, so the left half is refined first (deterministic).
        stack[top++] = {m, p.b, p.depth + 1};
        stack[top++] = {p.a, m, p.depth + 1};
    }
    return sum;
}

} // namespace dvrx::raycast
