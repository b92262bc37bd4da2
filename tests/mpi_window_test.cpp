// Data-parallel rendering without MPI (mpi/decomposition.h, core/volume.h's CellWindow): the
// k-d decomposition covers every cell once, and for every algorithm the partial images of the
// N regions, each rendered with its cell window and composited in the decomposition's
// visibility order, equal the single-process render within the bound of docs/distributed.md
// (a different association of the over operator, float32 partials, early termination's ε),
// on the generator scenes of scenes/ and on views with region boundaries through pixel centres.

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "core/algorithm.h"
#include "io/scene.h"
#include "mpi/decomposition.h"
#include "tests/test_registry.h"
#include "tests/test_scene.h"
#include "tests/test_support.h"

using namespace dvrx;

namespace {

/// The image bound of docs/distributed.md: early termination's ε (1e-6) plus float32 rounding of
/// the N partials and their composite.
constexpr double kMpiImageBound = 2e-6;

/// The partials of every region composited front to back, as the MPI root does.
LayeredImage mpiWindowedRender(const AlgorithmInfo& algo, const Scene& scene, const Camera& camera,
                               const RenderOptions& opt, int n) {
    const mpi::Decomposition d = mpi::decompose(scene.grid.cellDims(), n);
    std::vector<std::vector<float>> partials(static_cast<size_t>(n));
    for (int r = 0; r < n; ++r) {
        const Volume region{scene.grid, scene.tf, d.regions[size_t(r)]};
        partials[size_t(r)] = mpi::interleavedRgba(algo.render(region, camera, opt).image);
    }
    const std::vector<int> order = d.visibilityOrder(scene.grid, camera);
    REQUIRE(order.size() == size_t(n));
    std::vector<float> acc = partials[size_t(order.back())];
    for (size_t k = order.size() - 1; k-- > 0;)
        mpi::overInto(partials[size_t(order[k])].data(), acc.data(), acc.size() / 4);
    return mpi::rgbaImage(acc, camera.imageWidth(), camera.imageHeight());
}

double mpiMaxDifference(const LayeredImage& a, const LayeredImage& b) {
    double worst = 0;
    for (const char* c : {"R", "G", "B", "A"}) {
        const auto& x = a.channel(c);
        const auto& y = b.channel(c);
        REQUIRE(x.size() == y.size());
        for (size_t i = 0; i < x.size(); ++i)
            worst = std::max(worst, std::abs(double(x[i]) - double(y[i])));
    }
    return worst;
}

void mpiCheckScene(const Scene& scene, const Camera& camera, const std::vector<int>& counts,
                   const std::vector<std::string>& algos,
                   RayTraversal traversal = RayTraversal::CellWalk) {
    for (const std::string& name : algos) {
        const AlgorithmInfo* algo = test::testRegistry().find(name);
        REQUIRE(algo);
        REQUIRE(algo->built());
        RenderOptions opt = scene.render;
        opt.metrics = MetricSet::none();
        opt.threads = 2;
        opt.traversal = traversal;
        const LayeredImage whole = algo->render(scene.volume(), camera, opt).image;
        double alphaSum = 0;
        for (float a : whole.channel("A"))
            alphaSum += a;
        for (int n : counts) {
            const double diff =
                mpiMaxDifference(mpiWindowedRender(*algo, scene, camera, opt, n), whole);
            INFO(scene.name << " " << name << " " << n << " regions: max |diff| " << diff
                            << ", sum A " << alphaSum);
            CHECK(diff <= kMpiImageBound);
        }
    }
}

/// The metric channels of a distributed render, as mpi::renderDistributed makes them: each
/// region's A and I, the opacity in front of each region in visibility order, each region's
/// share of the metrics with it, the shares combined in order.
LayeredImage mpiWindowedMetrics(const AlgorithmInfo& algo, const Scene& scene, const Camera& camera,
                                const RenderOptions& opt, int n) {
    const mpi::Decomposition d = mpi::decompose(scene.grid.cellDims(), n);
    const std::vector<int> order = d.visibilityOrder(scene.grid, camera);
    const size_t pixels = size_t(camera.imageWidth()) * size_t(camera.imageHeight());
    std::vector<std::vector<double>> exact(static_cast<size_t>(n));
    for (int r = 0; r < n; ++r) {
        RenderOptions o = opt;
        o.metrics = MetricSet::none();
        o.exactAlphaOut = &exact[size_t(r)];
        algo.render(Volume{scene.grid, scene.tf, d.regions[size_t(r)]}, camera, o);
    }
    MetricSet measured = opt.metrics;
    measured.insert(Metric::NCells);
    std::vector<double> front(2 * pixels, 0.0);
    std::vector<std::vector<float>> records(static_cast<size_t>(n));
    for (int r : order) {
        RenderOptions o = opt;
        o.metrics = measured;
        o.metricFront = &front;
        const RenderResult m =
            algo.render(Volume{scene.grid, scene.tf, d.regions[size_t(r)]}, camera, o);
        records[size_t(r)] = mpi::metricRecords(m.image, measured);
        // The front of the next region: this front, then this region.
        std::vector<double> next = exact[size_t(r)];
        mpi::frontInto(front.data(), next.data(), pixels);
        front = std::move(next);
    }
    std::vector<float> acc = records[size_t(order.back())];
    for (size_t k = order.size() - 1; k-- > 0;)
        mpi::metricsInto(records[size_t(order[k])].data(), acc.data(), pixels);
    LayeredImage out(camera.imageWidth(), camera.imageHeight());
    mpi::addMetricChannels(out, acc, opt.metrics);
    return out;
}

/// Every metric of `whole` and of the distributed render, pixel by pixel: the pixels that
/// differ (any metric; float32 values compared exactly).
int mpiMetricMismatches(const AlgorithmInfo& algo, const Scene& scene, const Camera& camera,
                        const RenderOptions& opt, int n) {
    const LayeredImage whole = algo.render(scene.volume(), camera, opt).image;
    const LayeredImage parts = mpiWindowedMetrics(algo, scene, camera, opt, n);
    // The views see the volume, and the condition holds on some rays and not on others.
    double reached = 0, cells = 0;
    for (float v : whole.channel(metricChannel(Metric::Reached)))
        reached += v;
    for (float v : whole.channel(metricChannel(Metric::NCells)))
        cells += v;
    CHECK(reached > 0);
    CHECK(reached < double(whole.pixelCount()));
    CHECK(cells > double(whole.pixelCount()));
    int bad = 0;
    for (size_t i = 0; i < whole.pixelCount(); ++i) {
        bool same = true;
        for (Metric m : opt.metrics.list())
            same = same && whole.channel(metricChannel(m))[i] == parts.channel(metricChannel(m))[i];
        if (!same) {
            if (bad < 3)
                for (Metric m : opt.metrics.list())
                    UNSCOPED_INFO(algo.name << " pixel " << i << " " << metricName(m) << ": whole "
                                            << whole.channel(metricChannel(m))[i] << ", " << n
                                            << " regions " << parts.channel(metricChannel(m))[i]);
            ++bad;
        }
    }
    return bad;
}

std::vector<std::string> mpiAllAlgorithms() {
    std::vector<std::string> names;
    for (const AlgorithmInfo& a : test::testRegistry().all())
        if (a.built())
            names.push_back(a.name);
    return names;
}

} // namespace

TEST_CASE("mpi decomposition covers every cell once for uneven counts and tiny grids") {
    for (const glm::ivec3 dims :
         {glm::ivec3(31, 31, 31), glm::ivec3(7, 3, 50), glm::ivec3(1, 1, 1), glm::ivec3(2, 1, 3)})
        for (int n = 1; n <= 9; ++n) {
            const mpi::Decomposition d = mpi::decompose(dims, n);
            REQUIRE(d.regions.size() == size_t(n));
            std::vector<int> owners(size_t(dims.x) * dims.y * dims.z, 0);
            int64_t total = 0;
            for (const CellWindow& w : d.regions) {
                total += mpi::windowCells(w);
                for (int k = 0; k < dims.z; ++k)
                    for (int j = 0; j < dims.y; ++j)
                        for (int i = 0; i < dims.x; ++i)
                            if (w.contains({i, j, k}))
                                ++owners[size_t(i) + size_t(dims.x) * (j + size_t(dims.y) * k)];
            }
            INFO(dims.x << "x" << dims.y << "x" << dims.z << " cells, " << n << " regions");
            CHECK(total == int64_t(owners.size()));
            CHECK(std::all_of(owners.begin(), owners.end(), [](int o) { return o == 1; }));
        }
    // More regions than cells: some are empty, none overlaps.
    const mpi::Decomposition d = mpi::decompose({2, 1, 1}, 7);
    int empty = 0;
    for (const CellWindow& w : d.regions)
        empty += mpi::windowCells(w) == 0 ? 1 : 0;
    CHECK(empty == 5);
}

TEST_CASE("mpi visibility order puts the eye side of every split first") {
    const Grid grid =
        test::makeGrid({9, 9, 9}, {1, 1, 1}, {0, 0, 0}, [](int, int, int) { return 0.0; });
    const mpi::Decomposition d = mpi::decompose(grid.cellDims(), 2); // split x at cell 4
    REQUIRE(d.nodes[0].axis == 0);
    REQUIRE(d.nodes[0].plane == 4);
    auto ortho = [](glm::dvec3 eye) {
        return Camera::fromExplicit(Projection::Orthographic,
                                    ExplicitView{eye, {4, 4, 4}, {0, 0, 1}, 10, 30}, 4, 4);
    };
    CHECK(d.visibilityOrder(grid, ortho({-20, 4, 4})) == std::vector<int>{0, 1});
    CHECK(d.visibilityOrder(grid, ortho({20, 4, 4})) == std::vector<int>{1, 0});
    auto persp = [](glm::dvec3 eye, glm::dvec3 centre) {
        ExplicitView v{eye, centre, {0, 0, 1}, 1, 30};
        return Camera::fromExplicit(Projection::Perspective, v, 4, 4);
    };
    // Looking along +y from x = 3 (low side of the plane x = 4) and x = 5 (high side).
    CHECK(d.visibilityOrder(grid, persp({3, -30, 4}, {3, 4, 4})) == std::vector<int>{0, 1});
    CHECK(d.visibilityOrder(grid, persp({5, -30, 4}, {5, 4, 4})) == std::vector<int>{1, 0});
}

TEST_CASE("mpi windowed regions composite to the single-process image on the generator scenes") {
    const std::vector<std::string> all = mpiAllAlgorithms();
    for (const char* name :
         {"sphere", "blobs", "marschner-lobb", "phantom", "demo", "paper-fig6-1"}) {
        SceneOverrides o;
        o.width = 32;
        o.height = 32;
        const Scene scene =
            loadScene(test::sourceDir() / "scenes" / (std::string(name) + ".json"), o);
        mpiCheckScene(scene, scene.makeCamera(), {2, 3, 4, 7}, all);
    }
}

TEST_CASE("mpi windowed regions composite exactly on oblique and perspective views") {
    const std::vector<std::string> all = mpiAllAlgorithms();
    for (const Projection p : {Projection::Orthographic, Projection::Perspective}) {
        SceneOverrides o;
        o.width = 36;
        o.height = 36;
        o.view = OrbitView{37, 23, 11, 1};
        o.projection = p;
        const Scene scene = loadScene(test::sourceDir() / "scenes" / "blobs.json", o);
        mpiCheckScene(scene, scene.makeCamera(), {3, 7}, all);
    }
}

TEST_CASE("mpi regions meeting at a pixel centre: rays along a region boundary face and vertex") {
    // 8³ cells; the split planes of 2, 4 and 8 regions are x = 4, y = 4, z = 4 (cell planes).
    // Seen along −z with pixels of 1 world unit centred on integer x, y: the pixel rays at x = 4
    // run inside the boundary face x = 4, those at (4, 4) along the edge of four regions, and
    // the view along the diagonal passes through the region corner (4, 4, 4).
    const Grid grid = test::makeGrid({9, 9, 9}, {1, 1, 1}, {0, 0, 0}, [](int i, int j, int k) {
        return 0.2 + 0.6 * std::sin(0.7 * i + 0.3) * std::cos(0.5 * j - 0.2) + 0.05 * k;
    });
    const TransferFunction tf = TransferFunction::fromSigma(
        {{-1, 0.9, 0.5, 0.2, 0.0}, {0.3, 0.2, 0.8, 0.4, 0.7}, {1.2, 0.9, 0.9, 0.1, 1.5}});
    const Scene scene = test::makeScene(grid, tf, 9, 9);
    const std::vector<std::string> all = mpiAllAlgorithms();
    const Camera along = Camera::fromExplicit(
        Projection::Orthographic, ExplicitView{{4, 4, 20}, {4, 4, 0}, {0, 1, 0}, 9, 30}, 9, 9);
    mpiCheckScene(scene, along, {2, 3, 4, 7, 8}, all);
    const Camera diagonal = Camera::fromExplicit(
        Projection::Orthographic, ExplicitView{{24, 24, 24}, {4, 4, 4}, {0, 0, 1}, 12, 30}, 9, 9);
    mpiCheckScene(scene, diagonal, {2, 4, 8}, all);
    // The ray caster's validation traversal (Embree intersections with every cell face).
    mpiCheckScene(scene, along, {2, 4, 7}, {"ray-face-data", "ray-regular"},
                  RayTraversal::EmbreeFaces);
}

TEST_CASE("mpi metrics of windowed regions equal the single-process metrics") {
    const std::vector<std::string> all = mpiAllAlgorithms();
    for (const char* name : {"blobs", "marschner-lobb", "sphere"}) {
        SceneOverrides o;
        o.width = 24;
        o.height = 24;
        o.view = OrbitView{31, 17, 0, 1};
        const Scene scene =
            loadScene(test::sourceDir() / "scenes" / (std::string(name) + ".json"), o);
        for (const StopKind stop : {StopKind::Opacity, StopKind::Intensity})
            for (const std::string& algo : all)
                for (int n : {3, 7}) {
                    RenderOptions opt = scene.render;
                    opt.threads = 2;
                    opt.stop = stop;
                    if (stop == StopKind::Intensity)
                        opt.threshold = 0.05; // I ≥ 0.05: met on some rays, not on others
                    INFO(name << " " << algo << " " << n << " regions, " << stopKindName(stop));
                    CHECK(mpiMetricMismatches(*test::testRegistry().find(algo), scene,
                                              scene.makeCamera(), opt, n) == 0);
                }
    }
}
