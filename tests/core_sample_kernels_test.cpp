// The per-sample kernels of the regular models (core/segment_models.h): oneMinusExpNeg
// (1 − e^{−τ} by a Taylor polynomial for small τ) against long-double expm1l, sampleSegment
// against the closed form, and TfCursor against TransferFunction::operator() bit for bit.

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "core/segment_models.h"

using namespace dvrx;

namespace sample_kernels_test {

/// Uniform doubles in [0, 1) from a xorshift64 generator (reproducible everywhere).
class Xorshift {
public:
    explicit Xorshift(uint64_t seed) : m_state(seed) {}
    double operator()() {
        m_state ^= m_state << 13;
        m_state ^= m_state >> 7;
        m_state ^= m_state << 17;
        return double(m_state >> 11) * 0x1p-53;
    }

private:
    uint64_t m_state;
};

bool sameBits(double a, double b) {
    return std::memcmp(&a, &b, sizeof a) == 0;
}

bool sameBits(const TfSample& a, const TfSample& b) {
    return sameBits(a.r, b.r) && sameBits(a.g, b.g) && sameBits(a.b, b.b) &&
           sameBits(a.sigma, b.sigma);
}

} // namespace sample_kernels_test

TEST_CASE("oneMinusExpNeg is 1 - exp(-tau) to a few roundings for every tau",
          "[core][segment_models]") {
    // Reference: −expm1l(−τ) in long double (64-bit mantissa on x86-64, 113 elsewhere: either
    // way far finer than the double result). Log-uniform τ from 1e-300 to 50, plus the ends
    // of the polynomial's two ranges (1/16, 1/4) and their neighbours.
    sample_kernels_test::Xorshift u(0x5eed);
    std::vector<double> taus = {
        0.0625, std::nextafter(0.0625, 1.0), 0.25, std::nextafter(0.25, 1.0), 1e-300, 1e-17, 1.0};
    for (int i = 0; i < 200000; ++i)
        taus.push_back(std::pow(10.0, -300.0 + 301.7 * u()));
    double worst = 0, worstTau = 0;
    for (double tau : taus) {
        const long double ref = -expm1l(-static_cast<long double>(tau));
        const double got = oneMinusExpNeg(tau);
        const double rel = double(std::fabs((static_cast<long double>(got) - ref) / ref));
        if (rel > worst) {
            worst = rel;
            worstTau = tau;
        }
    }
    INFO("worst relative error " << worst << " at tau " << worstTau);
    WARN("oneMinusExpNeg: worst relative error " << worst << " at tau " << worstTau);
    CHECK(worst <= 4.0 * std::numeric_limits<double>::epsilon()); // 8.9e-16
    CHECK(oneMinusExpNeg(0.0) == 0.0);
    // Monotone across the two switch points (no step where the formula changes).
    for (double edge : {0.0625, 0.25}) {
        const double below = std::nextafter(edge, 0.0), above = std::nextafter(edge, 1.0);
        CHECK(oneMinusExpNeg(below) <= oneMinusExpNeg(edge));
        CHECK(oneMinusExpNeg(edge) <= oneMinusExpNeg(above));
    }
}

TEST_CASE("sampleSegment is the constant-sigma closed form for small optical depth",
          "[core][segment_models]") {
    sample_kernels_test::Xorshift u(7);
    for (int i = 0; i < 2000; ++i) {
        const double length = 0.01 + 2.0 * u(), sigma = std::pow(10.0, -6.0 + 6.0 * u());
        const TfSample s{u(), u(), u(), sigma};
        const SegmentColor c = sampleSegment(length, s);
        const long double a = -expm1l(-static_cast<long double>(sigma * length));
        CHECK(c.alpha == Approx(double(a)).epsilon(1e-15));
        CHECK(c.color.y == Approx(double(s.g * a)).epsilon(1e-15).margin(1e-300));
        CHECK(c.tau == sigma * length);
    }
    CHECK(sampleSegment(0.0, TfSample{1, 1, 1, 1}).alpha == 0.0);
    CHECK(sampleSegment(1.0, TfSample{1, 1, 1, 0}).alpha == 0.0);
}

TEST_CASE("TfCursor gives TransferFunction's samples bit for bit", "[core][segment_models]") {
    // TFs with steps, flat pieces, one point, and more than 16 points (binary search); values
    // in random order (a new piece almost every time), in slow ramps (the same piece for a
    // while), exactly at control values, outside the range, infinite and NaN.
    std::vector<TransferFunction> tfs = {TransferFunction::fromSigma({{0.0, 0.9, 0.2, 0.1, 0.0},
                                                                      {0.5, 0.2, 0.9, 0.1, 0.0},
                                                                      {0.5, 0.2, 0.9, 0.1, 1.5},
                                                                      {1.0, 0.1, 0.6, 1.0, 0.4}}),
                                         TransferFunction::fromSigma({{0.3, 1, 0.5, 0.2, 2.0}}),
                                         TransferFunction::fromSigma({{0.0, 0, 0, 0, 0},
                                                                      {0.2, 0.3, 0.3, 0.3, 0.3},
                                                                      {0.4, 0.3, 0.3, 0.3, 0.3},
                                                                      {0.4, 1.0, 0.0, 0.0, 3.0},
                                                                      {0.7, 0.0, 1.0, 0.0, 1.0}})};
    std::vector<TfPoint> many;
    for (int i = 0; i < 40; ++i)
        many.push_back({i / 39.0, 0.5 + 0.4 * std::sin(i), 0.2, 0.1 * i, 0.05 * (i % 7)});
    tfs.push_back(TransferFunction::fromSigma(many));
    sample_kernels_test::Xorshift u(99);
    for (const TransferFunction& tf : tfs) {
        std::vector<double> values;
        for (const TfPoint& p : tf.points())
            for (double v : {p.v, std::nextafter(p.v, -1e9), std::nextafter(p.v, 1e9)})
                values.push_back(v);
        for (int i = 0; i < 3000; ++i)
            values.push_back(-0.2 + 1.4 * u());
        for (int i = 0; i < 3000; ++i)
            values.push_back(-0.1 + i * (1.2 / 3000.0));
        values.push_back(std::numeric_limits<double>::infinity());
        values.push_back(-std::numeric_limits<double>::infinity());
        values.push_back(std::numeric_limits<double>::quiet_NaN());
        values.push_back(0.5);
        TfCursor cursor(tf);
        int differ = 0;
        for (double v : values)
            differ += sample_kernels_test::sameBits(cursor(v), tf(v)) ? 0 : 1;
        CHECK(differ == 0);
    }
}
