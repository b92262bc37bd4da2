// The ray caster's traversal (raycast/cell_walk.h, raycast/face_mesh.h): the iterator contract,
// the cell walk against the independent embree-faces traversal and against ray-exact's walk on
// random small volumes and views, the tie convention on axis-aligned views whose pixel centres
// lie on faces and edges, and empty-space gaps that count their cells exactly.

#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/cell_count.h"
#include "core/error.h"
#include "io/scene.h"
#include "raycast/cell_walk.h"
#include "raycast/exact_trace.h"
#include "raycast/ray_caster.h"
#include "tests/test_scene.h"
#include "tests/test_support.h"

using namespace dvrx;
using namespace dvrx::raycast;

namespace {

using test::makeGrid;
using test::makeScene;

TransferFunction greyTf(double sigma) {
    return TransferFunction::fromSigma(
        {{0.0, 0.2, 0.3, 0.4, 0.1 * sigma}, {1.0, 1.0, 0.8, 0.5, sigma}});
}

RenderOptions noSkip() {
    RenderOptions o;
    o.threads = 1;
    o.emptySpaceSkipping = false;
    o.earlyExit = false;
    return o;
}

/// Steps of one ray, traced by a caster.
std::vector<WalkStep> stepsOf(const RayCaster& caster, const Ray& ray) {
    CasterScratch scratch;
    std::vector<WalkStep> steps;
    caster.trace(ray, scratch, nullptr, &steps);
    return steps;
}

/// A ball in the middle of `dims` vertices (anisotropic spacing, a far origin): only it is
/// visible, the rest is empty bricks.
Scene ballScene(glm::ivec3 dims) {
    return makeScene(makeGrid(dims, {0.5, 0.5, 0.75}, {-3, 4, 1e5},
                              [](int i, int j, int k) {
                                  const double x = i - 20, y = j - 20, z = k - 20;
                                  return std::sqrt(x * x + y * y + z * z) / 20.0;
                              }),
                     TransferFunction::fromSigma({{0.0, 1, 1, 1, 1.0}, {0.3, 1, 1, 1, 0.0}}), 24,
                     24);
}

/// Contract: ordered, contiguous, positive length, from entry to exit.
void checkContract(const std::vector<WalkStep>& steps, double tEntry, double tExit) {
    if (steps.empty())
        return;
    CHECK(steps.front().tIn == tEntry);
    CHECK(steps.back().tOut == tExit);
    for (size_t i = 0; i < steps.size(); ++i) {
        INFO("step " << i);
        CHECK(steps[i].tOut > steps[i].tIn);
        CHECK(steps[i].cells >= 1);
        if (i > 0)
            CHECK(steps[i].tIn == steps[i - 1].tOut);
    }
}

} // namespace

TEST_CASE("cell walk and embree-faces give identical segment lists, equal to ray-exact's",
          "[raycast][traversal]") {
    std::mt19937 rng(20261213);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    int raysCompared = 0, raysHit = 0;
    for (int trial = 0; trial < 12; ++trial) {
        const glm::ivec3 dims(3 + int(uni(rng) * 6), 3 + int(uni(rng) * 6), 2 + int(uni(rng) * 7));
        const glm::dvec3 spacing(0.5 + uni(rng), 0.5 + uni(rng), 0.5 + 1.5 * uni(rng));
        const glm::dvec3 origin =
            trial % 3 == 0 ? glm::dvec3(1e6, -2e5, 3e4) : glm::dvec3(uni(rng), uni(rng), uni(rng));
        Scene scene =
            makeScene(makeGrid(dims, spacing, origin, [&](int, int, int) { return uni(rng); }),
                      greyTf(0.7), 16, 16);
        const Projection proj = trial % 2 ? Projection::Perspective : Projection::Orthographic;
        OrbitView view{360.0 * uni(rng), 170.0 * uni(rng) - 85.0, 0.0, 0.9 + 0.5 * uni(rng)};
        if (trial == 4)
            view = {0, 0, 0, 1}; // axis-aligned
        if (trial == 5)
            view = {90, 0, 0, 1};
        if (trial == 6)
            view = {45, 0, 0, 1}; // rays that can run through edges
        const Camera camera = Camera::fromOrbit(proj, view, scene.grid.boundsLower(),
                                                scene.grid.boundsUpper(), 16, 16);
        RenderOptions walkOpt = noSkip();
        RenderOptions faceOpt = noSkip();
        faceOpt.traversal = RayTraversal::EmbreeFaces;
        const RayCaster walk(scene.volume(), camera, walkOpt, SegmentModel::FaceData);
        const RayCaster faces(scene.volume(), camera, faceOpt, SegmentModel::FaceData);
        const ExactSegmentIntegrator integrator(scene.tf);
        ExactScratch exactScratch;
        RenderOptions exactOpt;
        exactOpt.earlyExit = false;
        for (int y = 0; y < 16; ++y)
            for (int x = 0; x < 16; ++x) {
                const Ray ray = camera.pixelRay(x, y);
                INFO("trial " << trial << " pixel " << x << "," << y);
                const std::vector<WalkStep> a = stepsOf(walk, ray);
                const std::vector<WalkStep> b = stepsOf(faces, ray);
                std::vector<Segment> exact;
                traceExactRay(scene.grid, integrator, ray, exactOpt, exactScratch, &exact);
                REQUIRE(a.size() == b.size());
                REQUIRE(a.size() == exact.size());
                for (size_t i = 0; i < a.size(); ++i) {
                    INFO("segment " << i);
                    CHECK(a[i].kind == WalkStep::Kind::Cell);
                    CHECK(a[i].cell == b[i].cell);
                    CHECK(a[i].tIn == b[i].tIn);
                    CHECK(a[i].tOut == b[i].tOut);
                    CHECK(scene.grid.cellId(a[i].cell) == exact[i].cell);
                    CHECK(a[i].tIn == Approx(exact[i].tIn).margin(1e-9));
                    CHECK(a[i].tOut == Approx(exact[i].tOut).margin(1e-9));
                }
                ++raysCompared;
                raysHit += a.empty() ? 0 : 1;
            }
    }
    CHECK(raysCompared == 12 * 256);
    CHECK(raysHit > 1000);
}

TEST_CASE("ties: rays on faces, edges and vertices take the cells on the + side",
          "[raycast][traversal][ties]") {
    // 5×5×5 vertices, spacing 1: a 5-pixel image of width 5 puts pixel centres on x = 0…4.
    Scene scene =
        makeScene(makeGrid({5, 5, 5}, {1, 1, 1}, {10, 20, 30},
                           [](int i, int j, int k) { return 0.1 * (i + 2 * j + 3 * k) / 6.0; }),
                  greyTf(1.0), 5, 5);
    struct Case {
        std::string name;
        ExplicitView view;
        int width, height;
    };
    const glm::dvec3 c(12, 22, 32);
    const std::vector<Case> cases = {
        // Along −z, pixel centres on the x and y planes: every ray runs along an edge line.
        {"edges along z", {c + glm::dvec3(0, 0, 10), c, {0, 1, 0}, 5.0, 30.0}, 5, 5},
        // Along +x, centres on z planes only (y between planes): rays in faces.
        {"faces along x", {c - glm::dvec3(10, 0, 0), c, {0, 0, 1}, 5.0, 30.0}, 5, 4},
    };
    for (const Case& k : cases) {
        const Camera camera =
            Camera::fromExplicit(Projection::Orthographic, k.view, k.width, k.height);
        const RayCaster walk(scene.volume(), camera, noSkip(), SegmentModel::FaceData);
        RenderOptions faceOpt = noSkip();
        faceOpt.traversal = RayTraversal::EmbreeFaces;
        const RayCaster faces(scene.volume(), camera, faceOpt, SegmentModel::FaceData);
        for (int y = 0; y < k.height; ++y)
            for (int x = 0; x < k.width; ++x) {
                INFO(k.name << " pixel " << x << "," << y);
                const Ray ray = camera.pixelRay(x, y);
                const glm::dvec3 rel = ray.origin - scene.grid.origin();
                const std::vector<WalkStep> a = stepsOf(walk, ray);
                const std::vector<WalkStep> b = stepsOf(faces, ray);
                REQUIRE(a.size() == 4);
                REQUIRE(b.size() == 4);
                for (size_t i = 0; i < a.size(); ++i) {
                    CHECK(a[i].cell == b[i].cell);
                    // The + side of every plane the ray lies in; the last cell on the upper face.
                    for (int axis = 0; axis < 3; ++axis)
                        if (ray.dir[axis] == 0.0) {
                            const int expect = std::min(3, int(std::floor(rel[axis])));
                            CHECK(a[i].cell[axis] == expect);
                        }
                }
            }
    }
}

TEST_CASE("gaps over empty bricks keep the contract and count their cells exactly",
          "[raycast][traversal][skip]") {
    // 41³ vertices (40³ cells: bricks of 2³, the default for a grid this small, 4³ and 8³);
    // only a ball in the middle is visible.
    const glm::ivec3 dims(41, 41, 41);
    Scene scene = ballScene(dims);
    for (int v = 0; v < 9; ++v) {
        const int brick = 2 << (v / 3);
        const OrbitView view =
            v % 3 == 0 ? OrbitView{30, 20, 0, 1}
                       : (v % 3 == 1 ? OrbitView{0, 0, 0, 1} : OrbitView{45, 45, 0, 1.3});
        const Camera camera =
            Camera::fromOrbit(Projection::Perspective, view, scene.grid.boundsLower(),
                              scene.grid.boundsUpper(), 24, 24);
        RenderOptions skipOpt = noSkip();
        skipOpt.emptySpaceSkipping = true;
        skipOpt.metrics = MetricSet::parse("ncells,vdist");
        const RayCaster skipping(scene.volume(), camera, skipOpt, SegmentModel::FaceData, brick);
        const RayCaster dense(scene.volume(), camera, noSkip(), SegmentModel::FaceData);
        REQUIRE(skipping.bricks() != nullptr);
        CHECK(skipping.bricks()->brickCells() == brick);
        CHECK(skipping.bricks()->nonEmptyCount() < skipping.bricks()->brickCount());
        int gaps = 0;
        for (int y = 0; y < 24; ++y)
            for (int x = 0; x < 24; ++x) {
                INFO("view " << v % 3 << " bricks " << brick << " pixel " << x << "," << y);
                const Ray ray = camera.pixelRay(x, y);
                const std::vector<WalkStep> s = stepsOf(skipping, ray);
                const std::vector<WalkStep> d = stepsOf(dense, ray);
                if (d.empty()) {
                    CHECK(s.empty());
                    continue;
                }
                checkContract(s, d.front().tIn, d.back().tOut);
                // Every skipped cell is one of the dense list, with the same boundaries.
                size_t j = 0;
                for (const WalkStep& st : s) {
                    REQUIRE(j + st.cells <= d.size());
                    CHECK(d[j].tIn == st.tIn);
                    CHECK(d[j + st.cells - 1].tOut == st.tOut);
                    if (st.kind == WalkStep::Kind::Gap) {
                        ++gaps;
                        CHECK(d[j + st.cells - 1].tIn == st.tLastIn);
                    } else {
                        CHECK(st.cell == d[j].cell);
                    }
                    j += size_t(st.cells);
                }
                CHECK(j == d.size());
            }
        CHECK(gaps > 0);
    }
}

TEST_CASE("forEachCell visits next()'s cells bit for bit, gaps and skips included",
          "[raycast][traversal][skip]") {
    // CellWalk::forEachCell (ray-face-data's image render) keeps the walk's state in locals;
    // it must give next()'s Cell steps exactly: cell, t, exit sample, and the entry sample
    // where the cell is fresh (first, after a gap, after a skipTo). On the ball of the test
    // above (anisotropic spacing, a far origin), with and without empty bricks, with skips to
    // plane crossings ahead, from oblique, axis-aligned (ties on faces and edges) and
    // perspective views.
    const glm::ivec3 dims(41, 41, 41);
    Scene scene = ballScene(dims);
    const Grid& grid = scene.grid;
    const WalkBox box(grid);
    struct Visit {
        glm::ivec3 cell;
        double tIn, tOut;
        bool fresh;
        glm::dvec3 localIn, localOut;
    };
    // A skip target after every 7th cell: the crossing of the x plane three cells ahead (a
    // plane crossing, as skipTo requires), when it lies ahead of the cell.
    auto skipTarget = [&](int n, const glm::ivec3& cell, double tOut, glm::dvec3 o,
                          glm::dvec3 d) -> double {
        if (n % 7 != 6 || d.x == 0.0)
            return -1.0;
        const int plane = d.x > 0.0 ? cell.x + 3 : cell.x - 2;
        if (plane < 1 || plane > dims.x - 2)
            return -1.0;
        const double t = planeCrossingT(grid, o, d, 0, plane);
        return t > tOut ? t : -1.0;
    };
    int rays = 0, fresh = 0, skips = 0, gapped = 0;
    for (int v = 0; v < 6; ++v) {
        const OrbitView view = v % 3 == 0   ? OrbitView{30, 20, 0, 1}
                               : v % 3 == 1 ? OrbitView{0, 0, 0, 1}
                                            : OrbitView{45, 45, 0, 1.3};
        const Camera camera =
            Camera::fromOrbit(v < 3 ? Projection::Orthographic : Projection::Perspective, view,
                              grid.boundsLower(), grid.boundsUpper(), 24, 24);
        RenderOptions skipOpt = noSkip();
        skipOpt.emptySpaceSkipping = true;
        const RayCaster caster(scene.volume(), camera, skipOpt, SegmentModel::FaceData, 2);
        REQUIRE(caster.bricks() != nullptr);
        for (const BrickMap* bricks : {static_cast<const BrickMap*>(nullptr), caster.bricks()})
            for (bool skipping : {false, true})
                for (int y = 0; y < 24; ++y)
                    for (int x = 0; x < 24; ++x) {
                        INFO("view " << v << " bricks " << (bricks != nullptr) << " skips "
                                     << skipping << " pixel " << x << "," << y);
                        const Ray ray = camera.pixelRay(x, y);
                        const glm::dvec3 o = ray.origin - grid.origin();
                        // next(), as traceDataImage used it.
                        std::vector<Visit> expected;
                        CellWalk a(grid, box, o, ray.dir, bricks);
                        a.setCounting(false);
                        bool isFresh = true;
                        WalkStep step;
                        int n = 0;
                        while (a.next(step)) {
                            if (step.kind == WalkStep::Kind::Gap) {
                                isFresh = true;
                                ++gapped;
                                continue;
                            }
                            expected.push_back({step.cell, step.tIn, step.tOut, isFresh,
                                                step.localIn, step.localOut});
                            isFresh = false;
                            const double t =
                                skipping ? skipTarget(n++, step.cell, step.tOut, o, ray.dir) : -1.0;
                            if (t > 0.0) {
                                a.skipTo(t);
                                isFresh = true;
                            }
                        }
                        std::vector<Visit> got;
                        CellWalk b(grid, box, o, ray.dir, bricks);
                        b.setCounting(false);
                        n = 0;
                        b.forEachCell([&](const CellVisit& c) {
                            got.push_back({c.cell, c.tIn, c.tOut, c.fresh, c.localIn, c.localOut});
                            const double t =
                                skipping ? skipTarget(n++, c.cell, c.tOut, o, ray.dir) : -1.0;
                            if (t > 0.0) {
                                ++skips;
                                return CellAction::skipTo(t);
                            }
                            return CellAction::next();
                        });
                        CHECK(a.queries() == b.queries());
                        REQUIRE(got.size() == expected.size());
                        rays += expected.empty() ? 0 : 1;
                        for (size_t i = 0; i < got.size(); ++i) {
                            INFO("cell " << i);
                            const Visit &g = got[i], &e = expected[i];
                            CHECK(g.cell == e.cell);
                            CHECK(g.tIn == e.tIn);
                            CHECK(g.tOut == e.tOut);
                            CHECK(g.localOut == e.localOut);
                            REQUIRE(g.fresh == e.fresh);
                            if (g.fresh) {
                                ++fresh;
                                CHECK(g.localIn == e.localIn);
                            }
                        }
                        // Stop ends the walk at once: the first cell only.
                        CellWalk c(grid, box, o, ray.dir, bricks);
                        int visited = 0;
                        c.forEachCell([&](const CellVisit&) {
                            ++visited;
                            return CellAction::stop();
                        });
                        CHECK(visited == (expected.empty() ? 0 : 1));
                    }
    }
    CHECK(rays > 1000);
    CHECK(skips > 1000);
    CHECK(gapped > 1000);
    CHECK(fresh > 2000);
}

TEST_CASE("embree-faces refuses large volumes with a clear message", "[raycast][traversal]") {
    Scene scene =
        makeScene(makeGrid({66, 66, 66}, {1, 1, 1}, {0, 0, 0}, [](int, int, int) { return 0.0; }),
                  greyTf(1.0), 8, 8);
    const Camera camera = scene.makeCamera();
    RenderOptions opt = noSkip();
    opt.traversal = RayTraversal::EmbreeFaces;
    try {
        RayCaster caster(scene.volume(), camera, opt, SegmentModel::FaceData);
        FAIL("no error");
    } catch (const InputError& e) {
        CHECK(e.field() == "--traversal");
        CHECK(e.value() == "embree-faces");
        CHECK(e.reason().find("small volumes") != std::string::npos);
    }
    // An unknown --traversal never reaches the caster: it is not a RayTraversal.
    CHECK(!parseRayTraversal("sideways"));
    CHECK(parseRayTraversal("embree-faces") == RayTraversal::EmbreeFaces);
}
