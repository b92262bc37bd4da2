#pragma once
/// \file exact_walk.h
/// The float64 cell walk of ray-exact (internal to raycast/).
///
/// Contract of ExactCellWalk::next(): it returns the ray's path through the vertex bounding box
/// as cell intervals (cell, tIn, tOut) that are ordered front to back, contiguous (each tIn is
/// the previous tOut), of positive length, start at tEntry() and end at tExit(). Interval ends
/// are the ray's crossings of the grid planes x = i·sx, y = j·sy, z = k·sz; crossings closer
/// than tieTolerance() to the previous end are merged, so a ray through an edge or a vertex
/// gives no spurious near-zero segments. The cell of an interval is the cell that contains its
/// midpoint under the half-open convention of Grid::cellContaining (on a shared plane the
/// higher cell, on the upper box face the last cell); docs/ray_exact.md explains the choice.
///
/// All geometry is relative to the grid origin (SPEC §4 Precision). No allocation.

#include <glm/glm.hpp>

#include "core/ray_box.h"

#include "core/grid.h"

namespace dvrx::raycast {

// The clip, the hit rule and the tie tolerance (kCellTieRelative·max(tExit, box diagonal)) are
// core's WalkBox (core/cell_count.h), one implementation for every traversal.

/// One interval of the walk.
struct ExactCellStep {
    glm::ivec3 cell{0};
    double tIn = 0, tOut = 0;
};

class ExactCellWalk {
public:
    /// `originRel` = ray origin − grid origin; `dir` unit length. The walk holds a reference to
    /// the grid, which must outlive it.
    ExactCellWalk(const Grid& grid, glm::dvec3 originRel, glm::dvec3 dir);

    /// False when the ray misses the box or only touches it (chord ≤ tieTolerance()).
    bool hit() const { return m_hit; }
    double tEntry() const { return m_t0; }
    double tExit() const { return m_t1; }
    double tieTolerance() const { return m_eps; }

    /// The next interval; false when the path is exhausted (or the ray missed).
    bool next(ExactCellStep& step);

private:
    /// t of axis a's next plane crossing, +inf when none is left inside (t0, t1).
    double planeT(int axis, int index) const;
    void advance(int axis);

    const Grid& m_grid;
    glm::dvec3 m_o, m_d;
    bool m_hit = false, m_done = true;
    double m_t0 = 0, m_t1 = 0, m_eps = 0, m_tCur = 0;
    glm::ivec3 m_nextPlane{0}; ///< index of the next plane crossed per axis
    glm::ivec3 m_step{0};      ///< +1 / −1 / 0 (axis never crossed)
    glm::dvec3 m_nextT{0.0};   ///< its t, +inf when exhausted
};

} // namespace dvrx::raycast
