#include "projection/visibility_order.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "core/grid.h"

namespace dvrx::projection {
namespace {

/// Slabs 0 … n−1 sorted front to back by their distance from slab `eye` (ties: lower first).
std::vector<int> slabsByDistance(int n, int eye) {
    std::vector<int> s(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i)
        s[size_t(i)] = i;
    std::stable_sort(s.begin(), s.end(),
                     [eye](int a, int b) { return std::abs(a - eye) < std::abs(b - eye); });
    return s;
}

/// Brick index of a slab, with slabs outside [0, n) mapped below / above every brick.
int brickOf(int slab, int n, int brickSize) {
    if (slab < 0)
        return -1;
    if (slab >= n)
        return (n + brickSize - 1) / brickSize;
    return slab / brickSize;
}

} // namespace

VisibilityOrder VisibilityOrder::orthographic(glm::ivec3 cellDims, glm::dvec3 dir, Order order) {
    VisibilityOrder v;
    v.m_dims = cellDims;
    for (int a = 0; a < 3; ++a) {
        // Rays move towards +a: every ray starts "below" slab 0.
        v.m_eyeSlab[a] = dir[a] >= 0.0 ? -1 : cellDims[a];
        v.m_axis[a] = slabsByDistance(cellDims[a], v.m_eyeSlab[a]);
        v.m_reversed[a] = order == Order::BackToFront && dir[a] != 0.0;
        if (v.m_reversed[a])
            std::reverse(v.m_axis[a].begin(), v.m_axis[a].end());
    }
    return v;
}

VisibilityOrder VisibilityOrder::perspective(const Grid& grid, glm::dvec3 eyeRel, Order order) {
    VisibilityOrder v;
    v.m_dims = grid.cellDims();
    for (int a = 0; a < 3; ++a) {
        const int n = v.m_dims[a];
        const double s = grid.spacing()[a];
        const double e = eyeRel[a];
        // Estimate, then correct with the exact plane coordinates i·s.
        double est = std::floor(e / s);
        est = std::clamp(est, -1.0, double(n));
        int k = int(est);
        while (k >= 0 && e < double(k) * s)
            --k;
        while (k < n && e >= double(k + 1) * s)
            ++k;
        v.m_eyeSlab[a] = k;
        v.m_axis[a] = slabsByDistance(n, k);
        v.m_reversed[a] = order == Order::BackToFront;
        if (v.m_reversed[a])
            std::reverse(v.m_axis[a].begin(), v.m_axis[a].end());
    }
    return v;
}

void VisibilityOrder::forEachCell(const std::function<void(glm::ivec3)>& visit) const {
    for (int z : m_axis[2])
        for (int y : m_axis[1])
            for (int x : m_axis[0])
                visit({x, y, z});
}

std::vector<int> VisibilityOrder::brickAxis(int a, int brickSize) const {
    const int n = m_dims[a];
    const int bricks = (n + brickSize - 1) / brickSize;
    const int eyeBrick = brickOf(m_eyeSlab[a], n, brickSize);
    std::vector<int> out(static_cast<size_t>(bricks));
    for (int b = 0; b < bricks; ++b)
        out[size_t(b)] = b;
    std::stable_sort(out.begin(), out.end(), [eyeBrick](int x, int y) {
        return std::abs(x - eyeBrick) < std::abs(y - eyeBrick);
    });
    if (m_reversed[a])
        std::reverse(out.begin(), out.end());
    return out;
}

std::vector<int> VisibilityOrder::slabsInBrick(int a, int b, int brickSize) const {
    std::vector<int> out;
    for (int slab : m_axis[a])
        if (slab / brickSize == b)
            out.push_back(slab);
    return out;
}

void forEachCellOrthographic(glm::ivec3 cellDims, glm::dvec3 dir, Order order,
                             const std::function<void(glm::ivec3)>& visit) {
    VisibilityOrder::orthographic(cellDims, dir, order).forEachCell(visit);
}

} // namespace dvrx::projection
