#include "mpi/decomposition.h"

#include "core/error.h"

#include <algorithm>

namespace dvrx::mpi {
namespace {

int build(Decomposition& d, glm::ivec3 lo, glm::ivec3 hi, int firstRegion, int n) {
    const int index = int(d.nodes.size());
    d.nodes.emplace_back();
    if (n == 1) {
        d.nodes[size_t(index)].region = firstRegion;
        d.regions[size_t(firstRegion)] = CellWindow{lo, hi};
        return index;
    }
    const glm::ivec3 extent = hi - lo;
    int axis = 0;
    for (int a = 1; a < 3; ++a)
        if (extent[a] > extent[axis])
            axis = a;
    const int nLow = n / 2;
    const int plane = lo[axis] + int(int64_t(extent[axis]) * nLow / n);
    glm::ivec3 lowHi = hi, highLo = lo;
    lowHi[axis] = plane;
    highLo[axis] = plane;
    const int low = build(d, lo, lowHi, firstRegion, nLow);
    const int high = build(d, highLo, hi, firstRegion + nLow, n - nLow);
    KdNode& node = d.nodes[size_t(index)];
    node.axis = axis;
    node.plane = plane;
    node.low = low;
    node.high = high;
    return index;
}

} // namespace

Decomposition decompose(glm::ivec3 cellDims, int n) {
    DVRX_CHECK(n >= 1);
    Decomposition d;
    d.regions.resize(size_t(n));
    d.nodes.reserve(size_t(2 * n));
    build(d, glm::ivec3(0), cellDims, 0, n);
    return d;
}

std::vector<int> Decomposition::visibilityOrder(const Grid& grid, const Camera& camera) const {
    std::vector<int> order;
    order.reserve(regions.size());
    const bool perspective = camera.projection() == Projection::Perspective;
    auto visit = [&](auto&& self, int index) -> void {
        const KdNode& node = nodes[size_t(index)];
        if (node.region >= 0) {
            order.push_back(node.region);
            return;
        }
        bool lowFirst;
        if (perspective)
            lowFirst = camera.eye()[node.axis] <
                       grid.origin()[node.axis] + double(node.plane) * grid.spacing()[node.axis];
        else
            lowFirst = camera.forward()[node.axis] >= 0.0;
        self(self, lowFirst ? node.low : node.high);
        self(self, lowFirst ? node.high : node.low);
    };
    visit(visit, 0);
    return order;
}

void overInto(const float* front, float* back, size_t pixels) {
    for (size_t i = 0; i < pixels; ++i, front += 4, back += 4) {
        const double t = 1.0 - double(front[3]);
        for (int c = 0; c < 4; ++c)
            back[c] = float(double(front[c]) + t * double(back[c]));
    }
}

namespace {
const char* const kRgbaNames[4] = {"R", "G", "B", "A"};
}

std::vector<float> interleavedRgba(const LayeredImage& image) {
    const size_t n = image.pixelCount();
    std::vector<float> out(4 * n);
    for (int c = 0; c < 4; ++c) {
        const std::vector<float>& ch = image.channel(kRgbaNames[c]);
        for (size_t i = 0; i < n; ++i)
            out[4 * i + size_t(c)] = ch[i];
    }
    return out;
}

LayeredImage rgbaImage(const std::vector<float>& rgba, int width, int height) {
    LayeredImage out(width, height);
    const size_t n = out.pixelCount();
    for (int c = 0; c < 4; ++c) {
        std::vector<float>& ch = out.addChannel(kRgbaNames[c]);
        for (size_t i = 0; i < n; ++i)
            ch[i] = rgba[4 * i + size_t(c)];
    }
    return out;
}

void frontInto(const double* front, double* back, size_t pixels) {
    for (size_t i = 0; i < pixels; ++i, front += 2, back += 2) {
        const double t = 1.0 - front[0];
        back[0] = front[0] + t * back[0];
        back[1] = front[1] + t * back[1];
    }
}

std::vector<float> metricRecords(const LayeredImage& image, const MetricSet& set) {
    const size_t n = image.pixelCount();
    std::vector<float> out(size_t(kMetricCount) * n, 0.0f);
    for (Metric m : set.list()) {
        const std::vector<float>& ch = image.channel(metricChannel(m));
        for (size_t i = 0; i < n; ++i)
            out[size_t(kMetricCount) * i + size_t(m)] = ch[i];
    }
    return out;
}

void addMetricChannels(LayeredImage& image, const std::vector<float>& records,
                       const MetricSet& set) {
    const size_t n = image.pixelCount();
    for (Metric m : set.list()) {
        std::vector<float>& ch = image.addChannel(metricChannel(m));
        for (size_t i = 0; i < n; ++i)
            ch[i] = records[size_t(kMetricCount) * i + size_t(m)];
    }
}

void metricsInto(const float* front, float* back, size_t pixels) {
    auto at = [](const float* r, Metric m) { return r[size_t(m)]; };
    for (size_t i = 0; i < pixels; ++i, front += kMetricCount, back += kMetricCount) {
        if (!(at(front, Metric::NCells) > 0.0f))
            continue; // the front region has no cell on this ray
        if (!(at(back, Metric::NCells) > 0.0f)) {
            std::copy(front, front + kMetricCount, back);
            continue;
        }
        float* b = back;
        b[size_t(Metric::NCells)] += at(front, Metric::NCells);
        b[size_t(Metric::NSamples)] += at(front, Metric::NSamples);
        b[size_t(Metric::Reached)] = std::max(at(front, Metric::Reached), at(b, Metric::Reached));
        b[size_t(Metric::VMin)] = std::min(at(front, Metric::VMin), at(b, Metric::VMin));
        b[size_t(Metric::VMax)] = std::max(at(front, Metric::VMax), at(b, Metric::VMax));
        if (at(front, Metric::First) >= 0.0f)
            b[size_t(Metric::First)] = at(front, Metric::First);
        // vdist and pdepth: the back region's (the last one with cells).
    }
}

int64_t windowCells(const CellWindow& w) {
    const glm::ivec3 e = glm::max(w.hi - w.lo, glm::ivec3(0));
    return int64_t(e.x) * e.y * e.z;
}

} // namespace dvrx::mpi
