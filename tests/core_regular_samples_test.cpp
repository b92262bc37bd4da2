// core/regular_samples.h: the SPEC §4 regular sample placement shared by ray-regular* and
// proj-texture, checked against its contract on random rays and on rays whose ends or cuts lie
// exactly on planes: the parts tile the chord, each sample lies in its part (at t_m where the
// plane is inside), and the ownership rule gives every sample to exactly one fragment — the
// same one whether a fragment asks (forEachOwned, the projector) or the fragments are walked in
// order (firstAtOrAfter, the ray caster).

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "core/regular_samples.h"

using namespace dvrx;

namespace {

struct Case {
    double h, q, df, t0, t1;
};

std::vector<Case> cases() {
    std::vector<Case> out = {
        {0.5, 0.0, 1.0, 0.25, 3.75},  // both ends on mid-planes
        {0.5, 0.0, 1.0, 0.5, 3.0},    // both ends on sample planes
        {0.5, 0.0, 1.0, 0.3, 0.4},    // chord inside one part
        {0.25, 0.1, 0.8, 10.0, 10.9}, // q ≠ 0 (orthographic origin off the eye plane)
        {0.1, -3.0, 0.35, 2.0, 7.0},  // oblique ray
    };
    std::mt19937_64 rng(20240611);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < 300; ++i) {
        const double h = 0.01 + u(rng);
        const double t0 = 100.0 * u(rng);
        out.push_back({h, 4.0 * (u(rng) - 0.5), 0.05 + 0.95 * u(rng), t0, t0 + 10.0 * u(rng)});
    }
    return out;
}

RegularSamples make(const Case& c) {
    return RegularSamples(c.h, c.q, c.df, c.t0, c.t1);
}

/// Cut [t0, t1] into adjacent fragments: random cuts, plus cuts exactly at some sample points
/// and mid-planes (where the ownership rule decides), and a ULP beside some points.
std::vector<double> cuts(const RegularSamples& s, std::mt19937_64& rng) {
    std::uniform_real_distribution<double> u(s.tEntry(), s.tExit());
    std::vector<double> c = {s.tEntry(), s.tExit()};
    for (int i = 0; i < 6; ++i)
        c.push_back(u(rng));
    for (int64_t m = s.first(); m <= s.last(); m += 3) {
        c.push_back(s.point(m));
        double lo, hi;
        s.part(m, lo, hi);
        c.push_back(hi);
        // One ULP to either side of a sample point (forEachOwned's candidate planes come from
        // the rounded plane coordinate of the fragment's ends).
        if (m + 1 <= s.last()) {
            c.push_back(std::nextafter(s.point(m + 1), -INFINITY));
            c.push_back(std::nextafter(s.point(m + 1), INFINITY));
        }
    }
    std::sort(c.begin(), c.end());
    c.erase(std::unique(c.begin(), c.end()), c.end());
    return c;
}

} // namespace

TEST_CASE("the parts of the samples tile the chord from tEntry to tExit", "[core][regular]") {
    for (const Case& c : cases()) {
        const RegularSamples s = make(c);
        INFO("h " << c.h << " q " << c.q << " d·f " << c.df << " chord " << c.t0 << " " << c.t1);
        REQUIRE(s.first() <= s.last());
        double lo, hi, prevHi = c.t0;
        for (int64_t m = s.first(); m <= s.last(); ++m) {
            INFO("m " << m);
            s.part(m, lo, hi);
            CHECK(lo == prevHi); // no gap, no overlap: bit for bit
            CHECK(hi > lo);
            prevHi = hi;
        }
        CHECK(prevHi == c.t1);
        s.part(s.first() - 1, lo, hi);
        CHECK(!(hi > lo));
        s.part(s.last() + 1, lo, hi);
        CHECK(!(hi > lo));
    }
}

TEST_CASE("each sample lies in its part, at t_m where the plane is inside", "[core][regular]") {
    for (const Case& c : cases()) {
        const RegularSamples s = make(c);
        INFO("h " << c.h << " q " << c.q << " d·f " << c.df << " chord " << c.t0 << " " << c.t1);
        double prev = -1e300;
        for (int64_t m = s.first(); m <= s.last(); ++m) {
            INFO("m " << m);
            double lo, hi;
            s.part(m, lo, hi);
            const double tm = (double(m) * c.h - c.q) / c.df; // SPEC §4, the shared expression
            CHECK(s.planeT(double(m)) == tm);
            const double p = s.point(m);
            CHECK(p >= lo);
            CHECK(p <= hi);
            if (tm >= lo && tm <= hi)
                CHECK(p == tm);
            else
                CHECK(p == 0.5 * (lo + hi));
            CHECK(p >= prev); // nondecreasing
            prev = p;
        }
    }
}

TEST_CASE("placement on exact planes", "[core][regular]") {
    // h = 0.5, q = 0, d·f = 1: plane m at t = m/2, mid-planes at odd quarters.
    const RegularSamples s(0.5, 0.0, 1.0, 0.25, 3.75);
    CHECK(s.first() == 1);
    CHECK(s.last() == 7);
    for (int64_t m = 1; m <= 7; ++m)
        CHECK(s.point(m) == 0.5 * double(m));
    // A chord from a sample plane: the first part is cut, its sample stays on its plane (t_m
    // lies in the part's closed interval).
    const RegularSamples cut(0.5, 0.0, 1.0, 0.5, 3.0);
    CHECK(cut.first() == 1);
    CHECK(cut.last() == 6);
    CHECK(cut.point(1) == 0.5);
    CHECK(cut.point(6) == 3.0);
    // A chord inside one part: one sample at the chord's midpoint.
    const RegularSamples inner(0.5, 0.0, 1.0, 0.3, 0.4);
    REQUIRE(inner.first() == inner.last());
    CHECK(inner.point(inner.first()) == 0.5 * (0.3 + 0.4));
}

TEST_CASE("every sample belongs to exactly one of a set of adjacent fragments", "[core][regular]") {
    std::mt19937_64 rng(7);
    for (const Case& c : cases()) {
        const RegularSamples s = make(c);
        const std::vector<double> cut = cuts(s, rng);
        INFO("h " << c.h << " q " << c.q << " d·f " << c.df << " chord " << c.t0 << " " << c.t1
                  << ", " << cut.size() - 1 << " fragments");
        const size_t nFrag = cut.size() - 1;

        // The rule itself: one owner per sample.
        for (int64_t m = s.first(); m <= s.last(); ++m) {
            int owners = 0;
            for (size_t f = 0; f < nFrag; ++f)
                owners += RegularSamples::owns(s.point(m), cut[f], cut[f + 1], f + 1 == nFrag);
            INFO("m " << m << " at " << s.point(m));
            CHECK(owners == 1);
        }

        // Asked per fragment (the projector): the samples in order, each once, with the same
        // point and part as point()/part().
        std::vector<int64_t> walked; // the sample index of each owned sample, ray caster order
        int64_t next = s.first();
        int64_t m = s.first();
        for (size_t f = 0; f < nFrag; ++f) {
            const bool last = f + 1 == nFrag;
            s.forEachOwned(cut[f], cut[f + 1], last, [&](double p, double lo, double hi) {
                REQUIRE(m <= s.last());
                double plo, phi;
                s.part(m, plo, phi);
                CHECK(p == s.point(m));
                CHECK(lo == plo);
                CHECK(hi == phi);
                ++m;
            });
            CHECK(s.countOwned(cut[f], cut[f + 1], last) ==
                  (last ? s.last() + 1 : s.firstAtOrAfter(next, cut[f + 1])) - next);
            // Walked in order (the ray caster): take samples while the point is < tOut.
            for (; next <= s.last() && (last || s.point(next) < cut[f + 1]); ++next)
                walked.push_back(next);
            CHECK(next == m);
        }
        CHECK(m == s.last() + 1);
        CHECK(int64_t(walked.size()) == s.last() - s.first() + 1);
    }
}

TEST_CASE("firstAtOrAfter jumps over a gap to the right sample", "[core][regular]") {
    for (const Case& c : cases()) {
        const RegularSamples s = make(c);
        std::mt19937_64 rng(11);
        std::uniform_real_distribution<double> u(c.t0, c.t1);
        for (int i = 0; i < 10; ++i) {
            const double t = u(rng);
            const int64_t k = s.firstAtOrAfter(s.first(), t);
            INFO("t " << t << " k " << k);
            CHECK(k >= s.first());
            CHECK(k <= s.last() + 1);
            if (k <= s.last())
                CHECK(s.point(k) >= t);
            if (k > s.first())
                CHECK(s.point(k - 1) < t);
        }
    }
}

TEST_CASE("the default step is half the smallest spacing", "[core][regular]") {
    const Grid g(glm::ivec3(2, 3, 4), glm::dvec3(2.0, 0.75, 1.5), glm::dvec3(1e6, 0.0, -3.0),
                 std::vector<float>(24, 0.0f));
    CHECK(defaultRegularStep(g) == 0.375);
}
