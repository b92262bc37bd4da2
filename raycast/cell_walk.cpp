#include "raycast/cell_walk.h"
#include "raycast/infinity.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include "core/cell_count.h"
#include "core/ray_box.h"

namespace dvrx::raycast {
namespace {}

CellWalk::CellWalk(const Grid& grid, glm::dvec3 originRel, glm::dvec3 dir, const BrickMap* bricks)
    : m_grid(grid), m_bricks(bricks), m_o(originRel), m_d(dir), m_invSpacing(1.0 / grid.spacing()) {
    const glm::dvec3 upper = glm::dvec3(grid.dims() - 1) * grid.spacing();
    double t0 = 0, t1 = 0;
    if (!clipRayToBox(m_o, m_d, upper, t0, t1))
        return;
    m_t0 = t0;
    m_t1 = t1;
    m_eps = cellTieTolerance(grid, t1);
    if (!(t1 - t0 > m_eps))
        return; // touches an edge or a corner only
    m_hit = true;
    m_done = false;
    m_skip = bricks != nullptr;
    m_tCur = t0;
    for (int a = 0; a < 3; ++a)
        m_step[a] = (m_d[a] == 0.0 || grid.dims()[a] < 3) ? 0 : (m_d[a] > 0.0 ? 1 : -1);
    restartAt(t0);
}

double CellWalk::planeT(int axis, int index) const {
    return planeCrossingT(m_grid, m_o, m_d, axis, index);
}

void CellWalk::advance(int axis) {
    const int i = m_nextPlane[axis] + m_step[axis];
    m_nextPlane[axis] = i;
    m_nextT[axis] = (i >= 1 && i <= m_grid.dims()[axis] - 2) ? planeT(axis, i) : kInf;
}

void CellWalk::restartAt(double t) {
    // First plane per axis strictly after t: an estimate from the coordinate, corrected by
    // comparing the crossing t itself so that the choice agrees with planeT() exactly.
    for (int a = 0; a < 3; ++a) {
        const int n = m_grid.dims()[a];
        if (m_step[a] == 0) {
            m_nextT[a] = kInf;
            continue;
        }
        const double coord = (m_o[a] + m_d[a] * t) * m_invSpacing[a];
        int i;
        if (m_step[a] > 0) {
            i = int(std::clamp(std::floor(coord) + 1.0, 1.0, double(n - 1)));
            while (i - 1 >= 1 && planeT(a, i - 1) > t)
                --i;
            while (i <= n - 2 && planeT(a, i) <= t)
                ++i;
        } else {
            i = int(std::clamp(std::ceil(coord) - 1.0, 0.0, double(n - 2)));
            while (i + 1 <= n - 2 && planeT(a, i + 1) > t)
                ++i;
            while (i >= 1 && planeT(a, i) <= t)
                --i;
        }
        m_nextPlane[a] = i;
        m_nextT[a] = (i >= 1 && i <= n - 2) ? planeT(a, i) : kInf;
    }
}

glm::dvec3 CellWalk::localAt(double t, glm::ivec3 cell) const {
    const glm::dvec3 p = (m_o + m_d * t) * m_invSpacing - glm::dvec3(cell);
    return glm::clamp(p, glm::dvec3(0.0), glm::dvec3(1.0));
}

inline void CellWalk::computeFaceSamples(WalkStep& step, glm::ivec3 cell, int entered,
                                         double tStart, double tEnd, bool last) {
    int leaving = 0;
    if (!last)
        for (int a = 0; a < 3; ++a)
            if (m_nextT[a] <= tEnd + m_eps)
                leaving |= 1 << a;
    bool carried = m_havePrevOut && !m_boxEntry;
    for (int a = 0; a < 3 && carried; ++a)
        carried = cell[a] == m_prevCell[a] + ((entered >> a) & 1 ? m_step[a] : 0);
    if (carried) {
        // What onFaces(localAt(tStart, cell), ...) gives: the previous exit point, on the
        // entry face of the crossed planes.
        step.localIn = m_prevOut;
        for (int a = 0; a < 3; ++a)
            if ((entered >> a) & 1)
                step.localIn[a] = m_d[a] > 0.0 ? 0.0 : 1.0;
        assert(step.localIn == onFaces(localAt(tStart, cell), cell, entered, false, false));
    } else {
        step.localIn = onFaces(localAt(tStart, cell), cell, entered, m_boxEntry, false);
    }
    step.localOut = onFaces(localAt(tEnd, cell), cell, leaving, last, true);
    m_havePrevOut = true;
    m_prevCell = cell;
    m_prevOut = step.localOut;
}

bool CellWalk::next(WalkStep& step) {
    if (m_done)
        return false;
    const double tStart = m_tCur;
    // Crossings that merge into the step's start (edge and vertex ties) are dropped; the
    // step then starts on those planes too.
    int entered = m_enteredAxes;
    m_enteredAxes = 0;
    for (int a = 0; a < 3; ++a)
        while (m_nextT[a] <= tStart + m_eps) {
            entered |= 1 << a;
            advance(a);
        }
    int axis = 0;
    for (int a = 1; a < 3; ++a)
        if (m_nextT[a] < m_nextT[axis])
            axis = a;
    double tEnd = m_nextT[axis];
    const bool last = tEnd >= m_t1 - m_eps;
    if (last)
        tEnd = m_t1;
    const glm::ivec3 cell = m_grid.cellContaining(m_o + m_d * (0.5 * (tStart + tEnd)));

    if (m_skip && m_bricks->cellEmpty(cell)) {
        // Transparent brick: ask Embree where the next non-empty brick begins.
        ++m_queries;
        const double tNext = m_bricks->nextNonEmpty(m_o, m_d, tStart, m_t1, m_eps);
        if (tNext > tEnd + m_eps) {
            double tGap = std::min(tNext, m_t1);
            if (tGap >= m_t1 - m_eps)
                tGap = m_t1;
            const CellCrossing cc = m_count
                                        ? countCellsBetween(m_grid, m_o, m_d, tStart, tGap, m_eps)
                                        : CellCrossing{0, tStart};
            step.kind = WalkStep::Kind::Gap;
            step.cell = cell;
            step.tIn = tStart;
            step.tOut = tGap;
            step.cells = cc.cells;
            step.tLastIn = cc.tLastIn;
            m_tCur = tGap;
            if (tGap == m_t1)
                m_done = true;
            else
                restartAt(tGap);
            // The gap ends on a cell boundary (a plane crossing, bit for bit): the next cell's
            // entry sample lies on the planes through tGap, like any other entry.
            m_enteredAxes = 0;
            for (int a = 0; a < 3; ++a) {
                const int prev = m_nextPlane[a] - m_step[a];
                if (m_step[a] != 0 && prev >= 1 && prev <= m_grid.dims()[a] - 2 &&
                    std::abs(planeT(a, prev) - tGap) <= m_eps)
                    m_enteredAxes |= 1 << a;
            }
            m_boxEntry = false;
            m_havePrevOut = false;
            return true;
        }
        // A non-empty brick begins inside this very cell (a tie along a brick face, or the
        // next brick is adjacent): skip just this cell.
        step.kind = WalkStep::Kind::Gap;
        step.cells = 1;
        step.tLastIn = tStart;
        m_havePrevOut = false;
    } else {
        step.kind = WalkStep::Kind::Cell;
        step.cells = 1;
        // Face samples lie exactly on their faces: the coordinate across a crossed plane is
        // set to 0 or 1 rather than computed, so a face sample is bilinear in that face's 4
        // vertices alone, as the projector's (a vertex off the face, weighted 1e-17 by
        // rounding, would otherwise make a transparent segment's α 1e-20 instead of 0).
        if (m_faceSamples)
            computeFaceSamples(step, cell, entered, tStart, tEnd, last);
    }
    step.cell = cell;
    step.tIn = tStart;
    step.tOut = tEnd;
    m_boxEntry = false;
    if (last)
        m_done = true;
    else {
        advance(axis);
        m_enteredAxes = 1 << axis;
    }
    m_tCur = tEnd;
    return true;
}

glm::dvec3 CellWalk::onFaces(glm::dvec3 local, glm::ivec3 cell, int planes, bool boxFace,
                             bool exit) const {
    for (int a = 0; a < 3; ++a) {
        if (m_step[a] == 0 && m_d[a] == 0.0)
            continue;
        const bool forward = m_d[a] > 0.0;
        // Entering a cell going +: its 0 face; leaving going +: its 1 face.
        const double face = (forward == exit) ? 1.0 : 0.0;
        if (planes & (1 << a)) {
            local[a] = face;
        } else if (boxFace) {
            // On the bounding box: the face on the box boundary, when the point is on it to
            // within rounding (the box entry/exit t is a float64 division).
            const bool onBoundary = face == 0.0 ? cell[a] == 0 : cell[a] == m_grid.dims()[a] - 2;
            if (onBoundary && std::abs(local[a] - face) <= 1e-9)
                local[a] = face;
        }
    }
    return local;
}

} // namespace dvrx::raycast
