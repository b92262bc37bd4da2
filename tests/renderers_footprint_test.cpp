// The cell projector's footprints: watertight coverage (every pixel's fragments tile its ray's
// chord, cell for cell the float64 walk's list), the fill rule on ties, visibility order under
// perspective, both compositing orders, thread-count independence and refused cameras.

#include <catch2/catch.hpp>

#include <cmath>
#include <map>
#include <mutex>
#include <random>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/cell_count.h"
#include "core/error.h"
#include "io/generators.h"
#include "io/scene.h"
#include "projection/footprint.h"
#include "projection/projector.h"
#include "projection/screen_mapping.h"
#include "projection/visibility_order.h"
#include "raycast/exact_walk.h"
#include "tests/test_scene.h"
#include "tests/test_support.h"

using namespace dvrx;
using namespace dvrx::projection;

namespace {

using test::makeGrid;
using test::makeScene;

Grid constantGrid(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 origin, float v) {
    return Grid(dims, spacing, origin, std::vector<float>(size_t(dims.x) * dims.y * dims.z, v));
}

struct View {
    const char* name;
    Projection proj;
    double az, el, roll;
};

const std::vector<View>& testViews() {
    static const std::vector<View> views = {
        {"oblique", Projection::Orthographic, 30, 20, 0},
        {"oblique-2", Projection::Orthographic, -117, -41, 13},
        {"az0", Projection::Orthographic, 0, 0, 0},
        {"az90", Projection::Orthographic, 90, 0, 0},
        {"el90", Projection::Orthographic, 0, 90, 0},
        {"az45", Projection::Orthographic, 45, 0, 0},
        {"perspective", Projection::Perspective, 30, 20, 0},
        {"perspective-az0", Projection::Perspective, 0, 0, 0},
        {"perspective-el90", Projection::Perspective, 0, 90, 0},
    };
    return views;
}

Camera viewCamera(const Scene& s, const View& v, int w, int h) {
    return Camera::fromOrbit(v.proj, OrbitView{v.az, v.el, v.roll, 1.0}, s.grid.boundsLower(),
                             s.grid.boundsUpper(), w, h);
}

RenderOptions plainOptions(int threads = 1) {
    RenderOptions o;
    o.threads = threads;
    o.metrics = MetricSet::none();
    o.earlyExit = false;
    return o;
}

/// Per-pixel fragment lists gathered through the visitor (one pixel is only ever touched by one
/// thread, so per-pixel vectors need no lock).
struct FragmentLog {
    explicit FragmentLog(int w, int h) : width(w), perPixel(size_t(w) * size_t(h)) {}
    int width;
    std::vector<std::vector<Fragment>> perPixel;
    FragmentVisitor visitor() {
        return [this](const Fragment& f) {
            perPixel[size_t(f.y) * size_t(width) + size_t(f.x)].push_back(f);
        };
    }
};

} // namespace

TEST_CASE("fragments tile every pixel's chord and match the float64 cell walk",
          "[renderers][watertight]") {
    // Anisotropic spacing and a far origin: geometry is relative to the grid origin.
    const Grid grid = constantGrid({5, 4, 6}, {1.0, 0.75, 1.5}, {1e6, -3.0, 2.5}, 1.0f);
    const Scene scene =
        makeScene(grid, TransferFunction::fromSigma({{0, 1, 1, 1, 0.3}, {1, 1, 1, 1, 0.3}}), 0, 0);
    for (const View& v : testViews())
        for (int size : {24, 17}) {
            INFO("view " << v.name << " size " << size);
            const Camera cam = viewCamera(scene, v, size, size);
            FragmentLog log(size, size);
            ProjectionOptions p;
            p.model = SegmentModel::FaceData;
            p.tileSize = 8; // several tiles, cells straddling them
            const RenderResult r =
                renderProjection(scene.volume(), cam, plainOptions(), p, log.visitor());
            CHECK(r.stats.at("overlaps") == 0);
            CHECK(r.stats.at("holes") == 0);
            double worstRel = 0.0;
            int mismatches = 0, covered = 0;
            std::string firstMismatch;
            for (int y = 0; y < size; ++y)
                for (int x = 0; x < size; ++x) {
                    const Ray ray = cam.pixelRay(x, y);
                    const glm::dvec3 o = ray.origin - grid.origin();
                    raycast::ExactCellWalk walk(grid, o, ray.dir);
                    const auto& frags = log.perPixel[size_t(y) * size + size_t(x)];
                    std::vector<std::pair<int64_t, double>> expected;
                    raycast::ExactCellStep st;
                    while (walk.next(st))
                        expected.emplace_back(grid.cellId(st.cell), st.tIn);
                    if (!walk.hit()) {
                        CHECK(frags.empty());
                        continue;
                    }
                    ++covered;
                    double sum = 0.0;
                    for (const Fragment& f : frags)
                        sum += f.tOut - f.tIn;
                    const double chord = walk.tExit() - walk.tEntry();
                    worstRel = std::max(worstRel, std::abs(sum - chord) / chord);
                    bool same = frags.size() == expected.size();
                    for (size_t i = 0; same && i < frags.size(); ++i)
                        same = frags[i].cell == expected[i].first &&
                               std::abs(frags[i].tIn - expected[i].second) <= 1e-9 * chord + 1e-12;
                    // Contiguity: each fragment starts where the previous one ended.
                    for (size_t i = 1; i < frags.size(); ++i)
                        CHECK(frags[i].tIn == Approx(frags[i - 1].tOut).margin(1e-9 * chord));
                    if (!same) {
                        ++mismatches;
                        std::ostringstream os;
                        os << "pixel " << x << "," << y << ": walk";
                        for (const auto& e : expected)
                            os << " " << e.first;
                        os << " | projector";
                        for (const Fragment& f : frags)
                            os << " " << f.cell << "(f" << f.frontFace << ",b" << f.backFace << ")";
                        if (firstMismatch.empty())
                            firstMismatch = os.str();
                    }
                }
            CHECK(covered > 0);
            CHECK(worstRel <= 1e-5);
            INFO(firstMismatch);
            CHECK(mismatches == 0);
        }
}

TEST_CASE("a constant field gives C = c(1 - exp(-sigma L)) with every model",
          "[renderers][closed-form]") {
    const Grid grid = constantGrid({4, 5, 3}, {1.0, 1.0, 2.0}, {0, 0, 0}, 0.5f);
    const double sigma = 0.4;
    const glm::dvec3 c(0.9, 0.6, 0.3);
    const Scene scene = makeScene(
        grid, TransferFunction::fromSigma({{0, c.r, c.g, c.b, sigma}, {1, c.r, c.g, c.b, sigma}}),
        0, 0);
    for (SegmentModel m : {SegmentModel::FaceData, SegmentModel::FaceColor,
                           SegmentModel::RegularColor, SegmentModel::Gouraud})
        for (const View& v : testViews()) {
            INFO(modelName(m) << " view " << v.name);
            const int size = 20;
            const Camera cam = viewCamera(scene, v, size, size);
            ProjectionOptions p;
            p.model = m;
            const RenderResult r = renderProjection(scene.volume(), cam, plainOptions(), p);
            double worst = 0.0;
            for (int y = 0; y < size; ++y)
                for (int x = 0; x < size; ++x) {
                    const Ray ray = cam.pixelRay(x, y);
                    raycast::ExactCellWalk walk(grid, ray.origin - grid.origin(), ray.dir);
                    const double L = walk.hit() ? walk.tExit() - walk.tEntry() : 0.0;
                    const double a = 1.0 - std::exp(-sigma * L);
                    worst = std::max(worst, std::abs(r.image.at("A", x, y) - a));
                    worst = std::max(worst, std::abs(r.image.at("R", x, y) - c.r * a));
                    worst = std::max(worst, std::abs(r.image.at("B", x, y) - c.b * a));
                }
            // Gouraud interpolates α linearly between polygon vertices: not exact (the blur of
            // the paper), but bounded; the other models are exact here.
            CHECK(worst <= (m == SegmentModel::Gouraud ? 0.15 : 1e-6));
        }
}

TEST_CASE("front-to-back and back-to-front give the same image and metrics", "[renderers][order]") {
    const Grid grid =
        generateVolume("marschner-lobb", glm::ivec3(9, 8, 10), nlohmann::json::object(),
                       glm::dvec3(1.0, 1.2, 0.8), glm::dvec3(0.0));
    const Scene scene = makeScene(grid,
                                  TransferFunction::fromSigma({{0.0, 0, 0, 0, 0},
                                                               {0.4, 0.2, 0.5, 1.0, 0.0},
                                                               {0.6, 1, 0.8, 0.2, 2.0},
                                                               {1.0, 1, 1, 1, 4.0}}),
                                  0, 0);
    RenderOptions o = plainOptions(2);
    o.metrics = MetricSet::all();
    o.threshold = 0.3;
    for (SegmentModel m :
         {SegmentModel::FaceData, SegmentModel::RegularColor, SegmentModel::Gouraud})
        for (const View& v : {testViews()[0], testViews()[4], testViews()[6]}) {
            INFO(modelName(m) << " view " << v.name);
            const Camera cam = viewCamera(scene, v, 24, 20);
            ProjectionOptions a, b;
            a.model = b.model = m;
            b.order = Order::BackToFront;
            const RenderResult ra = renderProjection(scene.volume(), cam, o, a);
            const RenderResult rb = renderProjection(scene.volume(), cam, o, b);
            CHECK(rb.stats.at("overlaps") == 0);
            for (const std::string& ch : ra.image.channelNames()) {
                INFO("channel " << ch);
                const auto& ca = ra.image.channel(ch);
                const auto& cb = rb.image.channel(ch);
                double worst = 0.0;
                for (size_t i = 0; i < ca.size(); ++i)
                    worst = std::max(worst, double(std::abs(ca[i] - cb[i])));
                CHECK(worst <= 1e-5);
            }
        }
}

TEST_CASE("one thread and several threads give bit-identical output", "[renderers][threads]") {
    const Grid grid = generateVolume("marschner-lobb", glm::ivec3(12, 12, 12),
                                     nlohmann::json::object(), std::nullopt, std::nullopt);
    const Scene scene =
        makeScene(grid,
                  TransferFunction::fromSigma(
                      {{0.0, 0, 0, 0, 0}, {0.5, 1, 0.5, 0.2, 1.5}, {1.0, 1, 1, 1, 3.0}}),
                  0, 0);
    RenderOptions o1 = plainOptions(1), o4 = plainOptions(4);
    o1.metrics = o4.metrics = MetricSet::all();
    for (SegmentModel m : {SegmentModel::FaceData, SegmentModel::FaceColor,
                           SegmentModel::RegularColor, SegmentModel::Gouraud}) {
        INFO(modelName(m));
        const Camera cam = viewCamera(scene, testViews()[6], 40, 32);
        ProjectionOptions p;
        p.model = m;
        p.tileSize = 8;
        const RenderResult a = renderProjection(scene.volume(), cam, o1, p);
        const RenderResult b = renderProjection(scene.volume(), cam, o4, p);
        for (const std::string& ch : a.image.channelNames())
            CHECK(a.image.channel(ch) == b.image.channel(ch));
    }
}

TEST_CASE("skipping transparent cells keeps ncells, vdist, pdepth and colour exact",
          "[renderers][skipping]") {
    // A sphere-like field: transparent outside, so whole bricks and cells are skipped.
    const Grid grid = generateVolume("sphere", glm::ivec3(20, 18, 22), nlohmann::json::object(),
                                     std::nullopt, std::nullopt);
    const auto [lo, hi] = grid.valueRange();
    const double mid = 0.5 * (lo + hi);
    const Scene scene =
        makeScene(grid,
                  TransferFunction::fromSigma(
                      {{lo, 1, 1, 1, 0.8}, {mid, 1, 0.5, 0, 0.0}, {hi, 0, 0, 0, 0.0}}),
                  0, 0);
    RenderOptions on = plainOptions(2), off = plainOptions(2);
    on.metrics = off.metrics = MetricSet::parse("ncells,vdist,pdepth,nsamples,reached,first");
    on.threshold = off.threshold = 0.2;
    off.emptySpaceSkipping = false;
    for (SegmentModel m :
         {SegmentModel::FaceData, SegmentModel::FaceColor, SegmentModel::RegularColor})
        for (const View& v : {testViews()[1], testViews()[3], testViews()[6]}) {
            INFO(modelName(m) << " view " << v.name);
            const Camera cam = viewCamera(scene, v, 32, 32);
            ProjectionOptions p;
            p.model = m;
            p.brickSize = 4;
            const RenderResult a = renderProjection(scene.volume(), cam, on, p);
            const RenderResult b = renderProjection(scene.volume(), cam, off, p);
            CHECK(a.stats.at("cells_skipped") > 0);
            CHECK(b.stats.at("cells_skipped") == 0);
            CHECK(a.stats.at("holes") == 0);
            for (const std::string& ch : a.image.channelNames()) {
                INFO("channel " << ch);
                const auto& ca = a.image.channel(ch);
                const auto& cb = b.image.channel(ch);
                double worst = 0.0;
                for (size_t i = 0; i < ca.size(); ++i)
                    worst = std::max(worst, double(std::abs(ca[i] - cb[i])));
                CHECK(worst <= 1e-5);
            }
        }
}

TEST_CASE("perspective visibility order holds with the eye inside one or two slab ranges",
          "[renderers][order]") {
    const Grid grid = constantGrid({7, 6, 5}, {1, 1, 1}, {0, 0, 0}, 0.f);
    // Eyes level with the volume on zero, one and two axes.
    for (const glm::dvec3 eye : {glm::dvec3(-3, -2, -4), glm::dvec3(2.5, -3, 9),
                                 glm::dvec3(3.0, 2.5, -6), glm::dvec3(9, 4.0, 2.0)}) {
        INFO("eye " << eye.x << "," << eye.y << "," << eye.z);
        for (Order order : {Order::FrontToBack, Order::BackToFront}) {
            const VisibilityOrder vo = VisibilityOrder::perspective(grid, eye, order);
            std::map<std::tuple<int, int, int>, int> rank;
            int n = 0;
            vo.forEachCell([&](glm::ivec3 c) { rank[{c.x, c.y, c.z}] = n++; });
            REQUIRE(rank.size() == size_t(grid.cellCount()));
            // Along rays from the eye to many points, cells must come in rank order.
            int violations = 0;
            for (int s = 0; s < 400; ++s) {
                const glm::dvec3 target(0.13 + 5.7 * std::fmod(s * 0.618034, 1.0),
                                        0.07 + 4.8 * std::fmod(s * 0.414214, 1.0),
                                        0.11 + 3.8 * std::fmod(s * 0.732051, 1.0));
                const glm::dvec3 d = glm::normalize(target - eye);
                raycast::ExactCellWalk walk(grid, eye, d);
                raycast::ExactCellStep st;
                int prev = order == Order::FrontToBack ? -1 : n;
                while (walk.next(st)) {
                    const int r = rank[{st.cell.x, st.cell.y, st.cell.z}];
                    if (order == Order::FrontToBack ? r < prev : r > prev)
                        ++violations;
                    prev = r;
                }
            }
            CHECK(violations == 0);
        }
    }
}

TEST_CASE("a perspective eye inside or level with the volume is refused", "[renderers][errors]") {
    const Grid grid = constantGrid({4, 4, 4}, {1, 1, 1}, {0, 0, 0}, 1.f);
    const Scene scene = makeScene(grid, TransferFunction::fromSigma({{0, 1, 1, 1, 1}}), 8, 8);
    ExplicitView ev;
    ev.eye = {1.5, 1.5, 1.5};
    ev.center = {1.5, 1.5, -1.0};
    const Camera inside = Camera::fromExplicit(Projection::Perspective, ev, 8, 8);
    ProjectionOptions p;
    try {
        renderProjection(scene.volume(), inside, plainOptions(), p);
        FAIL("expected InputError");
    } catch (const InputError& e) {
        CHECK(e.field() == "camera");
        CHECK(std::string(e.reason()).find("in front") != std::string::npos);
    }
    // Beside the box but level with it: part of the volume lies behind the eye plane.
    ev.eye = {1.5, 1.5, 5.0};
    ev.center = {1.5, 9.0, 5.0};
    ev.up = {0.0, 0.0, 1.0};
    const Camera beside = Camera::fromExplicit(Projection::Perspective, ev, 8, 8);
    CHECK_THROWS_AS(renderProjection(scene.volume(), beside, plainOptions(), p), InputError);
    // In front of a face, inside two slab ranges: fine.
    ev.eye = {1.5, 1.5, 9.0};
    ev.center = {1.5, 1.5, 0.0};
    ev.up = {0.0, 1.0, 0.0};
    const Camera front = Camera::fromExplicit(Projection::Perspective, ev, 8, 8);
    const RenderResult r = renderProjection(scene.volume(), front, plainOptions(), p);
    CHECK(r.image.at("A", 4, 4) > 0.9);
}

TEST_CASE("fill rule: a ray along a shared face belongs to the higher cell", "[renderers][ties]") {
    // Orthographic along -z with a view width that puts pixel centres exactly on the planes
    // x = 1 and y = 1 (docs/conventions.md: the + side cell, the last cell on the upper face).
    const Grid grid = constantGrid({3, 3, 2}, {1, 1, 1}, {0, 0, 0}, 1.f);
    const Scene scene = makeScene(grid, TransferFunction::fromSigma({{0, 1, 1, 1, 1}}), 4, 4);
    ExplicitView ev;
    ev.eye = {1.0, 1.0, 5.0};
    ev.center = {1.0, 1.0, 0.0};
    ev.width = 4.0; // pixel centres at x = -1.5, -0.5, 0.5, 1.5 ... relative to the eye
    for (int size : {4, 8}) {
        INFO("size " << size);
        const Camera cam = Camera::fromExplicit(Projection::Orthographic, ev, size, size);
        FragmentLog log(size, size);
        ProjectionOptions p;
        renderProjection(scene.volume(), cam, plainOptions(), p, log.visitor());
        for (int y = 0; y < size; ++y)
            for (int x = 0; x < size; ++x) {
                const Ray ray = cam.pixelRay(x, y);
                raycast::ExactCellWalk walk(grid, ray.origin - grid.origin(), ray.dir);
                raycast::ExactCellStep st;
                std::vector<int64_t> expected;
                while (walk.next(st))
                    expected.push_back(grid.cellId(st.cell));
                std::vector<int64_t> got;
                for (const Fragment& f : log.perPixel[size_t(y) * size + size_t(x)])
                    got.push_back(f.cell);
                INFO("pixel " << x << "," << y << " origin " << ray.origin.x << ","
                              << ray.origin.y);
                CHECK(got == expected);
            }
    }
}

TEST_CASE("fill rule: a ray through vertices where three front faces meet gets every cell",
          "[renderers][ties]") {
    // Orthographic along -(1,1,1) through the box centre, odd size: the centre pixel's ray runs
    // along the main diagonal through the vertices (k,k,k), where each diagonal cell's three
    // front faces (and three back faces) meet. The old rule (each edge owned by the face on the
    // positive side of its canonical direction) was cyclic there: no face owned the point and
    // the projector left the pixel empty (found by `dvrx stress`, vertices/ortho-diagonal).
    const Grid grid = constantGrid({5, 5, 5}, {1, 1, 1}, {0, 0, 0}, 1.f);
    const Scene scene = makeScene(grid, TransferFunction::fromSigma({{0, 1, 1, 1, 1}}), 9, 9);
    for (const Projection proj : {Projection::Orthographic, Projection::Perspective}) {
        ExplicitView ev;
        ev.center = glm::dvec3(proj == Projection::Orthographic ? 2.0 : 1.0);
        ev.eye = proj == Projection::Orthographic ? glm::dvec3(22.0) : glm::dvec3(-3.0);
        ev.width = 6.75;
        const Camera cam = Camera::fromExplicit(proj, ev, 9, 9);
        FragmentLog log(9, 9);
        renderProjection(scene.volume(), cam, plainOptions(), ProjectionOptions{}, log.visitor());
        for (int y = 0; y < 9; ++y)
            for (int x = 0; x < 9; ++x) {
                const Ray ray = cam.pixelRay(x, y);
                raycast::ExactCellWalk walk(grid, ray.origin - grid.origin(), ray.dir);
                raycast::ExactCellStep st;
                std::vector<int64_t> expected;
                while (walk.next(st))
                    expected.push_back(grid.cellId(st.cell));
                std::vector<int64_t> got;
                for (const Fragment& f : log.perPixel[size_t(y) * 9 + size_t(x)])
                    got.push_back(f.cell);
                INFO((proj == Projection::Orthographic ? "orthographic" : "perspective")
                     << " pixel " << x << "," << y);
                CHECK(got == expected);
            }
        // The centre ray crosses the diagonal cells (k,k,k).
        CHECK(log.perPixel[4 * 9 + 4].size() == 4);
    }
}

TEST_CASE("the silhouette splits into at most 7 polygons of positive area",
          "[renderers][footprint]") {
    const Grid grid = constantGrid({2, 2, 2}, {1, 1, 1}, {0, 0, 0}, 1.f);
    const Scene scene = makeScene(grid, TransferFunction::fromSigma({{0, 1, 1, 1, 1}}), 16, 16);
    for (const View& v : testViews()) {
        INFO("view " << v.name);
        const Camera cam = viewCamera(scene, v, 16, 16);
        ScreenMapping map(cam, grid.origin());
        std::array<glm::dvec2, 8> screen{};
        for (int n = 0; n < 8; ++n)
            screen[size_t(n)] = map.toScreen(glm::dvec3(n & 1, (n >> 1) & 1, (n >> 2) & 1));
        // The mapping inverts Camera::rayAt: the ray through a corner's screen point hits it.
        for (int n = 0; n < 8; ++n) {
            const Ray r = map.rayRel(screen[size_t(n)].x, screen[size_t(n)].y);
            const glm::dvec3 p(n & 1, (n >> 1) & 1, (n >> 2) & 1);
            const glm::dvec3 off = p - r.origin;
            CHECK(glm::length(off - glm::dot(off, r.dir) * r.dir) <= 1e-12);
        }
        FaceFacing facing;
        const glm::dvec3 eye = map.eyeRel(), f = map.forward();
        for (int a = 0; a < 3; ++a) {
            if (v.proj == Projection::Orthographic) {
                facing.f[size_t(2 * a)] = f[a] > 0   ? Facing::Front
                                          : f[a] < 0 ? Facing::Back
                                                     : Facing::EdgeOn;
                facing.f[size_t(2 * a + 1)] = f[a] < 0   ? Facing::Front
                                              : f[a] > 0 ? Facing::Back
                                                         : Facing::EdgeOn;
            } else {
                facing.f[size_t(2 * a)] = eye[a] < 0   ? Facing::Front
                                          : eye[a] > 0 ? Facing::Back
                                                       : Facing::EdgeOn;
                facing.f[size_t(2 * a + 1)] = eye[a] > 1   ? Facing::Front
                                              : eye[a] < 1 ? Facing::Back
                                                           : Facing::EdgeOn;
            }
        }
        CellFootprint fp;
        fp.build(screen, facing, {true, true, true});
        std::array<FootprintPolygon, 9> polys{};
        const int n = fp.buildPolygons(polys);
        int positive = 0;
        for (int i = 0; i < n; ++i) {
            double area = 0.0;
            for (int k = 0; k < polys[size_t(i)].count; ++k) {
                const glm::dvec2 a = polys[size_t(i)].v[size_t(k)];
                const glm::dvec2 b = polys[size_t(i)].v[size_t((k + 1) % polys[size_t(i)].count)];
                area += a.x * b.y - a.y * b.x;
            }
            positive += std::abs(area) > 1e-9 ? 1 : 0;
        }
        CHECK(positive >= 1);
        CHECK(positive <= 7);
        if (std::string(v.name) == "oblique")
            CHECK(positive == 7); // the paper's Figure 4.1 configuration
    }
}

TEST_CASE("orthographic footprints from the template cover what the full build covers",
          "[renderers][footprint]") {
    // Cells of a 4×3×5 lattice with spacing (1, 0.7, 1.3), seen along random and nearly
    // axis-aligned directions: every cell's footprint from the template has the full build's
    // quads, edge functions and inside signs bit for bit, gives every point strictly inside
    // the silhouette exactly one front and one back quad — the two vertices where three front
    // (back) faces meet included — and the full build's quads at points off the edges.
    const glm::dvec3 spacing(1.0, 0.7, 1.3);
    std::vector<glm::dvec3> dirs = {
        {1, 1, 1}, {-1, 2, -3}, {0.3, -1, 0.2}, {1, 1e-7, 1e-7}, {1e-6, -1, 1e-6}};
    std::mt19937_64 gen(17);
    auto uniform = [&gen](double lo, double hi) {
        return std::uniform_real_distribution<double>(lo, hi)(gen);
    };
    for (int i = 0; i < 8; ++i)
        dirs.push_back({uniform(-1, 1), uniform(-1, 1), uniform(-1, 1)});
    for (const glm::dvec3& dir : dirs) {
        INFO("direction " << dir.x << "," << dir.y << "," << dir.z);
        ExplicitView ev;
        ev.center = glm::dvec3(2.0, 1.0, 3.0);
        ev.eye = ev.center - 10.0 * glm::normalize(dir);
        ev.up = std::abs(glm::normalize(dir).y) > 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
        ev.width = 9.0;
        const Camera cam = Camera::fromExplicit(Projection::Orthographic, ev, 61, 53);
        ScreenMapping map(cam, glm::dvec3(0.0));
        FaceFacing facing;
        const glm::dvec3 f = map.forward();
        for (int a = 0; a < 3; ++a) {
            facing.f[size_t(2 * a)] = f[a] > 0 ? Facing::Front : Facing::Back;
            facing.f[size_t(2 * a + 1)] = f[a] < 0 ? Facing::Front : Facing::Back;
        }
        std::array<glm::dvec2, 3> axes;
        for (int a = 0; a < 3; ++a) {
            glm::dvec3 e(0.0);
            e[a] = spacing[a];
            axes[size_t(a)] = map.toScreen(e) - map.toScreen(glm::dvec3(0.0));
        }
        FootprintTemplate tpl;
        REQUIRE(tpl.build(facing, axes));
        CHECK(tpl.exclusive());
        CellFootprint viaTemplate, full;
        int points = 0;
        for (int k = 0; k < 5; ++k)
            for (int j = 0; j < 3; ++j)
                for (int i = 0; i < 4; ++i) {
                    std::array<glm::dvec2, 8> screen{};
                    for (int n = 0; n < 8; ++n)
                        screen[size_t(n)] = map.toScreen(
                            glm::dvec3(i + (n & 1), j + ((n >> 1) & 1), k + ((n >> 2) & 1)) *
                            spacing);
                    full.build(screen, facing, {i == 3, j == 2, k == 4});
                    REQUIRE(viaTemplate.buildFrom(tpl, screen));
                    CHECK(viaTemplate.exclusive());
                    CHECK_FALSE(full.exclusive());
                    REQUIRE(viaTemplate.frontCount() == full.frontCount());
                    REQUIRE(viaTemplate.backCount() == full.backCount());
                    // The template may test a quad's edges in another order: each of the
                    // full build's edges, found by its canonical corners, with its bits.
                    auto sameQuads = [](const FaceQuad& a, const FaceQuad& b) {
                        CHECK(a.face == b.face);
                        CHECK(a.valid == b.valid);
                        CHECK(a.corner == b.corner);
                        for (int e = 0; e < 4; ++e) {
                            int m = -1;
                            for (int ka = 0; ka < 4; ++ka)
                                if (a.edgeFrom[size_t(ka)] == b.edgeFrom[size_t(e)] &&
                                    a.edgeTo[size_t(ka)] == b.edgeTo[size_t(e)])
                                    m = ka;
                            REQUIRE(m >= 0);
                            CHECK(a.edgeStart[size_t(m)] == b.edgeStart[size_t(e)]);
                            CHECK(a.insideVector[size_t(m)] == b.insideVector[size_t(e)]);
                            CHECK(a.inside[size_t(m)] == b.inside[size_t(e)]);
                        }
                    };
                    for (int q = 0; q < full.frontCount(); ++q)
                        sameQuads(viaTemplate.front(q), full.front(q));
                    for (int q = 0; q < full.backCount(); ++q)
                        sameQuads(viaTemplate.back(q), full.back(q));
                    // The vertices where the front faces meet and where the back faces meet.
                    int frontVertex = 0;
                    for (int a = 0; a < 3; ++a)
                        frontVertex |= (f[a] < 0 ? 1 : 0) << a;
                    std::vector<glm::dvec2> inside = {screen[size_t(frontVertex)],
                                                      screen[size_t(7 - frontVertex)]};
                    for (int s = 0; s < 40; ++s) {
                        // Random points of the cell's box, projected: inside its silhouette.
                        const glm::dvec3 p(i + uniform(0.01, 0.99), j + uniform(0.01, 0.99),
                                           k + uniform(0.01, 0.99));
                        inside.push_back(map.toScreen(p * spacing));
                    }
                    for (size_t s = 0; s < inside.size(); ++s) {
                        const glm::dvec2 c = inside[s];
                        int nFront = 0, nBack = 0;
                        for (int q = 0; q < viaTemplate.frontCount(); ++q)
                            nFront += viaTemplate.insideQuad(viaTemplate.front(q), c) ? 1 : 0;
                        for (int q = 0; q < viaTemplate.backCount(); ++q)
                            nBack += viaTemplate.insideQuad(viaTemplate.back(q), c) ? 1 : 0;
                        INFO("cell " << i << "," << j << "," << k << " point " << s);
                        CHECK(nFront == 1);
                        CHECK(nBack == 1);
                        // Exclusive: the search may start at any quad.
                        for (int h = 0; h < 3; ++h) {
                            CHECK(viaTemplate.frontFrom(c, h) == viaTemplate.frontAt(c));
                            CHECK(viaTemplate.backFrom(c, h) == viaTemplate.backAt(c));
                        }
                        if (s >= 2) { // off the edges (with probability 1)
                            CHECK(viaTemplate.frontAt(c) == full.frontAt(c));
                            CHECK(viaTemplate.backAt(c) == full.backAt(c));
                        }
                        ++points;
                    }
                }
        CHECK(points == 60 * 42);
    }
    // A face seen edge-on has no template: those views build every footprint.
    FaceFacing edgeOn;
    edgeOn.f = {Facing::Front,  Facing::Back,  Facing::EdgeOn,
                Facing::EdgeOn, Facing::Front, Facing::Back};
    FootprintTemplate none;
    CHECK_FALSE(none.build(edgeOn, {glm::dvec2(1, 0), glm::dvec2(0, 0), glm::dvec2(0, 1)}));
    CHECK_FALSE(none.usable());
}
