#pragma once
/// \file streams.h
/// The two bases of SPEC §5 and the mapping between them, fed by RenderOptions::segmentVisitor.
///
/// - Ray basis: per pixel, its segments front to back (RayBasis).
/// - Projection basis: per cell, its footprint — the pixels it covers with the segment and the
///   contribution w = T_before·α_k it gives each (Footprints).
/// A ray algorithm streams the ray basis; grouping its segments by cell gives its footprints. A
/// projector streams the projection basis; sorting its fragments by depth per pixel gives its
/// rays. SegmentStreams reduces a stream as it arrives; it keeps the full lists only when asked
/// (probes, agreement on small images), otherwise just what each reduction needs per pixel.

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <vector>

#include "core/segment.h"

namespace dvrx::crossval {

/// The ray basis of one image: per pixel (index y·W + x) its segments, front to back.
struct RayBasis {
    int width = 0, height = 0;
    std::vector<std::vector<Segment>> pixels;

    const std::vector<Segment>& at(int x, int y) const {
        return pixels[size_t(y) * size_t(width) + size_t(x)];
    }
    int64_t segmentCount() const;
};

/// One entry of a cell's footprint: a pixel the cell covers and what it gives that pixel.
struct FootprintEntry {
    int x = 0, y = 0;
    Segment segment;
    double w = 0; ///< contribution T_before·α_k on that pixel's ray
};

/// The projection basis: per cell id, its footprint with pixels in row-major order.
struct Footprints {
    int width = 0, height = 0;
    std::map<int64_t, std::vector<FootprintEntry>> cells;
};

/// Ray basis → projection basis: every pixel's segments grouped by cell, with w computed along
/// each ray (front to back).
Footprints toFootprints(const RayBasis& rays);
/// Projection basis → ray basis: every cell's fragments sorted by t_in per pixel.
RayBasis toRays(const Footprints& footprints);

/// Below this a segment's opacity cannot change any pixel by more than 1e-12·max colour; one
/// algorithm may round such a segment to 0 where the other skips its brick as transparent.
inline constexpr double kNegligibleAlpha = 1e-12;

/// The same basis with only the segments of α_k > kNegligibleAlpha (those that composite
/// anything).
RayBasis contributingSegments(const RayBasis& rays);

/// A contributing cell of one pixel: w = T_before·α_k > 0 (SPEC §6).
struct CellWeight {
    int64_t cell = -1;
    double w = 0;
};

/// What a stream is reduced to. Everything is off by default.
struct StreamRequest {
    bool keepSegments = false;       ///< the full ray basis (probes, agreement, small images)
    bool contributions = false;      ///< per pixel, (cell, w) of the contributing cells up to
                                     ///< and including the one where the condition holds
    bool contributionVolume = false; ///< per cell, w summed over all pixels (whole rays)
    /// Per cell and colour channel c, w_c = T_before·C_k,c summed over all pixels (whole rays):
    /// the contribution factor per channel of the paper's §8.3 item 3 (T_before = 1 − A before
    /// the segment, C_k its premultiplied colour). Σ over cells of w_c is the image's channel c
    /// summed over pixels.
    bool contributionColor = false;
    /// The largest emitted colour component of the TF (values below 1 count as 1): the colour
    /// volume's fixed point leaves room for it (T_before·C_k,c ≤ max colour per pixel).
    double maxColor = 1.0;
    int64_t probeCell = -1;            ///< ≥ 0: per pixel, w of this one cell (the data probe)
    double threshold = 0.06;           ///< the stopping condition of SPEC §6: its T
    StopKind stop = StopKind::Opacity; ///< ... and what reaches T: A or the luminance I
    int64_t cellCount = 0;             ///< cells of the grid (for the contribution volume)
};

/// Collects one algorithm's stream of SegmentRecords. The visitor may be called from many
/// threads at once for different pixels (the contract of RenderOptions::segmentVisitor); per
/// pixel state is owned by the thread that renders it, the contribution volume is summed in
/// 2⁻⁴⁰ fixed point with atomic integer adds, so the result does not depend on the order or
/// the thread count.
class SegmentStreams {
public:
    /// `frontToBack`: the records of each pixel arrive front to back (ray algorithms and
    /// front-to-back projection), so they are reduced on the fly. Otherwise each pixel's
    /// records are kept, sorted by t_in and reduced in finish().
    SegmentStreams(int width, int height, const StreamRequest& request, bool frontToBack);

    /// The visitor for RenderOptions::segmentVisitor; valid while this object lives.
    std::function<void(const SegmentRecord&)> visitor();
    /// Call once after the render: sorts kept lists, reduces what was buffered.
    void finish();

    int width() const { return m_width; }
    int height() const { return m_height; }
    /// The ray basis (keepSegments only).
    const RayBasis& rays() const { return m_rays; }
    /// The contributing cells of pixel (x, y), front to back (contributions only).
    const std::vector<CellWeight>& contributions(int x, int y) const {
        return m_contrib[size_t(y) * size_t(m_width) + size_t(x)];
    }
    /// Σ w per cell id (contributionVolume only).
    std::vector<double> contributionVolume() const;
    /// Σ w_c per cell id for channel c = 0, 1, 2 (R, G, B; contributionColor only).
    std::vector<double> contributionColorVolume(int channel) const;
    /// w of the probe cell per pixel, row-major (probeCell ≥ 0 only).
    const std::vector<float>& probeImage() const { return m_probe; }

private:
    struct PixelState {
        double alpha = 0;     ///< accumulated opacity before the next segment
        double intensity = 0; ///< luminance of the accumulated colour (intensity condition)
        bool reached = false; ///< the condition (A or I ≥ threshold) held after some segment
    };
    void reduce(size_t pixel, const Segment& s);

    int m_width, m_height;
    StreamRequest m_request;
    bool m_frontToBack;
    bool m_buffer; ///< keep per-pixel lists (keepSegments, or not front to back)
    RayBasis m_rays;
    std::vector<PixelState> m_state;
    std::vector<std::vector<CellWeight>> m_contrib;
    std::unique_ptr<std::atomic<int64_t>[]> m_volume;
    std::unique_ptr<std::atomic<int64_t>[]> m_colorVolume; ///< 3 per cell: R, G, B
    double m_colorScale = 0;                               ///< fixed-point scale of m_colorVolume
    std::vector<float> m_probe;
};

} // namespace dvrx::crossval
