// core/cell_count.h: the analytic count of cells between two depths against merging every
// plane crossing by hand, on random rays (generic: O(1) path) and on rays through edges and
// vertices (the tie path), with the half-open tie convention.

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "core/cell_count.h"

using namespace dvrx;

namespace {

Grid zeroGrid(glm::ivec3 dims, glm::dvec3 spacing) {
    return Grid(dims, spacing, glm::dvec3(0.0),
                std::vector<float>(size_t(dims.x) * dims.y * dims.z, 0.0f));
}

/// All interior plane crossings in (tA, tB), sorted and merged with the walk's rule; returns
/// the boundaries (tA first), written independently of cell_count.cpp.
std::vector<double> boundariesByHand(const Grid& g, glm::dvec3 o, glm::dvec3 d, double tA,
                                     double tB, double eps) {
    std::vector<double> all;
    for (int a = 0; a < 3; ++a) {
        if (d[a] == 0.0)
            continue;
        for (int i = 1; i <= g.dims()[a] - 2; ++i) {
            const double t = planeCrossingT(g, o, d, a, i);
            if (t > tA + eps && t < tB - eps)
                all.push_back(t);
        }
    }
    std::sort(all.begin(), all.end());
    std::vector<double> kept = {tA};
    for (double t : all)
        if (t > kept.back() + eps)
            kept.push_back(t);
    return kept;
}

} // namespace

TEST_CASE("countCellsBetween matches merging every crossing on random rays", "[core][cell_count]") {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> uni(-1.0, 1.0);
    for (int trial = 0; trial < 2000; ++trial) {
        const glm::ivec3 dims(2 + int(rng() % 30), 2 + int(rng() % 30), 2 + int(rng() % 30));
        const glm::dvec3 s(0.3 + std::abs(uni(rng)), 0.3 + std::abs(uni(rng)),
                           0.3 + std::abs(uni(rng)));
        const Grid g = zeroGrid(dims, s);
        glm::dvec3 d = glm::normalize(glm::dvec3(uni(rng), uni(rng), uni(rng)));
        if (trial % 5 == 0)
            d[int(rng() % 3)] = 0.0, d = glm::normalize(d); // parallel to one axis' planes
        const glm::dvec3 upper = glm::dvec3(dims - 1) * s;
        const glm::dvec3 o = upper * 0.5 - d * 100.0 + glm::dvec3(uni(rng), uni(rng), uni(rng));
        const double tA = 100.0 - 40.0 * std::abs(uni(rng)), tB = tA + 60.0 * std::abs(uni(rng));
        const double eps = cellTieTolerance(g, tB);
        INFO("trial " << trial);
        const std::vector<double> ref = boundariesByHand(g, o, d, tA, tB, eps);
        const CellCrossing fast = countCellsBetween(g, o, d, tA, tB, eps);
        const CellCrossing walk = countCellsByWalking(g, o, d, tA, tB, eps);
        CHECK(fast.cells == int64_t(ref.size()));
        CHECK(walk.cells == int64_t(ref.size()));
        CHECK(fast.tLastIn == ref.back());
        CHECK(walk.tLastIn == ref.back());
    }
}

TEST_CASE("countCellsBetween merges crossings on edges and vertices", "[core][cell_count]") {
    // 9³ vertices, spacing 1: a ray along the main diagonal through vertex (0,0,0) meets the
    // three planes of each vertex at once; one along a face diagonal meets two at once.
    const Grid g = zeroGrid({9, 9, 9}, {1, 1, 1});
    const double eps = cellTieTolerance(g, 30.0);
    struct Ray1 {
        glm::dvec3 o, d;
        int64_t cellsInBox;
    };
    const double r3 = 1.0 / std::sqrt(3.0), r2 = 1.0 / std::sqrt(2.0);
    for (const Ray1& r : {Ray1{{-1, -1, -1}, {r3, r3, r3}, 8},    // through 7 interior vertices
                          Ray1{{-1, -1, 0.5}, {r2, r2, 0}, 8},    // through 7 interior edges
                          Ray1{{-1, -0.5, 0.5}, {r2, r2, 0}, 15}, // generic in z, ties none
                          Ray1{{-1, 2.0, 3.0}, {1, 0, 0}, 8}}) {  // along an edge line
        // Entry and exit of the box [0, 8]³ by hand.
        double t0 = 0, t1 = 1e300;
        for (int a = 0; a < 3; ++a) {
            if (r.d[a] == 0.0)
                continue;
            double ta = (0.0 - r.o[a]) / r.d[a], tb = (8.0 - r.o[a]) / r.d[a];
            t0 = std::max(t0, std::min(ta, tb));
            t1 = std::min(t1, std::max(ta, tb));
        }
        INFO("ray " << r.o.x << "," << r.o.y << "," << r.o.z);
        const CellCrossing c = countCellsBetween(g, r.o, r.d, t0, t1, eps);
        CHECK(c.cells == r.cellsInBox);
        CHECK(c.cells == int64_t(boundariesByHand(g, r.o, r.d, t0, t1, eps).size()));
        CHECK(countCellsByWalking(g, r.o, r.d, t0, t1, eps).cells == r.cellsInBox);
    }
}
