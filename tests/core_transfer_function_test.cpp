// Transfer function of SPEC §2: interpolation, steps, the α form, validation, maxSigma.

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/transfer_function.h"

using namespace dvrx;

TEST_CASE("piecewise linear evaluation and constant ends", "[core][tf]") {
    const auto tf =
        TransferFunction::fromSigma({{0, 0, 0, 0, 0}, {10, 1, 0.5, 0, 2}, {20, 0, 1, 1, 0}});
    CHECK(tf(-5).sigma == 0.0);
    CHECK(tf(5).sigma == Approx(1.0));
    CHECK(tf(5).g == Approx(0.25));
    CHECK(tf(15).r == Approx(0.5));
    CHECK(tf(15).b == Approx(0.5));
    CHECK(tf(25).b == 1.0);
    CHECK(tf(10).sigma == 2.0);
    CHECK(tf.controlValues() == std::vector<double>{0, 10, 20});
}

TEST_CASE("a step: the later point holds from its value on", "[core][tf]") {
    const auto tf = TransferFunction::fromSigma(
        {{0, 1, 1, 1, 0}, {0.5, 1, 1, 1, 0}, {0.5, 1, 0, 0, 3}, {1, 1, 0, 0, 3}});
    CHECK(tf(0.4999999).sigma == 0.0);
    CHECK(tf(0.5).sigma == 3.0);
    CHECK(tf(0.5).g == 0.0);
    CHECK(tf.pieceIndex(0.5) == 2);
    CHECK(tf.controlValues() == std::vector<double>{0, 0.5, 1});
    CHECK(tf.maxSigma(0.0, 0.49) == 0.0);
    CHECK(tf.maxSigma(0.0, 0.5) == 3.0);
    CHECK(tf.transparentOver(-1.0, 0.3));
}

TEST_CASE("pieceIndex is upper_bound - 1 for short and long TFs, steps included", "[core][tf]") {
    // 5 points take the linear scan, 41 the binary search (TransferFunction::pieceIndex).
    for (int n : {5, 41}) {
        std::vector<TfPoint> p;
        for (int i = 0; i < n; ++i) {
            const double v = i / 2; // every value twice: a step at each
            p.push_back({double(v), 1, 1, 1, double(i % 3)});
        }
        const auto tf = TransferFunction::fromSigma(p);
        INFO("points " << n);
        for (double v = -1.0; v <= n / 2 + 1.0; v += 0.25) {
            const auto it = std::upper_bound(tf.points().begin(), tf.points().end(), v,
                                             [](double x, const TfPoint& q) { return x < q.v; });
            CHECK(tf.pieceIndex(v) == int(it - tf.points().begin()) - 1);
        }
    }
}

TEST_CASE("alpha form converts each control point to sigma", "[core][tf]") {
    const auto tf = TransferFunction::fromAlpha({{0, 1, 1, 1, 0.0}, {1, 1, 1, 1, 0.5}}, 2.0);
    CHECK(tf(1).sigma == Approx(-std::log(0.5) / 2.0).epsilon(1e-15));
    // σ is then interpolated linearly (not α)
    CHECK(tf(0.5).sigma == Approx(-std::log(0.5) / 4.0).epsilon(1e-15));
}

TEST_CASE("bad transfer functions name the point", "[core][tf]") {
    auto fieldOf = [](auto&& fn) {
        try {
            fn();
        } catch (const InputError& e) {
            return e.field();
        }
        return std::string("<no error>");
    };
    CHECK(fieldOf([] {
              TransferFunction::fromSigma({{1, 0, 0, 0, 0}, {0, 0, 0, 0, 0}});
          }) == "points[1]");
    CHECK(fieldOf([] { TransferFunction::fromSigma({{0, 0, 0, 0, -1}}); }) == "points[0]");
    CHECK(fieldOf([] { TransferFunction::fromSigma({{0, -1, 0, 0, 0}}); }) == "points[0]");
    CHECK(fieldOf([] { TransferFunction::fromSigma({{0, NAN, 0, 0, 0}}); }) == "points[0]");
    CHECK(fieldOf([] { TransferFunction::fromSigma({}); }) == "points");
    CHECK(fieldOf([] {
              TransferFunction::fromAlpha({{0, 0, 0, 0, 1.5}}, 1.0);
          }) == "alpha_points[0]");
    CHECK(fieldOf([] {
              TransferFunction::fromAlpha({{0, 0, 0, 0, 0.5}}, 0.0);
          }) == "unit_distance");
    CHECK(fieldOf([] { TransferFunction::preset("nope", 0, 1, 1); }) == "preset");
}

TEST_CASE("presets cover the requested range", "[core][tf]") {
    for (const auto& name : TransferFunction::presetNames()) {
        const auto tf = TransferFunction::preset(name, 10, 20, 4.0);
        INFO(name);
        CHECK(tf.points().front().v == 10);
        CHECK(tf.points().back().v == 20);
        CHECK(tf.maxSigma(10, 20) == 4.0);
    }
}

TEST_CASE("clearOver is a sufficient test for transparentOver and finds the transparent ends",
          "[core][tf]") {
    // Transparent below 0.25 (a ramp from there), a step to σ = 0 at 0.8 and after.
    const TransferFunction tf = TransferFunction::fromSigma({{0.0, 1, 1, 1, 0.0},
                                                             {0.25, 1, 1, 1, 0.0},
                                                             {0.5, 1, 1, 1, 2.0},
                                                             {0.8, 1, 1, 1, 1.0},
                                                             {0.8, 1, 1, 1, 0.0},
                                                             {1.0, 1, 1, 1, 0.0}});
    CHECK(tf.clearOver(-5.0, 0.2499));
    CHECK_FALSE(tf.clearOver(-5.0, 0.25)); // strict: σ rises right after 0.25
    CHECK_FALSE(tf.clearOver(0.3, 0.4));
    CHECK(tf.clearOver(0.8001, 7.0));
    CHECK_FALSE(tf.clearOver(0.8, 7.0)); // the step's value itself
    // Random intervals: whenever clearOver holds, σ is 0 over the whole interval.
    uint32_t state = 12345;
    auto next = [&] {
        state = state * 1664525u + 1013904223u;
        return double(state >> 8) / double(1u << 24) * 1.4 - 0.2;
    };
    int clear = 0;
    for (int i = 0; i < 20000; ++i) {
        double a = next(), b = next();
        if (a > b)
            std::swap(a, b);
        if (tf.clearOver(a, b)) {
            ++clear;
            CHECK(tf.transparentOver(a, b));
        }
    }
    CHECK(clear > 1000);
    // A TF with σ > 0 at both ends has no clear end; one transparent everywhere is all clear.
    const TransferFunction dense =
        TransferFunction::fromSigma({{0.0, 1, 1, 1, 0.5}, {1.0, 1, 1, 1, 0.1}});
    CHECK_FALSE(dense.clearOver(-10.0, -9.0));
    CHECK_FALSE(dense.clearOver(9.0, 10.0));
    const TransferFunction none =
        TransferFunction::fromSigma({{0.0, 1, 1, 1, 0.0}, {1.0, 1, 1, 1, 0.0}});
    CHECK(none.clearOver(-1.0, 2.0));
}
