// libFuzzer target: the input is a transfer_function JSON object. It is read twice:
//  - directly: "points" / "alpha_points" arrays of 5 numbers go to TransferFunction::fromSigma
//    / fromAlpha (with "unit_distance");
//  - inside a minimal scene (a 3×3×3 ramp), so the scene's TF reader and presets run too.
// A TF that is accepted is then evaluated around every control value and at the extremes of
// the double range: colour and σ must be finite and ≥ 0, and maxSigma must bound σ.

#include <cmath>
#include <limits>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/transfer_function.h"
#include "fuzz/fuzz_support.h"
#include "io/scene.h"

namespace {

using nlohmann::json;

void checkTf(const dvrx::TransferFunction& tf) {
    std::vector<double> probes = {0.0, -1.0, 1.0, std::numeric_limits<double>::max(),
                                  -std::numeric_limits<double>::max()};
    const auto& pts = tf.points();
    for (size_t i = 0; i < pts.size(); ++i) {
        probes.push_back(pts[i].v);
        probes.push_back(std::nextafter(pts[i].v, -INFINITY));
        probes.push_back(std::nextafter(pts[i].v, INFINITY));
        if (i + 1 < pts.size())
            probes.push_back(pts[i].v + 0.5 * (pts[i + 1].v - pts[i].v));
    }
    const double lo = pts.front().v, hi = pts.back().v;
    const double maxS = tf.maxSigma(lo, hi);
    for (double v : probes) {
        if (!std::isfinite(v))
            continue;
        const dvrx::TfSample s = tf(v);
        const bool ok = std::isfinite(s.r) && std::isfinite(s.g) && std::isfinite(s.b) &&
                        std::isfinite(s.sigma) && s.r >= 0 && s.g >= 0 && s.b >= 0 &&
                        s.sigma >= 0 && (v < lo || v > hi || s.sigma <= maxS);
        const int piece = tf.pieceIndex(v);
        if (!ok || piece < -1 || piece >= int(pts.size()))
            std::abort();
    }
}

/// An array of [v, r, g, b, x] number arrays, or nullopt when it has another shape.
std::optional<std::vector<dvrx::TfPoint>> pointsOf(const json& a) {
    if (!a.is_array())
        return std::nullopt;
    std::vector<dvrx::TfPoint> pts;
    for (const json& p : a) {
        if (!p.is_array() || p.size() != 5)
            return std::nullopt;
        for (const json& x : p)
            if (!x.is_number())
                return std::nullopt;
        pts.push_back({p[0].get<double>(), p[1].get<double>(), p[2].get<double>(),
                       p[3].get<double>(), p[4].get<double>()});
    }
    return pts;
}

void direct(const json& t) {
    try {
        if (t.contains("points"))
            if (auto pts = pointsOf(t["points"]))
                checkTf(dvrx::TransferFunction::fromSigma(*pts));
        if (t.contains("alpha_points"))
            if (auto pts = pointsOf(t["alpha_points"])) {
                const double d = t.contains("unit_distance") && t["unit_distance"].is_number()
                                     ? t["unit_distance"].get<double>()
                                     : 1.0;
                checkTf(dvrx::TransferFunction::fromAlpha(*pts, d));
            }
    } catch (const dvrx::InputError&) {
    }
}

void inScene(const json& t) {
    const json scene = {{"volume",
                         {{"generator", "ramp"},
                          {"dims", {3, 3, 3}},
                          {"params", {{"axis", "x"}, {"v0", 0}, {"slope", 0.5}}}}},
                        {"transfer_function", t},
                        {"camera", {{"azimuth", 30}, {"elevation", 20}}},
                        {"image", {{"width", 4}, {"height", 4}}}};
    dvrx::SceneOverrides overrides;
    overrides.limits = dvrx::fuzz::smallLimits();
    try {
        checkTf(dvrx::parseScene(scene, dvrx::fuzz::scratchDir() / "tf-scene.json", overrides).tf);
    } catch (const dvrx::InputError&) {
    }
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const json t = json::parse(dvrx::fuzz::asText(data, size), nullptr, false);
    if (t.is_discarded() || !t.is_object())
        return 0;
    direct(t);
    inScene(t);
    return 0;
}
