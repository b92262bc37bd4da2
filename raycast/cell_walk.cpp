#include "raycast/cell_walk.h"

#include <algorithm>
#include <cmath>

#include "core/cell_count.h"
#include "core/ray_box.h"

namespace dvrx::raycast {

CellWalk::CellWalk(const Grid& grid, const WalkBox& box, glm::dvec3 originRel, glm::dvec3 dir,
                   const BrickMap* bricks)
    : m_grid(grid), m_bricks(bricks), m_o(originRel), m_d(dir), m_invSpacing(box.invSpacing()) {
    for (int a = 0; a < 3; ++a) {
        m_oAxis[size_t(a)] = m_o[a];
        m_dAxis[size_t(a)] = m_d[a];
        m_spacing[size_t(a)] = grid.spacing()[a];
        m_planeHi[size_t(a)] = grid.dims()[a] - 2;
    }
    RayChord chord;
    if (!box.clip(m_o, m_d, chord))
        return; // misses, or touches an edge or a corner only
    m_t0 = chord.t0;
    m_t1 = chord.t1;
    m_eps = chord.eps;
    m_hit = true;
    m_at.done = false;
    m_skip = bricks != nullptr;
    m_at.t = m_t0;
    const glm::ivec3 fixedCell = grid.cellContaining(m_o); // the axes without crossings
    for (int a = 0; a < 3; ++a) {
        m_step[a] = (m_d[a] == 0.0 || grid.dims()[a] < 3) ? 0 : (m_d[a] > 0.0 ? 1 : -1);
        m_cellOffset[a] = m_step[a] > 0 ? -1 : 0;
        m_exitFace[a] = m_d[a] > 0.0 ? 1.0 : 0.0;
        if (m_step[a] == 0)
            m_at.nextPlane[a] = fixedCell[a];
        else if (std::abs(m_d[a]) < kIndexCellSlope)
            m_indexCells = false;
    }
    // The crossings are set up by the first next() (which may skip them: startInEmptySpace).
    m_needsStart = true;
}

void CellWalk::restartAt(double t) {
    // First plane per axis strictly after t: an estimate from the coordinate, corrected by
    // comparing the crossing t itself so that the choice agrees with planeT() exactly.
    for (int a = 0; a < 3; ++a) {
        const int n = m_grid.dims()[a];
        if (m_step[a] == 0) {
            m_at.nextT[a] = kInf;
            continue;
        }
        const double coord = (m_o[a] + m_d[a] * t) * m_invSpacing[a];
        // Each plane's crossing is computed once (ti: the crossing of plane i, +inf outside the
        // interior planes 1 … n−2).
        auto crossing = [&](int i) { return (i >= 1 && i <= n - 2) ? planeT(a, i) : kInf; };
        const int s = m_step[a];
        int i = s > 0 ? int(std::clamp(std::floor(coord) + 1.0, 1.0, double(n - 1)))
                      : int(std::clamp(std::ceil(coord) - 1.0, 0.0, double(n - 2)));
        double ti = crossing(i);
        // Back while the plane before i is still crossed after t, then on while i is not.
        for (;;) {
            const int before = i - s;
            if (before < 1 || before > n - 2)
                break;
            const double tb = planeT(a, before);
            if (!(tb > t))
                break;
            i = before;
            ti = tb;
        }
        while (i >= 1 && i <= n - 2 && ti <= t) {
            i += s;
            ti = crossing(i);
        }
        m_at.nextPlane[a] = i;
        m_at.nextT[a] = ti;
    }
}

} // namespace dvrx::raycast
