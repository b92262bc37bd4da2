// Built-in generators (SPEC §9): closed forms at vertices, determinism, provenance and the
// errors for bad names, dims and parameters.

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "io/generators.h"
#include "tests/catch_support.h"

using dvrx::generateVolume;
using dvrx::Grid;
using dvrx::InputError;
using nlohmann::json;

namespace {

/// Run `fn`, which must throw InputError, and return the error for inspection.
using dvrx::test::catchInputError;

} // namespace

TEST_CASE("ramp is exact at every vertex and trilinear inside", "[io][generators]") {
    const glm::dvec3 spacing(0.5, 2.0, 3.0), origin(10.0, -3.0, 1e6);
    for (const char* axis : {"x", "y", "z"}) {
        INFO("axis " << axis);
        const Grid g =
            generateVolume("ramp", glm::ivec3(5, 4, 3),
                           json{{"axis", axis}, {"v0", 2.0}, {"slope", -1.5}}, spacing, origin);
        const int a = axis[0] - 'x';
        REQUIRE(g.dims() == glm::ivec3(5, 4, 3));
        CHECK(g.spacing() == spacing);
        CHECK(g.origin() == origin);
        for (int k = 0; k < 3; ++k)
            for (int j = 0; j < 4; ++j)
                for (int i = 0; i < 5; ++i) {
                    const int n = a == 0 ? i : a == 1 ? j : k;
                    CHECK(g.value(i, j, k) == float(2.0 - 1.5 * (n * spacing[a])));
                }
        // Trilinear interpolation of a linear field is the field itself.
        const glm::dvec3 rel(1.3, 2.7, 4.1);
        CHECK(g.sampleRelative(rel) == Approx(2.0 - 1.5 * rel[a]).margin(1e-5));
    }
}

TEST_CASE("ramp defaults: axis x, v0 0, slope 1, spacing 1, origin 0", "[io][generators]") {
    const Grid g = generateVolume("ramp", glm::ivec3(4, 2, 2), json(), {}, {});
    CHECK(g.spacing() == glm::dvec3(1.0));
    CHECK(g.origin() == glm::dvec3(0.0));
    for (int i = 0; i < 4; ++i)
        CHECK(g.value(i, 1, 1) == float(i));
}

TEST_CASE("constant fills every vertex", "[io][generators]") {
    const Grid g = generateVolume("constant", glm::ivec3(3, 4, 5), json{{"value", 7.25}}, {}, {});
    const auto [lo, hi] = g.valueRange();
    CHECK(lo == 7.25f);
    CHECK(hi == 7.25f);
    CHECK(g.vertexCount() == 60);
    const Grid zero = generateVolume("constant", std::nullopt, json::object(), {}, {});
    CHECK(zero.valueRange().second == 0.0f);
}

TEST_CASE("corners3 is the paper's 3x3x3 volume", "[io][generators]") {
    const Grid g = generateVolume("corners3", std::nullopt, json(), {}, {});
    REQUIRE(g.dims() == glm::ivec3(3));
    int zeros = 0;
    for (int k = 0; k < 3; ++k)
        for (int j = 0; j < 3; ++j)
            for (int i = 0; i < 3; ++i) {
                const bool corner = (i == 0 && j == 0 && k == 0) || (i == 2 && j == 2 && k == 2);
                INFO(i << "," << j << "," << k);
                CHECK(g.value(i, j, k) == (corner ? 0.0f : 1.0f));
                zeros += g.value(i, j, k) == 0.0f;
            }
    CHECK(zeros == 2);

    const auto dims = catchInputError(
        [] { generateVolume("corners3", glm::ivec3(3), json(), {}, {}, "volume"); });
    CHECK(dims.field() == "volume.dims");
    const auto params = catchInputError([] {
        generateVolume("corners3", std::nullopt, json{{"value", 1}}, {}, {}, "volume");
    });
    CHECK(params.field() == "volume.params.value");
}

TEST_CASE("sphere is the distance from the box centre", "[io][generators]") {
    const Grid g = generateVolume("sphere", glm::ivec3(5, 5, 5), json{{"radius", 1.5}}, {}, {});
    CHECK(g.value(2, 2, 2) == 0.0f);
    CHECK(g.value(0, 2, 2) == 2.0f);
    CHECK(g.value(4, 2, 2) == 2.0f);
    CHECK(g.value(0, 0, 0) == Approx(std::sqrt(12.0)));
    CHECK(g.value(4, 3, 2) == Approx(std::sqrt(5.0)));

    // Anisotropic spacing and a far origin: distances are world distances.
    const Grid a = generateVolume("sphere", glm::ivec3(3, 5, 2), json(), glm::dvec3(2, 0.5, 4),
                                  glm::dvec3(-1e5, 3, 7));
    // Centre = origin + (2·2, 4·0.5, 1·4)/2 = origin + (2, 1, 2).
    CHECK(a.value(1, 2, 0) == Approx(2.0));
    CHECK(a.value(0, 0, 0) == Approx(3.0));

    const auto bad = catchInputError([] {
        generateVolume("sphere", std::nullopt, json{{"radius", -1}}, {}, {}, "volume");
    });
    CHECK(bad.field() == "volume.params.radius");
    CHECK(bad.value() == "-1");
}

TEST_CASE("marschner-lobb matches the closed form at known points", "[io][generators]") {
    // 41³ maps vertex 20 to 0 and vertices 0, 40 to ∓1 on each axis.
    const Grid g = generateVolume("marschner-lobb", std::nullopt, json(), {}, {});
    REQUIRE(g.dims() == glm::ivec3(41));
    // On the z axis r = 0, so ρ = cos(2π fm) = 1 and the value is (1 − sin(πz/2) + 2α)/(2(1+α)).
    CHECK(g.value(20, 20, 20) == Approx(0.6).margin(1e-6));
    CHECK(g.value(20, 20, 0) == Approx(1.0).margin(1e-6));
    CHECK(g.value(20, 20, 40) == Approx(0.2).margin(1e-6));
    // A corner: r = √2, z = −1.
    const double pi = std::numbers::pi;
    const double rho = std::cos(2 * pi * 6 * std::cos(pi * std::sqrt(2.0) / 2));
    CHECK(g.value(0, 0, 0) == Approx((2.0 + 0.25 * (1 + rho)) / 2.5).margin(1e-6));
    const auto [lo, hi] = g.valueRange();
    CHECK(lo >= 0.0f);
    CHECK(hi <= 1.0f);

    // Parameters: alpha 0 removes the radial term.
    const Grid h = generateVolume("marschner-lobb", glm::ivec3(3, 3, 3),
                                  json{{"fm", 3}, {"alpha", 0.0}}, {}, {});
    CHECK(h.value(1, 1, 1) == Approx(0.5).margin(1e-7));
    CHECK(h.value(0, 0, 2) == Approx(0.0).margin(1e-7));
}

TEST_CASE("orbital spans 0 to 255, phantom is CT-like in 0 to 1", "[io][generators]") {
    const Grid o = generateVolume("orbital", std::nullopt, json(), {}, {});
    REQUIRE(o.dims() == glm::ivec3(64));
    auto [olo, ohi] = o.valueRange();
    CHECK(olo >= 0.0f);
    CHECK(ohi == Approx(255.0f));
    // Smooth: neighbouring vertices never jump by more than a fraction of the range.
    float maxJump = 0;
    for (int k = 0; k < 64; ++k)
        for (int j = 0; j < 64; ++j)
            for (int i = 0; i + 1 < 64; ++i)
                maxJump = std::max(maxJump, std::abs(o.value(i + 1, j, k) - o.value(i, j, k)));
    CHECK(maxJump < 60.0f);

    // 101³ puts vertex 50 at 0 and vertex 61 at 0.22 (the right ventricle's centre).
    const Grid p = generateVolume("phantom", glm::ivec3(101), json(), {}, {});
    auto [plo, phi] = p.valueRange();
    CHECK(plo == 0.0f);
    CHECK(phi == 1.0f);
    CHECK(p.value(50, 50, 50) == Approx(0.2f));              // brain: 1 − 0.8
    CHECK(p.value(61, 50, 50) == Approx(0.0f).margin(1e-6)); // ventricle: 1 − 0.8 − 0.2
    CHECK(p.value(50, 95, 50) == 1.0f);                      // skull at y = 0.9
    CHECK(p.value(0, 0, 0) == 0.0f);                         // air in the corner
}

TEST_CASE("blobs is three Gaussians in empty space, clamped to 1", "[io][generators]") {
    // 21³: vertex i sits at p = i/20, so (7, 8, 10) is the first centre (0.35, 0.4, 0.5).
    const Grid b = generateVolume("blobs", glm::ivec3(21), json(), {}, {});
    auto closedForm = [](glm::dvec3 p) {
        const glm::dvec3 c[3] = {{0.35, 0.4, 0.5}, {0.65, 0.55, 0.45}, {0.5, 0.7, 0.6}};
        double s = 0;
        for (const auto& ci : c)
            s += std::exp(-glm::dot(p - ci, p - ci) / 0.02);
        return std::min(1.0, s);
    };
    for (const glm::ivec3 v : {glm::ivec3(7, 8, 10), glm::ivec3(13, 11, 9), glm::ivec3(0, 0, 0),
                               glm::ivec3(20, 3, 17), glm::ivec3(10, 12, 11)})
        CHECK(b.value(v.x, v.y, v.z) == Approx(closedForm(glm::dvec3(v) / 20.0)).margin(1e-7));
    CHECK(b.value(7, 8, 10) == Approx(1.0).margin(1e-3)); // on a centre: about 1
    CHECK(b.value(0, 0, 0) < 1e-6f);                      // the corners are empty
    auto [lo, hi] = b.valueRange();
    CHECK(lo >= 0.0f);
    CHECK(hi <= 1.0f);
    // The default is the benchmarks' 64³.
    CHECK(generateVolume("blobs", std::nullopt, json(), {}, {}).dims() == glm::ivec3(64));
}

TEST_CASE("generators are deterministic and record their provenance", "[io][generators]") {
    for (const auto& info : dvrx::generatorList()) {
        INFO(info.name);
        const Grid a = generateVolume(info.name, std::nullopt, json(), {}, {});
        const Grid b = generateVolume(info.name, std::nullopt, json(), {}, {});
        CHECK(a.dims() == info.defaultDims);
        CHECK(a.provenance().source == "generator:" + info.name);
        CHECK(a.provenance().dtype == "float32");
        CHECK(a.provenance().sha256.size() == 64);
        CHECK(a.provenance().sha256 == b.provenance().sha256);
        CHECK(a.values() == b.values());
        CHECK(std::all_of(a.values().begin(), a.values().end(),
                          [](float v) { return std::isfinite(v); }));
    }
    const Grid r1 = generateVolume("ramp", glm::ivec3(4), json{{"slope", 1}}, {}, {});
    const Grid r2 = generateVolume("ramp", glm::ivec3(4), json{{"slope", 2}}, {}, {});
    CHECK(r1.provenance().sha256 != r2.provenance().sha256);
}

TEST_CASE("generator errors name the field and the value", "[io][generators]") {
    const auto name =
        catchInputError([] { generateVolume("torus", std::nullopt, json(), {}, {}, "volume"); });
    CHECK(name.field() == "volume.generator");
    CHECK(name.value() == "torus");
    CHECK(name.file().empty());

    const auto key = catchInputError([] {
        generateVolume("ramp", std::nullopt, json{{"slop", 1}}, {}, {}, "volume");
    });
    CHECK(key.field() == "volume.params.slop");

    const auto type = catchInputError([] {
        generateVolume("ramp", std::nullopt, json{{"slope", "abc"}}, {}, {}, "volume");
    });
    CHECK(type.field() == "volume.params.slope");
    CHECK(type.value() == "\"abc\"");

    const auto axis = catchInputError([] {
        generateVolume("ramp", std::nullopt, json{{"axis", "w"}}, {}, {}, "volume");
    });
    CHECK(axis.field() == "volume.params.axis");
    CHECK(axis.value() == "w");

    const auto notObject = catchInputError(
        [] { generateVolume("constant", std::nullopt, json::array({1}), {}, {}, "volume"); });
    CHECK(notObject.field() == "volume.params");

    const auto small = catchInputError(
        [] { generateVolume("constant", glm::ivec3(4, 1, 4), json(), {}, {}, "volume"); });
    CHECK(small.field() == "volume.dims[1]");
    CHECK(small.value() == "1");

    // 2^31−1 cubed overflows int64: the check must not.
    const auto overflow = catchInputError(
        [] { generateVolume("constant", glm::ivec3(2147483647), json(), {}, {}, "volume"); });
    CHECK(overflow.field() == "volume.dims");

    dvrx::ResourceLimits limits;
    limits.maxVoxels = 1000;
    const auto limit = catchInputError(
        [&] { generateVolume("constant", glm::ivec3(11, 10, 10), json(), {}, {}, "vol", limits); });
    CHECK(limit.field() == "vol.dims");
    CHECK_NOTHROW(generateVolume("constant", glm::ivec3(10), json(), {}, {}, "vol", limits));

    const auto spacing = catchInputError([] {
        generateVolume("constant", std::nullopt, json(), glm::dvec3(1, 0, 1), {}, "volume");
    });
    CHECK(spacing.field() == "volume.spacing[1]");

    const auto alpha = catchInputError([] {
        generateVolume("marschner-lobb", std::nullopt, json{{"alpha", -1}}, {}, {}, "volume");
    });
    CHECK(alpha.field() == "volume.params.alpha");
}
