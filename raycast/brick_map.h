#pragma once
/// \file brick_map.h
/// Empty-space skipping for the ray caster (internal to raycast/).
///
/// The cells are grouped into bricks of b³ cells, b = defaultBrickCells(grid) unless given (the
/// last brick per axis may be smaller). Each brick keeps the value range of all its vertices (its
/// boundary vertices included), computed once per grid. For a transfer function, a brick is
/// *non-empty* when TransferFunction::maxSigma over that range is > 0: conservative for trilinear
/// interpolation, which never leaves the range of its corners (Open VKL's macrocell value ranges).
/// The non-empty bricks are boxes of an Embree user geometry; a ray finds the next one through
/// Embree's BVH. Rebuilding for a new TF re-flags the bricks and rebuilds the BVH only.
///
/// Ownership: BrickMap owns its Embree device and scene; it keeps a reference to the grid,
/// which must outlive it. Queries are const and thread-safe.

#include <cstdint>
#include <memory>
#include <vector>

#include <glm/glm.hpp>

#include "core/grid.h"
#include "core/transfer_function.h"
#include "core/volume.h"

typedef struct RTCDeviceTy* RTCDevice;
typedef struct RTCSceneTy* RTCScene;

namespace dvrx::raycast {

struct BrickGeometryData;

/// Brick edge in cells, the measured choice (docs/raycast.md, "Empty-space skipping"): 2 for
/// grids of at most kSmallGridCells cells (64³; there the finer bricks skip a quarter of the
/// cells 4³ bricks walk, at ≤ 32 768 bricks), 4 above (on engine and bonsai 2³ bricks cost more
/// in Embree queries and BVH than they save).
inline constexpr int64_t kSmallGridCells = int64_t(1) << 18;
inline int defaultBrickCells(const Grid& grid) {
    return grid.cellCount() <= kSmallGridCells ? 2 : 4;
}

class BrickMap {
public:
    /// Compute the per-brick value ranges of `grid` (not yet flagged: call rebuild()).
    /// `brickCells` ≤ 0: defaultBrickCells(grid). With a cell `window` (core/volume.h) only the
    /// vertices of the window's cells are read: a brick's range is that of its part inside the
    /// window (a region grid stores no more), and a brick with no cell inside is not read; pass
    /// the same window to rebuild().
    explicit BrickMap(const Grid& grid, int brickCells = 0, int threads = 0,
                      const CellWindow& window = {});
    ~BrickMap();
    BrickMap(const BrickMap&) = delete;
    BrickMap& operator=(const BrickMap&) = delete;

    /// Flag the bricks that can be visible under `tf` and rebuild the Embree BVH over them.
    /// With a cell `window` (core/volume.h), a brick with no cell inside it is Empty and one
    /// that straddles its boundary is never Uniform (its cells outside are not composited).
    /// Returns the wall time of the rebuild in milliseconds.
    double rebuild(const TransferFunction& tf, int threads = 0, const CellWindow& window = {});

    /// True when every cell of the brick holding `cell` is transparent under the TF.
    bool cellEmpty(glm::ivec3 cell) const { return m_nonEmpty[flatIndex(brickOf(cell))] == 0; }

    /// What a brick holds under the TF: nothing visible (Empty), or visible values, all equal
    /// (Uniform: every vertex of the brick, its boundary included, has the same value, so the
    /// field is that constant in all its cells) or not (Varying).
    enum class State : uint8_t { Empty = 0, Varying = 1, Uniform = 2 };
    State cellState(glm::ivec3 cell) const { return State(m_nonEmpty[flatIndex(brickOf(cell))]); }
    /// The brick holding a cell. Asked once per cell step: a shift for power-of-two bricks
    /// (three integer divisions were a tenth of the walk).
    glm::ivec3 brickOf(glm::ivec3 cell) const {
        return m_brickShift >= 0 ? cell >> m_brickShift : cell / m_brickCells;
    }
    /// True when every brick is Varying (no empty and no uniform brick under the TF).
    bool allVarying() const { return !m_anyEmpty && !m_anyUniform; }
    /// Whether some brick is Empty / Uniform under the TF (without empty bricks a walk has
    /// nothing to skip, and need not ask).
    bool anyEmpty() const { return m_anyEmpty; }
    bool anyUniform() const { return m_anyUniform; }
    /// The value of a Uniform brick (its vertices' common value).
    double uniformValue(glm::ivec3 cell) const { return m_min[flatIndex(brickOf(cell))]; }
    /// Where the ray o + t·d (o relative to the grid origin) leaves the box of the brick holding
    /// `cell` going forward: the least crossing, with planeCrossingT, of the brick's far planes
    /// on the axes the ray moves along (+inf when it moves along none).
    double brickExit(glm::ivec3 cell, glm::dvec3 o, glm::dvec3 d) const;

    /// The earliest t ≥ tFrom at which the ray o + t·d (o relative to the grid origin) enters a
    /// non-empty brick whose exact float64 interval along the ray ends after tFrom + eps and
    /// starts before tTo; +inf when none. The value is computed with the walk's own plane
    /// crossing expression (planeCrossingT), so it is a cell boundary of the walk bit for bit.
    double nextNonEmpty(glm::dvec3 o, glm::dvec3 d, double tFrom, double tTo, double eps) const;

    size_t flatIndex(glm::ivec3 b) const {
        return size_t(b.x) + size_t(m_bricks.x) * (size_t(b.y) + size_t(m_bricks.y) * size_t(b.z));
    }
    int64_t brickCount() const { return int64_t(m_bricks.x) * m_bricks.y * m_bricks.z; }
    int64_t nonEmptyCount() const { return int64_t(m_nonEmptyList.size()); }
    /// Flat indices of the non-empty bricks, ascending.
    const std::vector<uint32_t>& nonEmptyBricks() const { return m_nonEmptyList; }
    /// Brick coordinates of a flat index.
    glm::ivec3 brickCoords(int64_t flat) const {
        return {int(flat % m_bricks.x), int((flat / m_bricks.x) % m_bricks.y),
                int(flat / (int64_t(m_bricks.x) * m_bricks.y))};
    }
    glm::ivec3 bricks() const { return m_bricks; }
    int brickCells() const { return m_brickCells; }
    /// Milliseconds spent on the value ranges in the constructor.
    double rangeMs() const { return m_rangeMs; }

    /// `count` non-empty bricks in a row along x from brick `first`: one Embree primitive.
    struct Run {
        uint32_t first = 0, count = 1;
    };
    /// The Embree primitives: the non-empty bricks merged into runs along x, ascending.
    const std::vector<Run>& runs() const { return m_runs; }

    /// Exact float64 interval [tEnter, tExit] of the ray in the box of a run of bricks (closed
    /// boxes; a single brick is a run of one). Returns false when the ray misses it.
    bool runInterval(Run run, glm::dvec3 o, glm::dvec3 d, double& tEnter, double& tExit) const;

private:
    const Grid& m_grid;
    int m_brickCells;
    int m_brickShift = -1; ///< log2(m_brickCells) when a power of two, else −1
    glm::ivec3 m_bricks{0};
    std::vector<float> m_min, m_max;              ///< per brick value range
    std::vector<uint8_t> m_nonEmpty;              ///< per brick State under the current TF
    std::vector<uint32_t> m_nonEmptyList;         ///< flat indices of the non-empty bricks
    std::vector<Run> m_runs;                      ///< the Embree primitives
    bool m_anyEmpty = true, m_anyUniform = false; ///< some brick is Empty / Uniform
    double m_rangeMs = 0;
    RTCDevice m_device = nullptr;
    RTCScene m_scene = nullptr;
    std::unique_ptr<BrickGeometryData> m_geometry; ///< user data of the Embree geometry
};

} // namespace dvrx::raycast
