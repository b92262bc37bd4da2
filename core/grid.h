#pragma once
/// \file grid.h
/// The regular grid of SPEC §1: scalar samples at vertices, cells between them, the trilinear
/// interpolant inside a cell and the bilinear one on a face.
///
/// Spaces: *world* coordinates are `origin + (i·sx, j·sy, k·sz)`; *local* coordinates of a cell
/// are (u, v, w) in [0, 1]³ measured from its lowest vertex. Renderers that use float32 geometry
/// work relative to `origin` (SPEC §4 Precision), never in world coordinates.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include "core/error.h"

namespace dvrx {

/// Where a grid came from: shown in EXR headers and reports so a run can be reproduced.
struct GridProvenance {
    std::string source; ///< file path or "generator:<name>"
    std::string sha256; ///< SHA-256 of the raw payload as read (before conversion to float)
    std::string dtype;  ///< stored type on input (uint8, uint16, int16, float32, float64)
};

/// Corner values of one cell in the order c[ix + 2·iy + 4·iz], ix,iy,iz ∈ {0,1}.
template <class T> using CellCorners = std::array<T, 8>;

/// The trilinear interpolant of eight corner values at local (u, v, w) ∈ [0,1]³.
template <class T> inline T trilinear(const CellCorners<T>& c, T u, T v, T w) {
    const T c00 = c[0] + (c[1] - c[0]) * u;
    const T c10 = c[2] + (c[3] - c[2]) * u;
    const T c01 = c[4] + (c[5] - c[4]) * u;
    const T c11 = c[6] + (c[7] - c[6]) * u;
    const T c0 = c00 + (c10 - c00) * v;
    const T c1 = c01 + (c11 - c01) * v;
    return c0 + (c1 - c0) * w;
}

/// The bilinear interpolant of four face corner values c[iu + 2·iv] at (u, v) ∈ [0,1]².
template <class T> inline T bilinear(const std::array<T, 4>& c, T u, T v) {
    const T c0 = c[0] + (c[1] - c[0]) * u;
    const T c1 = c[2] + (c[3] - c[2]) * u;
    return c0 + (c1 - c0) * v;
}

/// A box of vertices [lo, hi) of a grid (vertex indices per axis).
struct VertexBox {
    glm::ivec3 lo{0}, hi{0};
    glm::ivec3 dims() const { return hi - lo; }
    int64_t count() const { return int64_t(hi.x - lo.x) * (hi.y - lo.y) * (hi.z - lo.z); }
    bool contains(int i, int j, int k) const {
        return i >= lo.x && j >= lo.y && k >= lo.z && i < hi.x && j < hi.y && k < hi.z;
    }
    bool operator==(const VertexBox&) const = default;
};

/// A regular grid of float32 vertex samples. Immutable once built; cheap to share by reference.
///
/// A grid may store only a box of its vertices (a *region grid*, read by one rank of a
/// distributed render, docs/distributed.md): dims(), cellId(), origin, spacing and every
/// geometric query stay those of the whole volume, vertices keep their global indices, and
/// value(), corners() and vertexIndex() address the stored box (its values and strides). Reading
/// a vertex outside the box is a bug (DVRX_DCHECK in debug builds); a renderer given a region
/// grid must be given a cell window whose cells' vertices lie inside it (core/volume.h).
class Grid {
public:
    Grid() = default;
    /// `values` holds nx·ny·nz samples, x fastest. Dims ≥ 2 and spacing > 0 are checked by the
    /// readers (InputError); here they are invariants.
    Grid(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 origin, std::vector<float> values,
         GridProvenance provenance = {});
    /// A region grid: `values` holds the vertices of `stored` only (x fastest), a box inside
    /// [0, dims); `valueRange` is the whole volume's (what valueRange() reports).
    Grid(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 origin, VertexBox stored,
         std::vector<float> values, std::pair<float, float> valueRange,
         GridProvenance provenance = {});

    glm::ivec3 dims() const { return m_dims; }
    glm::ivec3 cellDims() const { return m_dims - 1; }
    glm::dvec3 spacing() const { return m_spacing; }
    glm::dvec3 origin() const { return m_origin; }
    const GridProvenance& provenance() const { return m_provenance; }
    void setProvenance(GridProvenance p) { m_provenance = std::move(p); }
    /// Replace spacing / origin (scene overrides of SPEC §9).
    void setSpacing(glm::dvec3 s) { m_spacing = s; }
    void setOrigin(glm::dvec3 o) { m_origin = o; }

    int64_t vertexCount() const { return int64_t(m_dims.x) * m_dims.y * m_dims.z; }
    int64_t cellCount() const { return int64_t(m_dims.x - 1) * (m_dims.y - 1) * (m_dims.z - 1); }
    /// The stored samples: every vertex's (x fastest), or the stored box's for a region grid.
    const std::vector<float>& values() const { return m_values; }
    /// The box of vertices held: [0, dims) unless a region grid.
    const VertexBox& storedBox() const { return m_stored; }
    /// True when every vertex is stored (not a region grid).
    bool storesAll() const { return m_stored.lo == glm::ivec3(0) && m_stored.hi == m_dims; }
    /// Strides of values() between rows (j) and slices (k).
    size_t rowStride() const { return m_rowStride; }
    size_t sliceStride() const { return m_sliceStride; }

    /// Index into values() of the vertex with global indices (i, j, k), which must lie in the
    /// stored box. One subtraction more than a whole grid's index (unsigned, wraps as intended).
    size_t vertexIndex(int i, int j, int k) const {
        DVRX_DCHECK(m_stored.contains(i, j, k));
        return size_t(i) + m_rowStride * size_t(j) + m_sliceStride * size_t(k) - m_base;
    }
    float value(int i, int j, int k) const { return m_values[vertexIndex(i, j, k)]; }

    /// SPEC §1: cell id = i + (nx−1)·(j + (ny−1)·k).
    int64_t cellId(int i, int j, int k) const {
        return int64_t(i) + int64_t(m_dims.x - 1) * (int64_t(j) + int64_t(m_dims.y - 1) * k);
    }
    int64_t cellId(glm::ivec3 c) const { return cellId(c.x, c.y, c.z); }
    glm::ivec3 cellCoords(int64_t id) const;

    /// Corner values of cell (i,j,k), c[ix + 2·iy + 4·iz].
    template <class T = double> CellCorners<T> corners(glm::ivec3 cell) const {
        // One index and three strides (asked once per cell or sample by the ray caster).
        DVRX_DCHECK(m_stored.contains(cell.x + 1, cell.y + 1, cell.z + 1));
        const float* v = m_values.data() + vertexIndex(cell.x, cell.y, cell.z);
        const size_t sy = m_rowStride, sz = m_sliceStride;
        return {T(v[0]),  T(v[1]),      T(v[sy]),      T(v[sy + 1]),
                T(v[sz]), T(v[sz + 1]), T(v[sz + sy]), T(v[sz + sy + 1])};
    }

    /// World-space bounds of the vertex bounding box.
    glm::dvec3 boundsLower() const { return m_origin; }
    glm::dvec3 boundsUpper() const { return m_origin + glm::dvec3(m_dims - 1) * m_spacing; }

    /// The cell containing a point given relative to the origin (world − origin), with the
    /// half-open tie convention of docs/conventions.md: a point exactly on the plane between
    /// cells i−1 and i belongs to cell i; points on the upper boundary belong to the last cell.
    glm::ivec3 cellContaining(glm::dvec3 relative) const {
        // Inline: the ray caster asks once per cell step.
        const glm::dvec3 f = glm::floor(relative / m_spacing);
        const glm::dvec3 hi = glm::dvec3(m_dims - 2);
        return glm::ivec3(glm::clamp(f, glm::dvec3(0.0), hi));
    }

    /// The cell a ray with direction `dir` is in just after the point with index coordinates `g`
    /// ((world − origin) / spacing): floor going +, ceil − 1 going − on each axis, so that on a
    /// face it is the cell the ray enters there (the walk's half-open convention); clamped.
    glm::ivec3 cellEntered(glm::dvec3 g, glm::dvec3 dir) const {
        glm::ivec3 cell;
        for (int a = 0; a < 3; ++a) {
            const double f = std::floor(g[a]);
            const int i = int(f) - (dir[a] < 0.0 && f == g[a] ? 1 : 0);
            cell[a] = std::clamp(i, 0, m_dims[a] - 2);
        }
        return cell;
    }

    /// Trilinear value at a point relative to the origin (clamped to the box).
    double sampleRelative(glm::dvec3 relative) const;
    double sampleWorld(glm::dvec3 world) const { return sampleRelative(world - m_origin); }

    /// Smallest and largest sample over all vertices of the volume (for a region grid: the
    /// whole volume's, given when it was built, not its box's).
    std::pair<float, float> valueRange() const;
    /// A region grid's whole-volume range (what the readers of every region found together).
    void setValueRange(std::pair<float, float> range) { m_range = range; }
    /// Smallest and largest sample over the stored vertices.
    std::pair<float, float> storedValueRange() const;

private:
    glm::ivec3 m_dims{0};
    glm::dvec3 m_spacing{1.0};
    glm::dvec3 m_origin{0.0};
    std::vector<float> m_values;
    VertexBox m_stored;
    size_t m_rowStride = 0, m_sliceStride = 0;
    size_t m_base = 0; ///< lo.x + rowStride·lo.y + sliceStride·lo.z of the stored box
    std::optional<std::pair<float, float>> m_range; ///< a region grid's whole-volume range
    GridProvenance m_provenance;
};

} // namespace dvrx
