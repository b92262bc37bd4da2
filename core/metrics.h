#pragma once
/// \file metrics.h
/// The per-pixel metrics of SPEC §6 and the one accumulator that every algorithm feeds.
///
/// Contract: an algorithm calls beginRay() with the ray's volume entry, then addSegment() for
/// each segment front to back (including segments with α = 0), then finish() with the exit.
/// Metrics stop changing once the stopping condition holds; compositing of the image goes on.

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace dvrx {

enum class Metric : uint8_t { NCells, VDist, PDepth, NSamples, Reached, VMax, VMin, First };
inline constexpr int kMetricCount = 8;

/// The name of a metric ("ncells", "vdist", ...): the --metrics value and the channel within a
/// layer (SPEC §7).
std::string_view metricName(Metric m);
/// The layer a render writes its metrics in: "metrics" (channels "metrics.ncells", ...).
inline constexpr std::string_view kMetricsLayer = "metrics";
/// The channel of a metric in a render's image: "metrics.<name>" (SPEC §7).
std::string metricChannel(Metric m);
/// The channel of `name` in the layer of `role` ("a", "b", "diff"): "a.ncells", "diff.R".
std::string roleChannel(std::string_view role, std::string_view name);
/// One-line description for `dvrx list`.
std::string_view metricDescription(Metric m);
inline constexpr std::array<Metric, kMetricCount> kAllMetrics = {
    Metric::NCells,  Metric::VDist, Metric::PDepth, Metric::NSamples,
    Metric::Reached, Metric::VMax,  Metric::VMin,   Metric::First};

/// A set of requested metrics (only requested layers are computed and written).
class MetricSet {
public:
    static MetricSet all() { return MetricSet((1u << kMetricCount) - 1); }
    static MetricSet none() { return MetricSet(0); }
    /// "all", "none" or a comma list of names; throws InputError(field "--metrics").
    static MetricSet parse(const std::string& list);
    bool contains(Metric m) const { return (m_bits >> unsigned(m)) & 1u; }
    bool empty() const { return m_bits == 0; }
    void insert(Metric m) { m_bits |= 1u << unsigned(m); }
    std::vector<Metric> list() const;
    std::string toString() const;

private:
    explicit MetricSet(uint32_t b) : m_bits(b) {}
    uint32_t m_bits = 0;
};

/// Metric values of one pixel, indexed by Metric.
struct PixelMetrics {
    std::array<double, kMetricCount> v{};
    double& operator[](Metric m) { return v[size_t(m)]; }
    double operator[](Metric m) const { return v[size_t(m)]; }
    /// The values of a ray that misses the volume: all 0, `first` −1.
    static PixelMetrics miss() {
        PixelMetrics p;
        p[Metric::First] = -1.0;
        return p;
    }
};

/// What the accumulator needs of one segment.
struct SegmentMetricInput {
    double tIn = 0, tOut = 0;  ///< world distance along the ray
    double alpha = 0;          ///< segment opacity
    double vMin = 0, vMax = 0; ///< smallest / largest data value the algorithm met in it
    int samples = 0;           ///< distinct new sample points this segment used
};

/// Accumulates the §6 metrics of one ray as its segments stream by. Stack object, no allocation.
class MetricAccumulator {
public:
    /// threshold T in (0, 1]: the condition is A ≥ T, tested in float64.
    explicit MetricAccumulator(double threshold) : m_threshold(threshold) {}

    void beginRay(double tEntry);
    bool conditionHeld() const { return m_reached; }

    /// Feed one segment. `aBefore` is the accumulated opacity before it. `depthAtOpacity(x)` must
    /// return the t in [tIn, tOut] at which the segment's own opacity (from tIn) reaches x ∈
    /// (0, α]; it is called at most once, only on the segment where the condition is met.
    template <class DepthFn>
    void addSegment(const SegmentMetricInput& s, double aBefore, DepthFn&& depthAtOpacity) {
        if (m_reached)
            return;
        countSegment(s);
        const double aAfter = aBefore + (1.0 - aBefore) * s.alpha;
        if (aAfter >= m_threshold) {
            // Opacity needed inside this segment: 1 − (1−aBefore)(1−x) = T.
            double x = 1.0 - (1.0 - m_threshold) / (1.0 - aBefore);
            x = x < 0.0 ? 0.0 : (x > s.alpha ? s.alpha : x);
            const double t = x <= 0.0 ? s.tIn : double(depthAtOpacity(x));
            m_pdepth = (t < s.tIn ? s.tIn : (t > s.tOut ? s.tOut : t)) - m_tEntry;
            m_reached = true;
        }
    }
    /// Feed a segment whose opacity varies like a constant σ across it (the default model):
    /// the depth where opacity x is reached is tIn + L·ln(1−x)/ln(1−α).
    void addSegment(const SegmentMetricInput& s, double aBefore);

    /// Close the ray at its volume exit and return the metrics.
    PixelMetrics finish(double tExit) const;

private:
    void countSegment(const SegmentMetricInput& s);

    double m_threshold;
    double m_tEntry = 0;
    bool m_reached = false;
    int64_t m_ncells = 0;
    int64_t m_nsamples = 0;
    double m_lastMid = 0;
    double m_pdepth = 0;
    double m_vmin = std::numeric_limits<double>::infinity();
    double m_vmax = -std::numeric_limits<double>::infinity();
    double m_first = -1.0;
};

/// The depth t ∈ [tIn, tOut] where a constant-σ segment of opacity α reaches opacity x ≤ α.
double constantSigmaDepth(double tIn, double tOut, double alpha, double x);

} // namespace dvrx
