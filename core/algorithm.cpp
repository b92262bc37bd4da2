#include "core/algorithm.h"

#include "core/error.h"

namespace dvrx {

std::vector<AlgorithmInfo> algorithmCatalog() {
    return {
        {"ray-exact",
         "ray",
         "reference: trilinear field along the ray integrated adaptively in float64, split at TF "
         "control values",
         {}},
        {"ray-face-data",
         "ray",
         "cell-face intersections; data bilinear on faces, linear between, TF pre-integrated",
         {}},
        {"ray-face-color",
         "ray",
         "cell-face intersections; colour and sigma classified at vertices, bilinear on faces",
         {}},
        {"ray-regular",
         "ray",
         "regular samples on shared view-aligned planes; trilinear data, then classify",
         {}},
        {"ray-regular-color",
         "ray",
         "regular samples on shared view-aligned planes; pre-classified colour interpolated",
         {}},
        {"proj-gouraud",
         "cell projection",
         "the paper's polygon projection: <=7 polygons per cell, Gouraud-interpolated colour",
         {}},
        {"proj-face-data",
         "cell projection",
         "scanline cell projection simulating ray-face-data",
         {}},
        {"proj-face-color",
         "cell projection",
         "scanline cell projection simulating ray-face-color",
         {}},
        {"proj-texture",
         "cell projection",
         "samples on shared view-aligned planes inside each cell (matches ray-regular-color)",
         {}},
    };
}

void AlgorithmRegistry::provide(const std::string& name, RenderFunction fn) {
    for (auto& a : m_algorithms)
        if (a.name == name) {
            a.render = std::move(fn);
            return;
        }
    DVRX_CHECK(!"provide(): not an algorithm of SPEC §4");
}

const AlgorithmInfo* AlgorithmRegistry::find(const std::string& name) const {
    for (const auto& a : m_algorithms)
        if (a.name == name)
            return &a;
    return nullptr;
}

std::vector<std::string> renderChannelNames(const MetricSet& metrics) {
    std::vector<std::string> names = {"R", "G", "B", "A"};
    for (Metric m : metrics.list())
        names.emplace_back(metricName(m));
    return names;
}

} // namespace dvrx
