#include "bench/suite.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/error.h"
#include "io/generators.h"
#include "report/svg_plot.h"

namespace dvrx::bench {

namespace fs = std::filesystem;
using report::PlotSeries;
using report::PlotSpec;
using report::renderSvgPlot;

std::string fmtNum(double v, const char* f) {
    if (!std::isfinite(v))
        return "-";
    char b[40];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

int64_t suiteSteps(const SuiteRequest& request) {
    int64_t configs = 0;
    for (const AlgorithmInfo* a : request.algorithms)
        configs += a->takesStep && !request.steps.empty() ? int64_t(request.steps.size()) : 1;
    return int64_t(request.sizes.size()) * (1 + configs * int64_t(request.threads.size()));
}

std::vector<BenchRecord> runSuite(const AlgorithmInfo& exact, const Scene& base,
                                  const SuiteRequest& request, Progress* progress) {
    // The configurations, then the progress bar over them.
    // One job per algorithm, step and size; its thread counts are timed interleaved.
    struct Job {
        const AlgorithmInfo* algo;
        double step;
        int w, h;
    };
    std::vector<Job> jobs;
    for (const auto& [w, h] : request.sizes)
        for (const AlgorithmInfo* a : request.algorithms) {
            if (a->takesStep && !request.steps.empty())
                for (double s : request.steps)
                    jobs.push_back({a, s, w, h});
            else
                jobs.push_back({a, 0.0, w, h});
        }

    std::vector<BenchRecord> records;
    for (const auto& [w, h] : request.sizes) {
        Scene scene = base;
        scene.width = w;
        scene.height = h;
        const Camera camera = scene.makeCamera();
        // The reference: ray-exact with every core, RGBA and the metrics the error compares.
        RenderOptions refOpt;
        refOpt.cancel = request.cancel;
        refOpt.threads = *std::max_element(request.threads.begin(), request.threads.end());
        refOpt.metrics = request.errorMetrics;
        refOpt.threshold = scene.render.threshold;
        refOpt.stop = scene.render.stop;
        const RenderResult reference = exact.render(scene.volume(), camera, refOpt);
        if (progress)
            progress->add(1);
        for (const Job& job : jobs) {
            if (job.w != w || job.h != h)
                continue;
            std::vector<RenderOptions> group;
            std::vector<BenchConfig> labels;
            for (int th : request.threads) {
                RenderOptions ro = scene.render;
                ro.cancel = request.cancel;
                ro.threads = th;
                ro.metrics = request.timedMetrics;
                if (job.step > 0)
                    ro.step = job.step;
                group.push_back(ro);
                labels.push_back({job.algo->name, job.step, w, h, th, request.view});
            }
            const bool isReference = job.algo->name == "ray-exact";
            for (BenchRecord& r : runBenchGroup(*job.algo, scene, camera, group, request.repeat,
                                                isReference ? nullptr : &reference.image,
                                                request.errorMetrics, labels)) {
                if (isReference)
                    r.hasError = true; // the reference itself: error 0 by definition
                records.push_back(std::move(r));
            }
            if (progress)
                progress->add(int64_t(request.threads.size()));
        }
        for (const auto& p : request.peers) {
            if (!p.is_object() || p.value("width", 0) != w || p.value("height", 0) != h)
                continue;
            BenchRecord r;
            r.source = p.value("name", std::string("peer"));
            r.config = {p.value("mapper", r.source),
                        p.value("sample_distance", 0.0),
                        w,
                        h,
                        p.value("threads", 0),
                        request.view};
            r.time = summarizeTimes(p.value("seconds", std::vector<double>{}));
            r.raysPerSecond = r.time.median > 0 ? double(w) * h / r.time.median : kNotMeasured;
            if (p.contains("setup_seconds") && p["setup_seconds"].is_number())
                r.setupMs = 1000.0 * p["setup_seconds"].get<double>();
            fs::path img = p.value("image", std::string());
            if (img.is_relative())
                img = request.peersDir / img;
            r.error = imageError(reference.image, readPeerImage(img, w, h));
            r.hasError = true;
            records.push_back(std::move(r));
        }
    }

    return records;
}

LayeredImage readPeerImage(const fs::path& file, int w, int h) {
    std::ifstream f(file, std::ios::binary);
    if (!f)
        throw InputError(file.string(), "image", file.string(), "cannot open the peer image");
    std::vector<float> rgba(size_t(w) * h * 4);
    f.read(reinterpret_cast<char*>(rgba.data()), std::streamsize(rgba.size() * sizeof(float)));
    if (f.gcount() != std::streamsize(rgba.size() * sizeof(float)))
        throw InputError(file.string(), "image", std::to_string(f.gcount()) + " bytes",
                         "expected " + std::to_string(rgba.size() * 4) + " bytes of float32 RGBA");
    LayeredImage img(w, h);
    const char* names[4] = {"R", "G", "B", "A"};
    for (int c = 0; c < 4; ++c) {
        auto& ch = img.addChannel(names[c]);
        for (size_t i = 0; i < ch.size(); ++i)
            ch[i] = rgba[i * 4 + c];
    }
    return img;
}

/// The same table in Markdown (bench/RESULTS.md collects these), with speed-ups when several
/// thread counts ran.
std::string markdownTable(const std::vector<BenchRecord>& recs, const std::string& heading) {
    std::ostringstream o;
    o << "### " << heading << "\n\n";
    o << "| algorithm | size | threads | step | median s | min s | max s | Mrays/s | Msegments/s "
         "| set-up ms | peak MiB | RMS err RGBA | max err RGBA | max Δncells | max Δpdepth |\n";
    o << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const BenchRecord& r : recs) {
        const double step =
            std::isfinite(r.stepUsed) ? r.stepUsed : (r.config.step > 0 ? r.config.step : NAN);
        auto metric = [&](const char* m) {
            const auto it = r.error.maxAbs.find(m);
            return it == r.error.maxAbs.end() ? std::string("-") : fmtNum(it->second, "%.3g");
        };
        o << "| " << (r.source == "dvrx" ? r.config.algorithm : r.source + " (peer)") << " | "
          << r.config.width << "x" << r.config.height << " | " << r.config.threads << " | "
          << fmtNum(step, "%.3g") << " | " << fmtNum(r.time.median) << " | " << fmtNum(r.time.min)
          << " | " << fmtNum(r.time.max) << " | " << fmtNum(r.raysPerSecond / 1e6, "%.3g") << " | "
          << fmtNum(r.segmentsPerSecond / 1e6, "%.3g") << " | " << fmtNum(r.setupMs, "%.3g")
          << " | " << fmtNum(r.peakMiB, "%.0f") << " | "
          << (r.hasError ? fmtNum(r.error.rmsRgba, "%.3e") : "-") << " | "
          << (r.hasError ? fmtNum(r.error.maxRgba, "%.3e") : "-") << " | " << metric("ncells")
          << " | " << metric("pdepth") << " |\n";
    }
    // Speed-up from the fewest to the most threads, per algorithm and step.
    std::map<std::string, std::map<int, double>> t;
    for (const BenchRecord& r : recs)
        if (r.source == "dvrx")
            t[r.config.algorithm + (r.config.step > 0 ? " h=" + fmtNum(r.config.step, "%.3g") : "")]
             [r.config.threads] = r.time.median;
    bool any = false;
    for (const auto& [k, m] : t)
        if (m.size() > 1) {
            if (!any)
                o << "\n| algorithm | threads | median s | speed-up |\n|---|---|---|---|\n";
            any = true;
            const double base = m.begin()->second;
            for (const auto& [th, sec] : m)
                o << "| " << k << " | " << th << " | " << fmtNum(sec) << " | "
                  << fmtNum(base / sec, "%.2f") << "x |\n";
        }
    o << "\n";
    return o.str();
}

/// Error against time, one series per algorithm (steps connected), peers hollow, the front.
std::string errorTimePlot(const std::vector<BenchRecord>& recs, const std::string& title) {
    PlotSpec spec;
    spec.title = title;
    spec.xLabel = "median wall time per frame (s)";
    spec.yLabel = "RMS error of RGBA against ray-exact";
    spec.logX = spec.logY = true;
    std::vector<std::string> order;
    std::map<std::string, report::PlotSeries> byName;
    std::vector<double> t, e;
    std::vector<report::PlotPoint> all;
    for (const BenchRecord& r : recs) {
        if (!r.hasError || r.error.rmsRgba <= 0)
            continue;
        const std::string name = r.source == "dvrx" ? r.config.algorithm : r.source;
        if (!byName.count(name)) {
            order.push_back(name);
            report::PlotSeries s;
            s.name = name;
            s.connect = true;
            s.hollow = r.source != "dvrx";
            byName[name] = s;
        }
        report::PlotPoint p{r.time.median, r.error.rmsRgba, ""};
        const double step = std::isfinite(r.stepUsed) ? r.stepUsed : r.config.step;
        if (step > 0)
            p.label = "h=" + fmtNum(step, "%.3g");
        byName[name].points.push_back(p);
        byName[name].annotate = byName[name].points.size() > 1;
        t.push_back(p.x);
        e.push_back(p.y);
        all.push_back(p);
    }
    for (auto& [name, s] : byName)
        std::sort(s.points.begin(), s.points.end(),
                  [](const report::PlotPoint& a, const report::PlotPoint& b) { return a.x < b.x; });
    for (const std::string& n : order)
        spec.series.push_back(byName[n]);
    for (size_t i : bench::paretoFront(t, e))
        spec.front.push_back(all[i]);
    return report::renderSvgPlot(spec);
}

/// Speed-up over the smallest thread count, per algorithm, with the ideal line.
std::string speedupPlot(const std::vector<BenchRecord>& recs, const std::string& title) {
    PlotSpec spec;
    spec.title = title;
    spec.xLabel = "threads";
    spec.yLabel = "speed-up over the fewest threads (median times)";
    std::map<std::string, std::map<int, double>> times; // key: algorithm [step]
    std::vector<std::string> order;
    int tmin = 1 << 30, tmax = 0;
    for (const BenchRecord& r : recs) {
        if (r.source != "dvrx")
            continue;
        std::string key = r.config.algorithm;
        if (r.config.step > 0)
            key += " h=" + fmtNum(r.config.step, "%.3g");
        key += " " + std::to_string(r.config.width) + "x" + std::to_string(r.config.height);
        if (!times.count(key))
            order.push_back(key);
        times[key][r.config.threads] = r.time.median;
        tmin = std::min(tmin, r.config.threads);
        tmax = std::max(tmax, r.config.threads);
    }
    for (const std::string& k : order) {
        const auto& m = times[k];
        if (!m.count(tmin))
            continue;
        report::PlotSeries s;
        s.name = k;
        s.connect = true;
        for (const auto& [th, sec] : m)
            s.points.push_back({double(th), m.at(tmin) / sec, fmtNum(m.at(tmin) / sec, "%.2fx")});
        spec.series.push_back(s);
    }
    report::PlotSeries ideal;
    ideal.name = "ideal (linear)";
    ideal.connect = true;
    ideal.dashed = true;
    ideal.markers = false;
    ideal.color = "#888888";
    ideal.points = {{double(tmin), 1.0, ""}, {double(tmax), double(tmax) / tmin, ""}};
    spec.series.push_back(ideal);
    return report::renderSvgPlot(spec);
}

/// The grid of the scene's analytic generator resampled with `cells` cells per axis over the
/// same box; empty when the scene's volume is a file.
std::function<Scene(int)> generatorRefinement(const Scene& scene) {
    const nlohmann::json& v =
        scene.json.contains("volume") ? scene.json["volume"] : nlohmann::json();
    if (!v.is_object() || !v.contains("generator") || v["generator"] == "corners3")
        return {};
    return [scene, v](int cells) {
        Scene s = scene;
        const glm::dvec3 extent = scene.grid.boundsUpper() - scene.grid.boundsLower();
        const glm::ivec3 cd = scene.grid.cellDims();
        const int longest = std::max({cd.x, cd.y, cd.z});
        // Keep the aspect of the cell counts; the longest axis gets `cells`.
        glm::ivec3 dims;
        for (int a = 0; a < 3; ++a)
            dims[a] = std::max(1, int(std::lround(double(cd[a]) * cells / longest))) + 1;
        const glm::dvec3 spacing = extent / glm::dvec3(dims - 1);
        s.grid = generateVolume(v["generator"].get<std::string>(), dims,
                                v.value("params", nlohmann::json::object()), spacing,
                                scene.grid.boundsLower());
        return s;
    };
}

std::string convergenceCsv(const std::vector<ConvergenceSeries>& series) {
    std::ostringstream csv;
    csv << "algorithm,parameter,h,rms_rgba,seconds\n";
    for (const auto& s : series)
        for (size_t i = 0; i < s.h.size(); ++i)
            csv << s.algorithm << "," << s.parameter << "," << s.h[i] << "," << s.error[i] << ","
                << s.seconds[i] << "\n";
    return csv.str();
}

nlohmann::json convergenceJson(const std::vector<ConvergenceSeries>& series, double tolerance,
                               bool* ok) {
    nlohmann::json j = nlohmann::json::array();
    bool all = true;
    for (const auto& s : series) {
        const bool checked = std::isfinite(s.documentedOrder);
        const bool pass = !checked || std::abs(s.fit.slope - s.documentedOrder) <= tolerance;
        all = all && pass;
        j.push_back(
            {{"algorithm", s.algorithm},
             {"parameter", s.parameter},
             {"h", s.h},
             {"rms_rgba", s.error},
             {"seconds", s.seconds},
             {"observed_order", s.fit.slope},
             {"r2", s.fit.r2},
             {"documented_order", checked ? nlohmann::json(s.documentedOrder) : nlohmann::json()},
             {"documented_in", s.documentedIn},
             {"within_tolerance", checked ? nlohmann::json(pass) : nlohmann::json()}});
    }
    if (ok)
        *ok = all;
    return j;
}

std::string convergencePlot(const std::vector<ConvergenceSeries>& series,
                            const std::string& title) {
    PlotSpec spec;
    spec.title = title;
    spec.xLabel = "step or cell size h (world units)";
    spec.yLabel = "RMS error of RGBA against ray-exact";
    spec.logX = spec.logY = true;
    for (const auto& s : series) {
        PlotSeries ps;
        ps.name = s.algorithm + " (" + s.parameter + ", p=" + fmtNum(s.fit.slope, "%.2f") + ")";
        ps.connect = true;
        for (size_t i = 0; i < s.h.size(); ++i)
            ps.points.push_back({s.h[i], s.error[i], ""});
        spec.series.push_back(ps);
    }
    return renderSvgPlot(spec);
}

std::string convergenceMarkdown(const std::vector<ConvergenceSeries>& series) {
    std::ostringstream md;
    md << "| algorithm | refined | h range | documented order | observed order | R² | points "
          "| documented in |\n|---|---|---|---|---|---|---|---|\n";
    for (const auto& s : series)
        md << "| " << s.algorithm << " | " << s.parameter << " | " << fmtNum(s.h.front(), "%.3g")
           << " … " << fmtNum(s.h.back(), "%.3g") << " | " << fmtNum(s.documentedOrder, "%.0f")
           << " | " << fmtNum(s.fit.slope, "%.3f") << " | " << fmtNum(s.fit.r2, "%.4f") << " | "
           << s.fit.points << " | " << s.documentedIn << " |\n";
    return md.str();
}

} // namespace dvrx::bench
