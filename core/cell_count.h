#pragma once
/// \file cell_count.h
/// The one function that counts the cells a ray crosses between two depths without visiting
/// them: used for skipped empty space by the ray caster (so `ncells` and `vdist` stay exact)
/// and by the cell projector for the same purpose.
///
/// The cells of a ray are the ones a float64 cell walk produces (docs/conventions.md): the ray
/// o + t·d (o relative to the grid origin) is cut at its crossings of the interior grid planes
/// t = (i·s_a − o_a)/d_a, i = 1 … n_a − 2; crossings closer than `eps` to the previous cell
/// boundary are merged into it (a ray through an edge or a vertex crosses two or three planes
/// at once), and so are crossings within `eps` of the end. Cells are half-open: a point on a
/// shared plane belongs to the higher cell.

#include <algorithm>
#include <cstdint>

#include <glm/glm.hpp>

#include "core/grid.h"
#include "core/volume.h"

namespace dvrx {

/// Relative tie tolerance shared by every cell walk in dvrx: two plane crossings closer than
/// kCellTieRelative·max(tExit, box diagonal) are one crossing.
inline constexpr double kCellTieRelative = 1e-12;

/// The tie tolerance of one ray whose box chord ends at tExit.
double cellTieTolerance(const Grid& grid, double tExit);

/// A ray's chord through the vertex box: [t0, t1], with its tie tolerance `eps`; set when
/// `meets` (the ray meets the closed box, perhaps only touching it).
struct RayChord {
    double t0 = 0, t1 = 0, eps = 0;
    bool meets = false;
};

/// The vertex box every walk clips a ray to (relative to the grid origin) and the scale of the
/// tie tolerance, computed once per grid (a render builds one; rays only clip).
class WalkBox {
public:
    explicit WalkBox(const Grid& grid)
        : m_upper(glm::dvec3(grid.dims() - 1) * grid.spacing()), m_diagonal(glm::length(m_upper)),
          m_invSpacing(1.0 / grid.spacing()) {}
    glm::dvec3 upper() const { return m_upper; }
    /// 1 / spacing, per axis (index coordinates of a point relative to the origin).
    glm::dvec3 invSpacing() const { return m_invSpacing; }
    /// cellTieTolerance: kCellTieRelative·max(tExit, box diagonal).
    double tieTolerance(double tExit) const {
        return kCellTieRelative * std::max(tExit, m_diagonal);
    }
    /// The hit rule of every traversal: the ray (o relative to the grid origin) meets the box
    /// in a chord longer than its tie tolerance (a ray that only touches an edge or a corner
    /// misses).
    bool clip(glm::dvec3 o, glm::dvec3 d, RayChord& chord) const;

private:
    glm::dvec3 m_upper;
    double m_diagonal;
    glm::dvec3 m_invSpacing;
};

/// The t (exact float64 expression every walk uses) at which the ray crosses plane `index` of
/// `axis`: (index·s_axis − o_axis) / d_axis. d_axis must be non-zero.
inline double planeCrossingT(const Grid& grid, glm::dvec3 originRel, glm::dvec3 dir, int axis,
                             int index) {
    return (double(index) * grid.spacing()[axis] - originRel[axis]) / dir[axis];
}

/// The part [lo, hi] of a ray's chord [t0, t1] inside a cell window (core/volume.h), for a
/// distributed render's metrics (the window's share of a ray). Window planes inside the grid
/// cross at planeCrossingT (the walks' own boundaries, bit for bit), the grid's faces at t0 and
/// t1. Empty (hi ≤ lo) when the ray misses the window. `atEntry`: the part starts at t0.
struct WindowSpan {
    double lo = 0, hi = 0;
    bool atEntry = true;
    bool empty() const { return !(hi > lo); }
};
WindowSpan windowSpan(const Grid& grid, const CellWindow& window, glm::dvec3 originRel,
                      glm::dvec3 dir, double t0, double t1);

/// Result of countCellsBetween.
struct CellCrossing {
    int64_t cells = 0;  ///< cells (segments of positive length) between tA and tB
    double tLastIn = 0; ///< where the last of them begins (tA when there is one cell)
};

/// Cells the ray crosses between the cell boundaries tA < tB (each one the box entry, a plane
/// crossing or the box exit): 1 + the number of distinct merged interior crossings in
/// (tA + eps, tB − eps). O(1) for rays whose crossing rates on two axes are not (close to) a
/// ratio of small integers; otherwise — the rays that can run through edges and vertices — the
/// count merges the crossings one by one with the walk's rule, so ties are counted exactly as
/// the walk counts them. docs/raycast.md ("Counting skipped cells") gives the argument.
CellCrossing countCellsBetween(const Grid& grid, glm::dvec3 originRel, glm::dvec3 dir, double tA,
                               double tB, double eps);

/// The same by merging the crossings one by one (the reference for tests; O(cells)).
CellCrossing countCellsByWalking(const Grid& grid, glm::dvec3 originRel, glm::dvec3 dir, double tA,
                                 double tB, double eps);

} // namespace dvrx
