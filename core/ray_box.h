#pragma once
/// \file ray_box.h
/// Clipping a ray to the vertex bounding box — one implementation for every traversal, so all
/// algorithms agree on where a ray enters and leaves the volume.

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/glm.hpp>

namespace dvrx {

/// Clip o + t·d (o relative to the grid origin) to the closed box [0, upper] and t ≥ 0 by the
/// slab method. A direction component that is exactly 0 keeps the ray inside that slab iff
/// lo ≤ o ≤ hi (closed slabs). Returns false for a miss; [t0, t1] may have zero length when
/// the ray only touches the box.
inline bool clipRayToBox(glm::dvec3 o, glm::dvec3 d, glm::dvec3 upper, double& t0, double& t1) {
    t0 = 0.0;
    t1 = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {
        if (d[a] == 0.0) {
            if (!(o[a] >= 0.0 && o[a] <= upper[a]))
                return false;
            continue;
        }
        double ta = (0.0 - o[a]) / d[a];
        double tb = (upper[a] - o[a]) / d[a];
        if (ta > tb)
            std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
    }
    return t1 >= t0 && std::isfinite(t1);
}

} // namespace dvrx
