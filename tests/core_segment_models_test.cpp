// core/segment_models.h against brute-force quadrature of the emission–absorption integral
// and closed forms: constant colour, constant σ, TF steps, the depth queries.

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

#include "core/segment_models.h"

using namespace dvrx;

namespace {

/// ∫₀ᴸ c(d)·σ(d)·e^{−∫₀ᵈσ} dd and the opacity by brute force: the midpoint rule with the exact
/// transmittance of each tiny step, on the smooth parts between `breaks` (values of d where
/// the integrand jumps), Richardson-extrapolated from n and 2n steps per part.
SegmentColor bruteForce(double length, const std::function<TfSample(double)>& f,
                        std::vector<double> breaks = {}, int n = 20000) {
    auto run = [&](int steps) {
        std::vector<double> cuts = {0.0};
        for (double b : breaks)
            if (b > 0.0 && b < length)
                cuts.push_back(b);
        std::sort(cuts.begin(), cuts.end());
        cuts.push_back(length);
        SegmentColor out;
        for (size_t p = 0; p + 1 < cuts.size(); ++p) {
            const double h = (cuts[p + 1] - cuts[p]) / steps;
            for (int i = 0; i < steps; ++i) {
                const TfSample a = f(cuts[p] + (i + 0.5) * h);
                const double dt = a.sigma * h;
                out.color += std::exp(-out.tau) * (-std::expm1(-dt)) * glm::dvec3(a.r, a.g, a.b);
                out.tau += dt;
            }
        }
        return out;
    };
    const SegmentColor a = run(n), b = run(2 * n);
    SegmentColor out;
    out.tau = (4.0 * b.tau - a.tau) / 3.0;
    out.alpha = -std::expm1(-out.tau);
    out.color = (4.0 * b.color - a.color) / 3.0;
    return out;
}

/// Uniform doubles in [0, 1) from a xorshift64 generator (reproducible everywhere).
class Uniform {
public:
    explicit Uniform(uint64_t seed) : m_state(seed) {}
    double operator()() {
        m_state ^= m_state << 13;
        m_state ^= m_state >> 7;
        m_state ^= m_state << 17;
        return double(m_state >> 11) * 0x1p-53;
    }

private:
    uint64_t m_state;
};

} // namespace

TEST_CASE("integrateLinearPiece matches brute force and closed forms", "[core][segment_models]") {
    struct Case {
        double L;
        TfSample a, b;
    };
    for (const Case& k : {Case{1.0, {1, 0.5, 0, 0.3}, {0, 0.5, 1, 2.0}},
                          Case{0.25, {0.2, 0.4, 0.6, 0.0}, {0.9, 0.1, 0.3, 5.0}},
                          Case{2.0, {0.9, 0.4, 0.1, 30.0}, {0.1, 0.9, 0.5, 0.0}},
                          Case{1e-3, {1, 1, 0, 0.2}, {0, 1, 1, 0.4}},
                          Case{3.0, {1, 0, 0, 50.0}, {0, 0, 1, 80.0}}}) {
        const SegmentColor got = integrateLinearPiece(k.L, {k.a.r, k.a.g, k.a.b}, k.a.sigma,
                                                      {k.b.r, k.b.g, k.b.b}, k.b.sigma);
        const SegmentColor ref = bruteForce(k.L, [&](double d) { return lerp(k.a, k.b, d / k.L); });
        INFO("L " << k.L << " sigma " << k.a.sigma << ".." << k.b.sigma);
        CHECK(got.tau == Approx(0.5 * (k.a.sigma + k.b.sigma) * k.L).epsilon(1e-14));
        CHECK(got.alpha == Approx(-std::expm1(-got.tau)).epsilon(1e-14));
        for (int c = 0; c < 3; ++c)
            CHECK(got.color[c] == Approx(ref.color[c]).epsilon(1e-10).margin(1e-13));
        // Constant colour: C = c·α exactly.
        const SegmentColor flat =
            integrateLinearPiece(k.L, {0.3, 0.6, 0.9}, k.a.sigma, {0.3, 0.6, 0.9}, k.b.sigma);
        CHECK(flat.color.y == Approx(0.6 * flat.alpha).epsilon(1e-15));
    }
    CHECK(integrateLinearPiece(1.0, {1, 1, 1}, 0.0, {0, 0, 0}, 0.0).alpha == 0.0);
    CHECK(integrateLinearPiece(0.0, {1, 1, 1}, 1.0, {0, 0, 0}, 1.0).alpha == 0.0);
}

TEST_CASE("integrateDataSegment splits at control values and steps", "[core][segment_models]") {
    // A step at v = 0.5 (σ 0 → 2) plus a kink at 0.8. For 0.1 → 0.95 over L = 1.7 by hand:
    // τ = (0.3·1.5 + 0.15·1)/0.5 = 1.2.
    const TransferFunction tf = TransferFunction::fromSigma({{0.0, 1, 0, 0, 0.0},
                                                             {0.5, 1, 0, 0, 0.0},
                                                             {0.5, 0, 1, 0, 2.0},
                                                             {0.8, 0, 0, 1, 1.0},
                                                             {1.0, 1, 1, 1, 1.0}});
    for (auto [sIn, sOut] : {std::pair{0.1, 0.95}, std::pair{0.95, 0.1}, std::pair{0.6, 0.7},
                             std::pair{0.3, 0.3}, std::pair{0.55, 0.55}}) {
        const double L = 1.7;
        const SegmentColor got = integrateDataSegment(tf, L, sIn, sOut);
        std::vector<double> breaks;
        for (double v : {0.5, 0.8})
            breaks.push_back((v - sIn) / (sOut - sIn) * L);
        const SegmentColor ref = bruteForce(
            L, [&](double d) { return tf(sIn + (sOut - sIn) * d / L); }, breaks);
        INFO("s " << sIn << " -> " << sOut);
        if (std::min(sIn, sOut) == 0.1)
            CHECK(got.tau == Approx(1.2).epsilon(1e-14));
        CHECK(got.alpha == Approx(ref.alpha).epsilon(1e-10).margin(1e-12));
        for (int c = 0; c < 3; ++c)
            CHECK(got.color[c] == Approx(ref.color[c]).epsilon(1e-9).margin(1e-12));
        // The depth query inverts the opacity of the part [0, d].
        if (got.alpha > 0.0) {
            const double x = 0.6 * got.alpha;
            const double d = dataSegmentDepthAtOpacity(tf, L, sIn, sOut, x);
            const double sAt = sIn + (sOut - sIn) * d / L;
            CHECK(integrateDataSegment(tf, d, sIn, sAt).alpha == Approx(x).epsilon(1e-10));
        }
    }
}

TEST_CASE("sampleSegment and the linear-σ depth query", "[core][segment_models]") {
    const SegmentColor s = sampleSegment(0.5, TfSample{0.2, 0.4, 0.8, 3.0});
    CHECK(s.alpha == Approx(1.0 - std::exp(-1.5)).epsilon(1e-15));
    CHECK(s.color.z == Approx(0.8 * s.alpha).epsilon(1e-15));
    for (auto [s0, s1] : {std::pair{0.0, 4.0}, std::pair{4.0, 0.0}, std::pair{1.0, 1.0}}) {
        const double L = 2.0;
        const SegmentColor whole = integrateLinearPiece(L, {1, 1, 1}, s0, {1, 1, 1}, s1);
        const double x = 0.4 * whole.alpha;
        const double d = linearSigmaDepthAtOpacity(L, s0, s1, x);
        const double sigmaAtD = s0 + (s1 - s0) * d / L;
        CHECK(integrateLinearPiece(d, {1, 1, 1}, s0, {1, 1, 1}, sigmaAtD).alpha ==
              Approx(x).epsilon(1e-12));
    }
}

TEST_CASE("integrateLinearPiece is accurate to 1e-12 relative for constant σ and linear colour",
          "[core][segment_models]") {
    // Closed form for σ constant: with x = σL, I0 = L·Σ_{k≥1} −(−x)^k/(k+1)! and
    // I1 = L·Σ_{k≥1} −k·(−x)^k/(k+1)!, summed in long double.
    for (double x : {1e-7, 3e-4, 2e-3, 0.03, 0.2, 0.9, 3.0}) {
        const double L = 1.3, sigma = x / L;
        long double i0 = 0, i1 = 0, term = 1; // term = (−x)^k/(k+1)!
        for (int k = 1; k < 60; ++k) {
            term *= -(long double)x / (k + 1);
            i0 -= term;
            i1 -= k * term;
        }
        const glm::dvec3 c0(0.9, 0.1, 0.4), c1(0.2, 0.8, 0.4);
        const SegmentColor got = integrateLinearPiece(L, c0, sigma, c1, sigma);
        for (int c = 0; c < 3; ++c) {
            const double ref = double((c0[c] * i0 + c1[c] * i1));
            INFO("x " << x << " channel " << c);
            CHECK(got.color[c] == Approx(ref).epsilon(1e-12));
        }
    }
}

TEST_CASE("integrateLinearPiece's series for small optical depth is accurate to 1e-13 relative",
          "[core][segment_models]") {
    // The series branch (τ ≤ 0.5, colour not constant): 4000 random linear pieces, from
    // τ = 1e-12 to 0.5, σ rising, falling, from 0 and to 0, against composite Simpson in long
    // double. With c0 = (1,0,0) and c1 = (0,1,0), C = (I0, I1)/L: the two weighted integrals.
    Uniform uniform(0x9e3779b97f4a7c15ull);
    double worst = 0;
    for (int i = 0; i < 4000; ++i) {
        const double length = 1e-3 + 2.0 * uniform();
        const double tau = std::pow(10.0, -12.0 + 11.7 * uniform()); // up to ≈ 0.5
        // σ0 : σ1 split of 2τ/L: from 0, to 0, or anywhere between.
        const int kind = i % 4;
        const double w = kind == 0 ? 0.0 : kind == 1 ? 1.0 : uniform();
        const double sigma0 = 2.0 * tau / length * w, sigma1 = 2.0 * tau / length * (1.0 - w);
        const SegmentColor got = integrateLinearPiece(length, {1, 0, 0}, sigma0, {0, 1, 0}, sigma1);
        // Reference: I0 = ∫(1−d/L)·σ·T dd, I1 = ∫(d/L)·σ·T dd with T = e^{−τ(d)}, Simpson.
        const int n = 3000;
        long double i0 = 0, i1 = 0;
        const long double h = (long double)length / n;
        for (int k = 0; k <= n; ++k) {
            const long double d = k * h, u = d / length;
            const long double s = sigma0 + (sigma1 - sigma0) * u;
            const long double t = std::exp(-(sigma0 * d + 0.5L * (sigma1 - sigma0) * d * u));
            const long double wk = (k == 0 || k == n) ? 1 : (k % 2 ? 4 : 2);
            i0 += wk * (1 - u) * s * t;
            i1 += wk * u * s * t;
        }
        i0 *= h / 3;
        i1 *= h / 3;
        const long double alpha = -std::expm1(-(long double)(0.5 * (sigma0 + sigma1) * length));
        INFO("L " << length << " sigma " << sigma0 << " .. " << sigma1);
        const double eA = double(std::abs(got.alpha - alpha) / alpha);
        const double e0 = i0 > 0 ? double(std::abs(got.color.x - i0) / i0) : 0.0;
        const double e1 = i1 > 0 ? double(std::abs(got.color.y - i1) / i1) : 0.0;
        CHECK(eA <= 1e-13);
        CHECK((i0 == 0 ? got.color.x == 0 : e0 <= 1e-13));
        CHECK((i1 == 0 ? got.color.y == 0 : e1 <= 1e-13));
        worst = std::max({worst, eA, e0, e1});
    }
    WARN("series: worst relative error " << worst);
}

TEST_CASE("DataSegmentBatch gives integrateDataSegment's results bit for bit",
          "[core][segment_models]") {
    // Random data segments of every kind the batch sorts (transparent ends, one piece with the
    // series, one piece with constant colour or large optical depth, several pieces, a TF step,
    // sIn == sOut, zero length, a segment starting where the last one ended) in batches of 1 to
    // kCapacity: each result must be the one integrateDataSegment gives alone, in every bit
    // (the batch integrates them in vector lanes, whose series stop one by one).
    // A TF of a few points (the lanes look its pieces up) and one of more points than the
    // lanes' tables hold (DataPieceLanes::kMaxPoints: every segment one at a time).
    const TransferFunction shortTf = TransferFunction::fromSigma({{0.0, 0.1, 0.1, 0.3, 0.0},
                                                                  {0.25, 0.2, 0.3, 0.9, 0.0},
                                                                  {0.5, 0.9, 0.6, 0.2, 0.4},
                                                                  {0.5, 0.9, 0.6, 0.2, 1.5},
                                                                  {0.8, 0.9, 0.6, 0.2, 3.0},
                                                                  {1.0, 1.0, 1.0, 0.9, 0.2}});
    std::vector<TfPoint> many;
    for (int i = 0; i < 40; ++i)
        many.push_back({0.25 + 0.75 * i / 39.0, 0.5 + 0.5 * std::sin(i), 0.3, 0.02 * i,
                        i == 0 ? 0.0 : 0.5 + 0.4 * std::cos(3.0 * i)});
    const TransferFunction longTf = TransferFunction::fromSigma(many);
    Uniform uniform(0x2545f4914f6cdd1dull);
    struct In {
        double length, sIn, sOut;
    };
    int tested = 0, compared = 0, dropped = 0;
    const int lanes = batchSeriesLanes(); // the CPU's default
    for (int round = 0; round < 3000; ++round) {
        const TransferFunction& tf = round % 5 == 4 ? longTf : shortTf;
        // In turn the SSE2, AVX2 and AVX-512 lanes, as far as the CPU has them (run-time
        // dispatch).
        setBatchSeriesLanes(2 << (round % 3));
        INFO("series lanes " << batchSeriesLanes());
        const int n = 1 + round % DataSegmentBatch::kCapacity;
        std::vector<In> in;
        for (int i = 0; i < n; ++i) {
            const int kind = int(uniform() * 7);
            const double length = kind == 5 ? 0.0 : std::pow(10.0, -4.0 + 4.3 * uniform());
            double a = uniform() * 1.1 - 0.05, b = a + (uniform() - 0.5) * 0.1;
            if (kind == 1)
                b = a; // constant value
            if (kind == 2)
                b = uniform(); // long value range: several pieces (8 such overflow the parts)
            if (kind == 3)
                a = 0.5, b = 0.5 + 0.05 * uniform(); // starts on the step
            if (kind == 6 && !in.empty())
                a = in.back().sOut; // a walk's next cell: the batch reuses the exit sample
            in.push_back({length, a, b});
        }
        DataSegmentBatch batch(tf);
        std::vector<In> kept;
        for (const In& s : in) {
            const bool stored = batch.add(s.length, s.sIn, s.sOut);
            const SegmentColor one = integrateDataSegment(tf, s.length, s.sIn, s.sOut);
            // Dropped only when the result is {} (no σ > 0 over the values, or no length).
            if (!stored) {
                CHECK(one.alpha == 0);
                CHECK(one.tau == 0);
                CHECK(one.color == glm::dvec3(0.0));
                ++dropped;
            } else {
                kept.push_back(s);
            }
        }
        REQUIRE(batch.size() == int(kept.size()));
        CHECK(batch.full() == (batch.size() == DataSegmentBatch::kCapacity));
        batch.finish();
        for (int i = 0; i < batch.size(); ++i) {
            const In& s = kept[size_t(i)];
            const SegmentColor one = integrateDataSegment(tf, s.length, s.sIn, s.sOut);
            INFO("length " << s.length << " s " << s.sIn << " .. " << s.sOut);
            CHECK(batch[i].alpha == one.alpha);
            CHECK(batch[i].color == one.color);
            CHECK(batch[i].tau == one.tau);
            ++compared;
            tested += one.alpha > 0 ? 1 : 0;
        }
        batch.clear();
        CHECK(batch.size() == 0);
    }
    setBatchSeriesLanes(lanes);
    CHECK(tested > compared / 2); // most kept segments are not transparent
    CHECK(dropped > 1000);        // and transparent ones were offered
}
