#pragma once
/// \file volume.h
/// What a renderer reads of a scene: the grid and the transfer function. A view: the caller owns
/// both and keeps them alive for the render (io/scene.h's Scene::volume() makes one).

#include <limits>

#include <glm/glm.hpp>

#include "core/grid.h"
#include "core/transfer_function.h"

namespace dvrx {

/// A box of cells [lo, hi) of the grid (cell indices per axis). A renderer given a window
/// composites only the segments of the cells inside it, walking and sampling the whole grid as
/// always (ray entry, plane crossings and regular sample positions come from the global box,
/// origin and indices), so that each segment it keeps is the one a render of the whole grid
/// makes: the partial (C, A) of one region of a decomposition (mpi/, docs/distributed.md).
/// The default window holds every cell.
struct CellWindow {
    glm::ivec3 lo{0};
    glm::ivec3 hi{std::numeric_limits<int>::max()};
    bool contains(glm::ivec3 c) const {
        return c.x >= lo.x && c.y >= lo.y && c.z >= lo.z && c.x < hi.x && c.y < hi.y && c.z < hi.z;
    }
    /// True when no cell of `grid` lies outside.
    bool coversAll(const Grid& grid) const {
        const glm::ivec3 n = grid.cellDims();
        return lo.x <= 0 && lo.y <= 0 && lo.z <= 0 && hi.x >= n.x && hi.y >= n.y && hi.z >= n.z;
    }
    /// True when some cell of the box [boxLo, boxHi) lies inside.
    bool meets(glm::ivec3 boxLo, glm::ivec3 boxHi) const {
        return boxLo.x < hi.x && boxLo.y < hi.y && boxLo.z < hi.z && lo.x < boxHi.x &&
               lo.y < boxHi.y && lo.z < boxHi.z;
    }
};

struct Volume {
    const Grid& grid;
    const TransferFunction& tf;
    CellWindow window{}; ///< the cells whose segments are composited (default: all)
};

} // namespace dvrx
