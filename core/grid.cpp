#include "core/grid.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace dvrx {

Grid::Grid(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 origin, std::vector<float> values,
           GridProvenance provenance)
    : Grid(dims, spacing, origin, VertexBox{glm::ivec3(0), dims}, std::move(values), {0.0f, 0.0f},
           std::move(provenance)) {
    m_range.reset();
}

Grid::Grid(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 origin, VertexBox stored,
           std::vector<float> values, std::pair<float, float> valueRange, GridProvenance provenance)
    : m_dims(dims), m_spacing(spacing), m_origin(origin), m_values(std::move(values)),
      m_stored(stored), m_range(valueRange), m_provenance(std::move(provenance)) {
    DVRX_CHECK(dims.x >= 2 && dims.y >= 2 && dims.z >= 2);
    for (int a = 0; a < 3; ++a)
        DVRX_CHECK(stored.lo[a] >= 0 && stored.lo[a] < stored.hi[a] && stored.hi[a] <= dims[a]);
    DVRX_CHECK_EQ(int64_t(m_values.size()), stored.count());
    m_rowStride = size_t(stored.hi.x - stored.lo.x);
    m_sliceStride = m_rowStride * size_t(stored.hi.y - stored.lo.y);
    m_base = size_t(stored.lo.x) + m_rowStride * size_t(stored.lo.y) +
             m_sliceStride * size_t(stored.lo.z);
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
    return m_range ? *m_range : storedValueRange();
}

std::pair<float, float> Grid::storedValueRange() const {
    if (m_values.empty())
        return {0.0f, 0.0f};
    auto [lo, hi] = std::minmax_element(m_values.begin(), m_values.end());
    return {*lo, *hi};
}

} // namespace dvrx
