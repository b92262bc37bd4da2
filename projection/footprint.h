#pragma once
/// \file footprint.h
/// A cell's footprint on the screen (internal to projection/, exposed for its tests): the 8
/// projected corners, the facing of its 6 faces, the projected front and back faces as quads
/// with an exact fill rule, and the ≤ 7 polygons where one front and one back face overlap.
///
/// Fill rule (docs/projection.md). A pixel centre c belongs to a projected face quad when, for
/// every edge, the edge function E(c) (evaluated with the edge's endpoints in canonical order,
/// lower vertex index first, so that every cell sharing the edge computes the same bits) is
/// strictly on the inside, or E(c) = 0 and the quad owns the edge:
///  - an edge between two faces of the same facing (inside the silhouette) belongs to the quad
///    on its positive side — exactly one of the two;
///  - a silhouette edge between a front and a back face belongs to neither: the ray only
///    touches the cell there;
///  - an edge on an edge-on face (the view runs inside the face's plane) belongs to the cell
///    that owns the face under the half-open convention of docs/conventions.md: the cell's lower
///    face, or its upper face on the volume's upper boundary.
/// The front quads of a cell tile its silhouette and so do the back quads, so each covered
/// pixel centre has exactly one (front, back) pair — its polygon.

#include <array>
#include <cstdint>

#include <glm/glm.hpp>

namespace dvrx::projection {

/// Faces are numbered 2·axis + side; side 0 is the lower face (coordinate i·s), 1 the upper.
inline constexpr int kFaceCount = 6;
enum class Facing : int8_t { Back = -1, EdgeOn = 0, Front = 1 };

/// The in-face axes of a face on axis a: u along (a + 1) % 3, v along (a + 2) % 3 (tables: the
/// per-fragment face lookups need no integer division).
inline constexpr int kAxisU[3] = {1, 2, 0}, kAxisV[3] = {2, 0, 1};

/// The corner of face (axis, side) at bilinear position (iu, iv) ∈ {0,1}², where u runs along
/// axis (a+1)%3 and v along (a+2)%3; corners are numbered ix + 2·iy + 4·iz.
constexpr int faceCorner(int axis, int side, int iu, int iv) {
    return (side << axis) | (iu << kAxisU[axis]) | (iv << kAxisV[axis]);
}

/// Per face (2·axis + side) its corners at (iu, iv) = (0,0) (1,0) (0,1) (1,1): faceCorner as a
/// table, for the per-fragment lookups.
inline constexpr std::array<std::array<int, 4>, kFaceCount> kFaceBilinearCorners = [] {
    std::array<std::array<int, 4>, kFaceCount> t{};
    for (int face = 0; face < kFaceCount; ++face) {
        const int a = face >> 1, s = face & 1;
        t[size_t(face)] = {faceCorner(a, s, 0, 0), faceCorner(a, s, 1, 0), faceCorner(a, s, 0, 1),
                           faceCorner(a, s, 1, 1)};
    }
    return t;
}();

struct FaceQuad {
    int face = -1;
    std::array<int, 4> corner{};             ///< cyclic: (0,0) (1,0) (1,1) (0,1) in (u, v)
    std::array<int, 4> edgeFrom{}, edgeTo{}; ///< canonical endpoints (corner ids) of each edge
    std::array<double, 4> inside{};          ///< +1 / −1: the sign of E on the inside of the edge
    std::array<bool, 4> owned{};             ///< whether E = 0 counts as inside
    /// Each edge's canonical start point, kept so that the per-pixel test does not gather it.
    std::array<glm::dvec2, 4> edgeStart{};
    /// inside[k]·(end − start) of each edge: E·inside in one step, the same bits as
    /// inside[k]·edge() (negating is exact).
    std::array<glm::dvec2, 4> insideVector{};
    bool valid = false; ///< false when the projection is degenerate
};

struct FootprintPolygon {
    int front = -1, back = -1; ///< indices into CellFootprint::front / back
    int count = 0;
    std::array<glm::dvec2, 12> v{};
};

/// How the cell's faces face the view, from the exact tests every walk uses.
struct FaceFacing {
    std::array<Facing, kFaceCount> f{};
};

class CellFootprint;

/// What every cell's footprint shares on an orthographic view where no face is edge-on: which
/// faces are front and back quads, their corners, canonical edges, inside signs and edge
/// ownership (docs/projection.md, "Footprint template"). Only the corners' screen positions,
/// and so the edge functions, differ from cell to cell; CellFootprint::buildFrom sets those.
/// The ownership of an edge between two faces of one facing follows build()'s perturbation
/// rule with the cell's exact projected axes (an edge's own axis gives exactly 0 there, where a
/// cell's rounded edge vector may give ±1e-16).
class FootprintTemplate {
public:
    /// `axisImage[a]`: the screen image of a cell's edge along axis a (the same for every cell of
    /// an orthographic view). False, and not usable(), where a face is edge-on or a projected
    /// face is within 1e-9 (relative) of degenerate: those views build every footprint in full.
    bool build(const FaceFacing& facing, const std::array<glm::dvec2, 3>& axisImage);
    bool usable() const { return m_usable; }
    /// No point lies in two front quads, nor in two back quads, of a footprint built from the
    /// template: every two front (back) quads share an edge with opposite inside signs and one
    /// owner, so its edge function has opposite signs (exact negation) in the two. Then the
    /// quad search may start anywhere (CellFootprint::frontFrom).
    bool exclusive() const { return m_exclusive; }
    /// The corners with the least x, least y, greatest x and greatest y (i = 0…3) on the screen:
    /// every cell's, up to rounding.
    int boxCorner(int i) const { return m_boxCorner[size_t(i)]; }

private:
    friend class CellFootprint;
    bool m_exclusive = false;
    std::array<int, 4> m_boxCorner{};
    std::array<FaceQuad, kFaceCount> m_front{}, m_back{};
    /// Per quad: twice its area (from the exact axes: (p2 − p0) × (p3 − p1)), and per edge the
    /// index (4·axis + the corner's other two bits) of its canonical cell edge.
    std::array<double, kFaceCount> m_frontArea{}, m_backArea{};
    std::array<std::array<int, 4>, kFaceCount> m_frontEdge{}, m_backEdge{};
    int m_frontCount = 0, m_backCount = 0;
    bool m_usable = false;
};

class CellFootprint {
public:
    /// `screen[n]` the projected corners; `facing` of the 6 faces; `ownsUpper[a]`: whether the
    /// cell is the last one on axis a (it then owns its upper face when that is edge-on).
    void build(const std::array<glm::dvec2, 8>& screen, const FaceFacing& facing,
               const std::array<bool, 3>& ownsUpper);
    /// The footprint of a cell whose faces face the view as the template's (an orthographic
    /// view): the template's quads with this cell's corners. False, leaving the footprint to
    /// build(), when one of the cell's projected faces has a different orientation (or none)
    /// after rounding than the template's.
    bool buildFrom(const FootprintTemplate& t, const std::array<glm::dvec2, 8>& screen);

    /// Index into front() of the front quad that holds pixel centre c, or −1.
    int frontAt(glm::dvec2 c) const { return find(m_front, m_frontCount, c); }
    int backAt(glm::dvec2 c) const { return find(m_back, m_backCount, c); }
    /// frontAt / backAt trying quad `hint` first: the same result where the footprint is
    /// exclusive() (a pixel's neighbour is usually in the same quad).
    int frontFrom(glm::dvec2 c, int hint) const { return findFrom(m_front, m_frontCount, c, hint); }
    int backFrom(glm::dvec2 c, int hint) const { return findFrom(m_back, m_backCount, c, hint); }
    /// Built from an exclusive template (FootprintTemplate::exclusive).
    bool exclusive() const { return m_applied && m_applied->exclusive(); }
    const FaceQuad& front(int i) const { return m_front[size_t(i)]; }
    const FaceQuad& back(int i) const { return m_back[size_t(i)]; }
    int frontCount() const { return m_frontCount; }
    int backCount() const { return m_backCount; }
    const std::array<glm::dvec2, 8>& screen() const { return m_screen; }

    /// The x-range [xl, xr] of the silhouette within the band |y − yc| ≤ band; false if empty.
    bool silhouetteSpan(double yc, double band, double& xl, double& xr) const;

    /// The ≤ 7 (at most 9 pairs are tried) polygons where a front and a back quad overlap
    /// (Sutherland–Hodgman clipping); built on demand (proj-gouraud and tests).
    int buildPolygons(std::array<FootprintPolygon, 9>& out) const;

    /// Edge function of corners (from, to) at c: (to − from) × (c − from).
    double edge(int from, int to, glm::dvec2 c) const {
        const glm::dvec2 a = m_screen[size_t(from)], b = m_screen[size_t(to)];
        return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    }
    bool insideQuad(const FaceQuad& q, glm::dvec2 c) const {
        if (!q.valid)
            return false;
        for (int k = 0; k < 4; ++k) {
            // inside·edge(edgeFrom, edgeTo, c) from the stored start and signed vector.
            const glm::dvec2 a = q.edgeStart[size_t(k)], d = q.insideVector[size_t(k)];
            const double e = d.x * (c.y - a.y) - d.y * (c.x - a.x);
            if (e > 0.0 || (e == 0.0 && q.owned[size_t(k)]))
                continue;
            return false;
        }
        return true;
    }

private:
    friend class FootprintTemplate;
    /// build() with `exactAxes` (the template's): the ownership rule's axes and edge directions.
    void buildImpl(const std::array<glm::dvec2, 8>& screen, const FaceFacing& facing,
                   const std::array<bool, 3>& ownsUpper, const glm::dvec2* exactAxes);
    int find(const std::array<FaceQuad, kFaceCount>& quads, int n, glm::dvec2 c) const {
        for (int i = 0; i < n; ++i)
            if (insideQuad(quads[size_t(i)], c))
                return i;
        return -1;
    }
    int findFrom(const std::array<FaceQuad, kFaceCount>& quads, int n, glm::dvec2 c,
                 int hint) const {
        if (insideQuad(quads[size_t(hint)], c))
            return hint;
        for (int i = 0; i < n; ++i)
            if (i != hint && insideQuad(quads[size_t(i)], c))
                return i;
        return -1;
    }
    /// The front quads' edges (corner k to k+1 of each, in order) for silhouetteSpan, with
    /// their y-range and differences (the same expressions, once per footprint).
    struct SpanEdge {
        glm::dvec2 a{0.0};
        double bx = 0, lo = 0, hi = 0, dx = 0, dy = 0;
    };
    /// Filled on the first silhouetteSpan() after build() (a cache: mutable).
    mutable std::array<SpanEdge, 4 * 3> m_span{};
    mutable bool m_spansReady = false;
    void buildSpans() const;

    std::array<glm::dvec2, 8> m_screen{};
    /// Up to 3 front faces; up to 5 back faces when the eye is level with the cell on two axes.
    std::array<FaceQuad, kFaceCount> m_front{}, m_back{};
    int m_frontCount = 0, m_backCount = 0;
    /// The template whose quads m_front / m_back hold (buildFrom copies them only when it
    /// changes); null after build().
    const FootprintTemplate* m_applied = nullptr;
};

} // namespace dvrx::projection
