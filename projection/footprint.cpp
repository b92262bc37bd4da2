#include "projection/footprint.h"

#include <algorithm>
#include <bit>
#include <cmath>

namespace dvrx::projection {
namespace {

double cross2(glm::dvec2 a, glm::dvec2 b) {
    return a.x * b.y - a.y * b.x;
}

double signedArea(const glm::dvec2* p, int n) {
    double a = 0.0;
    for (int i = 0; i < n; ++i)
        a += cross2(p[i], p[(i + 1) % n]);
    return 0.5 * a;
}

/// Corners of face 2·axis + side in the quad's cyclic order (0,0) (1,0) (1,1) (0,1) in (u, v).
constexpr std::array<std::array<int, 4>, kFaceCount> kFaceCorners = [] {
    std::array<std::array<int, 4>, kFaceCount> t{};
    for (int face = 0; face < kFaceCount; ++face) {
        const int a = face / 2, s = face % 2;
        t[size_t(face)] = {faceCorner(a, s, 0, 0), faceCorner(a, s, 1, 0), faceCorner(a, s, 1, 1),
                           faceCorner(a, s, 0, 1)};
    }
    return t;
}();

/// The corner of index m ∈ 0…3 among the 4 with bit `axis` clear (its other two bits in order).
constexpr int lowerCorner(int axis, int m) {
    const int low = m & ((1 << axis) - 1);
    return low | ((m >> axis) << (axis + 1));
}

/// Index 4·axis + m of the cell edge between corners `from` and `to` (one bit apart, from the
/// lower one), m as in lowerCorner.
int canonicalEdge(int from, int to) {
    const int axis = std::countr_zero(unsigned(from ^ to));
    const int low = from & ((1 << axis) - 1);
    return 4 * axis + (low | ((from >> (axis + 1)) << axis));
}

} // namespace

void CellFootprint::build(const std::array<glm::dvec2, 8>& screen, const FaceFacing& facing,
                          const std::array<bool, 3>& ownsUpper) {
    buildImpl(screen, facing, ownsUpper, nullptr);
}

void CellFootprint::buildImpl(const std::array<glm::dvec2, 8>& screen, const FaceFacing& facing,
                              const std::array<bool, 3>& ownsUpper, const glm::dvec2* exactAxes) {
    m_applied = nullptr;
    m_screen = screen;
    m_frontCount = m_backCount = 0;
    // The cell's projected axes, for the ownership of edges between faces of one facing (below).
    const glm::dvec2 axisImage[3] = {exactAxes ? exactAxes[0] : screen[1] - screen[0],
                                     exactAxes ? exactAxes[1] : screen[2] - screen[0],
                                     exactAxes ? exactAxes[2] : screen[4] - screen[0]};
    for (int face = 0; face < kFaceCount; ++face) {
        const Facing fc = facing.f[size_t(face)];
        if (fc == Facing::EdgeOn)
            continue;
        const int a = face >> 1, b = kAxisU[a], c = kAxisV[a];
        FaceQuad& q =
            fc == Facing::Front ? m_front[size_t(m_frontCount++)] : m_back[size_t(m_backCount++)];
        q.face = face;
        q.corner = kFaceCorners[size_t(face)];
        glm::dvec2 p[4];
        for (int k = 0; k < 4; ++k)
            p[k] = screen[size_t(q.corner[size_t(k)])];
        const double area = signedArea(p, 4);
        q.valid = area != 0.0;
        const double areaSign = area > 0.0 ? 1.0 : -1.0;
        // Edge k joins corner k and k+1; the adjacent face and whether the cyclic direction is
        // the canonical one (from the corner with the varying bit 0 to the one with bit 1).
        const int adjacent[4] = {2 * c + 0, 2 * b + 1, 2 * c + 1, 2 * b + 0};
        // A point on an edge between two faces of the same facing goes to the face that one
        // fixed perturbation of the point enters: the screen image of the world offset
        // (ε1, ε2, ε3), ε1 ≫ ε2 ≫ ε3 > 0 (the cell's own projected axes, first non-zero term
        // decides). One direction for every edge makes each point — vertices included — lie in
        // exactly one front and one back face. (The face on the positive side of the canonical
        // edge direction, the rule before, can be cyclic: where three front faces meet at a
        // vertex each owned one of its two edges there, and a ray through that vertex got no
        // fragment — found by `dvrx stress`, vertices/ortho-diagonal.)
        const bool canonical[4] = {true, true, false, false};
        for (int k = 0; k < 4; ++k) {
            const int from = q.corner[size_t(k)], to = q.corner[size_t((k + 1) % 4)];
            q.edgeFrom[size_t(k)] = canonical[k] ? from : to;
            q.edgeTo[size_t(k)] = canonical[k] ? to : from;
            q.inside[size_t(k)] = canonical[k] ? areaSign : -areaSign;
            q.edgeStart[size_t(k)] = screen[size_t(q.edgeFrom[size_t(k)])];
            const glm::dvec2 edgeVector =
                screen[size_t(q.edgeTo[size_t(k)])] - q.edgeStart[size_t(k)];
            q.insideVector[size_t(k)] = q.inside[size_t(k)] * edgeVector;
            const int g = adjacent[k];
            const Facing gf = facing.f[size_t(g)];
            if (gf == fc) {
                // The template's edge runs exactly along its own axis (the two corners differ
                // in that axis's bit only).
                const glm::dvec2 dir =
                    exactAxes ? exactAxes[std::countr_zero(unsigned(from ^ to))] : edgeVector;
                q.owned[size_t(k)] = false;
                for (const glm::dvec2& axis : axisImage) {
                    const double e = q.inside[size_t(k)] * cross2(dir, axis);
                    if (e != 0.0) {
                        q.owned[size_t(k)] = e > 0.0;
                        break;
                    }
                }
            } else if (gf == Facing::EdgeOn)
                q.owned[size_t(k)] = (g % 2 == 0) || ownsUpper[size_t(g / 2)];
            else
                q.owned[size_t(k)] = false;
        }
    }
    m_spansReady = false; // silhouetteSpan's edges: on its first call (narrow cells never ask)
}

bool FootprintTemplate::build(const FaceFacing& facing,
                              const std::array<glm::dvec2, 3>& axisImage) {
    m_usable = m_exclusive = false;
    for (const Facing f : facing.f)
        if (f == Facing::EdgeOn)
            return false;
    // A cell at the origin with the exact axes: its quads' corners, edges, inside signs and
    // ownership are every cell's.
    std::array<glm::dvec2, 8> p{};
    for (int n = 0; n < 8; ++n)
        for (int a = 0; a < 3; ++a)
            if ((n >> a) & 1)
                p[size_t(n)] += axisImage[size_t(a)];
    m_boxCorner = {0, 0, 0, 0};
    for (int n = 0; n < 8; ++n) {
        if (p[size_t(n)].x < p[size_t(m_boxCorner[0])].x)
            m_boxCorner[0] = n;
        if (p[size_t(n)].y < p[size_t(m_boxCorner[1])].y)
            m_boxCorner[1] = n;
        if (p[size_t(n)].x > p[size_t(m_boxCorner[2])].x)
            m_boxCorner[2] = n;
        if (p[size_t(n)].y > p[size_t(m_boxCorner[3])].y)
            m_boxCorner[3] = n;
    }
    CellFootprint fp;
    fp.buildImpl(p, facing, {false, false, false}, axisImage.data());
    auto take = [&](const std::array<FaceQuad, kFaceCount>& from, int count,
                    std::array<FaceQuad, kFaceCount>& to, std::array<double, kFaceCount>& area2,
                    std::array<std::array<int, 4>, kFaceCount>& edges) {
        for (int i = 0; i < count; ++i) {
            const FaceQuad& q = from[size_t(i)];
            const int a = q.face >> 1;
            glm::dvec2 c[4];
            for (int k = 0; k < 4; ++k)
                c[k] = p[size_t(q.corner[size_t(k)])];
            // A face seen nearly edge-on: its cells' rounded corners may turn it over.
            const double scale = glm::length(axisImage[size_t(kAxisU[a])]) *
                                 glm::length(axisImage[size_t(kAxisV[a])]);
            const double area = signedArea(c, 4);
            if (!(std::abs(area) > 1e-9 * scale))
                return false;
            // Its edges through the vertex where the side's quads meet first: a pixel of
            // another quad of the side fails there (the quad test is an AND: any order).
            FaceQuad r = q;
            int meet = 0;
            for (int b = 0; b < 3; ++b)
                for (int side = 0; side < 2; ++side)
                    if (facing.f[size_t(2 * b + side)] == facing.f[size_t(q.face)])
                        meet |= side << b;
            int order[4], n = 0;
            for (int pass = 0; pass < 2; ++pass)
                for (int k = 0; k < 4; ++k) {
                    const bool through =
                        q.edgeFrom[size_t(k)] == meet || q.edgeTo[size_t(k)] == meet;
                    if (through == (pass == 0))
                        order[n++] = k;
                }
            for (int k = 0; k < 4; ++k) {
                const size_t o = size_t(order[k]);
                r.edgeFrom[size_t(k)] = q.edgeFrom[o];
                r.edgeTo[size_t(k)] = q.edgeTo[o];
                r.inside[size_t(k)] = q.inside[o];
                r.owned[size_t(k)] = q.owned[o];
            }
            to[size_t(i)] = r;
            area2[size_t(i)] = cross2(c[2] - c[0], c[3] - c[1]);
            if (!((area2[size_t(i)] > 0.0) == (area > 0.0)))
                return false;
            for (int k = 0; k < 4; ++k)
                edges[size_t(i)][size_t(k)] =
                    canonicalEdge(r.edgeFrom[size_t(k)], r.edgeTo[size_t(k)]);
        }
        return true;
    };
    if (!take(fp.m_front, fp.m_frontCount, m_front, m_frontArea, m_frontEdge) ||
        !take(fp.m_back, fp.m_backCount, m_back, m_backArea, m_backEdge))
        return false;
    m_frontCount = fp.m_frontCount;
    m_backCount = fp.m_backCount;
    // Exclusive: every two quads of a side share an edge (the same canonical corners) with
    // opposite inside signs and exactly one owner.
    auto exclusiveSide = [](const std::array<FaceQuad, kFaceCount>& quads, int count) {
        for (int i = 0; i < count; ++i)
            for (int j = i + 1; j < count; ++j) {
                const FaceQuad &a = quads[size_t(i)], &b = quads[size_t(j)];
                bool split = false;
                for (int ka = 0; ka < 4; ++ka)
                    for (int kb = 0; kb < 4; ++kb)
                        split = split || (a.edgeFrom[size_t(ka)] == b.edgeFrom[size_t(kb)] &&
                                          a.edgeTo[size_t(ka)] == b.edgeTo[size_t(kb)] &&
                                          a.inside[size_t(ka)] == -b.inside[size_t(kb)] &&
                                          a.owned[size_t(ka)] != b.owned[size_t(kb)]);
                if (!split)
                    return false;
            }
        return true;
    };
    m_exclusive = exclusiveSide(m_front, m_frontCount) && exclusiveSide(m_back, m_backCount);
    m_usable = true;
    return true;
}

bool CellFootprint::buildFrom(const FootprintTemplate& t, const std::array<glm::dvec2, 8>& screen) {
    if (m_applied != &t) {
        m_front = t.m_front;
        m_back = t.m_back;
        m_frontCount = t.m_frontCount;
        m_backCount = t.m_backCount;
        m_applied = &t;
    }
    m_screen = screen;
    // The cell's 12 edges, canonical (lower corner to upper): build()'s edge vectors, bit for bit.
    std::array<glm::dvec2, 12> edge;
    for (int a = 0; a < 3; ++a)
        for (int m = 0; m < 4; ++m) {
            const int from = lowerCorner(a, m);
            edge[size_t(4 * a + m)] = screen[size_t(from | (1 << a))] - screen[size_t(from)];
        }
    auto place = [&](std::array<FaceQuad, kFaceCount>& quads, int count,
                     const std::array<double, kFaceCount>& area2,
                     const std::array<std::array<int, 4>, kFaceCount>& edges) {
        for (int i = 0; i < count; ++i) {
            FaceQuad& q = quads[size_t(i)];
            // The face as the template has it, within half its area (an orthographic view
            // projects every cell's face to the same parallelogram, up to rounding): else
            // rounding may have turned it over, and build() decides.
            const glm::dvec2 d0 = screen[size_t(q.corner[2])] - screen[size_t(q.corner[0])];
            const glm::dvec2 d1 = screen[size_t(q.corner[3])] - screen[size_t(q.corner[1])];
            const double a2 = area2[size_t(i)];
            if (!(std::abs(cross2(d0, d1) - a2) < 0.5 * std::abs(a2)))
                return false;
            for (int k = 0; k < 4; ++k) {
                const glm::dvec2 e = edge[size_t(edges[size_t(i)][size_t(k)])];
                q.edgeStart[size_t(k)] = screen[size_t(q.edgeFrom[size_t(k)])];
                q.insideVector[size_t(k)] = q.inside[size_t(k)] * e;
            }
        }
        return true;
    };
    if (!place(m_front, m_frontCount, t.m_frontArea, t.m_frontEdge) ||
        !place(m_back, m_backCount, t.m_backArea, t.m_backEdge)) {
        m_applied = nullptr;
        return false;
    }
    m_spansReady = false;
    return true;
}

void CellFootprint::buildSpans() const {
    for (int fi = 0; fi < m_frontCount; ++fi) {
        const FaceQuad& q = m_front[size_t(fi)];
        for (int k = 0; k < 4; ++k) {
            SpanEdge& e = m_span[size_t(4 * fi + k)];
            const glm::dvec2 pa = m_screen[size_t(q.corner[size_t(k)])];
            const glm::dvec2 pb = m_screen[size_t(q.corner[size_t((k + 1) % 4)])];
            e.a = pa;
            e.bx = pb.x;
            e.lo = std::min(pa.y, pb.y);
            e.hi = std::max(pa.y, pb.y);
            e.dx = pb.x - pa.x;
            e.dy = pb.y - pa.y;
        }
    }
    m_spansReady = true;
}

bool CellFootprint::silhouetteSpan(double yc, double band, double& xl, double& xr) const {
    if (!m_spansReady)
        buildSpans();
    // The front quads tile the silhouette: its x-range in the band is the range of their edges'
    // parts inside the band.
    const double y0 = yc - band, y1 = yc + band;
    xl = INFINITY;
    xr = -INFINITY;
    for (int i = 0; i < 4 * m_frontCount; ++i) {
        const SpanEdge& e = m_span[size_t(i)];
        if (e.hi < y0 || e.lo > y1)
            continue;
        if (e.hi - e.lo <= 1e-300) {
            xl = std::min(xl, std::min(e.a.x, e.bx));
            xr = std::max(xr, std::max(e.a.x, e.bx));
            continue;
        }
        // The edge's part with y in [y0, y1]: parameters where it enters and leaves.
        double t0 = (std::max(e.lo, y0) - e.a.y) / e.dy;
        double t1 = (std::min(e.hi, y1) - e.a.y) / e.dy;
        t0 = std::clamp(t0, 0.0, 1.0);
        t1 = std::clamp(t1, 0.0, 1.0);
        const double xa = e.a.x + e.dx * t0, xb = e.a.x + e.dx * t1;
        xl = std::min(xl, std::min(xa, xb));
        xr = std::max(xr, std::max(xa, xb));
    }
    return xl <= xr;
}

int CellFootprint::buildPolygons(std::array<FootprintPolygon, 9>& out) const {
    int n = 0;
    for (int fi = 0; fi < m_frontCount; ++fi) {
        const FaceQuad& f = m_front[size_t(fi)];
        if (!f.valid)
            continue;
        for (int bi = 0; bi < m_backCount; ++bi) {
            const FaceQuad& b = m_back[size_t(bi)];
            if (!b.valid)
                continue;
            // Sutherland–Hodgman: the front quad clipped by each edge line of the back quad
            // (inclusive, so polygons that only touch are kept as degenerate ones).
            std::array<glm::dvec2, 12> poly{}, next{};
            int count = 4;
            for (int k = 0; k < 4; ++k)
                poly[size_t(k)] = m_screen[size_t(f.corner[size_t(k)])];
            for (int c = 0; c < 4 && count > 0; ++c) {
                // The back quad's edges in its cyclic order (a template's quads test them in
                // another, FootprintTemplate::build): the clipping's rounding is the same.
                int k = 0;
                const int ca = b.corner[size_t(c)], cb = b.corner[size_t((c + 1) % 4)];
                while (k < 3 && !((b.edgeFrom[size_t(k)] == ca && b.edgeTo[size_t(k)] == cb) ||
                                  (b.edgeFrom[size_t(k)] == cb && b.edgeTo[size_t(k)] == ca)))
                    ++k;
                const glm::dvec2 a = m_screen[size_t(b.edgeFrom[size_t(k)])];
                const glm::dvec2 e = m_screen[size_t(b.edgeTo[size_t(k)])] - a;
                const double sgn = b.inside[size_t(k)];
                auto side = [&](glm::dvec2 p) { return sgn * cross2(e, p - a); };
                int m = 0;
                for (int i = 0; i < count; ++i) {
                    const glm::dvec2 p = poly[size_t(i)], q = poly[size_t((i + 1) % count)];
                    const double sp = side(p), sq = side(q);
                    if (sp >= 0.0 && m < 12)
                        next[size_t(m++)] = p;
                    if (((sp > 0.0 && sq < 0.0) || (sp < 0.0 && sq > 0.0)) && m < 12)
                        next[size_t(m++)] = p + (q - p) * (sp / (sp - sq));
                }
                poly = next;
                count = m;
            }
            if (count == 0)
                continue;
            FootprintPolygon& P = out[size_t(n++)];
            P.front = fi;
            P.back = bi;
            P.count = count;
            P.v = poly;
        }
    }
    return n;
}

} // namespace dvrx::projection
