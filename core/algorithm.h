#pragma once
/// \file algorithm.h
/// The one algorithm interface (SPEC §4). Every renderer — in raycast/ or projection/ —
/// registers an AlgorithmInfo; apps/ and crossval/ see algorithms only through it.

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "core/camera.h"
#include "core/layered_image.h"
#include "core/metrics.h"
#include "core/segment.h"

namespace dvrx {

struct Scene;
class Progress;

/// Early ray termination, the same for every algorithm: a ray (or a pixel's fragments, front to
/// back) stops once A ≥ 1 − kOpaqueEpsilon and the metric condition has held. What is left
/// changes A by < ε and each colour channel by < ε·max c (c ≤ 1 for the presets), below the
/// reciprocity tolerance (1e-5) and near float32's resolution of values ≈ 1 (6e-8 … 1e-7).
/// `--no-early-exit` turns it off (docs/raycast.md, docs/projection.md).
inline constexpr double kOpaqueEpsilon = 1e-6;

struct RenderOptions {
    int threads = 0;                      ///< 0: all hardware threads
    MetricSet metrics = MetricSet::all(); ///< metric channels to compute and write
    double threshold = 0.06;              ///< stopping condition A ≥ T (SPEC §6)
    double step = 0.0;                    ///< regular sampling step (world units); 0: default
    bool earlyExit = true;          ///< stop rays once A ≥ 1 − ε and no metric needs more
    bool emptySpaceSkipping = true; ///< skip bricks that are transparent under the TF
    /// Count every statistic, also those that cost time when no metric needs them (the ray
    /// caster's cells_skipped under --metrics none); `--stats` sets it.
    bool fullStats = false;
    std::string traversal;        ///< ray traversal: "" (default) or "embree-faces"
    bool backToFront = false;     ///< cell projection compositing order (same image)
    Progress* progress = nullptr; ///< add(pixels) as tiles finish (may be null)
    /// When set, every composited segment (α may be 0) is passed here, from the worker threads:
    /// it must be safe to call concurrently for different pixels. The segments of one pixel
    /// come from one thread. Off by default: rendering then keeps no lists (SPEC §5 Memory).
    std::function<void(const SegmentRecord&)> segmentVisitor;
};

struct RenderResult {
    LayeredImage image;                  ///< R,G,B,A and the requested metric channels
    double seconds = 0.0;                ///< wall time of the render itself
    std::map<std::string, double> stats; ///< counters: "segments", "rays_hit", ...
};

using RenderFunction =
    std::function<RenderResult(const Scene&, const Camera&, const RenderOptions&)>;

/// One of the nine algorithms of SPEC §4.
struct AlgorithmInfo {
    std::string name;        ///< the --algo value
    std::string traversal;   ///< "ray" or "cell projection"
    std::string description; ///< one line for `dvrx list`
    RenderFunction render;   ///< empty while not built yet
    bool built() const { return static_cast<bool>(render); }
};

/// All nine algorithm names of SPEC §4 in table order, with descriptions and no renderer.
std::vector<AlgorithmInfo> algorithmCatalog();

/// The catalogue with the renderers that are built filled in.
class AlgorithmRegistry {
public:
    AlgorithmRegistry() : m_algorithms(algorithmCatalog()) {}
    /// Attach the renderer of a catalogue entry.
    void provide(const std::string& name, RenderFunction fn);
    /// nullptr when the name is not one of SPEC §4.
    const AlgorithmInfo* find(const std::string& name) const;
    const std::vector<AlgorithmInfo>& all() const { return m_algorithms; }

private:
    std::vector<AlgorithmInfo> m_algorithms;
};

/// Channel names a render writes: R,G,B,A then the metric names.
std::vector<std::string> renderChannelNames(const MetricSet& metrics);

} // namespace dvrx
