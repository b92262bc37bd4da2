#include "core/transfer_function.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace dvrx {
namespace {

std::string fmt(double v) {
    std::ostringstream os;
    os.precision(17);
    os << v;
    return os.str();
}

void validate(const std::vector<TfPoint>& p, const char* key) {
    if (p.empty())
        throw InputError("", key, "[]", "a transfer function needs at least one control point");
    for (size_t i = 0; i < p.size(); ++i) {
        const std::string field = std::string(key) + "[" + std::to_string(i) + "]";
        const double vals[] = {p[i].v, p[i].r, p[i].g, p[i].b, p[i].sigma};
        for (double x : vals)
            if (!std::isfinite(x))
                throw InputError("", field, fmt(x), "control point values must be finite");
        // Samples are float32; a wider v would let the width of a piece overflow a double, so
        // that interpolation gives NaN (found by fuzzing: points at ±1e308).
        if (std::fabs(p[i].v) > double(std::numeric_limits<float>::max()))
            throw InputError("", field, fmt(p[i].v),
                             "control point value outside the float32 range of the samples "
                             "(|v| <= 3.4e38)");
        if (p[i].r < 0 || p[i].g < 0 || p[i].b < 0)
            throw InputError("", field, fmt(std::min({p[i].r, p[i].g, p[i].b})),
                             "colour must be >= 0");
        if (p[i].sigma < 0)
            throw InputError("", field, fmt(p[i].sigma), "extinction/opacity must be >= 0");
        if (i > 0 && p[i].v < p[i - 1].v)
            throw InputError("", field, fmt(p[i].v),
                             "control points must be sorted by value (previous is " +
                                 fmt(p[i - 1].v) + ")");
        if (i > 1 && p[i].v == p[i - 1].v && p[i - 1].v == p[i - 2].v)
            throw InputError("", field, fmt(p[i].v),
                             "at most two control points may share a value (a step)");
    }
}

} // namespace

TransferFunction::TransferFunction(std::vector<TfPoint> p) : m_points(std::move(p)) {
    // The transparent ends: below the first point with σ > 0 the TF rises from 0 only after
    // the point before it (or is 0 up to it, at a step); above the last one likewise.
    const size_t n = m_points.size();
    size_t first = 0;
    while (first < n && m_points[first].sigma <= 0.0)
        ++first;
    if (first == n) {
        m_clearBelow = std::numeric_limits<double>::infinity(); // transparent everywhere
        m_clearAbove = -std::numeric_limits<double>::infinity();
        return;
    }
    size_t last = n - 1;
    while (m_points[last].sigma <= 0.0)
        --last;
    m_clearBelow = first > 0 ? m_points[first - 1].v : -std::numeric_limits<double>::infinity();
    m_clearAbove = last + 1 < n ? m_points[last + 1].v : std::numeric_limits<double>::infinity();
}

TransferFunction TransferFunction::fromSigma(std::vector<TfPoint> points) {
    validate(points, "points");
    return TransferFunction(std::move(points));
}

TransferFunction TransferFunction::fromAlpha(std::vector<TfPoint> alphaPoints,
                                             double unitDistance) {
    if (!(unitDistance > 0) || !std::isfinite(unitDistance))
        throw InputError("", "unit_distance", fmt(unitDistance), "must be a finite number > 0");
    validate(alphaPoints, "alpha_points");
    for (size_t i = 0; i < alphaPoints.size(); ++i) {
        double a = alphaPoints[i].sigma;
        if (a > 1)
            throw InputError("", "alpha_points[" + std::to_string(i) + "]", fmt(a),
                             "opacity must lie in [0, 1]");
        a = std::min(a, 1.0 - 1e-12);
        alphaPoints[i].sigma = -std::log1p(-a) / unitDistance;
    }
    return TransferFunction(std::move(alphaPoints));
}

std::vector<std::string> TransferFunction::presetNames() {
    return {"grey-ramp", "hot", "cool-warm", "bone"};
}

TransferFunction TransferFunction::preset(const std::string& name, double lo, double hi,
                                          double sigmaMax) {
    const double d = hi - lo;
    auto at = [&](double f) { return lo + f * d; };
    std::vector<TfPoint> p;
    if (name == "grey-ramp") {
        p = {{at(0.0), 0, 0, 0, 0}, {at(1.0), 1, 1, 1, sigmaMax}};
    } else if (name == "hot") {
        p = {{at(0.0), 0, 0, 0, 0},
             {at(0.3), 0.8, 0.1, 0.0, 0.1 * sigmaMax},
             {at(0.6), 1.0, 0.6, 0.0, 0.5 * sigmaMax},
             {at(1.0), 1.0, 1.0, 0.9, sigmaMax}};
    } else if (name == "cool-warm") {
        p = {{at(0.0), 0.23, 0.30, 0.75, 0},
             {at(0.5), 0.87, 0.87, 0.87, 0.3 * sigmaMax},
             {at(1.0), 0.71, 0.02, 0.15, sigmaMax}};
    } else if (name == "bone") {
        p = {{at(0.0), 0, 0, 0, 0},
             {at(0.35), 0.55, 0.35, 0.25, 0},
             {at(0.5), 0.9, 0.75, 0.6, 0.4 * sigmaMax},
             {at(1.0), 1.0, 1.0, 0.95, sigmaMax}};
    } else {
        throw InputError("", "preset", name,
                         "unknown transfer function preset (grey-ramp, hot, cool-warm, bone)");
    }
    return fromSigma(std::move(p));
}

std::vector<double> TransferFunction::controlValues() const {
    std::vector<double> v;
    for (const auto& p : m_points)
        if (v.empty() || v.back() != p.v)
            v.push_back(p.v);
    return v;
}

template <class Pick> double TransferFunction::extremeSigma(double lo, double hi, Pick pick) const {
    if (m_points.empty())
        return 0.0;
    // A piecewise-linear function attains its extremes on [lo, hi] at an end or a control point;
    // at a step both sides count (the one below is approached, so it is a supremum / infimum).
    double m = pick((*this)(lo).sigma, (*this)(hi).sigma);
    for (size_t i = 0; i < m_points.size(); ++i)
        if (m_points[i].v >= lo && m_points[i].v <= hi)
            m = pick(m, m_points[i].sigma);
    return m;
}

double TransferFunction::maxSigma(double lo, double hi) const {
    return extremeSigma(lo, hi, [](double a, double b) { return std::max(a, b); });
}

double TransferFunction::minSigma(double lo, double hi) const {
    return extremeSigma(lo, hi, [](double a, double b) { return std::min(a, b); });
}

} // namespace dvrx
