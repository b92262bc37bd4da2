#include "core/cell_count.h"
#include "core/ray_box.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace dvrx {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Interior planes of one axis crossed strictly inside (lo, hi), in ray order.
struct AxisRange {
    int first = 0, step = 0; ///< index of the first plane crossed, +1/−1 per crossing
    int64_t count = 0;
    double lastT = -kInf; ///< t of the last one
};

AxisRange axisRange(const Grid& grid, glm::dvec3 o, glm::dvec3 d, int a, double lo, double hi) {
    AxisRange r;
    const int n = grid.dims()[a];
    if (d[a] == 0.0 || n < 3 || !(hi > lo))
        return r;
    auto T = [&](int i) { return planeCrossingT(grid, o, d, a, i); };
    const double s = grid.spacing()[a];
    // Estimates from the coordinates, then corrected with the very expression T() so that the
    // choice agrees with every walk bit for bit.
    const double cLo = (o[a] + d[a] * lo) / s, cHi = (o[a] + d[a] * hi) / s;
    auto clampIdx = [&](double x) { return int(std::clamp(x, 1.0, double(n - 2))); };
    if (d[a] > 0.0) {
        int i0 = clampIdx(std::floor(cLo) + 1.0);
        while (i0 - 1 >= 1 && T(i0 - 1) > lo)
            --i0;
        while (i0 <= n - 2 && T(i0) <= lo)
            ++i0;
        int i1 = clampIdx(std::ceil(cHi) - 1.0);
        while (i1 + 1 <= n - 2 && T(i1 + 1) < hi)
            ++i1;
        while (i1 >= 1 && T(i1) >= hi)
            --i1;
        if (i1 >= i0) {
            r.first = i0;
            r.step = 1;
            r.count = i1 - i0 + 1;
            r.lastT = T(i1);
        }
    } else {
        // t decreases with the index: the ray meets the high planes first.
        int i0 = clampIdx(std::ceil(cLo) - 1.0);
        while (i0 + 1 <= n - 2 && T(i0 + 1) > lo)
            ++i0;
        while (i0 >= 1 && T(i0) <= lo)
            --i0;
        int i1 = clampIdx(std::floor(cHi) + 1.0);
        while (i1 - 1 >= 1 && T(i1 - 1) < hi)
            --i1;
        while (i1 <= n - 2 && T(i1) >= hi)
            ++i1;
        if (i0 >= i1) {
            r.first = i0;
            r.step = -1;
            r.count = i0 - i1 + 1;
            r.lastT = T(i1);
        }
    }
    return r;
}

/// True when g is within 1e-9 (after multiplying by the denominator) of p/q with q ≤ 64: two
/// axes whose crossing rates have such a ratio can meet their planes at the same t again and
/// again (a ray along an edge direction); otherwise coincidences are isolated accidents.
bool nearSmallRational(double g) {
    double x = g;
    double hPrev = 1, hPrev2 = 0, kPrev = 0, kPrev2 = 1;
    for (int iter = 0; iter < 16; ++iter) {
        const double a = std::floor(x);
        const double h = a * hPrev + hPrev2, k = a * kPrev + kPrev2;
        if (k > 64.0)
            return false;
        if (std::abs(g * k - h) <= 1e-9)
            return true;
        const double frac = x - a;
        if (frac <= 0.0)
            return true;
        x = 1.0 / frac;
        hPrev2 = hPrev;
        hPrev = h;
        kPrev2 = kPrev;
        kPrev = k;
    }
    return false;
}

} // namespace

double cellTieTolerance(const Grid& grid, double tExit) {
    return WalkBox(grid).tieTolerance(tExit);
}

bool WalkBox::clip(glm::dvec3 o, glm::dvec3 d, RayChord& chord) const {
    double t0 = 0, t1 = 0;
    chord = {};
    if (!clipRayToBox(o, d, m_upper, t0, t1))
        return false;
    chord = {t0, t1, tieTolerance(t1), true};
    return chord.t1 - chord.t0 > chord.eps;
}

CellCrossing countCellsByWalking(const Grid& grid, glm::dvec3 o, glm::dvec3 d, double tA, double tB,
                                 double eps) {
    CellCrossing out{1, tA};
    const double lo = tA + eps, hi = tB - eps;
    AxisRange r[3];
    double nextT[3];
    int64_t left[3];
    int idx[3];
    for (int a = 0; a < 3; ++a) {
        r[a] = axisRange(grid, o, d, a, lo, hi);
        left[a] = r[a].count;
        idx[a] = r[a].first;
        nextT[a] = left[a] > 0 ? planeCrossingT(grid, o, d, a, idx[a]) : kInf;
    }
    double last = tA;
    for (;;) {
        int a = 0;
        for (int b = 1; b < 3; ++b)
            if (nextT[b] < nextT[a])
                a = b;
        const double c = nextT[a];
        if (!(c < hi))
            break;
        // The walk's merge rule: a crossing within eps of the current boundary is that boundary.
        if (c > last + eps) {
            ++out.cells;
            out.tLastIn = c;
            last = c;
        }
        if (--left[a] > 0) {
            idx[a] += r[a].step;
            nextT[a] = planeCrossingT(grid, o, d, a, idx[a]);
        } else {
            nextT[a] = kInf;
        }
    }
    return out;
}

CellCrossing countCellsBetween(const Grid& grid, glm::dvec3 o, glm::dvec3 d, double tA, double tB,
                               double eps) {
    const double lo = tA + eps, hi = tB - eps;
    AxisRange r[3];
    for (int a = 0; a < 3; ++a)
        r[a] = axisRange(grid, o, d, a, lo, hi);
    // Two axes that both cross planes here and whose crossing rates are a small rational ratio
    // may share crossings (edges, vertices): merge those exactly, one by one.
    for (int a = 0; a < 3; ++a)
        for (int b = a + 1; b < 3; ++b) {
            if (r[a].count == 0 || r[b].count == 0)
                continue;
            const double rateA = std::abs(d[a]) / grid.spacing()[a];
            const double rateB = std::abs(d[b]) / grid.spacing()[b];
            if (nearSmallRational(rateB / rateA))
                return countCellsByWalking(grid, o, d, tA, tB, eps);
        }
    CellCrossing out{1 + r[0].count + r[1].count + r[2].count, tA};
    for (int a = 0; a < 3; ++a)
        if (r[a].count > 0)
            out.tLastIn = std::max(out.tLastIn, r[a].lastT);
    return out;
}

WindowSpan windowSpan(const Grid& grid, const CellWindow& window, glm::dvec3 originRel,
                      glm::dvec3 dir, double t0, double t1) {
    WindowSpan span{t0, t1, true};
    const glm::ivec3 cells = grid.cellDims();
    const glm::ivec3 fixed = grid.cellContaining(originRel);
    for (int a = 0; a < 3; ++a) {
        const int lo = std::max(window.lo[a], 0), hi = std::min(window.hi[a], cells[a]);
        if (lo >= hi)
            return WindowSpan{t0, t0, false};
        if (dir[a] == 0.0) {
            if (fixed[a] < lo || fixed[a] >= hi)
                return WindowSpan{t0, t0, false};
            continue;
        }
        // Entered at the plane behind the ray's motion, left at the one ahead.
        const int enter = dir[a] > 0.0 ? lo : hi, leave = dir[a] > 0.0 ? hi : lo;
        if (enter != 0 && enter != cells[a]) {
            const double t = planeCrossingT(grid, originRel, dir, a, enter);
            if (t > span.lo) {
                span.lo = t;
                span.atEntry = false;
            }
        }
        if (leave != 0 && leave != cells[a])
            span.hi = std::min(span.hi, planeCrossingT(grid, originRel, dir, a, leave));
    }
    return span;
}

} // namespace dvrx
