#pragma once
/// \file transfer_function.h
/// The piecewise-linear transfer function of SPEC §2: control points (v, r, g, b, σ) sorted by
/// v; r, g, b ≥ 0 emitted colour (not premultiplied), σ ≥ 0 extinction per world unit.
/// Two points may share a v (a step): the later point holds from that value on. Below the first
/// and above the last point the TF is constant.

#include <algorithm>
#include <limits>
#include <string>
#include <vector>

namespace dvrx {

struct TfPoint {
    double v = 0, r = 0, g = 0, b = 0, sigma = 0;
};

/// Colour and extinction at one value.
struct TfSample {
    double r = 0, g = 0, b = 0, sigma = 0;
};

class TransferFunction {
public:
    TransferFunction() = default;
    /// σ form. Throws InputError (field "points[i]") on unsorted, negative or non-finite points
    /// or an empty list.
    static TransferFunction fromSigma(std::vector<TfPoint> points);
    /// α form: each control point's α over `unitDistance` d becomes σ = −ln(1−α)/d, and σ is then
    /// interpolated linearly (SPEC §2). α must lie in [0, 1); α = 1 is clamped to 1 − 1e-12
    /// (documented in docs/transfer_functions.md) because it has no finite σ.
    static TransferFunction fromAlpha(std::vector<TfPoint> alphaPoints, double unitDistance);
    /// A named preset spread over [lo, hi]: "grey-ramp", "hot", "cool-warm", "bone". Throws
    /// InputError for an unknown name.
    static TransferFunction preset(const std::string& name, double lo, double hi, double sigmaMax);
    static std::vector<std::string> presetNames();

    /// Evaluate at v (the later point of a step holds at the step value itself). Inline: the
    /// regular-sampling models classify every sample.
    TfSample operator()(double v) const {
        const int n = int(m_points.size());
        if (n == 0)
            return {};
        const int i = pieceIndex(v);
        if (i < 0 || i >= n - 1) {
            const TfPoint& p = i < 0 ? m_points.front() : m_points.back();
            return {p.r, p.g, p.b, p.sigma};
        }
        const TfPoint& a = m_points[size_t(i)];
        const TfPoint& b = m_points[size_t(i) + 1];
        const double f = (v - a.v) / (b.v - a.v); // b.v > v >= a.v, so b.v > a.v
        return {a.r + f * (b.r - a.r), a.g + f * (b.g - a.g), a.b + f * (b.b - a.b),
                a.sigma + f * (b.sigma - a.sigma)};
    }
    /// Index i of the linear piece that holds v: v in [points[i].v, points[i+1].v), or −1 below
    /// the first point, or size()−1 at and above the last.
    int pieceIndex(double v) const {
        // std::upper_bound's answer − 1 (the first point with v < p.v): a linear scan for the
        // usual handful of points, a binary search for long (lookup-table-like) TFs.
        if (m_points.size() > 16) {
            const auto it = std::upper_bound(m_points.begin(), m_points.end(), v,
                                             [](double x, const TfPoint& p) { return x < p.v; });
            return int(it - m_points.begin()) - 1;
        }
        int i = -1;
        for (const TfPoint& p : m_points) {
            if (v < p.v)
                break;
            ++i;
        }
        return i;
    }

    const std::vector<TfPoint>& points() const { return m_points; }
    /// Distinct control values, ascending: where the TF's derivative may jump.
    std::vector<double> controlValues() const;
    /// Largest σ over values in [lo, hi] (exact for a piecewise-linear TF).
    double maxSigma(double lo, double hi) const;
    /// Smallest σ over values in [lo, hi] (exact for a piecewise-linear TF; at a step both sides
    /// count): > 0 means no value there is transparent.
    double minSigma(double lo, double hi) const;
    /// True when σ = 0 for every value in [lo, hi]: a cell whose values stay there is empty.
    bool transparentOver(double lo, double hi) const { return maxSigma(lo, hi) <= 0.0; }
    /// A constant-time sufficient test for transparentOver: [lo, hi] lies strictly below every
    /// value with σ > 0 or strictly above all of them (the transparent ends of the TF, where
    /// most empty cells' values fall). Asked once per segment by the face models.
    bool clearOver(double lo, double hi) const { return hi < m_clearBelow || lo > m_clearAbove; }
    /// clearOver's bounds (for the vector lanes of core/lanes.h).
    double clearBelow() const { return m_clearBelow; }
    double clearAbove() const { return m_clearAbove; }

private:
    explicit TransferFunction(std::vector<TfPoint> p);
    /// maxSigma / minSigma: `pick` (std::max or std::min) over the ends and the control points
    /// inside [lo, hi].
    template <class Pick> double extremeSigma(double lo, double hi, Pick pick) const;
    std::vector<TfPoint> m_points;
    /// σ = 0 at every v < m_clearBelow and every v > m_clearAbove (see clearOver).
    double m_clearBelow = -std::numeric_limits<double>::infinity();
    double m_clearAbove = std::numeric_limits<double>::infinity();
};

} // namespace dvrx
