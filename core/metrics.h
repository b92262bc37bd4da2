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
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>

namespace dvrx {

/// What the stopping condition of SPEC §6 tests: the accumulated opacity A ≥ T (`--threshold
/// T`, `--stop opacity:T`), or the luminance of the accumulated premultiplied colour I ≥ T
/// (`--stop intensity:T`). Both grow monotonically front to back.
enum class StopKind : uint8_t { Opacity, Intensity };
/// "opacity", "intensity": the `--stop KIND:T` word and the scene's "stop.kind".
std::string_view stopKindName(StopKind k);
/// The kind of a name; nullopt when it is none.
std::optional<StopKind> parseStopKind(std::string_view name);
/// A whole stopping condition: `kind` reaches `value` (T).
struct StopCondition {
    StopKind kind = StopKind::Opacity;
    double value = 0.06;
};

/// Rec. 709 luminance of a (premultiplied) colour, I = 0.2126·R + 0.7152·G + 0.0722·B: the
/// quantity of the intensity condition (SPEC §6).
inline double luminance(const glm::dvec3& c) {
    return 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z;
}
inline double luminance(double r, double g, double b) {
    return 0.2126 * r + 0.7152 * g + 0.0722 * b;
}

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
    double tIn = 0, tOut = 0; ///< world distance along the ray
    double alpha = 0;         ///< segment opacity
    /// luminance(C_k) of the segment's premultiplied colour; read only by the intensity condition
    double luminance = 0;
    double vMin = 0, vMax = 0; ///< smallest / largest data value the algorithm met in it
    int samples = 0;           ///< distinct new sample points this segment used
};

/// Accumulates the §6 metrics of one ray as its segments stream by. Stack object, no allocation.
class MetricAccumulator {
public:
    /// The condition A ≥ T (Opacity, T ∈ (0, 1]) or I ≥ T (Intensity, T > 0), tested in float64
    /// with T as given. I is accumulated here from the segments' luminance,
    /// I += (1 − A_before)·luminance(C_k), which is the luminance of the composited colour.
    explicit MetricAccumulator(double threshold, StopKind kind = StopKind::Opacity)
        : m_threshold(threshold), m_kind(kind) {}

    void beginRay(double tEntry);
    /// After beginRay: the ray has opacity `aFront` and intensity `iFront` in front of the
    /// segments fed from here on (another region's, mpi/): each aBefore given to addSegment
    /// is taken as the opacity after that front, aFront + (1 − aFront)·aBefore, and when the
    /// front alone meets the condition it holds from the start (no segment is counted).
    void setFront(double aFront, double iFront) {
        m_front = aFront;
        m_intensity = iFront;
        m_reached = m_kind == StopKind::Opacity ? aFront >= m_threshold : iFront >= m_threshold;
    }
    bool conditionHeld() const { return m_reached; }
    StopKind stopKind() const { return m_kind; }

    /// Feed one segment. `aBefore` is the accumulated opacity before it. `depthAt(kind, x)` must
    /// return the t in [tIn, tOut] where, on the segment's own model from tIn,
    /// - kind Opacity: the segment's own opacity reaches x ∈ (0, α];
    /// - kind Intensity: the luminance of the segment's own partial colour (from tIn to t,
    ///   premultiplied, before the attenuation by 1 − aBefore) reaches x ∈ (0, luminance].
    /// It is called at most once, only on the segment where the condition is met, and only
    /// with the accumulator's own kind.
    template <class DepthFn>
    void addSegment(const SegmentMetricInput& s, double aBefore, DepthFn&& depthAt) {
        if (m_kind == StopKind::Opacity)
            addSegmentAs<StopKind::Opacity>(s, aBefore, depthAt);
        else
            addSegmentAs<StopKind::Intensity>(s, aBefore, depthAt);
    }
    /// addSegment for an accumulator whose kind is known to be K where the caller compiles its
    /// per-segment loop once per kind (the ray casters), so that the opacity loop carries
    /// nothing of the intensity condition.
    template <StopKind K, class DepthFn>
    void addSegmentAs(const SegmentMetricInput& s, double aBefore, DepthFn&& depthAt) {
        if (m_reached)
            return;
        if (m_front != 0.0)
            aBefore = m_front + (1.0 - m_front) * aBefore;
        countSegment(s);
        if constexpr (K == StopKind::Opacity) {
            const double aAfter = aBefore + (1.0 - aBefore) * s.alpha;
            if (aAfter >= m_threshold) {
                // Opacity needed inside this segment: 1 − (1−aBefore)(1−x) = T.
                double x = 1.0 - (1.0 - m_threshold) / (1.0 - aBefore);
                x = x < 0.0 ? 0.0 : (x > s.alpha ? s.alpha : x);
                reach(s, x <= 0.0 ? s.tIn : double(depthAt(StopKind::Opacity, x)));
            }
        } else {
            const double gain = (1.0 - aBefore) * s.luminance;
            const double iAfter = m_intensity + gain;
            if (iAfter >= m_threshold) {
                // Luminance needed from this segment alone: I_before + (1 − aBefore)·x = T.
                // Here gain ≥ T − I_before > 0, so 1 − aBefore > 0.
                double x = (m_threshold - m_intensity) / (1.0 - aBefore);
                x = x < 0.0 ? 0.0 : (x > s.luminance ? s.luminance : x);
                reach(s, x <= 0.0 ? s.tIn : double(depthAt(StopKind::Intensity, x)));
            }
            m_intensity = iAfter;
        }
    }
    /// Feed a segment whose opacity varies like a constant σ across it and whose colour is
    /// constant (the default model): the depth where opacity x is reached is
    /// tIn + L·ln(1−x)/ln(1−α); its partial colour is C_k·(partial opacity)/α.
    void addSegment(const SegmentMetricInput& s, double aBefore);
    template <StopKind K> void addSegmentAs(const SegmentMetricInput& s, double aBefore) {
        addSegmentAs<K>(s, aBefore,
                        [&](StopKind, double x) { return constantModelDepth(K, s, x); });
    }

    /// Close the ray at its volume exit and return the metrics.
    PixelMetrics finish(double tExit) const;

private:
    static double constantModelDepth(StopKind kind, const SegmentMetricInput& s, double x);
    void countSegment(const SegmentMetricInput& s);
    void reach(const SegmentMetricInput& s, double t) {
        m_pdepth = (t < s.tIn ? s.tIn : (t > s.tOut ? s.tOut : t)) - m_tEntry;
        m_reached = true;
    }

    double m_threshold;
    double m_intensity = 0; ///< I accumulated so far (intensity condition)
    double m_front = 0;     ///< opacity in front of the segments fed (setFront)
    double m_tEntry = 0;
    StopKind m_kind;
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
/// The same for a constant-σ, constant-colour segment of opacity α and colour luminance `lum`
/// whose partial colour's luminance reaches x ≤ lum (its partial colour is C·a(t)/α).
double constantSigmaDepthAtLuminance(double tIn, double tOut, double alpha, double lum, double x);

} // namespace dvrx
