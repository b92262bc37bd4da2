#include "core/algorithm.h"

#include "core/error.h"
#include "core/supersample.h"

namespace dvrx {

namespace {

/// One catalogue line: name, basis, model, interpolation, sampling, orders, description. The
/// reciprocal partner, the pair name and takesStep are derived in algorithmCatalog().
AlgorithmInfo entry(const char* name, Basis basis, SegmentModel model, Interpolation interp,
                    Sampling sampling, ConvergenceOrder inStep, ConvergenceOrder inCell,
                    const char* description) {
    AlgorithmInfo a;
    a.name = name;
    a.basis = basis;
    a.model = model;
    a.interpolation = interp;
    a.sampling = sampling;
    a.orderInStep = inStep;
    a.orderInCell = inCell;
    a.description = description;
    return a;
}

std::vector<AlgorithmInfo> makeCatalog() {
    using B = Basis;
    using M = SegmentModel;
    using I = Interpolation;
    using S = Sampling;
    const ConvergenceOrder none;
    const ConvergenceOrder faceData{2, "docs/segment_models.md chord error O(L^2); "
                                       "docs/benchmarks.md: 2"};
    const ConvergenceOrder faceColor{2, "docs/benchmarks.md (= face-data under a linear TF): 2"};
    std::vector<AlgorithmInfo> c = {
        entry("ray-exact", B::Ray, M::Exact, I::Data, S::Adaptive, none, none,
              "reference: trilinear field along the ray integrated adaptively in float64, "
              "split at TF control values"),
        entry("ray-face-data", B::Ray, M::FaceData, I::Data, S::Faces, none, faceData,
              "cell-face intersections; data bilinear on faces, linear between, TF "
              "pre-integrated"),
        entry("ray-face-color", B::Ray, M::FaceColor, I::Colour, S::Faces, none, faceColor,
              "cell-face intersections; colour and sigma classified at vertices, bilinear on "
              "faces"),
        entry("ray-regular", B::Ray, M::Regular, I::Data, S::Regular,
              {2, "docs/segment_models.md, Order of regular sampling: 2"}, none,
              "regular samples on shared view-aligned planes; trilinear data, then classify"),
        entry("ray-regular-color", B::Ray, M::RegularColor, I::Colour, S::Regular,
              {2, "docs/segment_models.md (= ray-regular under a linear TF): 2"}, none,
              "regular samples on shared view-aligned planes; pre-classified colour "
              "interpolated"),
        entry("proj-gouraud", B::CellProjection, M::Gouraud, I::Colour, S::Gouraud, none,
              {1, "docs/benchmarks.md (screen-space interpolation of chords): 1"},
              "the paper's polygon projection: <=7 polygons per cell, Gouraud-interpolated "
              "colour"),
        entry("proj-face-data", B::CellProjection, M::FaceData, I::Data, S::Faces, none, faceData,
              "scanline cell projection simulating ray-face-data"),
        entry("proj-face-color", B::CellProjection, M::FaceColor, I::Colour, S::Faces, none,
              faceColor, "scanline cell projection simulating ray-face-color"),
        entry("proj-texture", B::CellProjection, M::RegularColor, I::Colour, S::Regular,
              {2, "docs/projection.md (matches ray-regular-color): 2"}, none,
              "samples on shared view-aligned planes inside each cell (matches "
              "ray-regular-color)"),
    };
    // Derived: reciprocal partners are the entries of the other basis with the same model (the
    // pair is named after its ray member without "ray-"); regular sampling takes a step.
    for (AlgorithmInfo& a : c) {
        a.takesStep = a.sampling == S::Regular;
        for (const AlgorithmInfo& b : c)
            if (b.model == a.model && b.basis != a.basis) {
                a.reciprocal = b.name;
                const std::string& ray = a.basis == B::Ray ? a.name : b.name;
                a.pairName = ray.substr(ray.find('-') + 1);
            }
    }
    return c;
}

} // namespace

const char* basisName(Basis b) {
    return b == Basis::Ray ? "ray" : "cell projection";
}

const char* interpolationName(Interpolation i) {
    return i == Interpolation::Data ? "data" : "colour";
}

const char* samplingName(Sampling s) {
    switch (s) {
    case Sampling::Adaptive:
        return "adaptive";
    case Sampling::Faces:
        return "faces";
    case Sampling::Regular:
        return "regular";
    case Sampling::Gouraud:
        return "gouraud";
    }
    return "?";
}

const char* rayTraversalName(RayTraversal t) {
    return t == RayTraversal::CellWalk ? "cell-walk" : "embree-faces";
}

std::optional<RayTraversal> parseRayTraversal(std::string_view name) {
    for (RayTraversal t : {RayTraversal::CellWalk, RayTraversal::EmbreeFaces})
        if (name == rayTraversalName(t))
            return t;
    return std::nullopt;
}

const std::vector<AlgorithmInfo>& algorithmCatalog() {
    static const std::vector<AlgorithmInfo> catalog = makeCatalog();
    return catalog;
}

const AlgorithmInfo* findAlgorithm(std::string_view name) {
    for (const auto& a : algorithmCatalog())
        if (a.name == name)
            return &a;
    return nullptr;
}

const AlgorithmInfo* findAlgorithm(Basis basis, SegmentModel model) {
    for (const auto& a : algorithmCatalog())
        if (a.basis == basis && a.model == model)
            return &a;
    return nullptr;
}

const std::vector<std::pair<std::string, std::string>>& reciprocalPairs() {
    static const auto pairs = [] {
        std::vector<std::pair<std::string, std::string>> p;
        for (const auto& a : algorithmCatalog())
            if (a.basis == Basis::Ray && !a.reciprocal.empty())
                p.emplace_back(a.name, a.reciprocal);
        return p;
    }();
    return pairs;
}

bool isReciprocal(std::string_view a, std::string_view b) {
    const AlgorithmInfo* x = findAlgorithm(a);
    return x && !x->reciprocal.empty() && x->reciprocal == b;
}

void AlgorithmRegistry::provide(std::string_view name, RenderFunction fn) {
    for (auto& a : m_algorithms)
        if (a.name == name) {
            // Supersampling (RenderOptions::spp) in one place for every algorithm.
            a.render = [fn = std::move(fn)](const Volume& v, const Camera& c,
                                            const RenderOptions& o) {
                return o.spp > 1 ? renderSupersampled(fn, v, c, o) : fn(v, c, o);
            };
            return;
        }
    DVRX_CHECK(!"provide(): not an algorithm of SPEC §4");
}

const AlgorithmInfo* AlgorithmRegistry::find(std::string_view name) const {
    for (const auto& a : m_algorithms)
        if (a.name == name)
            return &a;
    return nullptr;
}

const AlgorithmInfo& AlgorithmRegistry::require(const std::string& name,
                                                const std::string& field) const {
    const AlgorithmInfo* a = find(name);
    if (!a) {
        std::string names;
        for (const auto& x : m_algorithms)
            names += (names.empty() ? "" : ", ") + x.name;
        throw InputError("", field, name, "unknown algorithm (one of: " + names + ")");
    }
    if (!a->built())
        throw InputError("", field, name,
                         "this algorithm is not built yet in this version (see `dvrx list`)");
    return *a;
}

std::vector<std::string> renderChannelNames(const MetricSet& metrics) {
    std::vector<std::string> names = {"R", "G", "B", "A"};
    for (Metric m : metrics.list())
        names.push_back(metricChannel(m));
    return names;
}

} // namespace dvrx
