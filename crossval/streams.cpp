#include "crossval/streams.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace dvrx::crossval {

namespace {
/// Fixed-point scale of the contribution volume: w ∈ [0, 1] per pixel, so 2⁴⁰ leaves room for
/// 2²³ pixels per cell in an int64 and resolves 1e-12.
constexpr double kFixedScale = 1099511627776.0; // 2^40

void sortByDepth(std::vector<Segment>& list) {
    std::stable_sort(list.begin(), list.end(),
                     [](const Segment& a, const Segment& b) { return a.tIn < b.tIn; });
}
} // namespace

int64_t RayBasis::segmentCount() const {
    int64_t n = 0;
    for (const auto& p : pixels)
        n += int64_t(p.size());
    return n;
}

RayBasis contributingSegments(const RayBasis& rays) {
    RayBasis out;
    out.width = rays.width;
    out.height = rays.height;
    out.pixels.resize(rays.pixels.size());
    for (size_t p = 0; p < rays.pixels.size(); ++p)
        for (const Segment& s : rays.pixels[p])
            if (s.alpha > kNegligibleAlpha)
                out.pixels[p].push_back(s);
    return out;
}

Footprints toFootprints(const RayBasis& rays) {
    Footprints fp;
    fp.width = rays.width;
    fp.height = rays.height;
    for (int y = 0; y < rays.height; ++y)
        for (int x = 0; x < rays.width; ++x) {
            double transmit = 1.0;
            for (const Segment& s : rays.at(x, y)) {
                fp.cells[s.cell].push_back(FootprintEntry{x, y, s, transmit * s.alpha});
                transmit *= 1.0 - s.alpha;
            }
        }
    return fp;
}

RayBasis toRays(const Footprints& footprints) {
    RayBasis rays;
    rays.width = footprints.width;
    rays.height = footprints.height;
    rays.pixels.resize(size_t(rays.width) * size_t(rays.height));
    for (const auto& [cell, entries] : footprints.cells)
        for (const FootprintEntry& e : entries)
            rays.pixels[size_t(e.y) * size_t(rays.width) + size_t(e.x)].push_back(e.segment);
    for (auto& p : rays.pixels)
        sortByDepth(p);
    return rays;
}

SegmentStreams::SegmentStreams(int width, int height, const StreamRequest& request,
                               bool frontToBack)
    : m_width(width), m_height(height), m_request(request), m_frontToBack(frontToBack) {
    const size_t n = size_t(width) * size_t(height);
    const bool reducing = request.contributions || request.contributionVolume ||
                          request.contributionColor || request.probeCell >= 0;
    m_buffer = request.keepSegments || (reducing && !frontToBack);
    if (m_buffer) {
        m_rays.width = width;
        m_rays.height = height;
        m_rays.pixels.resize(n);
    }
    if (reducing)
        m_state.resize(n);
    if (request.contributions)
        m_contrib.resize(n);
    if (request.contributionVolume) {
        DVRX_CHECK(request.cellCount > 0);
        m_volume = std::make_unique<std::atomic<int64_t>[]>(size_t(request.cellCount));
        for (int64_t c = 0; c < request.cellCount; ++c)
            m_volume[size_t(c)].store(0, std::memory_order_relaxed);
    }
    if (request.contributionColor) {
        DVRX_CHECK(request.cellCount > 0);
        m_colorVolume = std::make_unique<std::atomic<int64_t>[]>(3 * size_t(request.cellCount));
        for (size_t c = 0; c < 3 * size_t(request.cellCount); ++c)
            m_colorVolume[c].store(0, std::memory_order_relaxed);
        // w_c ≤ max colour per pixel: the scale of w divided by the power of two at or above it,
        // so the same 2^23 pixels per cell fit (exact: a power of two).
        m_colorScale = kFixedScale;
        for (double room = 1.0; room < request.maxColor && m_colorScale > 1.0; room *= 2.0)
            m_colorScale *= 0.5;
    }
    if (request.probeCell >= 0)
        m_probe.assign(n, 0.0f);
}

std::function<void(const SegmentRecord&)> SegmentStreams::visitor() {
    return [this](const SegmentRecord& r) {
        DVRX_CHECK(r.x >= 0 && r.x < m_width && r.y >= 0 && r.y < m_height);
        const size_t pixel = size_t(r.y) * size_t(m_width) + size_t(r.x);
        // Zero-length segments are not segments (SPEC §2).
        if (!(r.segment.tOut > r.segment.tIn))
            return;
        if (m_buffer)
            m_rays.pixels[pixel].push_back(r.segment);
        if (m_frontToBack && !m_state.empty())
            reduce(pixel, r.segment);
    };
}

void SegmentStreams::reduce(size_t pixel, const Segment& s) {
    PixelState& st = m_state[pixel];
    const double w = (1.0 - st.alpha) * s.alpha;
    if (m_request.contributions && !st.reached && w > 0.0)
        m_contrib[pixel].push_back(CellWeight{s.cell, w});
    if (m_volume && w > 0.0 && s.cell >= 0 && s.cell < m_request.cellCount)
        m_volume[size_t(s.cell)].fetch_add(int64_t(std::llround(w * kFixedScale)),
                                           std::memory_order_relaxed);
    if (m_colorVolume && s.cell >= 0 && s.cell < m_request.cellCount) {
        const double transmit = 1.0 - st.alpha;
        for (int c = 0; c < 3; ++c) {
            const double wc = transmit * s.color[c];
            if (wc > 0.0)
                m_colorVolume[3 * size_t(s.cell) + size_t(c)].fetch_add(
                    int64_t(std::llround(wc * m_colorScale)), std::memory_order_relaxed);
        }
    }
    if (s.cell == m_request.probeCell)
        m_probe[pixel] += float(w);
    if (m_request.stop == StopKind::Intensity) {
        st.intensity += (1.0 - st.alpha) * dvrx::luminance(s.color);
        if (st.intensity >= m_request.threshold)
            st.reached = true;
    } else if (st.alpha + w >= m_request.threshold)
        st.reached = true;
    st.alpha += w;
}

void SegmentStreams::finish() {
    if (!m_buffer)
        return;
    for (size_t p = 0; p < m_rays.pixels.size(); ++p) {
        auto& list = m_rays.pixels[p];
        if (!m_frontToBack) {
            sortByDepth(list);
            if (!m_state.empty())
                for (const Segment& s : list)
                    reduce(p, s);
        }
    }
}

std::vector<double> SegmentStreams::contributionColorVolume(int channel) const {
    DVRX_CHECK(channel >= 0 && channel < 3);
    std::vector<double> v;
    if (!m_colorVolume)
        return v;
    v.resize(size_t(m_request.cellCount));
    for (size_t c = 0; c < v.size(); ++c)
        v[c] = double(m_colorVolume[3 * c + size_t(channel)].load(std::memory_order_relaxed)) /
               m_colorScale;
    return v;
}

std::vector<double> SegmentStreams::contributionVolume() const {
    std::vector<double> v;
    if (!m_volume)
        return v;
    v.resize(size_t(m_request.cellCount));
    for (size_t c = 0; c < v.size(); ++c)
        v[c] = double(m_volume[c].load(std::memory_order_relaxed)) / kFixedScale;
    return v;
}

} // namespace dvrx::crossval
