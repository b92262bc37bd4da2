#include "io/core_json.h"

#include <cmath>
#include <cstdint>

namespace dvrx {

nlohmann::json toJson(const Camera& camera) {
    nlohmann::json j;
    const bool ortho = camera.projection() == Projection::Orthographic;
    const glm::dvec3 eye = camera.eye(), center = camera.center(), up = camera.up();
    j["projection"] = ortho ? "orthographic" : "perspective";
    j["eye"] = {eye.x, eye.y, eye.z};
    j["center"] = {center.x, center.y, center.z};
    j["up"] = {up.x, up.y, up.z};
    if (ortho)
        j["width"] = camera.viewWidth();
    else
        j["fov_y"] = camera.fovYDeg();
    j["image"] = {camera.imageWidth(), camera.imageHeight()};
    return j;
}

nlohmann::json toJson(const TransferFunction& tf) {
    nlohmann::json pts = nlohmann::json::array();
    for (const auto& p : tf.points())
        pts.push_back({p.v, p.r, p.g, p.b, p.sigma});
    return {{"points", pts}};
}

nlohmann::json statsJson(const std::map<std::string, double>& stats) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& [name, v] : stats) {
        if (!std::isfinite(v))
            j[name] = nullptr;
        else if (v == std::floor(v) && std::abs(v) < 9.007199254740992e15) // below 2^53: exact
            j[name] = int64_t(v);
        else
            j[name] = v;
    }
    return j;
}

} // namespace dvrx
