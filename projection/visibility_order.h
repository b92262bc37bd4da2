#pragma once
/// \file visibility_order.h
/// Visibility order of a grid's cells for the cell projector (SPEC §4 traversal "cell
/// projection"). Orthographic: a loop order from the signs of the view direction, so that a
/// cell is visited before every cell it can occlude (front to back) or after (back to front).

#include <cstdint>
#include <functional>

#include <glm/glm.hpp>

namespace dvrx::projection {

enum class Order { FrontToBack, BackToFront };

/// Visit every cell of a grid with `cellDims` cells per axis in visibility order for the
/// orthographic view direction `dir`. An axis with dir = 0 is visited in increasing order
/// (any order is correct there: cells in one such row never overlap on screen).
void forEachCellOrthographic(glm::ivec3 cellDims, glm::dvec3 dir, Order order,
                             const std::function<void(glm::ivec3)>& visit);

} // namespace dvrx::projection
