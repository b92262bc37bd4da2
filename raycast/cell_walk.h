#pragma once
/// \file cell_walk.h
/// The ray caster's traversal (internal to raycast/): a caller-driven iterator over the cells
/// one ray crosses, with empty-space skipping.
///
/// Contract of next(WalkStep&) (the tests check every point):
///  - Steps are ordered front to back and contiguous: the first starts at tEntry(), each
///    tIn is the previous tOut, the last ends at tExit(); every step has tOut > tIn.
///  - A Cell step is one cell of the ray's path (the cell containing the step's midpoint under
///    the half-open convention of docs/conventions.md), with its entry and exit points in the
///    cell's local coordinates [0,1]³: the face samples the segment models evaluate.
///  - A Gap step covers skipped empty space: `cells` cells whose bricks are transparent under
///    the TF, counted exactly by countCellsBetween (core/cell_count.h); `tLastIn` is where the
///    last of them begins, so ncells and vdist do not depend on skipping.
///  - Without skipping (no BrickMap, or setSkipping(false)) every step is a Cell step, and the
///    sequence equals the cut of the ray at its crossings of the interior grid planes, with
///    crossings within tieTolerance() of the previous boundary merged (edges, vertices) — the
///    same list ray-exact's walk produces, bit for bit.
/// Geometry is float64 relative to the grid origin (SPEC §4 Precision). No allocation.

#include <cstdint>

#include <glm/glm.hpp>

#include "core/grid.h"
#include "raycast/brick_map.h"

namespace dvrx::raycast {

struct WalkStep {
    enum class Kind : uint8_t { Cell, Gap };
    Kind kind = Kind::Cell;
    glm::ivec3 cell{0};                     ///< Cell: the cell; Gap: the first skipped cell
    double tIn = 0, tOut = 0;               ///< world distance along the ray
    int64_t cells = 1;                      ///< 1 for a Cell step; cells skipped for a Gap
    double tLastIn = 0;                     ///< Gap: start of its last cell (tIn when cells == 1)
    glm::dvec3 localIn{0.0}, localOut{0.0}; ///< Cell: entry / exit in the cell's [0,1]³
};

class CellWalk {
public:
    /// `originRel` = ray origin − grid origin, `dir` unit length. `bricks` may be null (no
    /// skipping). Grid and bricks must outlive the walk.
    CellWalk(const Grid& grid, glm::dvec3 originRel, glm::dvec3 dir,
             const BrickMap* bricks = nullptr);

    /// False when the ray misses the box or only touches it (chord ≤ tieTolerance()).
    bool hit() const { return m_hit; }
    double tEntry() const { return m_t0; }
    double tExit() const { return m_t1; }
    double tieTolerance() const { return m_eps; }

    /// Skipping may be switched per step (a metric that needs every data value turns it off
    /// until its condition holds).
    void setSkipping(bool on) { m_skip = on && m_bricks != nullptr; }

    /// Whether a Gap step counts its cells (countCellsBetween; on by default). Off, a gap
    /// reports cells = 0 and tLastIn = tIn: for renders that need neither metrics nor counts.
    void setCounting(bool on) { m_count = on; }

    /// Whether Cell steps carry their face samples localIn/localOut (on by default; the
    /// regular-sampling models, which sample at their own planes, switch them off).
    void setFaceSamples(bool on) { m_faceSamples = on; }

    /// The next step; false when the path is exhausted.
    bool next(WalkStep& step);

    /// Embree queries made so far (statistics).
    int64_t queries() const { return m_queries; }

private:
    double planeT(int axis, int index) const;
    void advance(int axis);
    /// Put the walk at boundary t (a crossing or the exit): next planes strictly after it.
    void restartAt(double t);
    glm::dvec3 localAt(double t, glm::ivec3 cell) const;
    /// The Cell step's localIn / localOut (entered / leaving: planes crossed, bit per axis).
    inline void computeFaceSamples(WalkStep& step, glm::ivec3 cell, int entered, double tStart,
                                   double tEnd, bool last);
    /// `local` with the coordinates across the crossed `planes` (bit per axis) set exactly to
    /// the cell's entry (exit = false) or exit face, and with `boxFace` also those within
    /// rounding of the bounding box.
    glm::dvec3 onFaces(glm::dvec3 local, glm::ivec3 cell, int planes, bool boxFace,
                       bool exit) const;

    const Grid& m_grid;
    const BrickMap* m_bricks;
    glm::dvec3 m_o, m_d, m_invSpacing;
    int m_enteredAxes = 0;  ///< planes (bit per axis) the next step starts on
    bool m_boxEntry = true; ///< the next step starts where the ray enters the box
    bool m_hit = false, m_done = true, m_skip = false, m_count = true;
    bool m_faceSamples = true;
    double m_t0 = 0, m_t1 = 0, m_eps = 0, m_tCur = 0;
    glm::ivec3 m_nextPlane{0}, m_step{0};
    /// The last Cell step's cell and exit sample: the next cell's entry sample is the same
    /// point (bit for bit: the same t, the same cell index on the axes not crossed).
    bool m_havePrevOut = false;
    glm::ivec3 m_prevCell{0};
    glm::dvec3 m_prevOut{0.0};
    glm::dvec3 m_nextT{0.0};
    int64_t m_queries = 0;
};

} // namespace dvrx::raycast
