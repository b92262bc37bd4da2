// The face-data packet loop of face_packets.cpp for one instruction set, included there once per
// set with DVRX_PK_NS (the namespace), DVRX_PK_TARGET (GCC's target string) and DVRX_PK_LANES
// (rays per vector) defined. Every function here carries that target, so no code outside these
// namespaces is compiled for it. Internal to raycast/.

namespace DVRX_PK_NS {

#define DVRX_PK [[gnu::target(DVRX_PK_TARGET), gnu::always_inline]] inline

#include "raycast/packet_vectors.inc"

/// The lanes' walks and their current cells (the colours are in each Lane's result). Integers
/// (planes, cells, axes) are held as doubles, exactly.
struct FaceLanes {
    // Where each walk is (CellWalk::Position, as in the vectors): the next interior plane's
    // crossing and index per axis, where the next step starts, the planes it starts on (bits
    // per axis) and the axis whose crossing alone may tie with it (Cursor::tieAxis, −1: any).
    VD nextT[3], nextPlane[3], t, entered, tieAxis;
    // The walk's constants (CellWalk::Frame).
    VD o[3], d[3], inv[3], step[3], cellOffset[3], planeHi[3], exitFace[3], t1, eps, span;
    VM indexCells;
    // The cell of this step: its index, [tIn, tOut], exit and (where fresh) entry samples.
    VD cell[3], tIn, tOut, out[3], in[3];
    VM fresh;
    // The corners of the cell (c0, c1 − c0, c2, c3 − c2, …) and the previous exit value.
    VD a0, d0, a2, d2, a4, d4, a6, d6;
    VD prev;
    // Lanes with a ray; the cells each visited, counted down (a cell is −1); lanes whose position
    // is in the vectors above (else in the lane's CellWalk::Cursor: a walk just begun or restarted,
    // taken a step by stepIn).
    VM active, visits, inVectors;
    // With empty bricks: the brick of each lane's cell last looked up (not empty; −1: none).
    VD brick[3];
};

/// One lane's scalar side: its walk, cursor, ray and result.
struct Lane {
    std::optional<CellWalk> walk;
    CellWalk::Cursor cursor;
    int ray = -1;
    CasterRayResult result;
};

DVRX_PK VD select3(VD axis, const VD* x) {
    return pick(axis == 0.0, x[0], pick(axis == 1.0, x[1], x[2]));
}

/// Lane l's position from the vectors into its cursor (after a step taken in the vectors: not
/// fresh, not at the box entry, not done).
[[gnu::target(DVRX_PK_TARGET)]] inline void toCursor(const FaceLanes& s, Lane& lane, int l) {
    CellWalk::Position& at = lane.cursor.at;
    for (int a = 0; a < 3; ++a) {
        at.nextT[size_t(a)] = s.nextT[a][l];
        at.nextPlane[size_t(a)] = int(s.nextPlane[a][l]);
    }
    at.t = s.t[l];
    at.enteredAxes = int(s.entered[l]);
    at.boxEntry = false;
    at.done = false;
    lane.cursor.fresh = false;
    lane.cursor.tieAxis = int(s.tieAxis[l]);
}

/// Lane l's position from its cursor into the vectors.
[[gnu::target(DVRX_PK_TARGET)]] inline void fromCursor(FaceLanes& s, const Lane& lane, int l) {
    const CellWalk::Position& at = lane.cursor.at;
    for (int a = 0; a < 3; ++a) {
        s.nextT[a][l] = at.nextT[size_t(a)];
        s.nextPlane[a][l] = at.nextPlane[size_t(a)];
    }
    s.t[l] = at.t;
    s.entered[l] = at.enteredAxes;
    s.tieAxis[l] = lane.cursor.tieAxis;
}

/// Start ray i in lane l: false when it misses the box (its result is then a miss).
[[gnu::target(DVRX_PK_TARGET), gnu::noinline]] bool startLane(FaceLanes& s, Lane& lane, int l,
                                                              const FaceDataScene& scene,
                                                              glm::dvec3 o, glm::dvec3 d, int i) {
    lane.walk.emplace(*scene.grid, *scene.box, o, d, scene.skip);
    lane.ray = i;
    lane.result = CasterRayResult{};
    CellWalk& walk = *lane.walk;
    if (!walk.hit())
        return false;
    lane.result.hit = true;
    walk.setCounting(false);
    lane.cursor = walk.begin();
    const CellWalk::Frame f = walk.frame();
    for (int a = 0; a < 3; ++a) {
        s.o[a][l] = f.o[a];
        s.d[a][l] = f.d[a];
        s.inv[a][l] = f.invSpacing[a];
        s.step[a][l] = f.step[a];
        s.cellOffset[a][l] = f.cellOffset[a];
        s.planeHi[a][l] = f.planeHi[a];
        s.exitFace[a][l] = f.exitFace[a];
    }
    s.t1[l] = f.t1;
    s.eps[l] = f.eps;
    s.span[l] = CellWalk::indexCellSpan() * f.eps; // stepCell's bound, the same product
    s.indexCells[l] = f.indexCells ? -1 : 0;
    s.inVectors[l] = 0;
    return true;
}

/// Lane l's step by its walk's stepIn (a fresh cell, a tie, the last cell, a cell computed from
/// the midpoint, a gap): its cell into the vectors. False when the walk is over.
[[gnu::target(DVRX_PK_TARGET), gnu::noinline]] bool scalarStep(FaceLanes& s, Lane& lane, int l) {
    if (s.inVectors[l])
        toCursor(s, lane, l);
    CellVisit v;
    if (!lane.walk->stepIn(lane.cursor, v))
        return false;
    for (int a = 0; a < 3; ++a) {
        s.cell[a][l] = v.cell[a];
        s.out[a][l] = v.localOut[a];
        s.in[a][l] = v.localIn[a];
    }
    s.tIn[l] = v.tIn;
    s.tOut[l] = v.tOut;
    s.fresh[l] = v.fresh ? -1 : 0;
    s.brick[0][l] = -1; // the next vector step looks its brick up
    fromCursor(s, lane, l);
    // After the path's last cell the cursor is done: the next step is stepIn's (which ends).
    s.inVectors[l] = lane.cursor.at.done ? 0 : -1;
    return true;
}

/// The bricks the walks skip (null: none is empty), and the brick of a cell index per axis:
/// cell ÷ size floored (BrickMap::brickOf; the division is correctly rounded, so its floor is
/// the integer quotient; by the exact reciprocal where the size is a power of two).
struct Bricks {
    const BrickMap* map = nullptr;
    double size = 1, inverse = 1;
    bool powerOfTwo = true;
    DVRX_PK VD of(VD cell) const { return floorLanes(powerOfTwo ? cell * inverse : cell / size); }
};

/// The common step of the lanes in `m` whose position is in the vectors: CellWalk::stepIn's
/// operations where the step merges no tie, is not the path's last and reads its cell off the
/// planes. Those lanes are returned, stepped; the others are untouched.
DVRX_PK VM vectorStep(FaceLanes& s, VM m, const double* spacing, const Bricks& bricks) {
    const VD tStart = s.t;
    // No merge: the only crossing that may tie is the tie axis's, and it lies beyond ε.
    VM ok = m & (s.tieAxis >= 0.0) & (select3(s.tieAxis, s.nextT) > tStart + s.eps);
    // nearestAxis: the first smallest crossing.
    const VM c1 = s.nextT[1] < s.nextT[0];
    VD axis = pick(c1, splat(1.0), splat(0.0));
    VD tEnd = pick(c1, s.nextT[1], s.nextT[0]);
    const VM c2 = s.nextT[2] < tEnd;
    axis = pick(c2, splat(2.0), axis);
    tEnd = pick(c2, s.nextT[2], tEnd);
    ok &= ~(tEnd >= s.t1 - s.eps); // not the last
    ok &= s.indexCells & (tEnd - tStart > s.span);
    if (!any(ok))
        return ok;
    VD cell[3];
    for (int a = 0; a < 3; ++a)
        cell[a] = s.nextPlane[a] + s.cellOffset[a];
    if (bricks.map) {
        // stepIn turns a cell of an empty brick into a gap: such lanes step there. A brick is
        // looked up where a lane enters another one than it last looked up (not empty then).
        VD brick[3];
        VM moved{};
        for (int a = 0; a < 3; ++a) {
            brick[a] = bricks.of(cell[a]);
            moved |= brick[a] != s.brick[a];
        }
        for (unsigned bits = laneBits(ok & moved); bits != 0; bits &= bits - 1) {
            const int l = __builtin_ctz(bits);
            if (bricks.map->cellEmpty({int(cell[0][l]), int(cell[1][l]), int(cell[2][l])})) {
                ok[l] = 0;
                continue;
            }
            for (int a = 0; a < 3; ++a)
                s.brick[a][l] = brick[a][l];
        }
    }
    // The cell off the planes; the planes left (leavingPlanes) and the exit sample on them.
    const VD limit = tEnd + s.eps;
    VM leaving[3];
    VM onlyOwn = ok;
    for (int a = 0; a < 3; ++a) {
        leaving[a] = s.nextT[a] <= limit;
        onlyOwn &= leaving[a] == (axis == double(a));
        // localAt: (o + d·t)·(1/s) − cell, glm::clamp's max then min; then the exit face.
        const VD x = (s.o[a] + s.d[a] * tEnd) * s.inv[a] - cell[a];
        const VD lo = pick(x < 0.0, splat(0.0), x);
        const VD p = pick(1.0 < lo, splat(1.0), lo);
        // The cell of the step, unmasked: a lane not stepped here gets its cell from stepIn or
        // has none (its slots are not read).
        s.out[a] = pick(leaving[a], s.exitFace[a], p);
        s.cell[a] = cell[a];
    }
    s.tIn = tStart;
    s.tOut = tEnd;
    s.fresh &= ~ok;
    // advanceIn on the axis crossed: its next plane and that plane's crossing.
    const VD plane = select3(axis, s.nextPlane) + select3(axis, s.step);
    const VD hi = select3(axis, s.planeHi);
    const VD h = pick(axis == 0.0, splat(spacing[0]),
                      pick(axis == 1.0, splat(spacing[1]), splat(spacing[2])));
    const VM inside = (plane >= 1.0) & (plane <= hi);
    const VD crossing =
        pick(inside, (plane * h - select3(axis, s.o)) / select3(axis, s.d), splat(kInf));
    for (int a = 0; a < 3; ++a) {
        const VM moved = ok & (axis == double(a));
        s.nextPlane[a] = pick(moved, plane, s.nextPlane[a]);
        s.nextT[a] = pick(moved, crossing, s.nextT[a]);
    }
    const VD bit = pick(axis == 0.0, splat(1.0), pick(axis == 1.0, splat(2.0), splat(4.0)));
    s.entered = pick(ok, bit, s.entered);
    s.tieAxis = pick(ok, pick(onlyOwn, axis, splat(-1.0)), s.tieAxis);
    s.t = pick(ok, tEnd, s.t);
    return ok;
}

/// The trilinear interpolant of the lanes' corners at local p, in trilinear()'s order.
DVRX_PK VD interpolate(const FaceLanes& s, const VD* p) {
    const VD c00 = s.a0 + s.d0 * p[0], c10 = s.a2 + s.d2 * p[0];
    const VD c01 = s.a4 + s.d4 * p[0], c11 = s.a6 + s.d6 * p[0];
    const VD c0 = c00 + (c10 - c00) * p[1], c1 = c01 + (c11 - c01) * p[1];
    return c0 + (c1 - c0) * p[2];
}

/// n rays through the lanes; out[i] for ray i.
[[gnu::target(DVRX_PK_TARGET)]] void packets(const FaceDataScene& scene, const glm::dvec3* origins,
                                             const glm::dvec3* dirs, int n, CasterRayResult* out) {
    const Grid& grid = *scene.grid;
    const float* values = grid.values().data();
    const int sy = int(grid.rowStride()), sz = int(grid.sliceStride());
    const double spacing[3] = {grid.spacing().x, grid.spacing().y, grid.spacing().z};
    const double clearBelow = scene.tf->clearBelow(), clearAbove = scene.tf->clearAbove();
    const double opaque = 1.0 - kOpaqueEpsilon;
    Bricks bricks;
    if (scene.skip) {
        const int cells = scene.skip->brickCells();
        bricks = {scene.skip, double(cells), 1.0 / double(cells),
                  std::has_single_bit(unsigned(cells))};
    }
    FaceLanes s{};
    std::array<Lane, N> lanes;
    int nextRay = 0;
    // Lane l takes rays until one hits the box (misses are results at once), or goes idle when
    // none is left.
    auto refill = [&](int l) {
        while (nextRay < n) {
            const int i = nextRay++;
            if (startLane(s, lanes[size_t(l)], l, scene, origins[i], dirs[i], i)) {
                s.active[l] = -1;
                return;
            }
            out[i] = lanes[size_t(l)].result;
        }
        s.active[l] = 0;
    };
    auto finish = [&](int l) {
        Lane& lane = lanes[size_t(l)];
        lane.result.queries = lane.walk->queries();
        lane.result.cellsVisited = -int64_t(s.visits[l]);
        s.visits[l] = 0;
        out[lane.ray] = lane.result;
        refill(l);
    };
    for (int l = 0; l < N; ++l)
        refill(l);
    // The segments handed to core/lanes.h (N readable entries each) and their results.
    double length[N] = {}, sIn[N] = {}, sOut[N] = {};
    int owner[N] = {}; // the lane of each segment
    SegmentColor seg[N];
    while (any(s.active)) {
        // The walks: the common step in the vectors, every other one by stepIn.
        const VM stepped = vectorStep(s, s.active & s.inVectors, spacing, bricks);
        const VM scalar = s.active & ~stepped;
        VM visited = stepped;
        for (unsigned bits = laneBits(scalar); bits != 0; bits &= bits - 1) {
            const int l = __builtin_ctz(bits);
            if (scalarStep(s, lanes[size_t(l)], l))
                visited[l] = -1;
            else
                finish(l); // its walk is over (the lane may hold a new ray now)
        }
        if (!any(visited))
            continue;
        s.visits += visited; // −1 a cell
        // The cells' corners (Grid::corners) and the face values: the exit's, the entry's where
        // fresh (else the previous exit's). Lanes without a cell are not gathered.
        const VD vertex = s.cell[0] + s.cell[1] * double(sy) + s.cell[2] * double(sz);
        const Index index = vertexIndex(pick(visited, vertex, splat(0.0)));
        gatherPair(values, index, visited, s.a0, s.d0);
        gatherPair(values, plus(index, sy), visited, s.a2, s.d2);
        gatherPair(values, plus(index, sz), visited, s.a4, s.d4);
        gatherPair(values, plus(index, sz + sy), visited, s.a6, s.d6);
        const VD exitValue = interpolate(s, s.out);
        VD entryValue = s.prev;
        if (any(visited & s.fresh))
            entryValue = pick(s.fresh, interpolate(s, s.in), s.prev);
        s.prev = pick(visited, exitValue, s.prev);
        // The segments worth compositing (DataSegmentBatch::add's test — std::min, std::max,
        // TransferFunction::clearOver — lane by lane), side by side in core/lanes.h.
        const VD len = s.tOut - s.tIn;
        const VD lo = pick(exitValue < entryValue, exitValue, entryValue);
        const VD hi = pick(entryValue < exitValue, exitValue, entryValue);
        const VM keep = visited & (len > 0.0) & ~((hi < clearBelow) | (lo > clearAbove));
        int k = 0;
        for (unsigned bits = laneBits(keep); bits != 0; bits &= bits - 1) {
            const int l = __builtin_ctz(bits);
            length[k] = len[l];
            sIn[k] = entryValue[l];
            sOut[k] = exitValue[l];
            owner[k++] = l;
        }
        if (k == 0)
            continue;
        dvrx::detail::integrateDataLanes(*scene.tf, *scene.pieces, k, length, sIn, sOut, seg);
        for (int j = 0; j < k; ++j) {
            const int l = owner[j];
            Lane& L = lanes[size_t(l)];
            compositeFrontToBack(L.result.rgba, seg[j].alpha, seg[j].color);
            if (scene.earlyExit && L.result.rgba.alpha >= opaque) {
                L.result.terminatedEarly = s.tOut[l] < L.walk->tExit();
                finish(l);
            }
        }
    }
}

#undef DVRX_PK

} // namespace DVRX_PK_NS
