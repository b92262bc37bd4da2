#pragma once
// The regular models' per-ray helpers, shared by RayCaster::traceSamples (ray_caster.cpp) and
// the dense loop (sample_pairs.cpp): the cell of each sample followed plane by plane, and one
// cell's trilinear interpolant. Internal to raycast/.

#include <cstdint>
#include <cstring>

#include <glm/glm.hpp>

#include "core/grid.h"
#include "raycast/infinity.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace dvrx::raycast::detail {

/// The cell of each regular sample along one ray, followed plane by plane: per axis the t at
/// which the ray leaves the current cell (planeCrossingT of the plane ahead, the walk's own
/// boundaries), so a sample moves on to the next cell when its point reaches that t — the
/// walk's ownership rule, tIn ≤ t < tOut — with one comparison per sample instead of a floor
/// per axis. restart() places it at a point from its coordinates (floor going +, ceil − 1
/// going −: Grid::cellEntered). It also keeps the cell's lowest vertex index and the local
/// coordinates' base oIndex − cell, updated on the axis crossed only.
class SampleCells {
public:
    SampleCells(const Grid& grid, glm::dvec3 o, glm::dvec3 d, glm::dvec3 oIndex)
        : m_grid(grid), m_d(d) {
        const int64_t stride[3] = {1, int64_t(grid.dims().x),
                                   int64_t(grid.dims().x) * int64_t(grid.dims().y)};
        for (int a = 0; a < 3; ++a) {
            const int step = d[a] > 0.0 ? 1 : (d[a] < 0.0 ? -1 : 0);
            m_step[a] = step;
            m_ahead[a] = step > 0 ? 1 : 0;
            // Interior planes 1 … n−2 only (none on an axis the ray does not cross).
            m_planeLo[a] = 1;
            m_planeHi[a] = step != 0 ? grid.dims()[a] - 2 : 0;
            m_vertexStep[a] = step * stride[a];
            m_o[a] = o[a];
            m_dir[a] = d[a];
            m_spacing[a] = grid.spacing()[a];
            m_oIndex[a] = oIndex[a];
        }
    }
    void restart(glm::dvec3 g) {
        const glm::ivec3 c = m_grid.cellEntered(g, m_d);
        vertex = int64_t(m_grid.vertexIndex(c.x, c.y, c.z));
        for (int a = 0; a < 3; ++a) {
            m_cell[a] = c[a];
            m_base[a] = m_oIndex[a] - double(c[a]);
            m_next[a] = crossing(a);
        }
        base = glm::dvec3(m_base[0], m_base[1], m_base[2]);
        updateMin();
    }
    /// Move to the cell owning a sample at t (≥ the last one); true when the cell changed.
    /// The crossed planes are taken in order of t, the nearest first (per axis the same planes
    /// as crossing each axis in turn, so the same cell).
    bool moveTo(double t) {
        if (!(t >= m_nextMin))
            return false;
        cross(t);
        return true;
    }
    /// moveTo with the crossing loop inline (for the dense loop).
    [[gnu::always_inline]] bool moveToInline(double t) {
        if (!(t >= m_nextMin))
            return false;
        crossInline(t);
        return true;
    }
    glm::ivec3 cell() const { return {m_cell[0], m_cell[1], m_cell[2]}; }
    /// t where the ray leaves the cell across axis a's plane ahead (+inf: none ahead).
    double crossingAhead(int a) const { return m_next[a]; }
    int64_t vertex = 0;   ///< Grid::vertexIndex(cell())
    glm::dvec3 base{0.0}; ///< oIndex − cell()

private:
    /// The planes up to t (out of line: the per-sample test stays small).
    [[gnu::noinline]] void cross(double t) { crossInline(t); }
    [[gnu::always_inline]] void crossInline(double t) {
        do {
            const int a = m_minAxis;
            m_cell[a] += m_step[a];
            vertex += m_vertexStep[a];
            m_base[a] = m_oIndex[a] - double(m_cell[a]);
            m_next[a] = crossing(a);
            updateMin();
        } while (t >= m_nextMin);
        base = glm::dvec3(m_base[0], m_base[1], m_base[2]);
    }
    void updateMin() {
        int a = m_next[1] < m_next[0] ? 1 : 0;
        if (m_next[2] < m_next[a])
            a = 2;
        m_minAxis = a;
        m_nextMin = m_next[a];
    }
    /// The crossing of the interior plane ahead of the cell on axis a (+inf: none ahead):
    /// planeCrossingT's expression.
    double crossing(int a) const {
        const int plane = m_cell[a] + m_ahead[a];
        return plane >= m_planeLo[a] && plane <= m_planeHi[a]
                   ? (double(plane) * m_spacing[a] - m_o[a]) / m_dir[a]
                   : kInf;
    }
    const Grid& m_grid;
    glm::dvec3 m_d;
    // Per axis, as plain arrays (indexed by a run-time axis).
    int m_cell[3] = {0, 0, 0}, m_step[3] = {0, 0, 0}, m_ahead[3] = {0, 0, 0};
    int m_planeLo[3] = {1, 1, 1}, m_planeHi[3] = {0, 0, 0};
    int64_t m_vertexStep[3] = {0, 0, 0};
    double m_o[3] = {0, 0, 0}, m_dir[3] = {0, 0, 0}, m_spacing[3] = {0, 0, 0};
    double m_oIndex[3] = {0, 0, 0}, m_base[3] = {0, 0, 0};
    double m_next[3] = {kInf, kInf, kInf};
    double m_nextMin = kInf;
    int m_minAxis = 0;
};

/// One cell's trilinear interpolant for the samples inside it: trilinear() (core/grid.h) with
/// the corner differences of its first level taken once per cell, and on x86-64 two of its
/// lerps at a time in SSE2 lanes — the same operations on the same operands in the same order,
/// so the same bits. p: the local coordinates, clamped to [0, 1]³ (also the same bits as
/// glm::clamp for the finite values they are).
class CellInterpolant {
public:
    /// The cell whose lowest vertex is at `v` (rows `sy`, slices `sz` floats apart), with
    /// base = o/s − cell: Grid::corners' values, converted to double.
    void set(const float* v, size_t sy, size_t sz, glm::dvec3 base) {
#if defined(__SSE2__)
        auto pair = [](const float* f) { // (f[0], f[1]) as doubles
            double bits;                 // the two floats' 8 bytes, loaded unaligned
            std::memcpy(&bits, f, sizeof bits);
            return _mm_cvtps_pd(_mm_castpd_ps(_mm_set_sd(bits)));
        };
        const __m128d c01 = pair(v), c23 = pair(v + sy), c45 = pair(v + sz),
                      c67 = pair(v + sz + sy);
        m_a0 = _mm_unpacklo_pd(c01, c45); // (c0, c4)
        m_d0 = _mm_sub_pd(_mm_unpackhi_pd(c01, c45), m_a0);
        m_a1 = _mm_unpacklo_pd(c23, c67); // (c2, c6)
        m_d1 = _mm_sub_pd(_mm_unpackhi_pd(c23, c67), m_a1);
        m_baseXY = _mm_set_pd(base.y, base.x);
        m_baseZ = _mm_set_sd(base.z);
#else
        m_c = {double(v[0]),  double(v[1]),      double(v[sy]),      double(v[sy + 1]),
               double(v[sz]), double(v[sz + 1]), double(v[sz + sy]), double(v[sz + sy + 1])};
        m_base = base;
#endif
    }
    void setDirection(glm::dvec3 dIndex) {
#if defined(__SSE2__)
        m_dXY = _mm_set_pd(dIndex.y, dIndex.x);
        m_dZ = _mm_set_sd(dIndex.z);
#else
        m_d = dIndex;
#endif
    }
    /// The value at the sample point t: local p = clamp(base + dIndex·t, 0, 1).
    double at(double t) const {
        glm::dvec3 p;
        return at(t, p);
    }
    double at(double t, glm::dvec3& p) const {
#if defined(__SSE2__)
        const __m128d zero = _mm_setzero_pd(), one = _mm_set1_pd(1.0), tt = _mm_set1_pd(t);
        const __m128d xy =
            _mm_min_pd(_mm_max_pd(_mm_add_pd(m_baseXY, _mm_mul_pd(m_dXY, tt)), zero), one);
        const __m128d z =
            _mm_min_sd(_mm_max_sd(_mm_add_sd(m_baseZ, _mm_mul_sd(m_dZ, tt)), zero), one);
        const __m128d uu = _mm_unpacklo_pd(xy, xy), vv = _mm_unpackhi_pd(xy, xy);
        const __m128d lo = _mm_add_pd(m_a0, _mm_mul_pd(m_d0, uu));            // (c00, c01)
        const __m128d hi = _mm_add_pd(m_a1, _mm_mul_pd(m_d1, uu));            // (c10, c11)
        const __m128d r = _mm_add_pd(lo, _mm_mul_pd(_mm_sub_pd(hi, lo), vv)); // (c0, c1)
        const double r0 = _mm_cvtsd_f64(r), r1 = _mm_cvtsd_f64(_mm_unpackhi_pd(r, r));
        const double w = _mm_cvtsd_f64(z);
        p = glm::dvec3(_mm_cvtsd_f64(xy), _mm_cvtsd_f64(vv), w);
        return r0 + (r1 - r0) * w;
#else
        p = glm::clamp(m_base + m_d * t, glm::dvec3(0.0), glm::dvec3(1.0));
        return trilinear(m_c, p.x, p.y, p.z);
#endif
    }

private:
#if defined(__SSE2__)
    __m128d m_a0, m_d0, m_a1, m_d1, m_baseXY, m_baseZ, m_dXY, m_dZ;
#else
    CellCorners<double> m_c{};
    glm::dvec3 m_base{0.0}, m_d{0.0};
#endif
};

} // namespace dvrx::raycast::detail
