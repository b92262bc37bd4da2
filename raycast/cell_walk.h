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

#include <array>
#include <cstdint>

#include <glm/glm.hpp>

#include "core/grid.h"
#include "raycast/brick_map.h"
#include "raycast/infinity.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <utility>

#include "core/cell_count.h"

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

/// One cell of CellWalk::forEachCell: what a Cell step of next() holds, with the entry sample
/// only where the path starts or restarts (`fresh`: the first cell, after a gap or a skipTo);
/// elsewhere the cell's entry is the previous cell's exit.
struct CellVisit {
    glm::ivec3 cell{0};
    double tIn = 0, tOut = 0;
    bool fresh = true;
    glm::dvec3 localIn{0.0};  ///< where `fresh`
    glm::dvec3 localOut{0.0}; ///< always
};

/// What forEachCell's callback asks for after a cell: the next one, the end of the walk, or
/// the walk continued at boundary t (as skipTo).
struct CellAction {
    enum class Kind : uint8_t { Next, Stop, SkipTo };
    Kind kind = Kind::Next;
    double t = 0;
    static CellAction next() { return {}; }
    static CellAction stop() { return {Kind::Stop, 0.0}; }
    static CellAction skipTo(double t) { return {Kind::SkipTo, t}; }
};

class CellWalk {
public:
    /// `originRel` = ray origin − grid origin, `dir` unit length; `box` is the grid's (built
    /// once per render). `bricks` may be null (no skipping). Grid and bricks must outlive the
    /// walk.
    CellWalk(const Grid& grid, const WalkBox& box, glm::dvec3 originRel, glm::dvec3 dir,
             const BrickMap* bricks = nullptr);

    /// False when the ray misses the box or only touches it (chord ≤ tieTolerance()).
    bool hit() const { return m_hit; }
    double tEntry() const { return m_t0; }
    double tExit() const { return m_t1; }
    double tieTolerance() const { return m_eps; }
    /// The ray: origin relative to the grid origin, unit direction.
    glm::dvec3 origin() const { return m_o; }
    glm::dvec3 direction() const { return m_d; }

    /// Skipping may be switched per step (a metric that needs every data value turns it off
    /// until its condition holds).
    void setSkipping(bool on) { m_skip = on && m_bricks != nullptr; }

    /// Whether a Gap step counts its cells (countCellsBetween; on by default). Off, a gap
    /// reports cells = 0 and tLastIn = tIn: for renders that need neither metrics nor counts.
    void setCounting(bool on) { m_count = on; }

    /// Whether Cell steps carry their face samples localIn/localOut (on by default; the
    /// regular-sampling models, which sample at their own planes, switch them off).
    void setFaceSamples(bool on) { m_faceSamples = on; }

    /// Whether a Cell step whose entry is the previous step's exit (the same point, on the
    /// crossed planes' faces) also gets its localIn (on by default). Off, localIn is set only
    /// where the walk starts or restarts (first cell, after a gap or skipTo, or where the cells
    /// are not adjacent), for a caller that carries the entry value from the previous exit.
    void setEntrySamples(bool on) { m_entrySamples = on; }

    /// The next step; false when the path is exhausted.
    bool next(WalkStep& step);

    /// The rest of the path's Cell steps, each passed to `visit(const CellVisit&)`, which
    /// returns a CellAction. The cells, their t and their face samples are next()'s bit for
    /// bit (the same helpers, in the same order); gaps are taken as next() takes them but not
    /// reported (the next cell is `fresh`). For a caller that needs only the cells, such as
    /// ray-face-data's image render: the walk's state stays in locals across cells, where
    /// next() stores and reloads it at every step (raycast/ray_caster.cpp, docs/raycast.md).
    /// setFaceSamples and setEntrySamples do not apply. After a Stop the walk is over.
    template <class F> void forEachCell(F&& visit);

    /// forEachCell one cell at a time, for a caller that holds several walks (the ray packets
    /// of ray-face-data, raycast/face_packets.h): begin() gives the position before the first
    /// cell, each stepIn() the next cell into `v` (false: the walk is over), skipIn() is the
    /// SkipTo action. The same cells bit for bit.
    struct Position;
    struct Cursor;
    inline Cursor begin();
    inline bool stepIn(Cursor& c, CellVisit& v);
    inline void skipIn(Cursor& c, double t);

    /// The per-ray constants of a step (for the packets' vector lanes; the walk's own
    /// members): per axis the origin, direction, step, cell offset, last interior plane and
    /// exit face; the exit t, the tie tolerance, and whether cells are read off the planes.
    struct Frame {
        double o[3], d[3], invSpacing[3], exitFace[3];
        int step[3], cellOffset[3], planeHi[3];
        double t1, eps;
        bool indexCells;
    };
    Frame frame() const {
        Frame f{};
        for (int a = 0; a < 3; ++a) {
            f.o[a] = m_oAxis[size_t(a)];
            f.d[a] = m_dAxis[size_t(a)];
            f.invSpacing[a] = m_invSpacing[a];
            f.exitFace[a] = m_exitFace[size_t(a)];
            f.step[a] = m_step[size_t(a)];
            f.cellOffset[a] = m_cellOffset[size_t(a)];
            f.planeHi[a] = m_planeHi[size_t(a)];
        }
        f.t1 = m_t1;
        f.eps = m_eps;
        f.indexCells = m_indexCells;
        return f;
    }
    /// stepCell's bound: a step longer than this many tie tolerances reads its cell off the
    /// planes where indexCells.
    static constexpr double indexCellSpan() { return kIndexCellSpan; }

    /// Embree queries made so far (statistics).
    int64_t queries() const { return m_queries; }

    /// Continue the path at boundary t, after the step just returned: a plane crossing computed
    /// with planeCrossingT (the walk's own boundaries bit for bit), or tExit(). The next step
    /// starts there as after a gap — for a caller that has integrated the path up to t itself
    /// (the ray caster's uniform bricks, docs/raycast.md). t is snapped to the exit within the
    /// tie tolerance.
    inline void skipTo(double t);

private:
    // Per axis as plain arrays: glm's operator[] with an index known only at run time is a
    // switch, and the walk indexes by axis at every step.
    using Axes = std::array<double, 3>;
    using Planes = std::array<int, 3>;

    double planeT(int axis, int index) const;
    void advance(int axis);
    /// advance() on crossings held by the caller (next()'s members or forEachCell's locals).
    inline void advanceIn(Axes& nextT, Planes& nextPlane, int axis) const;
    /// Drop the crossings within the tie tolerance of tStart (edges, vertices): the step
    /// starts on those planes too. Returns them (bit per axis).
    inline int mergeTies(double tStart, Axes& nextT, Planes& nextPlane) const;
    /// The axis whose crossing comes first (the lowest axis on a tie).
    static int nearestAxis(const Axes& nextT);
    /// The cell holding the step [tStart, tEnd]'s midpoint (see m_indexCells).
    inline glm::ivec3 stepCell(double tStart, double tEnd, const Planes& nextPlane) const;
    /// The planes (bit per axis) a step ending at tEnd leaves through, ties included.
    inline int leavingPlanes(const Axes& nextT, double tEnd) const;
    /// A Cell step's exit sample: on the exit face of the `leaving` planes, and on the box
    /// face where the step is the path's last.
    inline glm::dvec3 exitSample(glm::ivec3 cell, double tEnd, int leaving, bool last) const;
    /// Emit the Gap step [tStart, tNext] (snapped to the exit) and restart after it.
    inline void gapTo(WalkStep& step, glm::ivec3 firstCell, double tStart, double tNext);
    /// First call of next(): sets up the plane crossings, unless the ray starts in empty space
    /// and the first step is a gap (then the crossings are set up where the gap ends). True
    /// when it emitted that gap.
    inline bool startInEmptySpace(WalkStep& step);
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
    Axes m_oAxis{}, m_dAxis{}, m_spacing{};
    Planes m_planeHi{}; ///< the last interior plane per axis (dims − 2)

public:
    /// Where the walk is: what next() reads and advances, and forEachCell holds in locals.
    struct Position {
        Axes nextT{};         ///< the next interior plane's crossing per axis (+inf: none)
        Planes nextPlane{};   ///< that plane's index (the fixed cell on an axis not crossed)
        double t = 0;         ///< where the next step starts
        int enteredAxes = 0;  ///< planes (bit per axis) the next step starts on
        bool boxEntry = true; ///< the next step starts where the ray enters the box
        bool done = true;     ///< the path is exhausted
    };
    /// forEachCell's state between cells: the position, whether the next cell is `fresh`,
    /// and the axis whose crossing alone may tie with the next step's start (after a step
    /// that left through its own axis alone, the other axes' crossings were compared with
    /// this very bound — leavingPlanes: tEnd + ε, and tStart is that tEnd — and do not merge;
    /// −1 where any may).
    struct Cursor {
        Position at;
        bool fresh = true;
        int tieAxis = -1;
    };

private:
    Position m_at;
    bool m_hit = false, m_skip = false, m_count = true;
    bool m_faceSamples = true;
    bool m_entrySamples = true;
    Axes m_exitFace{};         ///< per axis the local coordinate of the exit face: 1 going +
    bool m_needsStart = false; ///< the crossings are not set up yet (see startInEmptySpace)
    double m_t0 = 0, m_t1 = 0, m_eps = 0;
    Planes m_step{};
    /// Cell of a step = m_at.nextPlane + m_cellOffset (−1 going +, 0 going −; on an axis without
    /// crossings m_at.nextPlane holds the fixed cell and the offset is 0). Used when every axis
    /// is crossed steeply (|d| ≥ kIndexCellSlope) or not at all, and the step is longer than
    /// kIndexCellSpan tie tolerances: then the midpoint lies ≥ 30 tolerances (in t) from every
    /// plane it is not on, i.e. ≥ 3e-11 of the box diagonal in space, some thousand times the
    /// rounding of its coordinates, so its computed cell is this one. Otherwise (rays almost
    /// parallel to a plane, near-vertex slivers) the midpoint is computed, as ray-exact does.
    Planes m_cellOffset{};
    bool m_indexCells = true;
    static constexpr double kIndexCellSlope = 1e-2, kIndexCellSpan = 64.0;
    /// The last Cell step's cell and exit sample: the next cell's entry sample is the same
    /// point (bit for bit: the same t, the same cell index on the axes not crossed).
    bool m_havePrevOut = false;
    glm::ivec3 m_prevCell{0};
    glm::dvec3 m_prevOut{0.0};
    int64_t m_queries = 0;
};

// Inline: the ray caster's inner loop calls next() once per cell.

[[gnu::always_inline]] inline double CellWalk::planeT(int axis, int index) const {
    // planeCrossingT's expression on the same values.
    return (double(index) * m_spacing[axis] - m_oAxis[axis]) / m_dAxis[axis];
}

[[gnu::always_inline]] inline void CellWalk::advanceIn(Axes& nextT, Planes& nextPlane,
                                                       int axis) const {
    const int i = nextPlane[axis] + m_step[axis];
    nextPlane[axis] = i;
    nextT[axis] = (i >= 1 && i <= m_planeHi[axis]) ? planeT(axis, i) : kInf;
}

inline void CellWalk::advance(int axis) {
    advanceIn(m_at.nextT, m_at.nextPlane, axis);
}

[[gnu::always_inline]] inline int CellWalk::mergeTies(double tStart, Axes& nextT,
                                                      Planes& nextPlane) const {
    int merged = 0;
    for (int a = 0; a < 3; ++a)
        while (nextT[a] <= tStart + m_eps) {
            merged |= 1 << a;
            advanceIn(nextT, nextPlane, a);
        }
    return merged;
}

[[gnu::always_inline]] inline int CellWalk::nearestAxis(const Axes& nextT) {
    int axis = 0;
    for (int a = 1; a < 3; ++a)
        if (nextT[a] < nextT[axis])
            axis = a;
    return axis;
}

[[gnu::always_inline]] inline glm::ivec3 CellWalk::stepCell(double tStart, double tEnd,
                                                            const Planes& nextPlane) const {
    // Read off the next planes (going +, the cell below the next plane; going −, the one above
    // it) where that is provably the midpoint's cell, else computed from the midpoint.
    const glm::ivec3 cell =
        m_indexCells && tEnd - tStart > kIndexCellSpan * m_eps
            ? glm::ivec3(nextPlane[0] + m_cellOffset[0], nextPlane[1] + m_cellOffset[1],
                         nextPlane[2] + m_cellOffset[2])
            : m_grid.cellContaining(m_o + m_d * (0.5 * (tStart + tEnd)));
    assert(cell == m_grid.cellContaining(m_o + m_d * (0.5 * (tStart + tEnd))));
    return cell;
}

[[gnu::always_inline]] inline int CellWalk::leavingPlanes(const Axes& nextT, double tEnd) const {
    const double limit = tEnd + m_eps;
    return (nextT[0] <= limit ? 1 : 0) | (nextT[1] <= limit ? 2 : 0) | (nextT[2] <= limit ? 4 : 0);
}

[[gnu::always_inline]] inline glm::dvec3 CellWalk::exitSample(glm::ivec3 cell, double tEnd,
                                                              int leaving, bool last) const {
    if (last)
        return onFaces(localAt(tEnd, cell), cell, leaving, true, true);
    // onFaces without the box test: the crossed planes' coordinates set to the exit face (a
    // leaving bit is set only on an axis with crossings).
    glm::dvec3 out = localAt(tEnd, cell);
    out.x = leaving & 1 ? m_exitFace[0] : out.x;
    out.y = leaving & 2 ? m_exitFace[1] : out.y;
    out.z = leaving & 4 ? m_exitFace[2] : out.z;
    assert(out == onFaces(localAt(tEnd, cell), cell, leaving, false, true));
    return out;
}

[[gnu::always_inline]] inline glm::dvec3 CellWalk::localAt(double t, glm::ivec3 cell) const {
    const glm::dvec3 p = (m_o + m_d * t) * m_invSpacing - glm::dvec3(cell);
    return glm::clamp(p, glm::dvec3(0.0), glm::dvec3(1.0));
}

[[gnu::always_inline]] inline void CellWalk::computeFaceSamples(WalkStep& step, glm::ivec3 cell,
                                                                int entered, double tStart,
                                                                double tEnd, bool last) {
    const int leaving = last ? 0 : leavingPlanes(m_at.nextT, tEnd);
    const bool carried = m_havePrevOut && !m_at.boxEntry &&
                         cell.x == m_prevCell.x + ((entered & 1) ? m_step[0] : 0) &&
                         cell.y == m_prevCell.y + ((entered & 2) ? m_step[1] : 0) &&
                         cell.z == m_prevCell.z + ((entered & 4) ? m_step[2] : 0);
    if (carried) {
        // What onFaces(localAt(tStart, cell), ...) gives: the previous exit point, on the
        // entry face of the crossed planes. Not needed by a caller that carries the entry
        // value itself (setEntrySamples(false)).
        if (m_entrySamples) {
            step.localIn = m_prevOut;
            for (int a = 0; a < 3; ++a)
                if ((entered >> a) & 1)
                    step.localIn[a] = 1.0 - m_exitFace[a];
            assert(step.localIn == onFaces(localAt(tStart, cell), cell, entered, false, false));
        }
    } else {
        step.localIn = onFaces(localAt(tStart, cell), cell, entered, m_at.boxEntry, false);
    }
    step.localOut = exitSample(cell, tEnd, leaving, last);
    m_havePrevOut = true;
    m_prevCell = cell;
    m_prevOut = step.localOut;
}

inline bool CellWalk::next(WalkStep& step) {
    if (m_at.done)
        return false;
    if (m_needsStart && startInEmptySpace(step))
        return true;
    const double tStart = m_at.t;
    // Crossings that merge into the step's start (edge and vertex ties) are dropped; the
    // step then starts on those planes too.
    const int entered = m_at.enteredAxes | mergeTies(tStart, m_at.nextT, m_at.nextPlane);
    m_at.enteredAxes = 0;
    const int axis = nearestAxis(m_at.nextT);
    double tEnd = m_at.nextT[axis];
    const bool last = tEnd >= m_t1 - m_eps;
    if (last)
        tEnd = m_t1;
    const glm::ivec3 cell = stepCell(tStart, tEnd, m_at.nextPlane);

    if (m_skip && m_bricks->cellEmpty(cell)) {
        // Transparent brick: ask Embree where the next non-empty brick begins.
        ++m_queries;
        const double tNext = m_bricks->nextNonEmpty(m_o, m_d, tStart, m_t1, m_eps);
        if (tNext > tEnd + m_eps) {
            gapTo(step, cell, tStart, tNext);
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
    m_at.boxEntry = false;
    if (last)
        m_at.done = true;
    else {
        advance(axis);
        m_at.enteredAxes = 1 << axis;
    }
    m_at.t = tEnd;
    return true;
}

inline CellWalk::Cursor CellWalk::begin() {
    Cursor c;
    if (!m_at.done && m_needsStart) {
        WalkStep gap; // a gap from the entry is taken, not reported
        startInEmptySpace(gap);
    }
    c.at = m_at;
    return c;
}

[[gnu::always_inline]] inline bool CellWalk::stepIn(Cursor& c, CellVisit& v) {
    Position& at = c.at;
    while (!at.done) {
        // next()'s steps, in its order.
        const double tStart = at.t;
        int entered = at.enteredAxes;
        if (c.tieAxis < 0 || at.nextT[size_t(c.tieAxis)] <= tStart + m_eps)
            entered |= mergeTies(tStart, at.nextT, at.nextPlane);
        const int axis = nearestAxis(at.nextT);
        double tEnd = at.nextT[axis];
        const bool last = tEnd >= m_t1 - m_eps;
        if (last)
            tEnd = m_t1;
        const glm::ivec3 cell = stepCell(tStart, tEnd, at.nextPlane);
        if (m_skip && m_bricks->cellEmpty(cell)) {
            // next() makes the gap from here: with the ties merged it merges none, and finds
            // the same axis, end and cell.
            WalkStep gap;
            at.enteredAxes = entered;
            m_at = at;
            next(gap);
            at = m_at;
            c.fresh = true;
            c.tieAxis = -1;
            continue;
        }
        v.cell = cell;
        v.tIn = tStart;
        v.tOut = tEnd;
        v.fresh = c.fresh;
        if (c.fresh) // computeFaceSamples' entry where the cell is not carried
            v.localIn = onFaces(localAt(tStart, cell), cell, entered, at.boxEntry, false);
        const int leaving = last ? 0 : leavingPlanes(at.nextT, tEnd);
        v.localOut = exitSample(cell, tEnd, leaving, last);
        at.boxEntry = false;
        c.fresh = false;
        if (last) {
            at.done = true;
        } else {
            advanceIn(at.nextT, at.nextPlane, axis);
            at.enteredAxes = 1 << axis;
            c.tieAxis = leaving == at.enteredAxes ? axis : -1;
        }
        at.t = tEnd;
        return true;
    }
    return false;
}

inline void CellWalk::skipIn(Cursor& c, double t) {
    m_at = c.at;
    skipTo(t);
    c.at = m_at;
    c.fresh = true;
    c.tieAxis = -1;
}

template <class F> void CellWalk::forEachCell(F&& visit) {
    // next()'s position in a local while the cells are visited; stored before next() or
    // skipTo() take over (a gap, a skip) and loaded again after.
    Cursor c = begin();
    CellVisit v;
    while (stepIn(c, v)) {
        const CellAction action = visit(std::as_const(v));
        if (action.kind == CellAction::Kind::Stop) {
            m_at.done = true;
            return;
        }
        if (action.kind == CellAction::Kind::SkipTo)
            skipIn(c, action.t);
    }
    m_at = c.at;
}

inline void CellWalk::gapTo(WalkStep& step, glm::ivec3 firstCell, double tStart, double tNext) {
    double tGap = std::min(tNext, m_t1);
    if (tGap >= m_t1 - m_eps)
        tGap = m_t1;
    const CellCrossing cc = m_count ? countCellsBetween(m_grid, m_o, m_d, tStart, tGap, m_eps)
                                    : CellCrossing{0, tStart};
    step.kind = WalkStep::Kind::Gap;
    step.cell = firstCell;
    step.tIn = tStart;
    step.tOut = tGap;
    step.cells = cc.cells;
    step.tLastIn = cc.tLastIn;
    skipTo(tGap);
}

inline void CellWalk::skipTo(double t) {
    if (t >= m_t1 - m_eps)
        t = m_t1;
    m_at.t = t;
    m_at.boxEntry = false;
    m_havePrevOut = false;
    m_at.enteredAxes = 0;
    if (t == m_t1) {
        m_at.done = true;
        return;
    }
    restartAt(t);
    // t is a cell boundary (a plane crossing, bit for bit): the next cell's entry sample lies
    // on the planes through t, like any other entry.
    for (int a = 0; a < 3; ++a) {
        const int prev = m_at.nextPlane[a] - m_step[a];
        if (m_step[a] != 0 && prev >= 1 && prev <= m_planeHi[a] &&
            std::abs(planeT(a, prev) - t) <= m_eps)
            m_at.enteredAxes |= 1 << a;
    }
}

inline bool CellWalk::startInEmptySpace(WalkStep& step) {
    m_needsStart = false;
    if (m_skip && !m_count) {
        // The cell the ray enters (floor going +, ceil − 1 going −, per axis): when its brick is
        // empty and Embree finds no non-empty brick before a later boundary, the path
        // [tEntry, that boundary] is one gap, and the first cell's own crossings are never
        // computed. (The first cell of the path lies in that gap, so the step is the one
        // next() would give; with counting on — metrics, probes — next() decides as always.)
        const glm::ivec3 cell = m_grid.cellEntered((m_o + m_d * m_t0) * m_invSpacing, m_d);
        if (m_bricks->cellEmpty(cell)) {
            ++m_queries;
            const double tNext = m_bricks->nextNonEmpty(m_o, m_d, m_t0, m_t1, m_eps);
            if (tNext > m_t0 + m_eps) {
                gapTo(step, cell, m_t0, tNext);
                return true;
            }
        }
    }
    restartAt(m_t0);
    return false;
}

[[gnu::always_inline]] inline glm::dvec3
CellWalk::onFaces(glm::dvec3 local, glm::ivec3 cell, int planes, bool boxFace, bool exit) const {
    for (int a = 0; a < 3; ++a) {
        if (m_step[a] == 0 && m_dAxis[a] == 0.0)
            continue;
        const bool forward = m_dAxis[a] > 0.0;
        // Entering a cell going +: its 0 face; leaving going +: its 1 face.
        const double face = (forward == exit) ? 1.0 : 0.0;
        if (planes & (1 << a)) {
            local[a] = face;
        } else if (boxFace) {
            // On the bounding box: the face on the box boundary, when the point is on it to
            // within rounding (the box entry/exit t is a float64 division).
            const bool onBoundary = face == 0.0 ? cell[a] == 0 : cell[a] == m_planeHi[a];
            if (onBoundary && std::abs(local[a] - face) <= 1e-9)
                local[a] = face;
        }
    }
    return local;
}

} // namespace dvrx::raycast
