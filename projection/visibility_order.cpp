#include "projection/visibility_order.h"

namespace dvrx::projection {

void forEachCellOrthographic(glm::ivec3 cellDims, glm::dvec3 dir, Order order,
                             const std::function<void(glm::ivec3)>& visit) {
    // Front to back along +dir: on an axis where the ray moves towards +, low indices are met
    // first. Back to front reverses every axis that matters.
    int start[3], step[3];
    for (int a = 0; a < 3; ++a) {
        bool increasing = dir[a] >= 0.0;
        if (order == Order::BackToFront && dir[a] != 0.0)
            increasing = !increasing;
        start[a] = increasing ? 0 : cellDims[a] - 1;
        step[a] = increasing ? 1 : -1;
    }
    for (int k = 0, z = start[2]; k < cellDims.z; ++k, z += step[2])
        for (int j = 0, y = start[1]; j < cellDims.y; ++j, y += step[1])
            for (int i = 0, x = start[0]; i < cellDims.x; ++i, x += step[0])
                visit({x, y, z});
}

} // namespace dvrx::projection
