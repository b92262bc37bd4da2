#pragma once
/// \file turntable.h
/// Turntables (SPEC §8 `dvrx turntable`; the paper's §7 web interface delivered its results as
/// GIF images): an orbit of views of one scene — azimuth 360°·i/N for frame i = 0 … N−1, at one
/// elevation — rendered by one algorithm (its image or a metric layer) or by two (a layer of
/// their comparison: a.*, b.*, diff.*), turned into the frames of one animated GIF (io/gif.h).
///
/// Two passes, so that every frame shares one palette and, for metric layers, one value range
/// and one colour bar: first every frame is rendered and the layer kept; then the range over all
/// frames is found, every frame mapped through the colour map with that range (the same picture
/// `dvrx render --metric-pngs` draws), the palette chosen over all frames' pixels, and each frame
/// mapped to it.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "core/algorithm.h"
#include "core/camera.h"
#include "io/colormap.h"
#include "io/gif.h"
#include "io/scene.h"

namespace dvrx::report {

/// How the frames share the threads.
enum class FrameSchedule {
    /// One frame per thread, each render single-threaded (the default: a render's serial setup —
    /// the ray caster's face mesh and BVH, the projector's visibility order — overlaps with the
    /// other frames' work; docs/turntable.md has the measurement).
    Parallel,
    /// One frame after the other, each render on every thread.
    Sequential,
};

/// "parallel", "sequential"; nullopt for anything else.
std::optional<FrameSchedule> parseFrameSchedule(const std::string& name);
std::string frameScheduleName(FrameSchedule s);

/// What a frame shows (parsed from the layer name by parseTurntableLayer).
struct TurntableLayer {
    std::string name;             ///< as given: "image", "metrics.ncells", "diff.A", ...
    bool image = false;           ///< the colour image over the background (single algorithm only)
    std::string role;             ///< pair mode: "a", "b" or "diff"; "" for a single algorithm
    std::string field;            ///< "R", "G", "B", "A" or a metric name ("" for the image)
    std::optional<Metric> metric; ///< the metric it needs rendered, if any
};

/// The layers a turntable can show. One algorithm: "image" (default), "R", "G", "B", "A",
/// "metrics.<metric>". Two (`pair`): "a.<f>", "b.<f>", "diff.<f>" with f one of R, G, B, A or a
/// metric name ("diff.A" is the default). Anything else: InputError (field "--layer") listing
/// what is accepted.
TurntableLayer parseTurntableLayer(const std::string& name, bool pair);

struct TurntableRequest {
    std::string a;     ///< the algorithm (--algo)
    std::string b;     ///< the second algorithm of a pair (--b); "" for one algorithm
    std::string layer; ///< "" → "image" for one algorithm, "diff.A" for a pair
    int frames = 36;   ///< N ≥ 1
    /// Degrees; unset: the scene's (an orbit camera's elevation, or an explicit camera's eye
    /// seen from the box centre). Roll, zoom and projection are always the scene's.
    std::optional<double> elevation;
    /// Shared by every render: stop condition, step, threads (the total for all frames), cancel,
    /// progress (each render adds its pixels to it). Its metrics are replaced by the one the
    /// layer needs (none for the image and colour channels).
    RenderOptions options;
    /// Colour map of metric layers; unset: diverging for diff.*, grey for reached, else the
    /// paper's rainbow.
    std::optional<ColorMapKind> colorMap;
    std::array<double, 3> background{0.0, 0.0, 0.0}; ///< the image layer's background (linear)
    int delayCentiseconds = 10;                      ///< per frame (GIF: 1/100 s)
    FrameSchedule schedule = FrameSchedule::Parallel;
    PaletteRequest palette;
};

struct TurntableResult {
    GifAnimation animation; ///< the frames, their palette and delay: io/gif.h encodes it
    TurntableLayer layer;
    std::vector<OrbitView> views; ///< frame i's view
    /// Metric layers: the value range every frame maps and its colour bar shows (diverging:
    /// symmetric about 0), over all frames.
    std::optional<std::array<double, 2>> range;
    std::optional<ColorMapKind> colorMap; ///< metric layers
    Palette palette;
    int imageWidth = 0, imageHeight = 0; ///< the render's size (the GIF is wider with a bar)
    int threads = 1;                     ///< the threads used, all frames together
    FrameSchedule schedule = FrameSchedule::Parallel;
    double renderSeconds = 0;   ///< pass 1: every frame rendered
    double quantizeSeconds = 0; ///< pass 2: colour map, palette, palette indices
};

/// Check a request before any work: frames in [1, 10000], elevation finite in [−90, 90], the
/// layer (parseTurntableLayer), the delay in [0, 65535], both algorithms built. InputError naming
/// the option (--frames, --elevation, --layer, --fps, --algo, --b).
void validateTurntableRequest(const AlgorithmRegistry& registry, const TurntableRequest& request);

/// Frame i's view of `frames`: the scene's orbit (or one derived from its explicit camera, zoom
/// 1) at azimuth 360·i/frames and the request's elevation.
OrbitView turntableView(const Scene& scene, std::optional<double> elevation, int frame, int frames);

/// Render the orbit and build its animation. Throws what validateTurntableRequest throws,
/// Cancelled when the options' token is cancelled (no frame is then returned), and InputError
/// when the frames together would hold more than 2^30 pixels.
TurntableResult renderTurntable(const AlgorithmRegistry& registry, const Scene& scene,
                                const TurntableRequest& request);

} // namespace dvrx::report
