// Cost against size (issue 16; not a test): render time against the volume size (n³ generator
// scenes at one image size) and against the image size (one volume), for a few algorithms, with
// the exponent of a log-log least-squares fit; and the process's resident peak (VmHWM, reset
// before each point) against the bound "the volume's own size + 64 MiB".
//
//   build/bench/dvrx_scaling_bench [-o DIR] [--runs N] [--algos a,b,c] [--volumes 64,128,...]
//       [--volume-image S] [--images 256,512,...] [--image-volume N] [--threads T] [--quick]
//       [--replot DIR/scaling.csv]
//
// Writes DIR/scaling.csv, DIR/scaling.md (the tables) and DIR/scaling_volume.svg,
// DIR/scaling_image.svg, DIR/scaling_memory.svg. `make bench-scaling` runs it into
// bench/results/scaling; `--quick` (tiny sizes) is the ctest smoke form.
//
// The scene: the Marschner-Lobb signal of scenes/marschner-lobb-dense.json (fm 6, alpha 0.25)
// on n³ vertices under that scene's dense TF, σ scaled by 127/(n−1) so that every n has the
// optical depth of the 128³ scene (spacing 1 per cell: without the scaling the larger volumes
// would turn opaque and end their rays early, and the sweep would measure the early exit).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <malloc.h>
#include <sstream>
#include <string>
#include <vector>

#include "bench/bench.h"
#include "bench/bench_support.h"
#include "core/allocator.h"
#include "renderers/renderers.h"
#include "report/svg_plot.h"

using namespace dvrx;
using namespace dvrx::bench;
using dvrx::report::PlotSeries;
using dvrx::report::PlotSpec;
using dvrx::report::renderSvgPlot;

namespace {

struct ScalingPoint {
    std::string sweep; ///< "volume" or "image"
    std::string algo;
    int n = 0;     ///< vertices per axis
    int image = 0; ///< pixels per axis
    double seconds = 0;
    double volumeMiB = 0, baseMiB = 0, peakMiB = 0, boundMiB = 0;
};

std::vector<int> parseInts(const char* s) {
    std::vector<int> out;
    std::stringstream ss(s);
    std::string item;
    while (std::getline(ss, item, ','))
        out.push_back(std::atoi(item.c_str()));
    return out;
}

std::vector<std::string> parseNames(const char* s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string item;
    while (std::getline(ss, item, ','))
        out.push_back(item);
    return out;
}

/// The dense Marschner-Lobb scene on n³ vertices (σ scaled to the 128³ optical depth).
Scene denseScene(int n) {
    Scene s;
    s.grid = generateVolume("marschner-lobb", glm::ivec3(n), {{"fm", 6}, {"alpha", 0.25}},
                            std::nullopt, std::nullopt);
    const double scale = 127.0 / double(n - 1);
    std::vector<TfPoint> pts = {{0.0, 0.0, 0.0, 0.0, 0.0},
                                {0.1, 0.1, 0.2, 0.6, 0.004},
                                {0.5, 0.9, 0.9, 0.9, 0.02},
                                {0.9, 1.0, 0.5, 0.1, 0.05},
                                {1.0, 1.0, 0.4, 0.1, 0.05}};
    for (auto& p : pts)
        p.sigma *= scale;
    s.tf = TransferFunction::fromSigma(pts);
    return s;
}

/// One point: `runs` timed renders (the first one after a warm-up when it is short), median;
/// the resident peak over them with the volume resident.
ScalingPoint measure(const AlgorithmInfo& algo, const Scene& scene, int image, int runs,
                     int threads, double baseMiB) {
    RenderOptions o;
    o.threads = threads;
    o.metrics = MetricSet::none();
    const Camera cam = obliqueCamera(scene.grid, image);
    ResidentMemory::resetPeak();
    std::vector<double> t;
    const double first = algo.render(scene.volume(), cam, o).seconds;
    if (first > 0.5)
        t.push_back(first); // long enough to need no warm-up
    while (int(t.size()) < runs)
        t.push_back(algo.render(scene.volume(), cam, o).seconds);
    ScalingPoint p;
    p.algo = algo.name;
    p.n = scene.grid.dims().x;
    p.image = image;
    p.seconds = median(t);
    p.volumeMiB = double(scene.grid.values().size() * sizeof(float)) / (1024.0 * 1024.0);
    p.baseMiB = baseMiB;
    p.peakMiB = ResidentMemory::peakMiB();
    p.boundMiB = p.volumeMiB + 64.0;
    return p;
}

std::string fmt(const char* f, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return buf;
}

/// Exponent of time against x (voxels or pixels) for one algorithm of one sweep.
LineFit fitSweep(const std::vector<ScalingPoint>& pts, const std::string& sweep,
                 const std::string& algo) {
    std::vector<double> x, y;
    for (const auto& p : pts)
        if (p.sweep == sweep && p.algo == algo) {
            x.push_back(sweep == "volume" ? std::pow(double(p.n), 3) : double(p.image) * p.image);
            y.push_back(p.seconds);
        }
    return fitLogLog(x, y);
}

std::string sweepPlot(const std::vector<ScalingPoint>& pts, const std::vector<std::string>& algos,
                      const std::string& sweep, const std::string& title) {
    PlotSpec spec;
    spec.title = title;
    spec.xLabel = sweep == "volume" ? "voxels (n³)" : "pixels (S²)";
    spec.yLabel = "render time [s]";
    spec.logX = spec.logY = true;
    for (const auto& a : algos) {
        PlotSeries s;
        const LineFit fit = fitSweep(pts, sweep, a);
        s.name = a + ": t ∝ x^" + fmt("%.2f", fit.slope);
        s.connect = true;
        for (const auto& p : pts)
            if (p.sweep == sweep && p.algo == a) {
                const double x =
                    sweep == "volume" ? std::pow(double(p.n), 3) : double(p.image) * p.image;
                s.points.push_back(
                    {x, p.seconds, std::to_string(p.n) + "³, " + std::to_string(p.image) + "²"});
            }
        spec.series.push_back(std::move(s));
    }
    return renderSvgPlot(spec);
}

std::string memoryPlot(const std::vector<ScalingPoint>& pts,
                       const std::vector<std::string>& algos) {
    PlotSpec spec;
    spec.title = "resident peak (VmHWM) less the RSS before the volume, volume sweep";
    spec.xLabel = "volume size [MiB]";
    spec.yLabel = "peak − RSS before the volume [MiB]";
    spec.logX = spec.logY = true;
    for (const auto& a : algos) {
        PlotSeries s;
        s.name = a;
        s.connect = true;
        for (const auto& p : pts)
            if (p.sweep == "volume" && p.algo == a)
                s.points.push_back({p.volumeMiB, p.peakMiB - p.baseMiB, std::to_string(p.n) + "³"});
        spec.series.push_back(std::move(s));
    }
    PlotSeries bound;
    bound.name = "bound: volume + 64 MiB";
    bound.connect = true;
    bound.dashed = true;
    bound.markers = false;
    bound.color = "#888888";
    for (const auto& p : pts)
        if (p.sweep == "volume" && p.algo == algos.front())
            bound.points.push_back({p.volumeMiB, p.boundMiB, ""});
    spec.series.push_back(std::move(bound));
    return renderSvgPlot(spec);
}

/// The rows of a scaling.csv written before (--replot: tables and plots again, no renders).
std::vector<ScalingPoint> readCsv(const std::filesystem::path& path) {
    std::ifstream f(path);
    if (!f)
        throw std::runtime_error("cannot read " + path.string());
    std::vector<ScalingPoint> pts;
    std::string line;
    std::getline(f, line); // header
    while (std::getline(f, line)) {
        const std::vector<std::string> c = parseNames(line.c_str());
        if (c.size() < 9)
            continue;
        ScalingPoint p;
        p.sweep = c[0];
        p.algo = c[1];
        p.n = std::stoi(c[2]);
        p.image = std::stoi(c[3]);
        p.seconds = std::stod(c[4]);
        p.volumeMiB = std::stod(c[5]);
        p.baseMiB = std::stod(c[6]);
        p.peakMiB = std::stod(c[7]);
        p.boundMiB = std::stod(c[8]);
        pts.push_back(p);
    }
    return pts;
}

std::string markdown(const std::vector<ScalingPoint>& pts, const std::vector<std::string>& algos,
                     int runs, int threads) {
    std::ostringstream md;
    md << "Median of " << runs << " timed render(s) per point, " << threads
       << " threads, --metrics none, orthographic view 30,20. Peak = the process's resident peak "
          "(VmHWM of /proc/self/status, reset before each point: it holds the resident volume, "
          "the render's buffers and the process's own resident memory — libraries, allocator). "
          "RSS before volume = VmRSS before the scene was generated, after malloc_trim(0) "
          "returned what earlier points left; peak − RSS before is what the volume and the "
          "render added, and is checked "
          "against the bound, volume + 64 MiB (the issue's, stated for a 512² render; a 2048² "
          "image alone is 64 MiB of float32 RGBA).\n\n";
    md << "| sweep | algorithm | volume | image | median s | volume MiB | RSS before volume MiB "
          "| peak MiB | peak − RSS before MiB | bound MiB | within bound |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& p : pts)
        md << "| " << p.sweep << " | " << p.algo << " | " << p.n << "³ | " << p.image << "² | "
           << fmt("%.4g", p.seconds) << " | " << fmt("%.1f", p.volumeMiB) << " | "
           << fmt("%.1f", p.baseMiB) << " | " << fmt("%.1f", p.peakMiB) << " | "
           << fmt("%.1f", p.peakMiB - p.baseMiB) << " | " << fmt("%.1f", p.boundMiB) << " | "
           << (p.peakMiB - p.baseMiB <= p.boundMiB ? "yes" : "**no**") << " |\n";
    md << "\n| algorithm | exponent in voxels (volume sweep) | R² | exponent in pixels (image "
          "sweep) | R² |\n|---|---|---|---|---|\n";
    for (const auto& a : algos) {
        const LineFit v = fitSweep(pts, "volume", a), i = fitSweep(pts, "image", a);
        md << "| " << a << " | " << fmt("%.3f", v.slope) << " | " << fmt("%.3f", v.r2) << " | "
           << fmt("%.3f", i.slope) << " | " << fmt("%.3f", i.r2) << " |\n";
    }
    return md.str();
}

} // namespace

int main(int argc, char** argv) {
    configureAllocator(); // as dvrx does
    int runs = 1, threads = 2, volumeImage = 256, imageVolume = 64;
    std::vector<int> volumes = {64, 128, 256, 512}, images = {256, 512, 1024, 2048};
    std::vector<std::string> algos = {"ray-face-data", "ray-regular", "proj-face-data"};
    std::filesystem::path out = "scaling-out", replot;
    for (int i = 1; i < argc; ++i) {
        const bool more = i + 1 < argc;
        if (!std::strcmp(argv[i], "-o") && more)
            out = argv[++i];
        else if (!std::strcmp(argv[i], "--runs") && more)
            runs = std::max(1, std::atoi(argv[++i]));
        else if (!std::strcmp(argv[i], "--threads") && more)
            threads = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--algos") && more)
            algos = parseNames(argv[++i]);
        else if (!std::strcmp(argv[i], "--volumes") && more)
            volumes = parseInts(argv[++i]);
        else if (!std::strcmp(argv[i], "--images") && more)
            images = parseInts(argv[++i]);
        else if (!std::strcmp(argv[i], "--volume-image") && more)
            volumeImage = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--image-volume") && more)
            imageVolume = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--replot") && more)
            replot = argv[++i];
        else if (!std::strcmp(argv[i], "--quick")) {
            volumes = {9, 17, 33};
            images = {16, 32, 64};
            volumeImage = 32;
            imageVolume = 17;
        } else {
            std::fprintf(stderr, "dvrx_scaling_bench: unknown or incomplete option %s\n", argv[i]);
            return 2;
        }
    }
    const auto& registry = builtAlgorithms();
    std::vector<const AlgorithmInfo*> infos;
    for (const auto& a : algos)
        infos.push_back(&registry.require(a, "--algos"));
    std::filesystem::create_directories(out);

    std::vector<ScalingPoint> pts;
    auto sweep = [&](const std::string& name, int n, const std::vector<int>& sizes) {
        // What the allocator kept from earlier points goes back first, so that "RSS before"
        // is the process's own and the volume's pages are counted in the peak.
        malloc_trim(0);
        const double base = ResidentMemory::currentMiB();
        const Scene scene = denseScene(n);
        for (int image : sizes)
            for (const auto* a : infos) {
                ScalingPoint p = measure(*a, scene, image, runs, threads, base);
                p.sweep = name;
                std::printf("%-6s %-16s %4d^3 %4d^2  %8.4f s  peak %7.1f MiB (volume %.1f, "
                            "before %.1f)\n",
                            name.c_str(), a->name.c_str(), n, image, p.seconds, p.peakMiB,
                            p.volumeMiB, base);
                std::fflush(stdout);
                pts.push_back(p);
            }
    };
    if (!replot.empty()) {
        pts = readCsv(replot);
    } else {
        // The image sweep first: the small volume, before the large ones raise what the
        // allocator keeps resident.
        sweep("image", imageVolume, images);
        for (int n : volumes)
            sweep("volume", n, {volumeImage});
    }

    std::ostringstream csv;
    csv << "sweep,algorithm,n,image,seconds,volume_mib,base_mib,peak_mib,bound_mib\n";
    for (const auto& p : pts)
        csv << p.sweep << "," << p.algo << "," << p.n << "," << p.image << ","
            << fmt("%.6g", p.seconds) << "," << fmt("%.3f", p.volumeMiB) << ","
            << fmt("%.3f", p.baseMiB) << "," << fmt("%.3f", p.peakMiB) << ","
            << fmt("%.3f", p.boundMiB) << "\n";
    writeTextFile(out / "scaling.csv", csv.str());
    writeTextFile(out / "scaling.md", markdown(pts, algos, runs, threads));
    writeTextFile(
        out / "scaling_volume.svg",
        sweepPlot(pts, algos, "volume",
                  "time against volume size (" + std::to_string(volumeImage) + "² image)"));
    writeTextFile(
        out / "scaling_image.svg",
        sweepPlot(pts, algos, "image",
                  "time against image size (" + std::to_string(imageVolume) + "³ volume)"));
    writeTextFile(out / "scaling_memory.svg", memoryPlot(pts, algos));
    std::printf("Wrote %s/scaling.csv, scaling.md, scaling_volume.svg, scaling_image.svg, "
                "scaling_memory.svg\n",
                out.string().c_str());
    return 0;
}
