#pragma once
/// \file algorithm.h
/// The algorithm catalogue (SPEC §4) and the one interface every renderer implements. The
/// catalogue is the one place that says what each algorithm is — basis, segment model,
/// interpolation, sampling, its reciprocal partner, its documented order of convergence, whether
/// it takes a step — and every table elsewhere (reciprocal pairs, pair names, orders, `dvrx
/// list`) is derived from it. A renderer library attaches its render function to the entries
/// of its basis (raycast/algorithms.cpp, projection/algorithms.cpp); renderers/ builds the
/// registry; crossval/ and the front ends see algorithms only through AlgorithmInfo.
///
/// Adding an algorithm: one line in algorithmCatalog() (core/algorithm.cpp) and its renderer.

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/camera.h"
#include "core/layered_image.h"
#include "core/metrics.h"
#include "core/segment.h"
#include "core/segment_models.h"
#include "core/volume.h"

namespace dvrx {

class Progress;
class CancelToken;

/// Early ray termination, the same for every algorithm: a ray (or a pixel's fragments, front to
/// back) stops once A ≥ 1 − kOpaqueEpsilon and the metric condition has held. What is left
/// changes A by < ε and each colour channel by < ε·max c (c ≤ 1 for the presets), below the
/// reciprocity tolerance (1e-5) and near float32's resolution of values ≈ 1 (6e-8 … 1e-7).
/// `--no-early-exit` turns it off (docs/raycast.md, docs/projection.md).
inline constexpr double kOpaqueEpsilon = 1e-6;

/// The two bases of SPEC §5: the order in which an algorithm visits the data.
enum class Basis : uint8_t {
    Ray,            ///< image order: one ray per pixel, its segments front to back
    CellProjection, ///< object order: cells in visibility order, each projected to its pixels
};
/// Where the transfer function is applied: to interpolated data, or before interpolation.
enum class Interpolation : uint8_t { Data, Colour };
/// Where the segment model takes its values along the ray.
enum class Sampling : uint8_t {
    Adaptive, ///< ray-exact: as many points as the 1e-9 tolerance needs
    Faces,    ///< the cell faces a ray crosses
    Regular,  ///< the shared view-aligned planes, step h
    Gouraud,  ///< polygon vertices, interpolated in screen space
};
/// How a ray-order algorithm finds the cells along a ray (`--traversal`).
enum class RayTraversal : uint8_t {
    CellWalk,    ///< the grid walk (default)
    EmbreeFaces, ///< Embree intersections with every cell face (validation, small volumes)
};

const char* basisName(Basis b);                 ///< "ray", "cell projection"
const char* interpolationName(Interpolation i); ///< "data", "colour"
const char* samplingName(Sampling s);           ///< "adaptive", "faces", "regular", "gouraud"
const char* rayTraversalName(RayTraversal t);   ///< "cell-walk", "embree-faces"
/// The traversal of a `--traversal` value; nullopt when it is not one.
std::optional<RayTraversal> parseRayTraversal(std::string_view name);

/// A documented order of convergence: error ∝ parameter^order.
struct ConvergenceOrder {
    double order = 0;                   ///< 0: none derived
    const char* where = "none derived"; ///< the doc that derives it
};

struct RenderOptions {
    int threads = 0;                      ///< 0: all hardware threads
    MetricSet metrics = MetricSet::all(); ///< metric channels to compute and write
    double threshold = 0.06;              ///< the stopping condition's T (SPEC §6)
    StopKind stop = StopKind::Opacity;    ///< what reaches T: A (opacity) or I (intensity)
    /// N: N×N stratified sub-pixel rays per pixel, box-filtered (`--spp N`, core/supersample.h);
    /// the metrics stay those of the primary ray. 1: one ray per pixel (SPEC §3).
    int spp = 1;
    double step = 0.0;              ///< regular sampling step (world units); 0: default
    bool earlyExit = true;          ///< stop rays once A ≥ 1 − ε and no metric needs more
    bool emptySpaceSkipping = true; ///< skip bricks that are transparent under the TF
    /// ray-regular's and ray-face-data's image renders trace several rays at once in vector
    /// lanes where the CPU has them (AVX2, AVX-512): the same samples and cells, the same image
    /// bit for bit where no brick is uniform (else to rounding, and within kOpaqueEpsilon where
    /// a ray turns opaque inside a uniform brick); false: one ray at a time
    /// (`--no-ray-packets`).
    bool rayPackets = true;
    /// Count every statistic, also those that cost time when no metric needs them (the ray
    /// caster's cells_skipped under --metrics none); `--stats` sets it.
    bool fullStats = false;
    RayTraversal traversal = RayTraversal::CellWalk; ///< ray-order algorithms
    bool backToFront = false;     ///< cell projection compositing order (same image)
    Progress* progress = nullptr; ///< add(pixels) as tiles finish (may be null)
    /// Checked before each tile and phase; a cancelled render throws Cancelled
    /// (core/render_harness.h). May be null.
    const CancelToken* cancel = nullptr;
    /// When set, every composited segment (α may be 0) is passed here, from the worker threads:
    /// it must be safe to call concurrently for different pixels. The segments of one pixel
    /// come from one thread. Off by default: rendering then keeps no lists (SPEC §5 Memory).
    std::function<void(const SegmentRecord&)> segmentVisitor;
    /// Distributed renders (mpi/, docs/distributed.md). When set, the float64 opacity A and
    /// the luminance I of each pixel's composited colour, 2 values a pixel (index y·W + x), are
    /// written here (the image itself is float32).
    std::vector<double>* exactAlphaOut = nullptr;
    /// When set, 2 values a pixel: the opacity A and intensity I accumulated in front of this
    /// render's cell window (Volume::window); the metrics then take the stopping condition with
    /// that much in front (MetricAccumulator::setFront). With a window, cells outside it feed
    /// no metric at all: the metrics are the window's share, combined over the regions by mpi/.
    const std::vector<double>* metricFront = nullptr;
};

struct RenderResult {
    LayeredImage image;                  ///< R,G,B,A and the requested metric channels
    double seconds = 0.0;                ///< wall time of the render itself
    std::map<std::string, double> stats; ///< counters: "segments", "rays_hit", ...
};

using RenderFunction =
    std::function<RenderResult(const Volume&, const Camera&, const RenderOptions&)>;

/// One algorithm of SPEC §4: what it is, and (once a renderer provides it) how to run it.
struct AlgorithmInfo {
    std::string name; ///< the --algo value
    Basis basis = Basis::Ray;
    SegmentModel model = SegmentModel::Exact;
    Interpolation interpolation = Interpolation::Data;
    Sampling sampling = Sampling::Faces;
    /// The algorithm of the other basis with the same model (SPEC §4 reciprocal pairs): both
    /// must give the same segments and colours. Empty when there is none.
    std::string reciprocal;
    /// The short name of the reciprocal pair ("face-data"), the same on both members.
    std::string pairName;
    bool takesStep = false;       ///< uses RenderOptions::step (regular sampling)
    ConvergenceOrder orderInStep; ///< error against ray-exact as the step h shrinks
    ConvergenceOrder orderInCell; ///< ... as the cells shrink (grid refinement)
    std::string description;      ///< one line for `dvrx list`
    RenderFunction render;        ///< empty while not built yet
    bool built() const { return static_cast<bool>(render); }
    bool isReference() const { return model == SegmentModel::Exact; }
};

/// The nine algorithms of SPEC §4 in table order, without renderers.
const std::vector<AlgorithmInfo>& algorithmCatalog();

/// The catalogue entry of that name; nullptr when the name is not one of SPEC §4.
const AlgorithmInfo* findAlgorithm(std::string_view name);

/// The entry of a basis and segment model; nullptr when there is none.
const AlgorithmInfo* findAlgorithm(Basis basis, SegmentModel model);

/// The reciprocal pairs of SPEC §4, {ray algorithm, projector}, in catalogue order.
const std::vector<std::pair<std::string, std::string>>& reciprocalPairs();

/// True when {a, b} (either order) is a reciprocal pair.
bool isReciprocal(std::string_view a, std::string_view b);

/// The catalogue with the renderers that are built filled in.
class AlgorithmRegistry {
public:
    AlgorithmRegistry() : m_algorithms(algorithmCatalog()) {}
    /// Attach the renderer of a catalogue entry.
    void provide(std::string_view name, RenderFunction fn);
    /// nullptr when the name is not one of SPEC §4.
    const AlgorithmInfo* find(std::string_view name) const;
    /// The built algorithm of that name; throws InputError naming `field` (the front end's
    /// option or key) and listing the names when it is unknown or not built.
    const AlgorithmInfo& require(const std::string& name, const std::string& field) const;
    const std::vector<AlgorithmInfo>& all() const { return m_algorithms; }

private:
    std::vector<AlgorithmInfo> m_algorithms;
};

/// Channel names a render writes: R,G,B,A then metrics.<name> for each metric (SPEC §7).
std::vector<std::string> renderChannelNames(const MetricSet& metrics);

} // namespace dvrx
