#include "raycast/exact_walk.h"
#include "raycast/infinity.h"

#include "core/ray_box.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace dvrx::raycast {
namespace {}

ExactCellWalk::ExactCellWalk(const Grid& grid, glm::dvec3 originRel, glm::dvec3 dir)
    : m_grid(grid), m_o(originRel), m_d(dir) {
    // One tolerance per ray, relative to the scene's scale: below it two crossings are one.
    RayChord chord;
    const bool hit = WalkBox(grid).clip(m_o, m_d, chord);
    m_t0 = chord.t0;
    m_t1 = chord.t1;
    m_eps = chord.eps;
    if (!hit)
        return; // misses, or touches an edge or a corner only
    m_hit = true;
    m_done = false;
    m_tCur = m_t0;

    // First plane per axis strictly after t0: start from the cell index at t0 and correct by
    // comparing the crossing t itself, so the choice agrees with planeT() exactly.
    for (int a = 0; a < 3; ++a) {
        const int n = grid.dims()[a];
        if (m_d[a] == 0.0 || n < 3) {
            m_step[a] = 0;
            m_nextT[a] = kInf;
            continue;
        }
        const double s = grid.spacing()[a];
        const double coord = (m_o[a] + m_d[a] * m_t0) / s;
        int i;
        if (m_d[a] > 0.0) {
            m_step[a] = 1;
            i = int(std::clamp(std::floor(coord) + 1.0, 1.0, double(n - 1)));
            while (i - 1 >= 1 && planeT(a, i - 1) > m_t0)
                --i;
            while (i <= n - 2 && planeT(a, i) <= m_t0)
                ++i;
        } else {
            m_step[a] = -1;
            i = int(std::clamp(std::ceil(coord) - 1.0, 0.0, double(n - 2)));
            while (i + 1 <= n - 2 && planeT(a, i + 1) > m_t0)
                ++i;
            while (i >= 1 && planeT(a, i) <= m_t0)
                --i;
        }
        m_nextPlane[a] = i;
        m_nextT[a] = (i >= 1 && i <= n - 2) ? planeT(a, i) : kInf;
    }
}

double ExactCellWalk::planeT(int axis, int index) const {
    return (double(index) * m_grid.spacing()[axis] - m_o[axis]) / m_d[axis];
}

void ExactCellWalk::advance(int axis) {
    const int i = m_nextPlane[axis] + m_step[axis];
    m_nextPlane[axis] = i;
    m_nextT[axis] = (i >= 1 && i <= m_grid.dims()[axis] - 2) ? planeT(axis, i) : kInf;
}

bool ExactCellWalk::next(ExactCellStep& step) {
    if (m_done)
        return false;
    const double tStart = m_tCur;
    // Drop crossings that merge into the interval's start (the edge/vertex ties).
    for (int a = 0; a < 3; ++a)
        while (m_nextT[a] <= tStart + m_eps)
            advance(a);
    int axis = 0;
    for (int a = 1; a < 3; ++a)
        if (m_nextT[a] < m_nextT[axis])
            axis = a;
    double tEnd = m_nextT[axis];
    if (tEnd >= m_t1 - m_eps) {
        tEnd = m_t1;
        m_done = true;
    } else {
        advance(axis);
    }
    step.tIn = tStart;
    step.tOut = tEnd;
    step.cell = m_grid.cellContaining(m_o + m_d * (0.5 * (tStart + tEnd)));
    m_tCur = tEnd;
    return true;
}

} // namespace dvrx::raycast
