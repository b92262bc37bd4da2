#include "report/turntable.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <mutex>

#include "core/error.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "core/render_harness.h"
#include "crossval/pair_metrics.h"
#include "io/png_preview.h"

namespace dvrx::report {

namespace {

constexpr int kMaxFrames = 10000;
constexpr int64_t kMaxTotalPixels = int64_t(1) << 30;

/// "R, G, B, A, ncells, vdist, ..." for messages.
std::string fieldList() {
    std::string s = "R, G, B, A";
    for (Metric m : kAllMetrics)
        s += ", " + std::string(metricName(m));
    return s;
}

std::optional<Metric> metricNamed(const std::string& name) {
    for (Metric m : kAllMetrics)
        if (metricName(m) == name)
            return m;
    return std::nullopt;
}

bool isColorField(const std::string& f) {
    return f == "R" || f == "G" || f == "B" || f == "A";
}

double secondsSince(std::chrono::steady_clock::time_point since) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

/// What pass 1 keeps of a frame: the picture (image layer) or the layer's values.
struct FrameData {
    RgbPicture picture;
    std::vector<float> values;
};

} // namespace

std::optional<FrameSchedule> parseFrameSchedule(const std::string& name) {
    if (name == "parallel")
        return FrameSchedule::Parallel;
    if (name == "sequential")
        return FrameSchedule::Sequential;
    return std::nullopt;
}

std::string frameScheduleName(FrameSchedule s) {
    return s == FrameSchedule::Parallel ? "parallel" : "sequential";
}

TurntableLayer parseTurntableLayer(const std::string& given, bool pair) {
    const std::string name = given.empty() ? (pair ? "diff.A" : "image") : given;
    TurntableLayer l;
    l.name = name;
    if (!pair) {
        if (name == "image") {
            l.image = true;
            return l;
        }
        if (isColorField(name)) {
            l.field = name;
            return l;
        }
        const std::string prefix = std::string(kMetricsLayer) + ".";
        if (name.rfind(prefix, 0) == 0)
            if (const auto m = metricNamed(name.substr(prefix.size()))) {
                l.field = name.substr(prefix.size());
                l.metric = m;
                return l;
            }
        throw InputError("", "--layer", name,
                         "unknown layer for one algorithm: expected image, R, G, B, A or "
                         "metrics.<metric> (" +
                             fieldList().substr(12) + "); a.*, b.* and diff.* need --b");
    }
    const size_t dot = name.find('.');
    const std::string role = dot == std::string::npos ? "" : name.substr(0, dot);
    const std::string field = dot == std::string::npos ? "" : name.substr(dot + 1);
    if (role == "a" || role == "b" || role == "diff") {
        if (isColorField(field)) {
            l.role = role;
            l.field = field;
            return l;
        }
        if (const auto m = metricNamed(field)) {
            l.role = role;
            l.field = field;
            l.metric = m;
            return l;
        }
    }
    throw InputError("", "--layer", name,
                     "unknown layer for a pair (--b): expected a.F, b.F or diff.F with F one of " +
                         fieldList());
}

void validateTurntableRequest(const AlgorithmRegistry& registry, const TurntableRequest& r) {
    if (r.frames < 1 || r.frames > kMaxFrames)
        throw InputError("", "--frames", std::to_string(r.frames),
                         "expected 1 ... " + std::to_string(kMaxFrames) + " frames");
    if (r.elevation && !(std::isfinite(*r.elevation) && std::abs(*r.elevation) <= 90.0))
        throw InputError("", "--elevation", std::to_string(*r.elevation),
                         "expected degrees in [-90, 90]");
    if (r.delayCentiseconds < 0 || r.delayCentiseconds > 65535)
        throw InputError("", "--fps", std::to_string(r.delayCentiseconds) + " cs per frame",
                         "a GIF frame's delay is 0 ... 65535 hundredths of a second");
    parseTurntableLayer(r.layer, !r.b.empty());
    for (const auto& [name, option] : {std::pair{r.a, "--algo"}, std::pair{r.b, "--b"}}) {
        if (name.empty() && std::string(option) == "--b")
            continue;
        const AlgorithmInfo* info = registry.find(name);
        if (!info)
            throw InputError("", option, name, "unknown algorithm (see `dvrx list`)");
        if (!info->built())
            throw InputError("", option, name, "this algorithm is not built yet (see `dvrx list`)");
    }
}

OrbitView turntableView(const Scene& scene, std::optional<double> elevation, int frame,
                        int frames) {
    OrbitView v;
    if (const auto* orbit = std::get_if<OrbitView>(&scene.camera.view)) {
        v = *orbit;
    } else {
        // An explicit camera: the elevation of its eye seen from the box centre; roll 0, zoom 1.
        const auto& e = std::get<ExplicitView>(scene.camera.view);
        const glm::dvec3 c = 0.5 * (scene.grid.boundsLower() + scene.grid.boundsUpper());
        const glm::dvec3 d = e.eye - c;
        const double len = glm::length(d);
        v = OrbitView{};
        v.elevation = len > 0 ? std::asin(std::clamp(d.y / len, -1.0, 1.0)) * 180.0 / M_PI : 0.0;
    }
    if (elevation)
        v.elevation = *elevation;
    v.azimuth = 360.0 * double(frame) / double(frames);
    return v;
}

TurntableResult renderTurntable(const AlgorithmRegistry& registry, const Scene& scene,
                                const TurntableRequest& request) {
    validateTurntableRequest(registry, request);
    const bool pair = !request.b.empty();
    TurntableResult out;
    out.layer = parseTurntableLayer(request.layer, pair);
    out.imageWidth = scene.width;
    out.imageHeight = scene.height;
    out.schedule = request.schedule;
    const int n = request.frames;
    if (int64_t(n) * scene.width * scene.height > kMaxTotalPixels)
        throw InputError("", "--frames", std::to_string(n),
                         std::to_string(n) + " frames of " + std::to_string(scene.width) + "x" +
                             std::to_string(scene.height) +
                             " would hold more than 2^30 pixels; fewer frames or a smaller --size");
    const AlgorithmInfo& algoA = *registry.find(request.a);
    const AlgorithmInfo* algoB = pair ? registry.find(request.b) : nullptr;
    for (int i = 0; i < n; ++i)
        out.views.push_back(turntableView(scene, request.elevation, i, n));

    // Only what the layer needs is computed: its one metric, or none.
    RenderOptions base = request.options;
    base.metrics = MetricSet::none();
    if (out.layer.metric)
        base.metrics.insert(*out.layer.metric);
    base.segmentVisitor = nullptr;
    const std::string channel = out.layer.image    ? ""
                                : pair             ? roleChannel(out.layer.role, out.layer.field)
                                : out.layer.metric ? metricChannel(*out.layer.metric)
                                                   : out.layer.field;

    // Pass 1: every frame rendered, its layer kept.
    const int threads = resolveThreads(request.options.threads);
    out.threads = threads;
    const bool parallelFrames = request.schedule == FrameSchedule::Parallel && n > 1;
    std::vector<FrameData> frames(static_cast<size_t>(n));
    auto renderFrame = [&](int i, int renderThreads) {
        const Camera camera = Camera::fromOrbit(scene.camera.projection, out.views[size_t(i)],
                                                scene.grid.boundsLower(), scene.grid.boundsUpper(),
                                                scene.width, scene.height);
        RenderOptions opt = base;
        opt.threads = renderThreads;
        RenderResult a = algoA.render(scene.volume(), camera, opt);
        FrameData& f = frames[size_t(i)];
        if (!pair) {
            if (out.layer.image)
                f.picture = imagePicture(a.image, request.background);
            else
                f.values = a.image.channel(channel);
            return;
        }
        RenderResult b = algoB->render(scene.volume(), camera, opt);
        LayeredImage layers(scene.width, scene.height);
        crossval::addPairLayers(layers, a.image, b.image, base.metrics);
        f.values = layers.channel(channel);
    };
    const auto t0 = std::chrono::steady_clock::now();
    if (parallelFrames) {
        // One frame per thread; a failure (Cancelled, a bad-input error) stops the frames not
        // yet started and is rethrown here.
        std::mutex mutex;
        std::exception_ptr failure;
        parallelFor(n, threads, [&](int64_t i) {
            {
                std::lock_guard<std::mutex> lock(mutex);
                if (failure)
                    return;
            }
            try {
                if (request.options.cancel && request.options.cancel->cancelled())
                    throw Cancelled();
                renderFrame(int(i), 1);
            } catch (...) {
                std::lock_guard<std::mutex> lock(mutex);
                if (!failure)
                    failure = std::current_exception();
            }
        });
        if (failure)
            std::rethrow_exception(failure);
    } else {
        for (int i = 0; i < n; ++i)
            renderFrame(i, threads);
    }
    out.renderSeconds = secondsSince(t0);

    // Pass 2: the shared range over every frame, the pictures, one palette, the indices.
    const auto t1 = std::chrono::steady_clock::now();
    MetricPngOptions mo;
    if (!out.layer.image) {
        mo.map = request.colorMap                      ? *request.colorMap
                 : out.layer.role == "diff"            ? ColorMapKind::Diverging
                 : out.layer.metric == Metric::Reached ? ColorMapKind::Grey
                                                       : ColorMapKind::Rainbow;
        mo.title = out.layer.name;
        // The range writeMetricPng would choose for all frames at once: every frame's values
        // stacked into one tall image.
        LayeredImage all(scene.width, scene.height * n);
        std::vector<float>& v = all.addChannel("layer");
        for (int i = 0; i < n; ++i)
            std::copy(frames[size_t(i)].values.begin(), frames[size_t(i)].values.end(),
                      v.begin() + std::ptrdiff_t(size_t(i) * frames[size_t(i)].values.size()));
        const MetricPngLayout range = metricPngLayout(all, "layer", mo);
        mo.lo = range.lo;
        mo.hi = range.hi;
        out.range = std::array<double, 2>{mo.lo, mo.hi};
        out.colorMap = mo.map;
        parallelFor(n, threads, [&](int64_t i) {
            LayeredImage one(scene.width, scene.height);
            one.addChannel("layer") = std::move(frames[size_t(i)].values);
            frames[size_t(i)].picture = metricPicture(one, "layer", mo);
        });
    }
    std::vector<const RgbPicture*> pictures;
    for (const FrameData& f : frames)
        pictures.push_back(&f.picture);
    out.palette = medianCutPalette(pictures, request.palette);
    out.animation.width = frames[0].picture.width;
    out.animation.height = frames[0].picture.height;
    out.animation.palette = out.palette.colors;
    out.animation.delayCentiseconds = request.delayCentiseconds;
    out.animation.frames.resize(size_t(n));
    parallelFor(n, threads, [&](int64_t i) {
        PaletteMapper mapper(out.palette.colors);
        out.animation.frames[size_t(i)] = mapper.map(frames[size_t(i)].picture);
    });
    out.quantizeSeconds = secondsSince(t1);
    return out;
}

} // namespace dvrx::report
