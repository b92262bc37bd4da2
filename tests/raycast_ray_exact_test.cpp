// ray-exact (SPEC §4) against closed forms: constant and ramp fields, TF steps, hand-computed
// metrics on a small grid, the cell-walk contract, and thread-count independence.

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/progress.h"
#include "io/scene.h"
#include "raycast/exact_polynomial.h"
#include "raycast/exact_trace.h"
#include "raycast/exact_walk.h"
#include "raycast/ray_exact.h"
#include "tests/test_scene.h"
#include "tests/test_support.h"

using namespace dvrx;
using namespace dvrx::raycast;

namespace {

using test::makeGrid;
using test::makeScene;

constexpr double kTol = 1e-9; // SPEC §4: ray-exact is a reference to ≤ 1e-9 per channel

/// The ray's parameter interval inside the closed box [lo, hi] (t ≥ 0), written independently
/// of the renderer: per axis the t of both planes, or for a ray parallel to the slab all t or
/// none. Returns false when the ray misses.
bool boxInterval(const Ray& r, glm::dvec3 lo, glm::dvec3 hi, double& tNear, double& tFar) {
    tNear = 0.0;
    tFar = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {
        if (r.dir[a] == 0.0) {
            if (r.origin[a] < lo[a] || r.origin[a] > hi[a])
                return false;
            continue;
        }
        const double ta = (lo[a] - r.origin[a]) / r.dir[a];
        const double tb = (hi[a] - r.origin[a]) / r.dir[a];
        tNear = std::max(tNear, std::min(ta, tb));
        tFar = std::min(tFar, std::max(ta, tb));
    }
    return tFar > tNear;
}

double chordLength(const Ray& r, const Grid& g) {
    double t0, t1;
    return boxInterval(r, g.boundsLower(), g.boundsUpper(), t0, t1) ? t1 - t0 : 0.0;
}

/// A camera configuration for the sweep tests.
struct View {
    std::string name;
    Camera camera;
};

std::vector<View> orbitViews(const Grid& g, int w, int h) {
    std::vector<View> views;
    const struct {
        double az, el, roll;
    } angles[] = {{0, 0, 0},   {90, 0, 0},    {0, 90, 0},  {180, -90, 0},
                  {30, 20, 0}, {-47, 63, 10}, {270, 0, 90}};
    for (Projection p : {Projection::Orthographic, Projection::Perspective})
        for (const auto& a : angles) {
            OrbitView ov{a.az, a.el, a.roll, 1.0};
            std::string name = std::string(p == Projection::Orthographic ? "ortho" : "persp") +
                               " az " + std::to_string(a.az) + " el " + std::to_string(a.el) +
                               " roll " + std::to_string(a.roll);
            views.push_back(
                {name, Camera::fromOrbit(p, ov, g.boundsLower(), g.boundsUpper(), w, h)});
        }
    return views;
}

/// Trace every pixel in float64 and return the largest |error| of (R, G, B, A) against
/// `expected(ray)`.
double maxPixelError(const Scene& s, const Camera& cam,
                     const std::function<Rgba(const Ray&)>& expected) {
    const ExactSegmentIntegrator integ(s.tf);
    ExactScratch scratch;
    RenderOptions opt;
    opt.threshold = 0.5;
    double worst = 0.0;
    for (int y = 0; y < cam.imageHeight(); ++y)
        for (int x = 0; x < cam.imageWidth(); ++x) {
            const Ray ray = cam.pixelRay(x, y);
            const ExactRayResult r = traceExactRay(s.grid, integ, ray, opt, scratch);
            const Rgba e = expected(ray);
            double err = std::abs(r.rgba.alpha - e.alpha);
            for (int c = 0; c < 3; ++c)
                err = std::max(err, std::abs(r.rgba.color[c] - e.color[c]));
            if (err > worst) {
                worst = err;
                INFO("pixel " << x << "," << y << " A " << r.rgba.alpha << " vs " << e.alpha);
                CHECK(err <= kTol);
            }
        }
    return worst;
}

/// The rendered float32 image agrees with the float64 expectation to float rounding.
void checkImage(const Scene& s, const Camera& cam,
                const std::function<Rgba(const Ray&)>& expected) {
    RenderOptions opt;
    opt.threads = 2;
    opt.metrics = MetricSet::none();
    const RenderResult res = renderRayExact(s.volume(), cam, opt);
    const auto& img = res.image;
    REQUIRE(img.channelNames() == std::vector<std::string>{"R", "G", "B", "A"});
    double worst = 0.0;
    for (int y = 0; y < cam.imageHeight(); ++y)
        for (int x = 0; x < cam.imageWidth(); ++x) {
            const Rgba e = expected(cam.pixelRay(x, y));
            worst = std::max({worst, std::abs(img.at("R", x, y) - e.color.r),
                              std::abs(img.at("G", x, y) - e.color.g),
                              std::abs(img.at("B", x, y) - e.color.b),
                              std::abs(img.at("A", x, y) - e.alpha)});
        }
    CHECK(worst <= 1e-6);
}

} // namespace

TEST_CASE("ray-exact: constant field gives c(1 - e^{-sigma L}) for every view", "[raycast]") {
    const double sigma = 0.7;
    const glm::dvec3 c(0.9, 0.5, 0.2);
    const auto tf =
        TransferFunction::fromSigma({{0.0, c.r, c.g, c.b, sigma}, {10.0, c.r, c.g, c.b, sigma}});
    auto expectedFor = [&](const Grid& g) {
        return [&g, &c, sigma](const Ray& ray) {
            const double a = -std::expm1(-sigma * chordLength(ray, g));
            return Rgba{c * a, a};
        };
    };

    SECTION("isotropic grid, orbit views") {
        const Grid g = makeGrid({5, 4, 6}, {1, 1, 1}, {0, 0, 0}, [](int, int, int) { return 3.0; });
        const Scene s = makeScene(g, tf, 16, 16);
        double worst = 0;
        for (const View& v : orbitViews(s.grid, 16, 16)) {
            INFO(v.name);
            worst = std::max(worst, maxPixelError(s, v.camera, expectedFor(s.grid)));
        }
        INFO("max error " << worst);
        CHECK(worst <= kTol);
        checkImage(s, orbitViews(s.grid, 16, 16)[4].camera, expectedFor(s.grid));
    }

    SECTION("anisotropic spacing and an origin offset of 1e6") {
        const Grid g = makeGrid({4, 6, 5}, {0.5, 1.5, 2.0}, {1e6, -1e6, 1e6 + 0.25},
                                [](int, int, int) { return 3.0; });
        const Scene s = makeScene(g, tf, 16, 12);
        double worst = 0;
        for (const View& v : orbitViews(s.grid, 16, 12)) {
            INFO(v.name);
            worst = std::max(worst, maxPixelError(s, v.camera, expectedFor(s.grid)));
        }
        INFO("max error " << worst);
        CHECK(worst <= kTol);
        checkImage(s, orbitViews(s.grid, 16, 12)[9].camera, expectedFor(s.grid));
    }

    SECTION("pixel centres exactly on cell faces, edges and the box boundary") {
        // Box [0,8]³, spacing 2. A view width of 16 over 8 pixels, centred on coordinate 1 of
        // each screen axis, puts the pixel centres at the even coordinates −6, −4, …, 8 (all
        // exact in binary), so rays run along cell faces, along edges, and along the box's
        // boundary faces (inside: the box is closed).
        const Grid g = makeGrid({5, 5, 5}, {2, 2, 2}, {0, 0, 0}, [](int, int, int) { return 3.0; });
        const Scene s = makeScene(g, tf, 8, 8);
        struct Ev {
            glm::dvec3 eye, center, up;
        };
        const Ev evs[] = {{{1, 1, 20}, {1, 1, 0}, {0, 1, 0}},  {{1, 1, -20}, {1, 1, 0}, {0, 1, 0}},
                          {{20, 1, 1}, {0, 1, 1}, {0, 1, 0}},  {{-20, 1, 1}, {0, 1, 1}, {0, 0, 1}},
                          {{1, 20, 1}, {1, 0, 1}, {0, 0, -1}}, {{1, -20, 1}, {1, 0, 1}, {1, 0, 0}}};
        double worst = 0;
        int hits = 0, boundaryHits = 0;
        for (const Ev& e : evs) {
            ExplicitView ev;
            ev.eye = e.eye;
            ev.center = e.center;
            ev.up = e.up;
            ev.width = 16;
            const Camera cam = Camera::fromExplicit(Projection::Orthographic, ev, 8, 8);
            worst = std::max(worst, maxPixelError(s, cam, expectedFor(s.grid)));
            for (int y = 0; y < 8; ++y)
                for (int x = 0; x < 8; ++x) {
                    const Ray ray = cam.pixelRay(x, y);
                    const double L = chordLength(ray, s.grid);
                    if (L == 0.0)
                        continue;
                    ++hits;
                    CHECK(L == 8.0);
                    bool onBoundary = false;
                    for (int a = 0; a < 3; ++a) {
                        if (ray.dir[a] != 0.0)
                            continue;
                        CHECK(std::fmod(ray.origin[a], 2.0) == 0.0); // on a grid plane
                        onBoundary |= ray.origin[a] == 0.0 || ray.origin[a] == 8.0;
                    }
                    boundaryHits += onBoundary;
                }
        }
        CHECK(hits == 6 * 25);
        CHECK(boundaryHits == 6 * 16);
        INFO("max error " << worst);
        CHECK(worst <= kTol);
    }
}

TEST_CASE("ray-exact: ramp field with a linear TF matches the closed form", "[raycast]") {
    // f = v0 + slope·x (x relative to the grid origin): trilinear interpolation is exact, and
    // the vertex values are exact in float32.
    const double v0 = 1.0, slope = 0.5, vMax = 8.0;
    const double s0 = 0.2, s1 = 1.4; // σ(v) = s0 + (s1 − s0)·v/vMax
    const glm::dvec3 c0(0.1, 0.9, 0.3), c1(1.0, 0.2, 0.6);
    const glm::dvec3 spacing = GENERATE(glm::dvec3(1, 1, 1), glm::dvec3(0.5, 1.25, 2));
    const glm::dvec3 origin = GENERATE(glm::dvec3(0, 0, 0), glm::dvec3(1e6, 2e6, -1e6));
    const Grid g = makeGrid({6, 4, 5}, spacing, origin,
                            [&](int i, int, int) { return v0 + slope * i * spacing.x; });
    auto value = [&](const Ray& r, double t) {
        return v0 + slope * ((r.origin.x - origin.x) + r.dir.x * t);
    };
    auto sigmaOf = [&](double v) { return s0 + (s1 - s0) * v / vMax; };
    INFO("spacing " << spacing.x << "," << spacing.y << "," << spacing.z << " origin " << origin.x);

    SECTION("constant colour: C = c·(1 − e^{−τ}), τ = L·σ(midpoint)") {
        const Scene s = makeScene(
            g,
            TransferFunction::fromSigma({{0, c0.r, c0.g, c0.b, s0}, {vMax, c0.r, c0.g, c0.b, s1}}),
            16, 16);
        auto expected = [&](const Ray& r) {
            double t0, t1;
            if (!boxInterval(r, g.boundsLower(), g.boundsUpper(), t0, t1))
                return Rgba{};
            // σ is linear in t along the ray, so its integral is length × midpoint value.
            const double tau = (t1 - t0) * sigmaOf(value(r, 0.5 * (t0 + t1)));
            const double a = -std::expm1(-tau);
            return Rgba{c0 * a, a};
        };
        double worst = 0;
        for (const View& v : orbitViews(g, 16, 16)) {
            INFO(v.name);
            worst = std::max(worst, maxPixelError(s, v.camera, expected));
        }
        INFO("max error " << worst);
        CHECK(worst <= kTol);
        checkImage(s, orbitViews(g, 16, 16)[11].camera, expected);
    }

    SECTION("colour linear in v: by parts, C = γ(1−E_L) − δ·L·E_L + δ∫E") {
        const Scene s = makeScene(
            g,
            TransferFunction::fromSigma({{0, c0.r, c0.g, c0.b, s0}, {vMax, c1.r, c1.g, c1.b, s1}}),
            12, 12);
        auto expected = [&](const Ray& r) {
            double t0, t1;
            if (!boxInterval(r, g.boundsLower(), g.boundsUpper(), t0, t1))
                return Rgba{};
            // Along p = t − t0: σ = α + β p, c = γ + δ p, τ = α p + β p²/2. Since σ e^{−τ} =
            // −(e^{−τ})', ∫(γ + δp)σe^{−τ} = γ(1 − E(L)) − δ L E(L) + δ ∫E; ∫E by composite
            // Simpson (E is smooth), a different route from the renderer's Gauss–Kronrod.
            const double L = t1 - t0;
            const double va = value(r, t0), vb = value(r, t1);
            const double alpha = sigmaOf(va), beta = (sigmaOf(vb) - alpha) / L;
            const glm::dvec3 gamma = c0 + (c1 - c0) * (va / vMax);
            const glm::dvec3 delta = (c1 - c0) * ((vb - va) / vMax / L);
            auto E = [&](double p) { return std::exp(-(alpha * p + 0.5 * beta * p * p)); };
            const int n = 4000;
            const double h = L / n;
            double sum = E(0) + E(L);
            for (int i = 1; i < n; ++i)
                sum += (i & 1 ? 4.0 : 2.0) * E(i * h);
            const double intE = sum * h / 3.0;
            const double eL = E(L);
            return Rgba{gamma * (1.0 - eL) + delta * (intE - L * eL), 1.0 - eL};
        };
        double worst = 0;
        for (const View& v : orbitViews(g, 12, 12)) {
            INFO(v.name);
            worst = std::max(worst, maxPixelError(s, v.camera, expected));
        }
        INFO("max error " << worst);
        CHECK(worst <= kTol);
    }
}

TEST_CASE("ray-exact: a TF step on the ramp matches the piecewise closed form", "[raycast]") {
    const double slope = 1.0;
    const glm::dvec3 cLow(1.0, 0.0, 0.0), cHigh(0.0, 0.5, 1.0);
    // Step off a grid plane (2.3) and on one (3.0); σ linear on both sides.
    const double vs = GENERATE(2.3, 3.0);
    const auto tf = TransferFunction::fromSigma({{0, cLow.r, cLow.g, cLow.b, 0.1},
                                                 {vs, cLow.r, cLow.g, cLow.b, 0.4},
                                                 {vs, cHigh.r, cHigh.g, cHigh.b, 2.0},
                                                 {6, cHigh.r, cHigh.g, cHigh.b, 1.0}});
    auto colourOf = [&](double v) { return v < vs ? cLow : cHigh; };
    const Grid g =
        makeGrid({6, 3, 4}, {1, 1, 1}, {0, 0, 0}, [&](int i, int, int) { return slope * i; });
    const Scene s = makeScene(g, tf, 16, 16);
    auto expected = [&](const Ray& r) {
        double t0, t1;
        if (!boxInterval(r, g.boundsLower(), g.boundsUpper(), t0, t1))
            return Rgba{};
        // Cut the chord where v = vs; on each part σ is linear in t and the colour constant.
        double cuts[3] = {t0, t1, t1};
        int n = 2;
        if (r.dir.x != 0.0) {
            const double ts = (vs / slope - r.origin.x) / r.dir.x;
            if (ts > t0 && ts < t1) {
                cuts[1] = ts;
                n = 3;
            }
        }
        Rgba acc;
        for (int i = 0; i + 1 < n; ++i) {
            const double mid = 0.5 * (cuts[i] + cuts[i + 1]);
            const double vMid = slope * (r.origin.x + r.dir.x * mid);
            const double va = slope * (r.origin.x + r.dir.x * cuts[i]);
            const double vb = slope * (r.origin.x + r.dir.x * cuts[i + 1]);
            // Linear in v on this part: average of the (one-sided) end values.
            const bool low = vMid < vs;
            auto side = [&](double v) {
                return low ? 0.1 + 0.3 * v / vs : 2.0 - (v - vs) / (6 - vs);
            };
            const double tau = (cuts[i + 1] - cuts[i]) * 0.5 * (side(va) + side(vb));
            const double a = -std::expm1(-tau);
            compositeFrontToBack(acc, a, colourOf(vMid) * a);
        }
        return acc;
    };
    double worst = 0;
    for (const View& v : orbitViews(g, 16, 16)) {
        INFO(v.name << " step at " << vs);
        worst = std::max(worst, maxPixelError(s, v.camera, expected));
    }
    INFO("max error " << worst);
    CHECK(worst <= kTol);
}

namespace {

/// The 4×3×3 grid of the hand-computed metric cases: v(i,j,k) = i + k, so the trilinear field
/// is exactly v = x + z. TF: white, σ = max(0, v − 2).
struct HandGrid {
    Grid grid =
        makeGrid({4, 3, 3}, {1, 1, 1}, {0, 0, 0}, [](int i, int, int k) { return double(i + k); });
    TransferFunction tf =
        TransferFunction::fromSigma({{0, 1, 1, 1, 0}, {2, 1, 1, 1, 0}, {12, 1, 1, 1, 10}});
};

struct Expect {
    double ncells, vdist, pdepth, nsamples, reached, vmax, vmin, first;
};

void checkMetrics(const PixelMetrics& m, const Expect& e) {
    CHECK(m[Metric::NCells] == e.ncells);
    CHECK(m[Metric::VDist] == Approx(e.vdist).margin(kTol));
    CHECK(m[Metric::PDepth] == Approx(e.pdepth).margin(kTol));
    CHECK(m[Metric::NSamples] == e.nsamples);
    CHECK(m[Metric::Reached] == e.reached);
    CHECK(m[Metric::VMax] == Approx(e.vmax).margin(kTol));
    CHECK(m[Metric::VMin] == Approx(e.vmin).margin(kTol));
    CHECK(m[Metric::First] == Approx(e.first).margin(kTol));
}

ExactRayResult traceHand(const HandGrid& h, const Ray& ray, double threshold,
                         std::vector<Segment>* segs = nullptr) {
    const ExactSegmentIntegrator integ(h.tf);
    ExactScratch scratch;
    RenderOptions opt;
    opt.threshold = threshold;
    return traceExactRay(h.grid, integ, ray, opt, scratch, segs);
}

} // namespace

TEST_CASE("ray-exact: metrics on a 4x3x3 grid against hand-computed values", "[raycast]") {
    const HandGrid h;

    SECTION("down the column x = 2.5, y = 0.5: cells (2,0,1) then (2,0,0)") {
        // z = 2 − t' (t' from the entry at t = 8): v = 4.5 − t', σ = 2.5 − t'.
        // τ(t') = 2.5 t' − t'²/2: 2 over the first cell, 1 over the second.
        const Ray ray{{2.5, 0.5, 10.0}, {0, 0, -1}};
        std::vector<Segment> segs;
        const ExactRayResult r = traceHand(h, ray, 0.5, &segs);
        REQUIRE(segs.size() == 2);
        CHECK(segs[0].cell == h.grid.cellId(2, 0, 1));
        CHECK(segs[1].cell == h.grid.cellId(2, 0, 0));
        CHECK(segs[0].tIn == 8.0);
        CHECK(segs[0].tOut == 9.0);
        CHECK(segs[1].tOut == 10.0);
        CHECK(segs[0].alpha == Approx(-std::expm1(-2.0)).margin(kTol));
        CHECK(segs[1].alpha == Approx(-std::expm1(-1.0)).margin(kTol));
        CHECK(r.rgba.alpha == Approx(-std::expm1(-3.0)).margin(kTol));
        CHECK(r.rgba.color.g == Approx(r.rgba.alpha).margin(kTol));

        // T = 0.5 inside the first cell: 2.5t − t²/2 = ln 2.
        const double d05 = 2.5 - std::sqrt(6.25 - 2 * std::log(2.0));
        checkMetrics(r.metrics, {1, 0.5, d05, 2, 1, 4.5, 3.5, 0});
        // T = 0.9 inside the second: 1.5u − u²/2 = ln 10 − 2 with u = t' − 1.
        const double u = (3.0 - std::sqrt(9.0 - 8.0 * (std::log(10.0) - 2.0))) / 2.0;
        checkMetrics(traceHand(h, ray, 0.9).metrics, {2, 1.5, 1 + u, 3, 1, 4.5, 2.5, 0});
        // T = 0.99 > A = 1 − e^{−3}: never reached, the whole chord counts.
        checkMetrics(traceHand(h, ray, 0.99).metrics, {2, 1.5, 2, 3, 0, 4.5, 2.5, 0});
    }

    SECTION("up the column x = 0.5: a transparent cell, then a TF crossing inside a cell") {
        // Cell (0,0,0): v = 0.5 + z ≤ 1.5, σ = 0. Cell (0,0,1): σ = z − 1.5 above z = 1.5, so
        // the TF control value 2 is crossed inside it (one interior split point).
        const Ray ray{{0.5, 0.5, -10.0}, {0, 0, 1}};
        const ExactRayResult r = traceHand(h, ray, 0.5);
        CHECK(r.rgba.alpha == Approx(-std::expm1(-0.125)).margin(kTol));
        checkMetrics(r.metrics, {2, 1.5, 2, 4, 0, 2.5, 0.5, 1});
        // T = 0.1: (z − 1.5)²/2 = −ln 0.9 → depth 1.5 + √(−2 ln 0.9) from the entry.
        const double d = 1.5 + std::sqrt(-2.0 * std::log(0.9));
        checkMetrics(traceHand(h, ray, 0.1).metrics, {2, 1.5, d, 4, 1, 2.5, 0.5, 1});
    }

    SECTION("an oblique ray through two cell edges: no spurious zero-length segments") {
        // From (−1, 0.5, −1) along (1,0,1)/√2: enters on the box edge x = z = 0 at t = √2,
        // crosses the edge x = z = 1 at 2√2 and leaves through x = z = 2 at 3√2. v = √2 t' and
        // σ = √2 t' − 2 beyond t' = √2 (all of the second cell): τ = √2 in total.
        const double r2 = std::numbers::sqrt2;
        const Ray ray{{-1, 0.5, -1}, glm::normalize(glm::dvec3(1, 0, 1))};
        std::vector<Segment> segs;
        const ExactRayResult r = traceHand(h, ray, 0.5, &segs);
        REQUIRE(segs.size() == 2);
        CHECK(segs[0].cell == h.grid.cellId(0, 0, 0));
        CHECK(segs[1].cell == h.grid.cellId(1, 0, 1));
        CHECK(segs[0].tIn == Approx(r2).margin(kTol));
        CHECK(segs[0].tOut == Approx(2 * r2).margin(kTol));
        CHECK(segs[1].tOut == Approx(3 * r2).margin(kTol));
        CHECK(segs[0].alpha == Approx(0.0).margin(1e-15));
        CHECK(r.rgba.alpha == Approx(-std::expm1(-r2)).margin(kTol));
        // T = 0.5: u²/√2 = ln 2 past the first cell.
        const double d = r2 + std::sqrt(r2 * std::log(2.0));
        checkMetrics(r.metrics, {2, 1.5 * r2, d, 3, 1, 4, 0, r2});
    }

    SECTION("a ray that misses: every metric 0, first −1") {
        const ExactRayResult r = traceHand(h, Ray{{10, 10, 10}, {0, 0, -1}}, 0.5);
        CHECK_FALSE(r.hit);
        CHECK(r.rgba.alpha == 0.0);
        checkMetrics(r.metrics, {0, 0, 0, 0, 0, 0, 0, -1});
        // Crossing the box's edge x = y = 0 transversally touches it in one point: a miss too.
        const ExactRayResult e =
            traceHand(h, Ray{{-1, 1, 1}, glm::normalize(glm::dvec3(1, -1, 0))}, 0.5);
        CHECK_FALSE(e.hit);
    }

    SECTION("a ray along the upper boundary face takes the last cells") {
        const Ray ray{{3.0, 0.5, 10.0}, {0, 0, -1}};
        std::vector<Segment> segs;
        const ExactRayResult r = traceHand(h, ray, 0.5, &segs);
        REQUIRE(segs.size() == 2);
        CHECK(segs[0].cell == h.grid.cellId(2, 0, 1));
        // v = 3 + z: σ = 1 + z, τ = ∫_0^2 (1 + z) dz = 4.
        CHECK(r.rgba.alpha == Approx(-std::expm1(-4.0)).margin(kTol));
        // Along the interior plane x = 1 the higher cell (i = 1) is taken.
        segs.clear();
        traceHand(h, Ray{{1.0, 0.5, 10.0}, {0, 0, -1}}, 0.5, &segs);
        REQUIRE(segs.size() == 2);
        CHECK(segs[0].cell == h.grid.cellId(1, 0, 1));
    }
}

TEST_CASE("ray-exact: the segment list obeys the walk contract on a cubic field", "[raycast]") {
    // A field with all trilinear cross terms and a TF with several points: the segments must be
    // contiguous and ordered, their cells must contain their midpoints, and the colour must
    // match a fine trapezoid integration of the sampled field along each segment. (No TF step
    // here: a jump would make the trapezoid rule O(h); steps have their closed-form test.)
    const Grid g = makeGrid({4, 5, 3}, {1.0, 0.75, 1.5}, {-2, 3, 1}, [](int i, int j, int k) {
        return std::sin(1.3 * i + 0.7 * j * j - 0.9 * k) * 2.0 + 2.0;
    });
    const auto tf = TransferFunction::fromSigma({{0.5, 0.2, 0.1, 0.9, 0.0},
                                                 {1.5, 0.9, 0.4, 0.1, 1.5},
                                                 {2.5, 0.3, 0.8, 0.3, 0.3},
                                                 {2.9, 1.0, 1.0, 1.0, 2.5},
                                                 {3.7, 0.0, 0.5, 0.5, 0.8}});
    const Camera cam = Camera::fromOrbit(Projection::Perspective, {37, 21, 5, 1.3}, g.boundsLower(),
                                         g.boundsUpper(), 8, 8);
    const ExactSegmentIntegrator integ(tf);
    ExactScratch scratch;
    RenderOptions opt;
    opt.earlyExit = false;
    double worst = 0;
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) {
            const Ray ray = cam.pixelRay(x, y);
            std::vector<Segment> segs;
            const ExactRayResult r = traceExactRay(g, integ, ray, opt, scratch, &segs);
            double t0, t1;
            const bool hit = boxInterval(ray, g.boundsLower(), g.boundsUpper(), t0, t1);
            REQUIRE(r.hit == hit);
            if (!hit)
                continue;
            INFO("pixel " << x << "," << y);
            CHECK(segs.front().tIn == Approx(t0).margin(1e-12));
            CHECK(segs.back().tOut == Approx(t1).margin(1e-12));
            Rgba acc;
            for (size_t i = 0; i < segs.size(); ++i) {
                const Segment& s = segs[i];
                REQUIRE(s.tOut > s.tIn);
                if (i > 0)
                    CHECK(s.tIn == segs[i - 1].tOut);
                const glm::dvec3 mid = ray.origin + ray.dir * (0.5 * (s.tIn + s.tOut)) - g.origin();
                CHECK(s.cell == g.cellId(g.cellContaining(mid)));
                // Trapezoid rule on the sampled field, τ running along: O(h²), ~1e-7 here.
                const int n = 2000;
                const double h = (s.tOut - s.tIn) / n;
                std::vector<double> sig(n + 1);
                std::vector<glm::dvec3> col(n + 1);
                for (int k = 0; k <= n; ++k) {
                    const TfSample ts = tf(g.sampleWorld(ray.origin + ray.dir * (s.tIn + k * h)));
                    sig[size_t(k)] = ts.sigma;
                    col[size_t(k)] = glm::dvec3(ts.r, ts.g, ts.b) * ts.sigma;
                }
                double tau = 0;
                glm::dvec3 c(0.0);
                for (int k = 0; k < n; ++k) {
                    const double tauNext = tau + 0.5 * h * (sig[size_t(k)] + sig[size_t(k) + 1]);
                    c +=
                        0.5 * h *
                        (col[size_t(k)] * std::exp(-tau) + col[size_t(k) + 1] * std::exp(-tauNext));
                    tau = tauNext;
                }
                CHECK(s.alpha == Approx(-std::expm1(-tau)).margin(1e-6));
                for (int ch = 0; ch < 3; ++ch)
                    CHECK(s.color[ch] == Approx(c[ch]).margin(1e-6));
                worst = std::max(worst, std::abs(s.alpha + std::expm1(-tau)));
                compositeFrontToBack(acc, s.alpha, s.color);
            }
            CHECK(r.rgba.alpha == Approx(acc.alpha).margin(1e-15));
        }
    INFO("max alpha deviation from the trapezoid reference " << worst);
    CHECK(worst < 1e-6);
}

TEST_CASE("ray-exact: polynomial helpers", "[raycast]") {
    // Expanding the trilinear form along a line agrees with evaluating it pointwise.
    const CellCorners<double> k = {0.3, -1.2, 2.5, 0.7, 1.1, -0.4, 0.9, 3.3};
    const glm::dvec3 p0(0.1, 0.8, 0.35), dp(0.3, -0.5, 0.4);
    const Cubic f = trilinearAlongLine(k, p0, dp);
    for (double s = 0; s <= 1.0; s += 0.125) {
        const glm::dvec3 p = p0 + s * dp;
        CHECK(f(s) == Approx(trilinear(k, p.x, p.y, p.z)).margin(1e-14));
        CHECK(f.shifted(0.25)(s - 0.25) == Approx(f(s)).margin(1e-14));
    }
    // Derivative roots: p = s³ − 3s has p' = 3s² − 3, roots ±1.
    double r[2];
    REQUIRE(derivativeRootsInside(Cubic{{0, -3, 0, 1}}, -2, 2, r) == 2);
    CHECK(r[0] == Approx(-1.0).margin(1e-15));
    CHECK(r[1] == Approx(1.0).margin(1e-15));
    CHECK(derivativeRootsInside(Cubic{{0, -3, 0, 1}}, 0, 1, r) == 0); // strictly inside only
    REQUIRE(derivativeRootsInside(Cubic{{1, 2, -1, 0}}, 0, 3, r) == 1);
    CHECK(r[0] == 1.0);
    // Bracketed root of a monotone cubic to full precision.
    const Cubic m{{-2, 1, 0, 1}}; // s³ + s − 2, root 1
    const double root = solveBracketed(
        [&](double s, double* d) {
            *d = m.derivative(s);
            return m(s);
        },
        0.0, 3.0, m(0.0));
    CHECK(std::abs(root - 1.0) <= 4e-16);
}

TEST_CASE("ray-exact: render output, stats and metric channels", "[raycast]") {
    const HandGrid h;
    Scene s = makeScene(h.grid, h.tf, 24, 20);
    ExplicitView ev;
    ev.eye = {1.5, 1.0, 10};
    ev.center = {1.5, 1.0, 0};
    ev.width = 4.8; // 0.2 per pixel: pixel centres at x = −0.8 + 0.2·(x + 0.5)
    const Camera cam = Camera::fromExplicit(Projection::Orthographic, ev, 24, 20);
    RenderOptions opt;
    opt.threads = 2;
    opt.threshold = 0.5;
    opt.metrics = MetricSet::parse("ncells,first,pdepth");
    Progress progress("test", 24 * 20, false);
    opt.progress = &progress;
    const RenderResult res = renderRayExact(s.volume(), cam, opt);
    CHECK(res.image.channelNames() == std::vector<std::string>{"R", "G", "B", "A", "metrics.ncells",
                                                               "metrics.pdepth", "metrics.first"});
    CHECK(res.image.width() == 24);
    CHECK(res.image.height() == 20);
    for (const char* k : {"segments", "rays_hit", "rays_terminated_early", "quadrature_evals"})
        CHECK(res.stats.count(k) == 1);

    // Each pixel's channels equal a float64 trace of the same ray, at the same index.
    const ExactSegmentIntegrator integ(h.tf);
    ExactScratch scratch;
    RenderOptions ro;
    ro.threshold = 0.5;
    int hits = 0;
    for (int y = 0; y < 20; ++y)
        for (int x = 0; x < 24; ++x) {
            const ExactRayResult r = traceExactRay(h.grid, integ, cam.pixelRay(x, y), ro, scratch);
            hits += r.hit;
            CHECK(res.image.at("A", x, y) == float(r.rgba.alpha));
            CHECK(res.image.at("metrics.ncells", x, y) == float(r.metrics[Metric::NCells]));
            CHECK(res.image.at("metrics.first", x, y) == float(r.metrics[Metric::First]));
        }
    CHECK(res.stats.at("rays_hit") == hits);
    // Row y = 0 is the top: the top row lies above the box (y > 2), so it misses.
    CHECK(res.image.at("metrics.first", 3, 0) == -1.0f);
    CHECK(res.image.at("A", 12, 10) > 0.0f);
    // Colour is linear in v nowhere in this TF: no quadrature needed.
    CHECK(res.stats.at("quadrature_evals") == 0);
}

TEST_CASE("ray-exact: early exit only after the metric condition", "[raycast]") {
    const Grid g = makeGrid({3, 3, 9}, {1, 1, 1}, {0, 0, 0}, [](int, int, int) { return 1.0; });
    const auto tf = TransferFunction::fromSigma({{0, 1, 1, 1, 40.0}});
    const ExactSegmentIntegrator integ(tf);
    ExactScratch scratch;
    const Ray ray{{0.5, 0.5, 20}, {0, 0, -1}};
    RenderOptions opt;
    opt.threshold = 1.0; // A reaches exactly 1 only once e^{−τ} underflows past 1 − 2⁻⁵³
    ExactRayResult r = traceExactRay(g, integ, ray, opt, scratch);
    CHECK(r.terminatedEarly);
    CHECK(r.segments == 1);
    opt.earlyExit = false;
    r = traceExactRay(g, integ, ray, opt, scratch);
    CHECK_FALSE(r.terminatedEarly);
    CHECK(r.segments == 8);
    CHECK(r.metrics[Metric::NCells] == 1);
}

TEST_CASE("ray-exact: 1 thread and 2 threads give bit-identical images", "[raycast]") {
    const Grid g = makeGrid({7, 6, 5}, {1, 0.8, 1.2}, {0.5, -3, 2}, [](int i, int j, int k) {
        return 0.5 * i + std::cos(0.9 * j) * 2.0 + 0.3 * k * k;
    });
    const auto tf = TransferFunction::fromSigma(
        {{0.0, 0.1, 0.2, 0.9, 0.0}, {2.0, 0.9, 0.5, 0.1, 0.8}, {5.0, 1.0, 1.0, 0.7, 1.6}});
    const Scene s = makeScene(g, tf, 32, 32);
    const Camera cam = Camera::fromOrbit(Projection::Perspective, {30, 20, 0, 1}, g.boundsLower(),
                                         g.boundsUpper(), 32, 32);
    RenderOptions opt;
    opt.threshold = 0.3;
    opt.threads = 1;
    const RenderResult a = renderRayExact(s.volume(), cam, opt);
    opt.threads = 2;
    const RenderResult b = renderRayExact(s.volume(), cam, opt);
    REQUIRE(a.image.channelNames() == b.image.channelNames());
    CHECK(a.image.channelNames().size() == 4 + kMetricCount);
    for (const auto& name : a.image.channelNames()) {
        INFO(name);
        const auto& ca = a.image.channel(name);
        const auto& cb = b.image.channel(name);
        REQUIRE(ca.size() == cb.size());
        CHECK(std::memcmp(ca.data(), cb.data(), ca.size() * sizeof(float)) == 0);
    }
    CHECK(a.stats == b.stats);
    CHECK(a.stats.at("quadrature_evals") > 0);
}
