#include "core/grid.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace dvrx {

Grid::Grid(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 origin, std::vector<float> values,
           GridProvenance provenance)
    : m_dims(dims), m_spacing(spacing), m_origin(origin), m_values(std::move(values)),
      m_provenance(std::move(provenance)) {
    DVRX_CHECK(dims.x >= 2 && dims.y >= 2 && dims.z >= 2);
    DVRX_CHECK_EQ(int64_t(m_values.size()), vertexCount());
}

glm::ivec3 Grid::cellCoords(int64_t id) const {
    const int64_t cx = m_dims.x - 1, cy = m_dims.y - 1;
    return {int(id % cx), int((id / cx) % cy), int(id / (cx * cy))};
}

double Grid::sampleRelative(glm::dvec3 relative) const {
    const glm::ivec3 c = cellContaining(relative);
    const glm::dvec3 local = relative / m_spacing - glm::dvec3(c);
    const auto u = std::clamp(local.x, 0.0, 1.0);
    const auto v = std::clamp(local.y, 0.0, 1.0);
    const auto w = std::clamp(local.z, 0.0, 1.0);
    return trilinear(corners<double>(c), u, v, w);
}

std::pair<float, float> Grid::valueRange() const {
    if (m_values.empty())
        return {0.0f, 0.0f};
    auto [lo, hi] = std::minmax_element(m_values.begin(), m_values.end());
    return {*lo, *hi};
}

} // namespace dvrx
