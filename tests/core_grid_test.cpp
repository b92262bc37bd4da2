// Grid contracts of SPEC §1: indexing, the trilinear/bilinear interpolants, the tie convention.

#include <catch2/catch.hpp>

#include <random>

#include "core/grid.h"

using namespace dvrx;

namespace {
Grid makeGrid(glm::ivec3 dims, glm::dvec3 spacing = glm::dvec3(1.0)) {
    std::vector<float> v(size_t(dims.x) * dims.y * dims.z);
    for (int k = 0; k < dims.z; ++k)
        for (int j = 0; j < dims.y; ++j)
            for (int i = 0; i < dims.x; ++i)
                v[size_t(i) + size_t(dims.x) * (size_t(j) + size_t(dims.y) * k)] =
                    float(i + 10 * j + 100 * k);
    return Grid(dims, spacing, glm::dvec3(0.0), std::move(v));
}
} // namespace

TEST_CASE("cell ids follow SPEC §1 and invert", "[core][grid]") {
    const Grid g = makeGrid({4, 3, 5});
    CHECK(g.cellCount() == 3 * 2 * 4);
    CHECK(g.cellId(0, 0, 0) == 0);
    CHECK(g.cellId(2, 0, 0) == 2);
    CHECK(g.cellId(0, 1, 0) == 3);
    CHECK(g.cellId(0, 0, 1) == 6);
    CHECK(g.cellId(2, 1, 3) == 2 + 3 * (1 + 2 * 3));
    for (int64_t id = 0; id < g.cellCount(); ++id)
        CHECK(g.cellId(g.cellCoords(id)) == id);
    CHECK(g.value(3, 2, 4) == 423.0f);
}

TEST_CASE("trilinear reproduces corners and is exact for linear fields", "[core][grid]") {
    const Grid g = makeGrid({3, 3, 3}, {0.5, 2.0, 1.0});
    const auto c = g.corners<double>({1, 1, 1});
    for (int n = 0; n < 8; ++n) {
        const double u = n & 1, v = (n >> 1) & 1, w = (n >> 2) & 1;
        CHECK(trilinear(c, u, v, w) == c[size_t(n)]);
    }
    // The field i + 10j + 100k is linear in the indices, so trilinear is exact everywhere.
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    for (int n = 0; n < 100; ++n) {
        const double u = U(rng), v = U(rng), w = U(rng);
        CHECK(trilinear(c, u, v, w) == Approx(1 + u + 10 * (1 + v) + 100 * (1 + w)).epsilon(1e-14));
        const glm::dvec3 rel((1 + u) * 0.5, (1 + v) * 2.0, (1 + w) * 1.0);
        CHECK(g.sampleRelative(rel) == Approx(1 + u + 10 * (1 + v) + 100 * (1 + w)).epsilon(1e-12));
    }
    // float and double agree to float precision
    const auto cf = g.corners<float>({0, 1, 0});
    CHECK(trilinear(cf, 0.25f, 0.5f, 0.75f) == Approx(0.25 + 10 * 1.5 + 100 * 0.75).epsilon(1e-6));
}

TEST_CASE("bilinear on a shared face matches both cells' trilinear", "[core][grid]") {
    std::vector<float> v(27);
    std::mt19937 rng(3);
    for (auto& x : v)
        x = float(std::uniform_real_distribution<double>(-5, 5)(rng));
    const Grid g({3, 3, 3}, glm::dvec3(1.0), glm::dvec3(0.0), v);
    const auto a = g.corners<double>({0, 0, 0}); // face x = 1 is its +x face
    const auto b = g.corners<double>({1, 0, 0}); // and the -x face of this cell
    const std::array<double, 4> face = {a[1], a[3], a[5], a[7]};
    for (double s : {0.0, 0.3, 1.0})
        for (double t : {0.0, 0.6, 1.0}) {
            const double fa = trilinear(a, 1.0, s, t);
            const double fb = trilinear(b, 0.0, s, t);
            CHECK(fa == Approx(fb).epsilon(1e-14));
            CHECK(bilinear(face, s, t) == Approx(fa).epsilon(1e-14));
        }
}

TEST_CASE("tie convention: points on a plane belong to the higher cell", "[core][grid]") {
    const Grid g = makeGrid({4, 4, 4}, {2.0, 1.0, 0.5});
    CHECK(g.cellContaining({2.0, 0.0, 0.0}) == glm::ivec3(1, 0, 0));
    CHECK(g.cellContaining({1.999, 0.999, 0.499}) == glm::ivec3(0, 0, 0));
    CHECK(g.cellContaining({4.0, 1.0, 0.5}) == glm::ivec3(2, 1, 1));
    // upper boundary and beyond clamp to the last cell, below clamps to the first
    CHECK(g.cellContaining({6.0, 3.0, 1.5}) == glm::ivec3(2, 2, 2));
    CHECK(g.cellContaining({-1.0, -1.0, -1.0}) == glm::ivec3(0, 0, 0));
    CHECK(g.boundsUpper() == glm::dvec3(6.0, 3.0, 1.5));
}
