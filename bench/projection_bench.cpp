// Cell-projector benchmark (not a test): proj-face-data against ray-face-data on the same scene,
// 1 and 2 threads, image only (--metrics none), medians of N runs. Volumes: a 64³ (and 128³)
// smooth field built here, engine 256×256×128 and bonsai 256³ from ../shared/data when present.
//
//   build/bench/dvrx_projection_bench [--runs N] [--size S] [--data DIR] [--quick]

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "bench/bench_support.h"
#include "core/allocator.h"
#include "core/camera.h"
#include "io/scene.h"
#include "io/volume_io.h"
#include "projection/projector.h"
#include "raycast/ray_caster.h"

using namespace dvrx;
using namespace dvrx::bench;

namespace {

void benchScene(const char* name, Scene& scene, int size, int runs) {
    const Camera cam =
        Camera::fromOrbit(Projection::Orthographic, OrbitView{30, 20, 0, 1},
                          scene.grid.boundsLower(), scene.grid.boundsUpper(), size, size);
    // Interleaved: every repetition times proj 1T, proj 2T, ray 1T, ray 2T one after the other,
    // so a change of machine speed (shared, noisy hosts) falls on all four alike; the speed-up
    // is the median of the per-repetition ratios.
    RenderOptions o1;
    o1.threads = 1;
    o1.metrics = MetricSet::none();
    RenderOptions o2 = o1;
    o2.threads = 2;
    projection::ProjectionOptions p;
    p.model = SegmentModel::FaceData;
    std::vector<double> proj[2], ray[2], projUp, rayUp;
    for (int r = 0; r < runs; ++r) {
        for (int k = 0; k < 2; ++k)
            proj[k].push_back(timeIt(
                1, [&] { projection::renderProjection(scene.volume(), cam, k ? o2 : o1, p); }));
        for (int k = 0; k < 2; ++k)
            ray[k].push_back(timeIt(1, [&] {
                raycast::renderRayCaster(scene.volume(), cam, k ? o2 : o1, SegmentModel::FaceData);
            }));
        projUp.push_back(proj[0].back() / proj[1].back());
        rayUp.push_back(ray[0].back() / ray[1].back());
    }
    std::printf("%-10s %dx%d  proj-face-data 1T %.3f s 2T %.3f s (x%.2f) | ray-face-data 1T "
                "%.3f s 2T %.3f s (x%.2f) | proj/ray (2T) %.2f\n",
                name, size, size, median(proj[0]), median(proj[1]), median(projUp), median(ray[0]),
                median(ray[1]), median(rayUp), median(proj[1]) / median(ray[1]));
}

} // namespace

int main(int argc, char** argv) {
    configureAllocator(); // as dvrx does: repeated renders reuse their buffers
    int runs = 3, size = 512;
    bool quick = false;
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
    }
    for (int n : quick ? std::vector<int>{64} : std::vector<int>{64, 128}) {
        Scene s;
        s.grid = smoothField(n);
        s.tf = rampTf(0.0, 1.0, 0.3, 0.2);
        benchScene(("smooth" + std::to_string(n)).c_str(), s, size, runs);
    }
    if (quick)
        return 0;
    for (const char* file :
         {"engine_256x256x128_uint8.raw.gz", "bonsai_256x256x256_uint8.raw.gz"}) {
        const auto path = data / file;
        if (!std::filesystem::exists(path)) {
            std::printf("%s: not found, skipped\n", file);
            continue;
        }
        VolumeFileRequest req;
        req.file = path;
        Scene s;
        s.grid = loadVolumeFile(req);
        s.tf = rampTf(0.0, 255.0, 0.3, 0.05);
        benchScene(std::string(file).substr(0, std::string(file).find('_')).c_str(), s, size, runs);
    }
    return 0;
}
