// The packet loop of sample_packets.cpp for one instruction set, included there once per set
// with DVRX_PK_NS (the namespace), DVRX_PK_TARGET (GCC's target string) and DVRX_PK_LANES
// (rays per vector) defined: the same source compiled for AVX2 (4 lanes) and AVX-512 (8).
// Every function here carries that target, so no code outside these namespaces is compiled for
// it. Internal to raycast/.

namespace DVRX_PK_NS {

#define DVRX_PK [[gnu::target(DVRX_PK_TARGET), gnu::always_inline]] inline

#include "raycast/packet_vectors.inc"

/// One packet's state: the lanes' rays, samples, cells, interpolants, TF pieces and colours.
struct Lanes {
    // The ray: o and d per axis (o relative to the grid's origin), o/s and d/s.
    VD o[3], dir[3], oIndex[3], dIndex[3];
    // Per axis the cell walk's constants (SampleCells): step ±1/0, the plane ahead's offset,
    // the last interior plane (0 where the ray does not cross the axis).
    VD step[3], ahead[3], planeHi[3], vertexStep[3];
    // The samples (RegularSamples and its Cursor): planes, chord, cursor.
    VD q, df, t0, t1, last;
    VD m, lo, hi, point, upper;
    // SampleCells: cell, next crossing per axis, base = oIndex − cell; the cell's first vertex
    // (an index below 2^53, exact in a double).
    VD cell[3], next[3], base[3], vertex;
    // With empty bricks: the brick of the cell per axis (cell ÷ brick size, floored), so that
    // a brick's state is looked up only where a lane enters another brick.
    VD brick[3];
    // CellInterpolant per lane: the corners c0, c2, c4, c6 and the differences c1−c0, ….
    VD a0, d0, a2, d2, a4, d4, a6, d6;
    // TfCursor per lane: its piece [pieceLo, pieceHi), start, width, constant, base, slope.
    VD pieceLo, pieceHi, start, width;
    VM constant;
    VD ar, ag, ab, as, kr, kg, kb, ks;
    // The accumulated colour and opacity; which lanes still sample; per lane the samples taken
    // and the cells loaded, counted down (a true lane is −1).
    VD cr, cg, cb, ca;
    VM active, samples, visited;
};

DVRX_PK VD crossing(const Lanes& s, int a, double spacing) {
    // SampleCells::crossing: the interior plane ahead of the cell, else +inf.
    const VD plane = s.cell[a] + s.ahead[a];
    const VM inside = (plane >= 1.0) & (plane <= s.planeHi[a]);
    return pick(inside, (plane * spacing - s.o[a]) / s.dir[a], splat(kInf));
}

/// Load lane l's cell corners (CellInterpolant::set).
DVRX_PK void loadCorners(Lanes& s, int l, const float* values, size_t sy, size_t sz) {
    const float* v = values + int64_t(s.vertex[l]);
    const double c0 = v[0], c1 = v[1], c2 = v[sy], c3 = v[sy + 1];
    const double c4 = v[sz], c5 = v[sz + 1], c6 = v[sz + sy], c7 = v[sz + sy + 1];
    s.a0[l] = c0;
    s.d0[l] = c1 - c0;
    s.a2[l] = c2;
    s.d2[l] = c3 - c2;
    s.a4[l] = c4;
    s.d4[l] = c5 - c4;
    s.a6[l] = c6;
    s.d6[l] = c7 - c6;
}

/// loadCorners for every moved lane in four gathers; where every vertex index fits 32 bits.
DVRX_PK void gatherCorners(Lanes& s, VM moved, const float* values, int sy, int sz) {
    const Index index = vertexIndex(s.vertex); // exact: below 2^31
    gatherPair(values, index, moved, s.a0, s.d0);
    gatherPair(values, plus(index, sy), moved, s.a2, s.d2);
    gatherPair(values, plus(index, sz), moved, s.a4, s.d4);
    gatherPair(values, plus(index, sz + sy), moved, s.a6, s.d6);
}

/// Lane l's TF piece, from its cursor after that selected the piece of a value.
DVRX_PK void loadPiece(Lanes& s, int l, const TfCursor& c) {
    s.pieceLo[l] = c.pieceLo();
    s.pieceHi[l] = c.pieceHi();
    s.start[l] = c.start();
    s.width[l] = c.width();
    s.constant[l] = c.constantPiece() ? -1 : 0;
    s.ar[l] = c.base().r;
    s.ag[l] = c.base().g;
    s.ab[l] = c.base().b;
    s.as[l] = c.base().sigma;
    s.kr[l] = c.slope().r;
    s.kg[l] = c.slope().g;
    s.kb[l] = c.slope().b;
    s.ks[l] = c.slope().sigma;
}

/// The lanes' values at their sample points (CellInterpolant::at): local p clamped to [0, 1]³,
/// then the lerps in its order.
DVRX_PK VD valueAt(const Lanes& s) {
    VD p[3];
    for (int a = 0; a < 3; ++a) {
        const VD x = s.base[a] + s.dIndex[a] * s.point;
        const VD lo = pick(x > 0.0, x, splat(0.0));
        p[a] = pick(lo < 1.0, lo, splat(1.0));
    }
    const VD lo0 = s.a0 + s.d0 * p[0], hi0 = s.a2 + s.d2 * p[0];
    const VD lo1 = s.a4 + s.d4 * p[0], hi1 = s.a6 + s.d6 * p[0];
    const VD r0 = lo0 + (hi0 - lo0) * p[1], r1 = lo1 + (hi1 - lo1) * p[1];
    return r0 + (r1 - r0) * p[2];
}

/// oneMinusExpNeg's first range (τ ≤ 0.0625): its Estrin scheme, lane by lane the same bits.
DVRX_PK VD oneMinusExpNegSmall(VD tau) {
    constexpr const auto& c = kOneMinusExpNegTerms;
    const VD x = -tau;
    const VD x2 = x * x, x4 = x2 * x2;
    const VD p01 = c[0] + c[1] * x, p23 = c[2] + c[3] * x;
    const VD p45 = c[4] + c[5] * x, p67 = c[6] + c[7] * x;
    const VD p03 = p01 + p23 * x2, p47 = p45 + p67 * x2;
    return tau * ((p03 + p47 * x4) + c[8] * (x4 * x4));
}

/// Lane l's sample lies in an empty brick: move its cursor as traceSamples does, to the first
/// sample at or after the next non-empty brick (one Embree query), or to the next sample when
/// that brick begins at this very point. False when no non-empty brick is left on the ray.
[[gnu::target(DVRX_PK_TARGET)]] bool jumpPastEmpty(Lanes& s, int l, const PacketRay& r,
                                                   const BrickMap& bricks, int64_t& queries) {
    ++queries;
    const double tp = s.point[l];
    const double tNext = bricks.nextNonEmpty(r.o, r.d, tp, r.planes.tExit(), r.eps);
    if (!(tNext <= r.planes.tExit()))
        return false;
    const int64_t m = int64_t(s.m[l]);
    const RegularSamples::Cursor c =
        r.planes.cursor(tNext > tp ? r.planes.firstAtOrAfter(m, tNext) : m + 1);
    s.m[l] = double(c.m);
    s.lo[l] = c.lo;
    s.hi[l] = c.hi;
    s.point[l] = c.point;
    s.upper[l] = c.upperPlane;
    return true;
}

/// Lane l's sample is fresh (the first, or after a jump): place its cell from the point
/// (SampleCells restart, then move, as the one-ray loops do) and, where that cell's brick is
/// empty, jump past it (jumpPastEmpty), until a sample lies in a non-empty brick (its corners
/// loaded, counted) or none is left (the lane stops). `bricks` null: no brick is empty.
[[gnu::target(DVRX_PK_TARGET), gnu::noinline]] void settleLane(Lanes& s, int l, const Grid& grid,
                                                               const PacketRay& r,
                                                               const BrickMap* bricks,
                                                               int64_t& queries) {
    const glm::dvec3 invSpacing = 1.0 / grid.spacing(), oIndex = r.o * invSpacing;
    for (;;) {
        if (s.m[l] > s.last[l]) {
            s.active[l] = 0;
            return;
        }
        const double tp = s.point[l];
        SampleCells cells(grid, r.o, r.d, oIndex);
        cells.restart((r.o + r.d * tp) * invSpacing);
        cells.moveTo(tp);
        const glm::ivec3 cell = cells.cell();
        if (bricks && bricks->cellState(cell) == BrickMap::State::Empty) {
            if (!jumpPastEmpty(s, l, r, *bricks, queries)) {
                s.active[l] = 0;
                return;
            }
            continue;
        }
        for (int a = 0; a < 3; ++a) {
            s.cell[a][l] = cell[a];
            s.next[a][l] = cells.crossingAhead(a);
            s.base[a][l] = oIndex[a] - double(cell[a]);
        }
        s.vertex[l] = double(cells.vertex);
        if (bricks) {
            const glm::ivec3 b = bricks->brickOf(cell);
            for (int a = 0; a < 3; ++a)
                s.brick[a][l] = b[a];
        }
        loadCorners(s, l, grid.values().data(), grid.rowStride(), grid.sliceStride());
        s.visited[l] -= 1;
        return;
    }
}

template <size_t... I>
std::array<TfCursor, sizeof...(I)> cursorsFor(const TransferFunction& tf,
                                              std::index_sequence<I...>) {
    return {((void)I, TfCursor(tf))...};
}

/// n ≤ N rays in the lanes; out[l] for rays[l].
[[gnu::target(DVRX_PK_TARGET)]] void packet(const Grid& grid, const TransferFunction& tf,
                                            const BrickMap* bricks, const PacketRay* rays, int n,
                                            bool earlyExit, CasterRayResult* out) {
    const float* values = grid.values().data();
    const size_t sy = grid.rowStride(), sz = grid.sliceStride();
    const glm::dvec3 spacing = grid.spacing(), invSpacing = 1.0 / spacing;
    const double h = rays[0].planes.step();
    // Gathers take 32-bit indices: every float of the grid must have one.
    const bool gatherable = grid.values().size() < (size_t(1) << 31);
    Lanes s{};
    std::array<TfCursor, N> cursors = cursorsFor(tf, std::make_index_sequence<N>());
    bool early[N] = {};
    int64_t queries[N] = {};
    const double brickSize = bricks ? double(bricks->brickCells()) : 1.0;
    for (int l = 0; l < N; ++l) {
        // Lanes past n repeat ray 0 inactive, so that every lane holds finite numbers.
        const PacketRay& r = rays[l < n ? l : 0];
        const glm::dvec3 oIndex = r.o * invSpacing, dIndex = r.d * invSpacing;
        for (int a = 0; a < 3; ++a) {
            s.o[a][l] = r.o[a];
            s.dir[a][l] = r.d[a];
            s.oIndex[a][l] = oIndex[a];
            s.dIndex[a][l] = dIndex[a];
            const int step = r.d[a] > 0.0 ? 1 : (r.d[a] < 0.0 ? -1 : 0);
            s.step[a][l] = step;
            s.ahead[a][l] = step > 0 ? 1 : 0;
            s.planeHi[a][l] = step != 0 ? grid.dims()[a] - 2 : 0;
            s.vertexStep[a][l] = double(step) * double(a == 0 ? 1 : a == 1 ? sy : sz);
        }
        const RegularSamples& planes = r.planes;
        const RegularSamples::Cursor c = planes.cursor(planes.first());
        s.q[l] = planes.offset();
        s.df[l] = planes.dirDotForward();
        s.t0[l] = planes.tEntry();
        s.t1[l] = planes.tExit();
        s.last[l] = double(planes.last());
        s.m[l] = double(c.m);
        s.lo[l] = c.lo;
        s.hi[l] = c.hi;
        s.point[l] = c.point;
        s.upper[l] = c.upperPlane;
        const bool sampled = l < n && planes.first() <= planes.last();
        s.active[l] = sampled ? -1 : 0;
        if (l < n) {
            out[l] = CasterRayResult{};
            out[l].hit = true;
        }
        if (!sampled) {
            // No sample: cell 0 stands in (never moved, its corners inside the grid).
            for (int a = 0; a < 3; ++a)
                s.next[a][l] = kInf;
            loadCorners(s, l, values, sy, sz);
            continue;
        }
        // The first sample's cell as the one-ray loops find it (and, in an empty brick, the
        // first sample past it).
        settleLane(s, l, grid, r, bricks, queries[l]);
        if (!s.active[l]) {
            for (int a = 0; a < 3; ++a)
                s.next[a][l] = kInf;
            s.vertex[l] = 0;
            loadCorners(s, l, values, sy, sz);
        }
    }
    const double opaque = 1.0 - kOpaqueEpsilon;
    VD v = valueAt(s); // each lane's current sample value
    while (any(s.active)) {
        // Classify (TfCursor): lanes whose value left their piece select anew.
        const VM stale = s.active & ~((v >= s.pieceLo) & (v < s.pieceHi));
        if (any(stale))
            for (int l = 0; l < N; ++l)
                if (stale[l]) {
                    (void)cursors[l](v[l]);
                    loadPiece(s, l, cursors[l]);
                }
        const VD f = (v - s.start) / s.width;
        const VD r = pick(s.constant, s.ar, s.ar + f * s.kr);
        const VD g = pick(s.constant, s.ag, s.ag + f * s.kg);
        const VD b = pick(s.constant, s.ab, s.ab + f * s.kb);
        const VD sigma = pick(s.constant, s.as, s.as + f * s.ks);
        // sampleSegment: τ = σ·L, α = 1 − e^{−τ} (oneMinusExpNeg), C = c·α.
        const VD len = s.hi - s.lo;
        const VD tau = pick(s.active, sigma * len, splat(0.0));
        VD alpha = oneMinusExpNegSmall(tau);
        const VM large = tau > 0.0625;
        if (any(large))
            for (int l = 0; l < N; ++l)
                if (large[l])
                    alpha[l] = oneMinusExpNeg(tau[l]);
        // compositeFrontToBack where σ > 0.
        const VM lit = s.active & (sigma > 0.0);
        const VD t = 1.0 - s.ca;
        s.cr = pick(lit, s.cr + t * (r * alpha), s.cr);
        s.cg = pick(lit, s.cg + t * (g * alpha), s.cg);
        s.cb = pick(lit, s.cb + t * (b * alpha), s.cb);
        s.ca = pick(lit, s.ca + t * alpha, s.ca);
        s.samples += s.active; // −1 a sample
        // A lane stops at an opaque sample (early termination) or at its last sample.
        const VM opaqueNow = earlyExit ? VM(lit & (s.ca >= opaque)) : VM{};
        const VM atLast = s.m >= s.last;
        if (any(opaqueNow))
            for (int l = 0; l < N; ++l)
                if (opaqueNow[l])
                    early[l] = s.m[l] < s.last[l];
        s.active &= ~(opaqueNow | atLast);
        if (!any(s.active))
            break;
        // RegularSamples::advance.
        s.lo = pick(s.t0 < s.upper, s.upper, s.t0);
        s.m = s.m + 1.0;
        s.upper = ((s.m + 0.5) * h - s.q) / s.df;
        const VD tm = (s.m * h - s.q) / s.df;
        s.hi = pick(s.upper < s.t1, s.upper, s.t1);
        s.point = pick((tm >= s.lo) & (tm <= s.hi), tm, 0.5 * (s.lo + s.hi));
        // SampleCells::moveTo, axis by axis (each axis crosses the same planes in any order).
        VM moved{}, entered{};
        for (int a = 0; a < 3; ++a) {
            VM cross = s.active & (s.point >= s.next[a]);
            while (any(cross)) {
                s.cell[a] = pick(cross, s.cell[a] + s.step[a], s.cell[a]);
                if (bricks) {
                    // cell ÷ size is correctly rounded, so its floor is the integer quotient.
                    const VD brick = floorLanes(s.cell[a] / brickSize);
                    entered |= cross & (brick != s.brick[a]);
                    s.brick[a] = pick(cross, brick, s.brick[a]);
                }
                s.vertex = pick(cross, s.vertex + s.vertexStep[a], s.vertex);
                s.base[a] = s.oIndex[a] - s.cell[a];
                s.next[a] = pick(cross, crossing(s, a, spacing[a]), s.next[a]);
                moved |= cross;
                cross = s.active & (s.point >= s.next[a]);
            }
        }
        if (bricks && any(entered)) {
            // A lane whose new cell lies in an empty brick jumps past it (settleLane). Only a
            // lane that entered another brick can have: the others' bricks are not empty.
            for (int l = 0; l < N; ++l)
                if (entered[l] &&
                    bricks->cellState({int(s.cell[0][l]), int(s.cell[1][l]), int(s.cell[2][l])}) ==
                        BrickMap::State::Empty) {
                    moved[l] = 0;
                    if (jumpPastEmpty(s, l, rays[l], *bricks, queries[l]))
                        settleLane(s, l, grid, rays[l], bricks, queries[l]);
                    else
                        s.active[l] = 0;
                }
            if (!any(s.active))
                break;
        }
        if (any(moved)) {
            s.visited += moved;
            if (gatherable) {
                gatherCorners(s, moved, values, int(sy), int(sz));
            } else {
                for (int l = 0; l < N; ++l)
                    if (moved[l])
                        loadCorners(s, l, values, sy, sz);
            }
        }
        v = valueAt(s);
    }
    for (int l = 0; l < n; ++l) {
        out[l].rgba.color = glm::dvec3(s.cr[l], s.cg[l], s.cb[l]);
        out[l].rgba.alpha = s.ca[l];
        out[l].samples = -s.samples[l];
        out[l].cellsVisited = -s.visited[l];
        out[l].terminatedEarly = early[l];
        out[l].queries = queries[l];
    }
}

#undef DVRX_PK

} // namespace DVRX_PK_NS
