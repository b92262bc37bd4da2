#pragma once
/// \file visibility_order.h
/// Visibility order of a grid's cells for the cell projector (SPEC §4 traversal "cell
/// projection").
///
/// Contract: front to back, a cell comes before every cell that some camera ray meets after it
/// (back to front: the reverse). On a regular grid this holds for a nested loop in which every
/// axis runs through its slabs by a per-axis key that never decreases along any camera ray:
///  - orthographic: the sign of the view direction on that axis (any order where it is 0: cells
///    that differ only on that axis never overlap on screen);
///  - perspective: the distance |i − e| in slabs from the slab e that holds the eye (e < 0 or
///    e ≥ n when the eye is outside the slab range; ties between the two sides of the eye do not
///    matter, no ray reaches both). A ray from the eye moves away from the eye's slab on every
///    axis, so this is correct also when the eye lies inside the slab range of one or two axes.
/// A lexicographic loop over such keys is a linear extension of "meets earlier on every axis".
/// The same keys order bricks of cells (brick index distance from the eye's brick), and cells
/// inside a brick by the cell keys, which keeps the global order valid.

#include <cstdint>
#include <functional>
#include <vector>

#include <glm/glm.hpp>

namespace dvrx {
class Grid;
}

namespace dvrx::projection {

enum class Order { FrontToBack, BackToFront };

/// Per-axis slab sequences of a visibility order.
class VisibilityOrder {
public:
    /// Orthographic view direction `dir` (world = relative: the grid is axis-aligned).
    static VisibilityOrder orthographic(glm::ivec3 cellDims, glm::dvec3 dir, Order order);
    /// Perspective eye relative to the grid origin. The eye's slab on each axis is found with
    /// the exact plane coordinates i·s used by every walk (half-open: an eye on plane i is in
    /// slab i).
    static VisibilityOrder perspective(const Grid& grid, glm::dvec3 eyeRel, Order order);

    glm::ivec3 cellDims() const { return m_dims; }
    /// Slab indices of axis a in visiting order (a permutation of 0 … n_a − 1).
    const std::vector<int>& axis(int a) const { return m_axis[a]; }
    /// The eye's slab on axis a (may be < 0 or ≥ n_a), or the orthographic sentinel.
    int eyeSlab(int a) const { return m_eyeSlab[a]; }

    /// Visit every cell in order.
    void forEachCell(const std::function<void(glm::ivec3)>& visit) const;

    /// Brick indices of axis a (bricks of `brickSize` cells) in visiting order.
    std::vector<int> brickAxis(int a, int brickSize) const;
    /// The slabs of axis a inside brick b, in visiting order.
    std::vector<int> slabsInBrick(int a, int b, int brickSize) const;

private:
    glm::ivec3 m_dims{0};
    std::vector<int> m_axis[3];
    int m_eyeSlab[3] = {0, 0, 0};
    bool m_reversed[3] = {false, false, false}; ///< back to front on this axis
};

/// Visit every cell of a grid with `cellDims` cells per axis in visibility order for the
/// orthographic view direction `dir`. An axis with dir = 0 is visited in increasing order
/// (any order is correct there: cells in one such row never overlap on screen).
void forEachCellOrthographic(glm::ivec3 cellDims, glm::dvec3 dir, Order order,
                             const std::function<void(glm::ivec3)>& visit);

} // namespace dvrx::projection
