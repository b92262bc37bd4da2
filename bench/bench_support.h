#pragma once
/// \file bench_support.h
/// What the two C++ benches (raycast_bench.cpp, projection_bench.cpp) share: timing helpers,
/// the smooth field, the ramp TF and the oblique view they render with. Header-only; benches only.

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/camera.h"
#include "core/grid.h"
#include "core/transfer_function.h"
#include "io/exr.h"
#include "io/generators.h"
#include "io/scene.h"

namespace dvrx::bench {

/// Write a result file (CSV, Markdown, JSON, SVG) atomically: an interrupted or failed bench
/// leaves the previous file, never a partial one (writeFileAtomically, io/exr.h).
inline void writeTextFile(const std::filesystem::path& path, const std::string& text) {
    writeFileAtomically(path, [&](const std::filesystem::path& tmp) {
        std::ofstream f(tmp);
        f << text;
        f.flush();
        if (!f)
            throw std::runtime_error("cannot write " + path.string());
    });
}

inline double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
}

/// Median wall time of `runs` calls.
inline double timeIt(int runs, const std::function<void()>& fn) {
    std::vector<double> t;
    for (int i = 0; i < runs; ++i) {
        const auto a = std::chrono::steady_clock::now();
        fn();
        t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count());
    }
    return median(t);
}

/// Three Gaussian blobs in [0, 1], smooth, with empty space around them: generator `blobs`
/// (docs/generators.md), the volume of scenes/blobs.json.
inline Grid smoothField(int n) {
    return generateVolume("blobs", glm::ivec3(n), nlohmann::json::object(), std::nullopt,
                          std::nullopt);
}

/// A TF over [lo, hi]: transparent below `from`, then a colour ramp with σ up to sigmaMax.
inline TransferFunction rampTf(double lo, double hi, double from, double sigmaMax) {
    const double a = lo + from * (hi - lo);
    return TransferFunction::fromSigma({{lo, 0.1, 0.1, 0.3, 0.0},
                                        {a, 0.2, 0.3, 0.9, 0.0},
                                        {0.5 * (a + hi), 0.9, 0.6, 0.2, 0.5 * sigmaMax},
                                        {hi, 1.0, 1.0, 0.9, sigmaMax}});
}

/// The issues' timing case: the blobs field (n³) with the TF of scenes/blobs.json's bench
/// (transparent below a quarter of the range, σ up to 16 per box diagonal).
inline Scene blobsScene(int n = 64) {
    Scene scene;
    scene.grid = smoothField(n);
    const auto [lo, hi] = scene.grid.valueRange();
    const double extent = glm::length(scene.grid.boundsUpper() - scene.grid.boundsLower());
    scene.tf = rampTf(lo, hi, 0.25, 16.0 / extent);
    return scene;
}

/// The benches' oblique orthographic view (azimuth 30, elevation 20), size × size pixels.
inline Camera obliqueCamera(const Grid& grid, int size) {
    return Camera::fromOrbit(Projection::Orthographic, {30, 20, 0, 1}, grid.boundsLower(),
                             grid.boundsUpper(), size, size);
}

} // namespace dvrx::bench
