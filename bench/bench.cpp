#include "bench/bench.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "io/generators.h"

namespace dvrx::bench {

TimingStats summarizeTimes(std::vector<double> seconds) {
    TimingStats t;
    t.runs = seconds;
    if (seconds.empty())
        return t;
    std::sort(seconds.begin(), seconds.end());
    const size_t n = seconds.size();
    t.median = (n % 2) ? seconds[n / 2] : 0.5 * (seconds[n / 2 - 1] + seconds[n / 2]);
    t.min = seconds.front();
    t.max = seconds.back();
    return t;
}

ImageError imageError(const LayeredImage& reference, const LayeredImage& image) {
    DVRX_CHECK_EQ(reference.width(), image.width());
    DVRX_CHECK_EQ(reference.height(), image.height());
    ImageError e;
    double sumSq = 0;
    size_t count = 0;
    for (const std::string& name : reference.channelNames()) {
        const std::vector<float>* b = image.find(name);
        if (!b)
            continue;
        const std::vector<float>& a = reference.channel(name);
        const bool rgba = name == "R" || name == "G" || name == "B" || name == "A";
        // Metrics are keyed by their name ("ncells"), not their channel ("metrics.ncells").
        const std::string prefix = std::string(kMetricsLayer) + ".";
        const std::string key = name.rfind(prefix, 0) == 0 ? name.substr(prefix.size()) : name;
        double m = 0;
        for (size_t i = 0; i < a.size(); ++i) {
            const double d = double((*b)[i]) - double(a[i]);
            m = std::max(m, std::abs(d));
            if (rgba) {
                sumSq += d * d;
                ++count;
            }
        }
        e.maxAbs[key] = m;
        if (rgba)
            e.maxRgba = std::max(e.maxRgba, m);
    }
    e.rmsRgba = count ? std::sqrt(sumSq / double(count)) : 0.0;
    return e;
}

namespace {

/// A "VmXXX:   1234 kB" line of /proc/self/status, in MiB.
double procStatusMiB(const char* key) {
    std::ifstream f("/proc/self/status");
    std::string line;
    const std::string k = std::string(key) + ":";
    while (std::getline(f, line))
        if (line.rfind(k, 0) == 0) {
            std::istringstream ss(line.substr(k.size()));
            double kb = 0;
            ss >> kb;
            return kb / 1024.0;
        }
    return kNotMeasured;
}

double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double statOr(const std::map<std::string, double>& s, const std::string& key, double fallback) {
    const auto it = s.find(key);
    return it == s.end() ? fallback : it->second;
}

} // namespace

bool ResidentMemory::resetPeak() {
    std::ofstream f("/proc/self/clear_refs");
    if (!f)
        return false;
    f << "5";
    f.flush();
    return bool(f);
}

double ResidentMemory::peakMiB() {
    return procStatusMiB("VmHWM");
}
double ResidentMemory::currentMiB() {
    return procStatusMiB("VmRSS");
}

RepeatedRender renderRepeated(const AlgorithmInfo& algo, const Volume& volume, const Camera& camera,
                              RenderOptions options, int repeat, RenderResult first) {
    constexpr double kWarmUpSeconds = 0.5;
    constexpr int kMaxWarmUps = 20;
    options.progress = nullptr;
    RepeatedRender out;
    out.result = std::move(first);
    double warm = out.result.seconds;
    for (int w = 1; w < kMaxWarmUps && warm < kWarmUpSeconds; ++w) {
        out.result = RenderResult{};
        out.result = algo.render(volume, camera, options);
        warm += out.result.seconds;
    }
    for (int r = 0; r < repeat; ++r) {
        out.result = RenderResult{};
        out.result = algo.render(volume, camera, options);
        out.timedRuns.push_back(out.result.seconds);
    }
    if (!out.timedRuns.empty()) {
        std::vector<double> sorted = out.timedRuns;
        std::sort(sorted.begin(), sorted.end());
        out.result.seconds = sorted[sorted.size() / 2];
    }
    return out;
}

std::vector<BenchRecord> runBenchGroup(const AlgorithmInfo& algo, const Scene& scene,
                                       const Camera& camera,
                                       const std::vector<RenderOptions>& options, int repeat,
                                       const LayeredImage* reference, const MetricSet& metricRun,
                                       const std::vector<BenchConfig>& labels) {
    const size_t n = options.size();
    std::vector<BenchRecord> recs(n);
    // Peak memory covers the warm-ups and the timed runs of this group only.
    const double before = ResidentMemory::currentMiB();
    ResidentMemory::resetPeak();

    // Warm-up: caches, page faults of the output buffers, TBB's thread pool.
    for (const RenderOptions& o : options)
        (void)algo.render(scene.volume(), camera, o);

    // Interleaved: repetition r times every configuration once, so that a drift of the machine's
    // speed (shared hosts) falls on all of them alike — 1 → N thread ratios stay meaningful.
    std::vector<std::vector<double>> seconds(n), setup(n);
    std::vector<RenderResult> last(n);
    for (int r = 0; r < std::max(1, repeat); ++r)
        for (size_t i = 0; i < n; ++i) {
            const auto t0 = std::chrono::steady_clock::now();
            last[i] = algo.render(scene.volume(), camera, options[i]);
            seconds[i].push_back(secondsSince(t0));
            double s = 0;
            bool any = false;
            for (const char* key : {"bvh_build_ms", "brick_ranges_ms", "face_mesh_build_ms"})
                if (last[i].stats.count(key)) {
                    s += last[i].stats.at(key);
                    any = true;
                }
            if (any)
                setup[i].push_back(s);
        }
    const double peak = ResidentMemory::peakMiB();
    const double pixels = double(camera.imageWidth()) * double(camera.imageHeight());
    for (size_t i = 0; i < n; ++i) {
        BenchRecord& rec = recs[i];
        rec.config = labels[i];
        rec.config.algorithm = algo.name;
        rec.peakMiB = peak;
        rec.peakDeltaMiB = peak - before;
        rec.time = summarizeTimes(seconds[i]);
        rec.stats = last[i].stats;
        if (!setup[i].empty())
            rec.setupMs = summarizeTimes(setup[i]).median;
        if (rec.time.median > 0) {
            rec.raysPerSecond = pixels / rec.time.median;
            const double segs =
                statOr(last[i].stats, "segments", statOr(last[i].stats, "fragments", kNotMeasured));
            if (!std::isnan(segs))
                rec.segmentsPerSecond = segs / rec.time.median;
        }
        rec.stepUsed = statOr(last[i].stats, "step", kNotMeasured);

        if (reference) {
            rec.error = imageError(*reference, last[i].image);
            rec.hasError = true;
            if (!metricRun.empty()) {
                RenderOptions mo = options[i];
                mo.metrics = metricRun;
                const RenderResult m = algo.render(scene.volume(), camera, mo);
                for (const auto& [name, v] : imageError(*reference, m.image).maxAbs)
                    if (!rec.error.maxAbs.count(name))
                        rec.error.maxAbs[name] = v;
            }
        }
    }
    return recs;
}

BenchRecord runBenchConfig(const AlgorithmInfo& algo, const Scene& scene, const Camera& camera,
                           const RenderOptions& options, int repeat, const LayeredImage* reference,
                           const MetricSet& metricRun, const BenchConfig& label) {
    return runBenchGroup(algo, scene, camera, {options}, repeat, reference, metricRun, {label})
        .front();
}

LineFit fitLogLog(const std::vector<double>& x, const std::vector<double>& y) {
    LineFit f;
    std::vector<double> lx, ly;
    for (size_t i = 0; i < std::min(x.size(), y.size()); ++i)
        if (x[i] > 0 && y[i] > 0 && std::isfinite(x[i]) && std::isfinite(y[i])) {
            lx.push_back(std::log(x[i]));
            ly.push_back(std::log(y[i]));
        }
    f.points = int(lx.size());
    if (lx.size() < 2)
        return f;
    const double n = double(lx.size());
    double mx = 0, my = 0;
    for (size_t i = 0; i < lx.size(); ++i) {
        mx += lx[i] / n;
        my += ly[i] / n;
    }
    double sxx = 0, sxy = 0, syy = 0;
    for (size_t i = 0; i < lx.size(); ++i) {
        sxx += (lx[i] - mx) * (lx[i] - mx);
        sxy += (lx[i] - mx) * (ly[i] - my);
        syy += (ly[i] - my) * (ly[i] - my);
    }
    if (sxx <= 0)
        return f;
    f.slope = sxy / sxx;
    f.intercept = my - f.slope * mx;
    // R² = 1 − SS_res / SS_tot; a perfectly flat series fits perfectly.
    const double ssRes = syy - f.slope * sxy;
    f.r2 = syy > 0 ? 1.0 - std::max(0.0, ssRes) / syy : 1.0;
    return f;
}

std::vector<size_t> paretoFront(const std::vector<double>& time, const std::vector<double>& error) {
    std::vector<size_t> order;
    for (size_t i = 0; i < std::min(time.size(), error.size()); ++i)
        if (std::isfinite(time[i]) && std::isfinite(error[i]))
            order.push_back(i);
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
        return time[a] != time[b] ? time[a] < time[b] : error[a] < error[b];
    });
    // Sweep by increasing time: a point is on the front when it is more accurate than every
    // faster one.
    std::vector<size_t> front;
    double best = std::numeric_limits<double>::infinity();
    for (size_t i : order)
        if (error[i] < best) {
            front.push_back(i);
            best = error[i];
        }
    return front;
}

namespace {

std::string csvNum(double v) {
    if (std::isnan(v))
        return "";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
}

nlohmann::json jnum(double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

const char* kMetricNames[] = {"ncells",  "vdist", "pdepth", "nsamples",
                              "reached", "vmax",  "vmin",   "first"};

} // namespace

std::string benchCsv(const std::vector<BenchRecord>& records) {
    std::ostringstream s;
    s << "source,algorithm,view,width,height,threads,step,median_s,min_s,max_s,runs,rays_per_s,"
         "segments_per_s,setup_ms,peak_mib,peak_delta_mib,rms_rgba,max_rgba,max_R,max_G,max_B,"
         "max_A";
    for (const char* m : kMetricNames)
        s << ",max_" << m;
    s << "\n";
    for (const BenchRecord& r : records) {
        const auto err = [&](const std::string& ch) {
            const auto it = r.error.maxAbs.find(ch);
            return (r.hasError && it != r.error.maxAbs.end()) ? csvNum(it->second) : std::string();
        };
        const double step = !std::isnan(r.stepUsed)
                                ? r.stepUsed
                                : (r.config.step > 0 ? r.config.step : kNotMeasured);
        s << r.source << "," << r.config.algorithm << ",\"" << r.config.view << "\","
          << r.config.width << "," << r.config.height << "," << r.config.threads << ","
          << csvNum(step) << "," << csvNum(r.time.median) << "," << csvNum(r.time.min) << ","
          << csvNum(r.time.max) << "," << r.time.runs.size() << "," << csvNum(r.raysPerSecond)
          << "," << csvNum(r.segmentsPerSecond) << "," << csvNum(r.setupMs) << ","
          << csvNum(r.peakMiB) << "," << csvNum(r.peakDeltaMiB) << ","
          << (r.hasError ? csvNum(r.error.rmsRgba) : "") << ","
          << (r.hasError ? csvNum(r.error.maxRgba) : "");
        for (const char* ch : {"R", "G", "B", "A"})
            s << "," << err(ch);
        for (const char* m : kMetricNames)
            s << "," << err(m);
        s << "\n";
    }
    return s.str();
}

nlohmann::json benchJson(const BenchRecord& r) {
    nlohmann::json j;
    j["source"] = r.source;
    j["algorithm"] = r.config.algorithm;
    j["view"] = r.config.view;
    j["width"] = r.config.width;
    j["height"] = r.config.height;
    j["threads"] = r.config.threads;
    j["step"] = jnum(!std::isnan(r.stepUsed) ? r.stepUsed
                                             : (r.config.step > 0 ? r.config.step : kNotMeasured));
    j["seconds"] = {
        {"median", r.time.median}, {"min", r.time.min}, {"max", r.time.max}, {"runs", r.time.runs}};
    j["rays_per_second"] = jnum(r.raysPerSecond);
    j["segments_per_second"] = jnum(r.segmentsPerSecond);
    j["setup_ms"] = jnum(r.setupMs);
    j["peak_mib"] = jnum(r.peakMiB);
    j["peak_delta_mib"] = jnum(r.peakDeltaMiB);
    if (r.hasError) {
        nlohmann::json e = {{"rms_rgba", r.error.rmsRgba}, {"max_rgba", r.error.maxRgba}};
        nlohmann::json per = nlohmann::json::object();
        for (const auto& [k, v] : r.error.maxAbs)
            per[k] = v;
        e["max_abs"] = per;
        j["error_vs_ray_exact"] = e;
    } else {
        j["error_vs_ray_exact"] = nullptr;
    }
    nlohmann::json st = nlohmann::json::object();
    for (const auto& [k, v] : r.stats)
        st[k] = jnum(v);
    j["stats"] = st;
    return j;
}

// --- Orders of convergence ------------------------------------------------------------------

Scene convergenceScene(int cells, int width, int height) {
    // An 8-unit box whatever the resolution, so refining the grid keeps the world geometry,
    // the TF's σ per unit length and the camera.
    const double side = 8.0;
    const glm::dvec3 spacing(side / cells);
    Scene s;
    s.name = "convergence-ml" + std::to_string(cells);
    s.grid = generateVolume("marschner-lobb", glm::ivec3(cells + 1),
                            nlohmann::json{{"fm", 1.0}, {"alpha", 0.25}}, spacing, glm::dvec3(0.0));
    // One linear piece over the field's range [0, 1]: σ from 0.05 to 0.6 per unit, so a ray
    // through the box reaches an optical depth of about 2 — neither transparent nor opaque.
    s.tf = TransferFunction::fromSigma({{0.0, 0.9, 0.2, 0.1, 0.05}, {1.0, 0.1, 0.6, 1.0, 0.6}});
    s.camera.projection = Projection::Orthographic;
    s.camera.view = OrbitView{33, 21, 0, 1.1};
    s.width = width;
    s.height = height;
    return s;
}

double documentedOrder(const std::string& algorithm, const std::string& parameter,
                       std::string* where) {
    // The catalogue's documented orders (core/algorithm.h).
    const AlgorithmInfo* a = findAlgorithm(algorithm);
    ConvergenceOrder o;
    if (a && parameter == "step")
        o = a->orderInStep;
    else if (a && parameter == "cell")
        o = a->orderInCell;
    if (where)
        *where = o.where;
    return o.order > 0 ? o.order : kNotMeasured;
}

std::vector<ConvergenceSeries>
runConvergence(const AlgorithmRegistry& registry, const Scene& scene,
               const std::function<Scene(int cells)>& gridScene, const ConvergenceOptions& options,
               const std::function<void(const std::string&)>& onProgress) {
    const AlgorithmInfo* exact = registry.find("ray-exact");
    if (!exact || !exact->built())
        throw InputError("", "--convergence", "ray-exact", "the reference renderer is not built");
    RenderOptions ro;
    ro.threads = options.threads;
    ro.cancel = options.cancel;
    ro.metrics = MetricSet::none();
    auto timed = [](const AlgorithmInfo& a, const Scene& s, const Camera& c, const RenderOptions& o,
                    double* seconds) {
        const auto t0 = std::chrono::steady_clock::now();
        RenderResult r = a.render(s.volume(), c, o);
        *seconds = secondsSince(t0);
        return r;
    };
    std::vector<ConvergenceSeries> out;

    // Step refinement: one reference, the steps relative to the smallest spacing.
    {
        Scene s = scene;
        s.width = options.width;
        s.height = options.height;
        const Camera cam = s.makeCamera();
        const RenderResult ref = exact->render(s.volume(), cam, ro);
        const glm::dvec3 sp = s.grid.spacing();
        const double unit = std::min({sp.x, sp.y, sp.z});
        for (const std::string& name : options.stepAlgorithms) {
            const AlgorithmInfo* a = registry.find(name);
            if (!a || !a->built())
                continue;
            if (onProgress)
                onProgress(name + " (step)");
            ConvergenceSeries cs;
            cs.algorithm = name;
            cs.parameter = "step";
            cs.documentedOrder = documentedOrder(name, "step", &cs.documentedIn);
            for (double f : options.steps) {
                RenderOptions o = ro;
                o.step = f * unit;
                double sec = 0;
                const RenderResult r = timed(*a, s, cam, o, &sec);
                cs.h.push_back(o.step);
                cs.error.push_back(imageError(ref.image, r.image).rmsRgba);
                cs.seconds.push_back(sec);
            }
            cs.fit = fitLogLog(cs.h, cs.error);
            out.push_back(std::move(cs));
        }
    }

    // Grid refinement: the same analytic field on finer grids, each against its own ray-exact.
    if (gridScene) {
        std::vector<ConvergenceSeries> series;
        for (const std::string& name : options.gridAlgorithms) {
            const AlgorithmInfo* a = registry.find(name);
            if (!a || !a->built())
                continue;
            ConvergenceSeries cs;
            cs.algorithm = name;
            cs.parameter = "cell";
            cs.documentedOrder = documentedOrder(name, "cell", &cs.documentedIn);
            series.push_back(std::move(cs));
        }
        for (int cells : options.cells) {
            if (onProgress)
                onProgress("grid " + std::to_string(cells) + "^3 cells");
            Scene s = gridScene(cells);
            s.width = options.width;
            s.height = options.height;
            const Camera cam = s.makeCamera();
            const RenderResult ref = exact->render(s.volume(), cam, ro);
            const glm::dvec3 sp = s.grid.spacing();
            for (ConvergenceSeries& cs : series) {
                double sec = 0;
                const RenderResult r = timed(*registry.find(cs.algorithm), s, cam, ro, &sec);
                cs.h.push_back(std::max({sp.x, sp.y, sp.z}));
                cs.error.push_back(imageError(ref.image, r.image).rmsRgba);
                cs.seconds.push_back(sec);
            }
        }
        for (ConvergenceSeries& cs : series) {
            cs.fit = fitLogLog(cs.h, cs.error);
            out.push_back(std::move(cs));
        }
    }
    return out;
}

} // namespace dvrx::bench
