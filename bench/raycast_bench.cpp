// Ray-caster benchmark (not a test): 512², oblique orthographic view, 2 threads, image only
// (--metrics none, as VTK renders), medians of N runs side by side. Volumes: a 64³ smooth
// field built here, and engine / bonsai from ../shared/data when they load. Also: the brick
// size sweep, the TF rebuild time of the brick BVH at 256³, 1 → 2 thread scaling and the
// sparse-TF (≈10 % of bricks non-empty) against the dense-TF time.
//
//   build/bench/dvrx_raycast_bench [--runs N] [--size S] [--data DIR] [--quick] [--sweep]
//                                  [--profile face-data|face-color|regular|regular-color]
//
// --profile renders only the smooth field with one model, `--runs` times (step 1 for the
// regular models), and prints nothing else: the loop to run under `perf record`.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#if defined(__linux__)
#include <sched.h>
#endif

#include "bench/bench_support.h"
#include "core/allocator.h"
#include "core/camera.h"
#include "core/error.h"
#include "io/scene.h"
#include "io/volume_io.h"
#include "raycast/brick_map.h"
#include "raycast/ray_caster.h"
#include "raycast/ray_exact.h"

using namespace dvrx;
using namespace dvrx::bench;
using namespace dvrx::raycast;

namespace {

/// A TF visible everywhere (every brick non-empty).
TransferFunction denseTf(double lo, double hi, double sigmaMax) {
    return TransferFunction::fromSigma({{lo, 0.1, 0.1, 0.3, 0.02 * sigmaMax},
                                        {0.5 * (lo + hi), 0.9, 0.6, 0.2, 0.3 * sigmaMax},
                                        {hi, 1.0, 1.0, 0.9, sigmaMax}});
}

struct BenchVolume {
    std::string name;
    Scene scene;
};

bool loadShared(const std::filesystem::path& dir, const std::string& stem, BenchVolume& out) {
    const std::filesystem::path file = dir / (stem + ".raw.gz");
    if (!std::filesystem::exists(file))
        return false;
    try {
        VolumeFileRequest req;
        req.file = file;
        out.scene.grid = loadVolumeFile(req);
        out.name = stem;
        return true;
    } catch (const InputError& e) {
        std::printf("(%s not loadable: %s)\n", stem.c_str(), e.message().c_str());
        return false;
    } catch (const std::exception& e) {
        std::printf("(%s not loadable: %s)\n", stem.c_str(), e.what());
        return false;
    }
}

/// This VM's two vCPUs are not equally fast: for seconds at a time one runs a render up to 45 %
/// slower than the other (measured by pinning), which caps a 1 → 2 thread ratio below 2 however
/// well the render scales. So the 1-thread render is also timed pinned to each core, and the
/// 2-thread time compared with the time the two cores together would need at their own
/// speeds, 1 / (1/t₀ + 1/t₁): the parallel efficiency (1.0 = all of both cores' speed used).
void printParallelEfficiency(int runs, const std::function<double(const RenderOptions&)>& time,
                             const RenderOptions& oneThread, const RenderOptions& twoThreads) {
#if defined(__linux__)
    std::vector<double> eff, vsMean;
    cpu_set_t saved;
    if (sched_getaffinity(0, sizeof(saved), &saved) != 0 || CPU_COUNT(&saved) < 2)
        return;
    std::vector<int> cpus;
    for (int c = 0; c < CPU_SETSIZE && cpus.size() < 2; ++c)
        if (CPU_ISSET(c, &saved))
            cpus.push_back(c);
    auto pinned = [&](int cpu) {
        cpu_set_t one;
        CPU_ZERO(&one);
        CPU_SET(cpu, &one);
        sched_setaffinity(0, sizeof(one), &one);
        time(oneThread); // warm this core
        const double t = time(oneThread);
        sched_setaffinity(0, sizeof(saved), &saved);
        return t;
    };
    std::printf("  1 thread pinned to cpu %d / cpu %d, 2 threads:", cpus[0], cpus[1]);
    for (int r = 0; r < runs; ++r) {
        const double t0 = pinned(cpus[0]), t1 = pinned(cpus[1]);
        time(twoThreads);
        const double t2 = time(twoThreads);
        eff.push_back(1.0 / (1.0 / t0 + 1.0 / t1) / t2);
        vsMean.push_back(0.5 * (t0 + t1) / t2);
        std::printf(" %.3f/%.3f/%.3f", t0, t1, t2);
    }
    std::printf("\n  parallel efficiency (median) %.2f; 2 threads against the mean 1-thread core "
                "%.2fx\n",
                median(eff), median(vsMean));
#else
    (void)runs, (void)time, (void)oneThread, (void)twoThreads;
#endif
}

/// The TF threshold at which about `fraction` of the bricks stay non-empty (bisection).
double sparseFrom(const Grid& grid, double lo, double hi, double fraction) {
    BrickMap map(grid);
    double a = 0.0, b = 1.0;
    for (int it = 0; it < 30; ++it) {
        const double m = 0.5 * (a + b);
        map.rebuild(rampTf(lo, hi, m, 1.0));
        const double f = double(map.nonEmptyCount()) / double(map.brickCount());
        (f > fraction ? a : b) = m;
    }
    return b;
}

} // namespace

int main(int argc, char** argv) {
    configureAllocator(); // as dvrx does: repeated renders reuse their buffers
    int runs = 5, size = 512;
    bool quick = false, sweepOnly = false;
    std::string profile;
    std::filesystem::path data = std::filesystem::path(DVRX_SOURCE_DIR) / ".." / "shared" / "data";
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--runs") && i + 1 < argc)
            runs = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--size") && i + 1 < argc)
            size = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--data") && i + 1 < argc)
            data = argv[++i];
        else if (!std::strcmp(argv[i], "--quick"))
            quick = true;
        else if (!std::strcmp(argv[i], "--sweep"))
            sweepOnly = true;
        else if (!std::strcmp(argv[i], "--profile") && i + 1 < argc)
            profile = argv[++i];
    }
    if (!profile.empty()) {
        const SegmentModel models[] = {SegmentModel::FaceData, SegmentModel::FaceColor,
                                       SegmentModel::Regular, SegmentModel::RegularColor};
        const char* names[] = {"face-data", "face-color", "regular", "regular-color"};
        int m = 0;
        while (m < 4 && profile != names[m])
            ++m;
        if (m == 4) {
            std::fprintf(stderr, "--profile: unknown model %s\n", profile.c_str());
            return 2;
        }
        const Scene scene = blobsScene();
        const Camera camera = obliqueCamera(scene.grid, size);
        RenderOptions opt;
        opt.threads = 1;
        opt.metrics = MetricSet::none();
        opt.step = 1.0;
        std::vector<double> t;
        for (int r = 0; r < runs; ++r)
            t.push_back(
                timeIt(1, [&] { renderRayCaster(scene.volume(), camera, opt, models[m]); }));
        RenderOptions counted = opt;
        counted.fullStats = true;
        const RenderResult r = renderRayCaster(scene.volume(), camera, counted, models[m]);
        std::printf("ray-%s smooth 64^3 %dx%d 1 thread: median %.4f s, min %.4f s; %.0f rays hit, "
                    "%.0f segments, %.0f cells skipped, %.0f Embree queries\n",
                    names[m], size, size, median(t), *std::min_element(t.begin(), t.end()),
                    r.stats.at("rays_hit"), r.stats.at("segments"), r.stats.at("cells_skipped"),
                    r.stats.at("embree_queries"));
        return 0;
    }
    const int threads = 2;
    std::printf("dvrx ray-caster benchmark: %dx%d, oblique view (az 30, el 20), %d threads, "
                "median of %d runs, --metrics none\n\n",
                size, size, threads, runs);

    std::vector<BenchVolume> volumes;
    volumes.push_back({"smooth 64^3", {}});
    volumes.back().scene.grid = smoothField(64);
    if (!quick) {
        BenchVolume v;
        if (loadShared(data, "engine_256x256x128_uint8", v))
            volumes.push_back(std::move(v));
        BenchVolume w;
        if (loadShared(data, "bonsai_256x256x256_uint8", w))
            volumes.push_back(std::move(w));
    }

    for (BenchVolume& vol : volumes) {
        Scene& scene = vol.scene;
        const auto [lo, hi] = scene.grid.valueRange();
        const double extent = glm::length(scene.grid.boundsUpper() - scene.grid.boundsLower());
        // σ so that a dense ray through the whole box reaches an optical depth of about 4.
        const double sigma = 4.0 / extent * 4.0;
        scene.tf = rampTf(lo, hi, 0.25, sigma);
        const Camera camera =
            Camera::fromOrbit(Projection::Orthographic, {30, 20, 0, 1}, scene.grid.boundsLower(),
                              scene.grid.boundsUpper(), size, size);
        RenderOptions opt;
        opt.threads = threads;
        opt.metrics = MetricSet::none();
        std::printf("## %s (%d x %d x %d)\n\n", vol.name.c_str(), scene.grid.dims().x,
                    scene.grid.dims().y, scene.grid.dims().z);

        // Brick map: value ranges (per grid) and the TF rebuild (flags + BVH), medians.
        {
            std::vector<double> rangeMs, rebuildMs;
            int64_t nonEmpty = 0, total = 0;
            for (int r = 0; r < std::max(3, runs); ++r) {
                BrickMap map(scene.grid, 0, threads);
                rangeMs.push_back(map.rangeMs());
                rebuildMs.push_back(map.rebuild(scene.tf, threads));
                nonEmpty = map.nonEmptyCount();
                total = map.brickCount();
            }
            std::printf("brick map (%d^3 cells): value ranges %.2f ms (once per grid), TF rebuild "
                        "(flags + BVH) %.2f ms, %lld of %lld bricks non-empty\n\n",
                        defaultBrickCells(scene.grid), median(rangeMs), median(rebuildMs),
                        (long long)nonEmpty, (long long)total);
        }

        auto render = [&](SegmentModel m, const RenderOptions& o) {
            return timeIt(runs, [&] { renderRayCaster(scene.volume(), camera, o, m); });
        };
        if (!sweepOnly) {
            // The algorithms side by side.
            std::printf("| algorithm | step | median s | vs ray-face-data |\n|---|---|---|---|\n");
            const double tFace = render(SegmentModel::FaceData, opt);
            std::printf("| ray-face-data | - | %.4f | 1.00 |\n", tFace);
            const double tColor = render(SegmentModel::FaceColor, opt);
            std::printf("| ray-face-color | - | %.4f | %.2f |\n", tColor, tColor / tFace);
            for (double step : {1.0, 0.5}) {
                RenderOptions o = opt;
                o.step = step;
                const double t = render(SegmentModel::Regular, o);
                std::printf("| ray-regular | %.2f | %.4f | %.2f |\n", step, t, t / tFace);
                const double tc = render(SegmentModel::RegularColor, o);
                std::printf("| ray-regular-color | %.2f | %.4f | %.2f |\n", step, tc, tc / tFace);
            }
            if (scene.grid.cellCount() <= 64 * 64 * 64) {
                const double t = timeIt(1, [&] { renderRayExact(scene.volume(), camera, opt); });
                std::printf("| ray-exact (1 run) | - | %.4f | %.2f |\n", t, t / tFace);
            }
            std::printf("\n");

            // Skipping off, 1 thread, early exit off.
            {
                RenderOptions o = opt;
                o.emptySpaceSkipping = false;
                const double tNoSkip = render(SegmentModel::FaceData, o);
                // 1 and 2 threads interleaved, so that a change of machine speed falls on both;
                // the speed-up is the median of the per-repetition ratios.
                o = opt;
                o.threads = 1;
                std::vector<double> one, two, up;
                auto faceData = [&](const RenderOptions& x) {
                    return timeIt(1, [&] {
                        renderRayCaster(scene.volume(), camera, x, SegmentModel::FaceData);
                    });
                };
                for (int r = 0; r < runs; ++r) {
                    one.push_back(faceData(o));
                    two.push_back(faceData(opt));
                    up.push_back(one.back() / two.back());
                }
                std::printf("ray-face-data: no skipping %.4f s (skipping saves %.0f%%); 1 thread "
                            "%.4f s -> 2 threads %.4f s = %.2fx (interleaved)\n",
                            tNoSkip, 100.0 * (1.0 - tFace / tNoSkip), median(one), median(two),
                            median(up));
                printParallelEfficiency(
                    runs, [&](const RenderOptions& x) { return faceData(x); }, o, opt);
            }

            // Sparse TF (≈10 % of bricks non-empty) against a TF that leaves every brick non-empty.
            {
                const double from = sparseFrom(scene.grid, lo, hi, 0.10);
                Scene sparse = scene;
                sparse.tf = rampTf(lo, hi, from, sigma);
                Scene dense = scene;
                dense.tf = denseTf(lo, hi, sigma * 0.25);
                BrickMap probe(sparse.grid);
                probe.rebuild(sparse.tf);
                const double fraction = double(probe.nonEmptyCount()) / double(probe.brickCount());
                const double ts = timeIt(runs, [&] {
                    renderRayCaster(sparse.volume(), camera, opt, SegmentModel::FaceData);
                });
                const double td = timeIt(runs, [&] {
                    renderRayCaster(dense.volume(), camera, opt, SegmentModel::FaceData);
                });
                std::printf("sparse TF (%.1f%% of bricks non-empty) %.4f s vs dense TF %.4f s: "
                            "%.0f%% of the dense time\n",
                            100.0 * fraction, ts, td, 100.0 * ts / td);
            }

        } // !sweepOnly

        // Brick size sweep (ray-face-data, the scene's TF): render time and TF rebuild time.
        std::printf("brick size sweep (ray-face-data render s / TF rebuild ms):");
        for (int b : {2, 4, 8, 16, 32}) {
            const double t = timeIt(runs, [&] {
                const RayCaster caster(scene.volume(), camera, opt, SegmentModel::FaceData, b);
                caster.render();
            });
            BrickMap map(scene.grid, b, threads);
            std::vector<double> ms;
            for (int r = 0; r < 3; ++r)
                ms.push_back(map.rebuild(scene.tf, threads));
            std::printf(" %d^3 %.4f s / %.2f ms;", b, t, median(ms));
        }
        std::printf("\n\n");
    }
    return 0;
}
