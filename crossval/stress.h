#pragma once
/// \file stress.h
/// The numerical stress suite (`dvrx stress`, SPEC §8; docs/testing.md, "Numerical stress
/// suite"): generated scenes that are hard for floating point — rays in cell faces, along edges
/// and through vertices, views 1e-7 rad off an axis, extreme spacings and origins, optical
/// depths from 1e-8 to 1e3 per cell, TF steps, values near the float range limits, degenerate
/// image sizes and thresholds. Every case is run through the three reciprocal pairs (agreement
/// on, the tolerances of `dvrx crossval`) and against `ray-exact` where a bound is documented;
/// every channel of every render is scanned for NaN and Inf. Like the rest of crossval/ it sees
/// the renderers only through the AlgorithmRegistry.

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "core/algorithm.h"
#include "core/camera.h"
#include "io/scene.h"

namespace dvrx {
class Progress;
}

namespace dvrx::crossval {

/// One generated case: a scene, its camera and which documented bounds against ray-exact apply.
struct StressCase {
    std::string name;   ///< "family/variant", unique
    std::string family; ///< e.g. "axis-faces"
    std::string what;   ///< one line: what is hard about it
    bool quick = false; ///< part of `--quick`
    Scene scene;        ///< grid, TF, size and threshold (built in memory)
    Camera camera;
    /// The trilinear field is linear along every ray inside every cell and the TF is piecewise
    /// linear: ray-face-data / proj-face-data equal ray-exact up to float32 geometry.
    bool faceDataExact = false;
    /// ... and the TF is linear over the values used, with constant colour or constant σ, so
    /// classification commutes with interpolation: ray-face-color / proj-face-color too.
    bool faceColorExact = false;
    /// Constant field and TF: every regular sample is exact (ray-regular*, proj-texture).
    bool regularExact = false;
    /// When set, the analytic field at a point relative to the grid origin, for the closed form
    /// of ray-exact (linear σ along the ray and constant colour: A = 1 − e^{−L(σ_in+σ_out)/2}).
    std::function<double(glm::dvec3 relative)> closedFormField;
    /// Check the metrics' stopping condition (pdepth, reached, ncells): the reciprocal pairs'
    /// metrics against each other, and the algorithms that are exact here (those above)
    /// against the closed form of pdepth and reached (needs closedFormField).
    bool checkStop = false;
};

/// The generated cases: the full suite, or the short one of `--quick`.
std::vector<StressCase> stressCases(bool quick);

enum class StressVerdict { Pass, Tie, Fail };
const char* stressVerdictName(StressVerdict v);

/// One line of the stress table: one check of one case.
struct StressRow {
    std::string caseName;
    std::string check; ///< a pair ("face-data"), "<pair> vs exact", "closed form", "finite"
    double maxAbs = 0; ///< largest |ΔRGBA| (agree.rgba, or against the reference)
    int worstX = -1, worstY = -1;
    double bound = -1;     ///< the tolerance applied to maxAbs (per pixel: the largest); −1: none
    int64_t nonFinite = 0; ///< NaN or Inf values over every channel the check looked at
    int64_t ties = 0;      ///< pixels that agree only through a tie (agree.tie)
    StressVerdict verdict = StressVerdict::Pass;
    std::string detail; ///< why it failed, or what was compared
};

struct StressOptions {
    int threads = 0;
    Progress* progress = nullptr; ///< add(1) per finished render (may be null)
    /// Every render reads it (RenderOptions::cancel; may be null): a cancel throws Cancelled.
    const CancelToken* cancel = nullptr;
};

/// Renders one case needs (for progress totals).
int stressRendersPerCase();

/// Run every check of one case. Throws only on broken input (InputError from a renderer, e.g.
/// an algorithm that is not built): a renderer that returns NaN or a wrong image gives a failing
/// row, not an exception.
std::vector<StressRow> runStressCase(const AlgorithmRegistry& registry, const StressCase& c,
                                     const StressOptions& options);

nlohmann::json toJson(const StressRow& row);

/// The whole suite over `cases` (`dvrx stress`): every row, and per family whether all its
/// checks passed.
struct StressSummary {
    std::vector<StressRow> rows;
    std::map<std::string, bool> families; ///< family → no check failed
    int64_t cases = 0, failedCases = 0;
    std::map<std::string, int64_t> counts = {{"pass", 0}, {"tie", 0}, {"fail", 0}};
    double seconds = 0; ///< wall time of the suite
    bool quick = false;
    bool pass() const { return counts.at("fail") == 0; }
};
StressSummary runStressSuite(const AlgorithmRegistry& registry,
                             const std::vector<StressCase>& cases, const StressOptions& options);

/// {"version", "quick", "cases", "failed_cases", "families", "counts", "pass", "seconds",
/// "rows": [toJson(row)...]}
nlohmann::json toJson(const StressSummary& summary);

} // namespace dvrx::crossval
