// The algorithm catalogue (core/algorithm.h): the nine algorithms of SPEC §4 and every table
// derived from it.

#include <set>

#include <catch2/catch.hpp>

#include "core/algorithm.h"

using namespace dvrx;

TEST_CASE("the catalogue holds the nine algorithms of SPEC 4 in table order", "[core][algorithm]") {
    std::vector<std::string> names;
    for (const AlgorithmInfo& a : algorithmCatalog())
        names.push_back(a.name);
    CHECK(names == std::vector<std::string>{"ray-exact", "ray-face-data", "ray-face-color",
                                            "ray-regular", "ray-regular-color", "proj-gouraud",
                                            "proj-face-data", "proj-face-color", "proj-texture"});
    for (const AlgorithmInfo& a : algorithmCatalog()) {
        INFO(a.name);
        CHECK(!a.built()); // the catalogue has no renderers; renderers/ attaches them
        CHECK(findAlgorithm(a.name) == &a);
        CHECK(findAlgorithm(a.basis, a.model) == &a); // (basis, model) identifies an algorithm
        CHECK((a.name.rfind("ray-", 0) == 0) == (a.basis == Basis::Ray));
        CHECK(a.takesStep == (a.sampling == Sampling::Regular));
    }
    CHECK(findAlgorithm("ray-magic") == nullptr);
    CHECK(findAlgorithm(Basis::CellProjection, SegmentModel::Exact) == nullptr);
}

TEST_CASE("reciprocal pairs are derived from the catalogue and are those of SPEC 4",
          "[core][algorithm]") {
    using Pair = std::pair<std::string, std::string>;
    CHECK(reciprocalPairs() == std::vector<Pair>{{"ray-face-data", "proj-face-data"},
                                                 {"ray-face-color", "proj-face-color"},
                                                 {"ray-regular-color", "proj-texture"}});
    std::set<std::string> pairNames;
    for (const auto& [a, b] : reciprocalPairs()) {
        INFO(a << " / " << b);
        CHECK(isReciprocal(a, b));
        CHECK(isReciprocal(b, a));
        const AlgorithmInfo& x = *findAlgorithm(a);
        const AlgorithmInfo& y = *findAlgorithm(b);
        CHECK(x.model == y.model); // same segment model, other basis
        CHECK(x.basis != y.basis);
        CHECK(x.pairName == y.pairName);
        pairNames.insert(x.pairName);
    }
    CHECK(pairNames == std::set<std::string>{"face-data", "face-color", "regular-color"});
    CHECK(!isReciprocal("ray-exact", "proj-gouraud"));
    CHECK(!isReciprocal("ray-face-data", "proj-face-color"));
    CHECK(!isReciprocal("ray-face-data", "ray-face-data"));
    for (const char* lone : {"ray-exact", "ray-regular", "proj-gouraud"})
        CHECK(findAlgorithm(lone)->reciprocal.empty());
}

TEST_CASE("documented convergence orders and the registry", "[core][algorithm]") {
    CHECK(findAlgorithm("ray-regular")->orderInStep.order == 2);
    CHECK(findAlgorithm("proj-texture")->orderInStep.order == 2);
    CHECK(findAlgorithm("proj-gouraud")->orderInCell.order == 1);
    CHECK(findAlgorithm("ray-face-data")->orderInCell.order == 2);
    CHECK(findAlgorithm("ray-exact")->orderInStep.order == 0);
    CHECK(findAlgorithm("ray-exact")->isReference());

    AlgorithmRegistry r;
    CHECK(r.all().size() == algorithmCatalog().size());
    r.provide("ray-regular",
              [](const Volume&, const Camera&, const RenderOptions&) { return RenderResult{}; });
    CHECK(r.find("ray-regular")->built());
    CHECK(!r.find("ray-exact")->built());
    CHECK(r.find("nope") == nullptr);
}

TEST_CASE("ray traversal names round-trip", "[core][algorithm]") {
    for (RayTraversal t : {RayTraversal::CellWalk, RayTraversal::EmbreeFaces})
        CHECK(parseRayTraversal(rayTraversalName(t)) == t);
    CHECK(!parseRayTraversal(""));
    CHECK(!parseRayTraversal("Cell-Walk"));
}
