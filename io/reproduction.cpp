#include "io/reproduction.h"

#include <sstream>

#include <nlohmann/json.hpp>

#include "core/parallel.h"
#include "io/core_json.h"

namespace dvrx {
namespace {

std::string vec3(glm::dvec3 v) {
    return nlohmann::json({v.x, v.y, v.z}).dump();
}

} // namespace

const char* dvrxVersion() {
    return DVRX_VERSION;
}

void addSceneAttributes(LayeredImage& image, const Scene& scene, const Camera& camera) {
    auto& a = image.attributes();
    const Grid& g = scene.grid;
    a["dvrx:version"] = dvrxVersion();
    a["dvrx:sceneFile"] = scene.path.string();
    a["dvrx:scene"] = scene.json.dump();
    a["dvrx:volumeSource"] = g.provenance().source;
    a["dvrx:volumeSha256"] = g.provenance().sha256;
    a["dvrx:volumeDtype"] = g.provenance().dtype;
    a["dvrx:dims"] = nlohmann::json({g.dims().x, g.dims().y, g.dims().z}).dump();
    a["dvrx:spacing"] = vec3(g.spacing());
    a["dvrx:origin"] = vec3(g.origin());
    a["dvrx:transferFunction"] = toJson(scene.tf).dump();
    a["dvrx:camera"] = toJson(camera).dump();
}

void addRunAttributes(LayeredImage& image, const std::string& role, const std::string& algorithm,
                      const RenderOptions& options, const RenderResult& result) {
    auto& a = image.attributes();
    const std::string p = role.empty() ? "dvrx:" : "dvrx:" + role + ".";
    a[p + "algorithm"] = algorithm;
    nlohmann::json params = {{"step", options.step},
                             {"spp", options.spp},
                             {"early_exit", options.earlyExit},
                             {"metrics", options.metrics.toString()}};
    a[p + "parameters"] = params.dump();
    a["dvrx:threshold"] = nlohmann::json(options.threshold).dump();
    a["dvrx:stop"] = stopJson(StopCondition{options.stop, options.threshold}).dump();
    a["dvrx:threads"] = std::to_string(resolveThreads(options.threads));
    a["dvrx:metrics"] = options.metrics.toString();
    a[p + "timeRenderSeconds"] = nlohmann::json(result.seconds).dump();
    a[p + "stats"] = statsJson(result.stats).dump(); // counters as integers
}

void addCommandAttribute(LayeredImage& image, int argc, char** argv) {
    std::ostringstream os;
    for (int i = 0; i < argc; ++i) {
        if (i)
            os << ' ';
        const std::string s = argv[i];
        if (s.find_first_of(" \t'\"$") != std::string::npos)
            os << '\'' << s << '\'';
        else
            os << s;
    }
    image.attributes()["dvrx:command"] = os.str();
}

std::string shellQuote(const std::string& s) {
    if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                          "0123456789_-+./,:=") == std::string::npos)
        return s;
    std::string q = "'";
    for (char c : s)
        q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

} // namespace dvrx
