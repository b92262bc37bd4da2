// The ray caster's dense-volume paths (docs/raycast.md, "Dense volumes"): uniform bricks
// integrated as one constant segment over the ray's chord through them (ray-regular and
// ray-face-data image renders), and direct sampling that follows each sample's cell plane by
// plane without brick tests when no brick is empty. Each image render is checked against the
// render with exact counters (--stats), which walks and composites cell by cell with none of
// these shortcuts, and ray-face-data against ray-exact where its model is exact.

#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "core/camera.h"
#include "io/scene.h"
#include "raycast/ray_caster.h"
#include "raycast/ray_exact.h"
#include "raycast/sample_packets.h"
#include "tests/test_scene.h"
#include "tests/test_support.h"

using namespace dvrx;
using namespace dvrx::raycast;

namespace dense_test {

double maxRgbaDiff(const RenderResult& a, const RenderResult& b) {
    double m = 0;
    for (const char* c : {"R", "G", "B", "A"}) {
        const auto& x = a.image.channel(c);
        const auto& y = b.image.channel(c);
        for (size_t i = 0; i < x.size(); ++i)
            m = std::max(m, std::abs(double(x[i]) - double(y[i])));
    }
    return m;
}

/// The packets' render `p` is the one-ray render `o` bit for bit: every RGBA channel, the
/// float64 opacity and luminance of every pixel (RenderOptions::exactAlphaOut) and `stats`.
void checkSameBits(const RenderResult& o, const RenderResult& p, const std::vector<double>& exactO,
                   const std::vector<double>& exactP, const std::vector<const char*>& stats) {
    for (const char* c : {"R", "G", "B", "A"}) {
        const std::vector<float>& x = o.image.channel(c);
        const std::vector<float>& y = p.image.channel(c);
        REQUIRE(x.size() == y.size());
        CHECK(std::memcmp(x.data(), y.data(), x.size() * sizeof(float)) == 0);
    }
    REQUIRE(exactO.size() == exactP.size());
    CHECK(std::memcmp(exactO.data(), exactP.data(), exactO.size() * sizeof(double)) == 0);
    for (const char* stat : stats)
        CHECK(o.stats.at(stat) == p.stats.at(stat));
}

double maxAlpha(const RenderResult& r) {
    double m = 0;
    for (float a : r.image.channel("A"))
        m = std::max(m, double(a));
    return m;
}

/// A 33³ grid that is 0 for x ≤ 12 and a ramp in x beyond — uniform bricks beside a field
/// that is linear along every segment, so that ray-face-data is exact there — and, with
/// `block`, one constant block (value 0.6) in the far corner, uniform inside, with trilinear
/// mixtures around it.
Grid stepRampGrid(bool block) {
    return test::makeGrid({33, 33, 33}, {1, 1, 1}, {0, 0, 0}, [block](int i, int j, int k) {
        if (block && i >= 24 && j >= 24 && k >= 24)
            return 0.6;
        return i <= 12 ? 0.0 : (i - 12) / 40.0;
    });
}

struct View {
    const char* name;
    Camera camera;
};

std::vector<View> views(const Grid& g, int size) {
    const glm::dvec3 lo = g.boundsLower(), hi = g.boundsUpper();
    const glm::dvec3 c = 0.5 * (lo + hi);
    return {
        {"oblique",
         Camera::fromOrbit(Projection::Orthographic, {30, 20, 0, 1}, lo, hi, size, size)},
        {"perspective",
         Camera::fromOrbit(Projection::Perspective, {-40, 25, 10, 1}, lo, hi, size, size)},
        {"axis-aligned",
         Camera::fromOrbit(Projection::Orthographic, {90, 0, 0, 1}, lo, hi, size, size)},
        // Rays along −z through the vertices' x and y (pixel centres on integer x, y): along
        // cell edges, through the faces of uniform bricks.
        {"edges", Camera::fromExplicit(Projection::Orthographic,
                                       {glm::dvec3(c.x + 0.5, c.y + 0.5, hi.z + 40),
                                        glm::dvec3(c.x + 0.5, c.y + 0.5, c.z),
                                        {0, 1, 0},
                                        double(size),
                                        30.0},
                                       size, size)},
    };
}

} // namespace dense_test

TEST_CASE("uniform bricks in one segment: image renders equal the cell-by-cell ones",
          "[raycast][dense]") {
    // Translucent (most rays reach the exit) and opaque (most stop early, inside uniform
    // bricks too), both with σ > 0 at every value: no brick is empty, many are uniform.
    const Grid grid = dense_test::stepRampGrid(true);
    const TransferFunction translucent = TransferFunction::fromSigma(
        {{0.0, 0.2, 0.3, 0.9, 0.02}, {0.5, 0.9, 0.6, 0.1, 0.08}, {1.0, 1.0, 1.0, 1.0, 0.1}});
    const TransferFunction opaque = TransferFunction::fromSigma(
        {{0.0, 0.2, 0.3, 0.9, 0.5}, {0.5, 0.9, 0.6, 0.1, 1.5}, {1.0, 1.0, 1.0, 1.0, 2.0}});
    for (const TransferFunction* tf : {&translucent, &opaque}) {
        const Scene scene = test::makeScene(grid, *tf, 32, 32);
        for (const dense_test::View& v : dense_test::views(scene.grid, 32))
            for (SegmentModel model :
                 {SegmentModel::FaceData, SegmentModel::Regular, SegmentModel::RegularColor})
                for (double step : {0.0, 0.37})
                    for (int brick : {2, 4}) { // the default here, and the one above 64³
                        if (step != 0.0 && model == SegmentModel::FaceData)
                            continue;
                        INFO((tf == &opaque ? "opaque " : "translucent ")
                             << v.name << " " << algorithmName(model) << " step " << step
                             << " bricks " << brick);
                        RenderOptions image;
                        image.threads = 2;
                        image.step = step;
                        image.metrics = MetricSet::none();
                        // The shortcut, not the packets that sample through uniform bricks
                        // (the packets' own tests are below).
                        image.rayPackets = false;
                        RenderOptions walked = image;
                        walked.fullStats = true;
                        const RenderResult a =
                            RayCaster(scene.volume(), v.camera, image, model, brick).render();
                        const RenderResult w =
                            RayCaster(scene.volume(), v.camera, walked, model, brick).render();
                        CHECK(dense_test::maxAlpha(w) > 0.2);
                        CHECK(dense_test::maxRgbaDiff(a, w) <= 1e-6);
                        CHECK(a.stats.at("rays_hit") == w.stats.at("rays_hit"));
                        CHECK(a.stats.at("bricks_nonempty") == a.stats.at("bricks_total"));
                        if (tf == &opaque)
                            continue;
                        // The shortcut was taken: fewer segments integrated than cells walked.
                        CHECK(a.stats.at("cells_visited") <
                              (brick == 2 ? 0.95 : 0.8) * w.stats.at("cells_visited"));
                        if (model != SegmentModel::FaceData) {
                            // Every sample is counted, merged or not (ties on brick faces
                            // aside). (Where rays stop early the counts differ anyway: the
                            // walked render finishes the cell, a merged brick counts it all.)
                            CHECK(std::abs(a.stats.at("samples") - w.stats.at("samples")) <=
                                  0.001 * w.stats.at("samples"));
                        }
                    }
    }
}

TEST_CASE("ray-face-data through uniform bricks equals ray-exact where the field is linear",
          "[raycast][dense]") {
    // The step-ramp field is constant or linear in x inside every cell, so the data model is
    // exact and the merged segments must give ray-exact's image (docs/segment_models.md).
    const Scene scene = test::makeScene(
        dense_test::stepRampGrid(false),
        TransferFunction::fromSigma({{0.0, 0.2, 0.3, 0.9, 0.03}, {1.0, 1.0, 0.6, 0.1, 0.3}}), 24,
        24);
    for (const dense_test::View& v : dense_test::views(scene.grid, 24)) {
        INFO(v.name);
        RenderOptions opt;
        opt.threads = 2;
        opt.metrics = MetricSet::none();
        const RenderResult exact = renderRayExact(scene.volume(), v.camera, opt);
        const RenderResult fd =
            renderRayCaster(scene.volume(), v.camera, opt, SegmentModel::FaceData);
        CHECK(dense_test::maxAlpha(exact) > 0.3);
        CHECK(dense_test::maxRgbaDiff(exact, fd) <= 1e-6);
    }
}

TEST_CASE("direct sampling of a volume without empty bricks equals the walked render",
          "[raycast][dense]") {
    // Every brick visible and varying: the regular models' image render follows the samples'
    // cells plane by plane and asks no brick; it must give the walked render's image and
    // sample count, also where samples fall exactly on cell faces (h = 1 along the edges).
    const Scene scene = test::makeScene(
        test::makeGrid({17, 15, 13}, {1, 1, 1.5}, {0, 0, 0},
                       [](int i, int j, int k) {
                           return 0.5 + 0.45 * std::sin(0.7 * i + 0.3 * j) * std::cos(0.5 * k);
                       }),
        TransferFunction::fromSigma(
            {{0.0, 0.9, 0.2, 0.1, 0.05}, {0.5, 0.2, 0.9, 0.1, 0.3}, {1.0, 0.1, 0.6, 1.0, 0.1}}),
        28, 28);
    for (const dense_test::View& v : dense_test::views(scene.grid, 28))
        for (SegmentModel model : {SegmentModel::Regular, SegmentModel::RegularColor})
            for (double step : {1.0, 0.37}) {
                INFO(v.name << " " << algorithmName(model) << " step " << step);
                RenderOptions image;
                image.threads = 2;
                image.step = step;
                image.metrics = MetricSet::none();
                RenderOptions walked = image;
                walked.fullStats = true;
                const RenderResult a = renderRayCaster(scene.volume(), v.camera, image, model);
                const RenderResult w = renderRayCaster(scene.volume(), v.camera, walked, model);
                CHECK(dense_test::maxAlpha(w) > 0.2);
                CHECK(dense_test::maxRgbaDiff(a, w) <= 1e-6);
                CHECK(a.stats.at("samples") == w.stats.at("samples"));
                CHECK(a.stats.at("embree_queries") == 0);
            }
}

namespace dense_test {

/// The one-ray render and the packets' render (RenderOptions::rayPackets) of `model` at
/// `step`, with each one's float64 opacity and luminance (RenderOptions::exactAlphaOut).
struct PacketPair {
    RenderResult one, packets;
    std::vector<double> exactOne, exactPackets;
};

PacketPair renderPacketPair(const Scene& scene, const Camera& camera, SegmentModel model,
                            double step) {
    PacketPair r;
    RenderOptions one;
    one.threads = 2;
    one.step = step;
    one.metrics = MetricSet::none();
    one.rayPackets = false;
    one.exactAlphaOut = &r.exactOne;
    RenderOptions packets = one;
    packets.rayPackets = true;
    packets.exactAlphaOut = &r.exactPackets;
    r.one = renderRayCaster(scene.volume(), camera, one, model);
    r.packets = renderRayCaster(scene.volume(), camera, packets, model);
    CHECK(r.one.stats.count("packet_rays") == 0);
    if (raycast::detail::packetLanes() > 0)
        CHECK(r.packets.stats.at("packet_rays") > 0);
    return r;
}

/// The packet models and, per model, the steps tried and the counts that must agree.
struct PacketModel {
    SegmentModel model;
    std::vector<double> steps;
    std::vector<const char*> stats;
};

const std::vector<PacketModel>& packetModels() {
    // ray-regular: the default step, 1 (samples on cell faces along the edges) and 0.37.
    static const std::vector<PacketModel> models = {
        {SegmentModel::Regular,
         {0.0, 1.0, 0.37},
         {"samples", "cells_visited", "rays_hit", "rays_terminated_early", "embree_queries"}},
        {SegmentModel::FaceData,
         {0.0},
         {"cells_visited", "rays_hit", "rays_terminated_early", "embree_queries"}},
    };
    return models;
}

} // namespace dense_test

TEST_CASE("ray packets give the one-at-a-time loop's image and counts bit for bit",
          "[raycast][dense]") {
    // ray-regular and ray-face-data trace a tile's rays several at a time in vector lanes
    // where the CPU has AVX2 (sample_packets.cpp: a row's rays kPacketRays at a time;
    // face_packets.cpp: the tile's rays streamed through the lanes, the common walk step in
    // the vectors and every other one — the first cell, ties, the last cell, near-parallel
    // rays, gaps — by CellWalk's own stepIn). Each lane must be the one-ray loop's result
    // exactly: every channel bit, the float64 opacity and luminance, the samples, cells, early
    // stops and Embree queries. The TFs: translucent with a step and a range beyond the data
    // (constant pieces, pieces changing along the rays, σ = 0 below 0.2: segments dropped as
    // clear), and opaque (τ > 1/16 per sample, so the opacity leaves the polynomial's range,
    // and rays stop early at different samples and cells). Size 29: partial packets at the
    // row ends; the views include rays that miss, rays along the axes and along cell edges
    // (ties at every step) and a perspective camera, whose rays in a packet differ in
    // direction.
    const Grid grid =
        test::makeGrid({19, 17, 13}, {1, 0.8, 1.5}, {3, -2, 7}, [](int i, int j, int k) {
            return 0.5 + 0.5 * std::sin(0.6 * i + 0.35 * j) * std::cos(0.45 * k + 0.2 * i);
        });
    const TransferFunction translucent = TransferFunction::fromSigma({{0.2, 0.0, 0.0, 0.0, 0.0},
                                                                      {0.5, 0.9, 0.2, 0.1, 0.2},
                                                                      {0.5, 0.2, 0.9, 0.1, 0.05},
                                                                      {0.9, 0.1, 0.6, 1.0, 0.3}});
    const TransferFunction opaque = TransferFunction::fromSigma(
        {{0.0, 0.2, 0.3, 0.9, 0.6}, {0.5, 0.9, 0.6, 0.1, 1.8}, {1.0, 1.0, 1.0, 1.0, 3.0}});
    for (const TransferFunction* tf : {&translucent, &opaque}) {
        const Scene scene = test::makeScene(grid, *tf, 29, 29);
        for (const dense_test::View& v : dense_test::views(scene.grid, 29))
            for (const dense_test::PacketModel& m : dense_test::packetModels())
                for (double step : m.steps)
                    for (int lanes : {4, raycast::detail::kPacketRays}) {
                        // Each instruction set this CPU has: AVX2 (4 lanes) and AVX-512 (8).
                        raycast::detail::limitPacketLanes(lanes);
                        INFO(v.name << " " << algorithmName(m.model) << " step " << step
                                    << (tf == &opaque ? " opaque" : " translucent") << " lanes "
                                    << raycast::detail::packetLanes());
                        const dense_test::PacketPair r =
                            dense_test::renderPacketPair(scene, v.camera, m.model, step);
                        CHECK(dense_test::maxAlpha(r.one) > 0.2);
                        dense_test::checkSameBits(r.one, r.packets, r.exactOne, r.exactPackets,
                                                  m.stats);
                        if (tf == &opaque && step == 0.0)
                            CHECK(r.packets.stats.at("rays_terminated_early") > 0);
                    }
    }
    raycast::detail::limitPacketLanes(raycast::detail::kPacketRays);
}

TEST_CASE("ray packets skip empty bricks as the one-ray loop does, and go through uniform ones",
          "[raycast][dense]") {
    // Empty bricks (σ = 0 below `cut`: the low x, a third or most of the grid): each lane skips
    // them with the one-ray loop's Embree queries and jumps (ray-regular) or gaps (ray-face-
    // data's walk), so the render is that loop's bit for bit — image, float64 opacity, samples,
    // cells and queries — for both lane widths.
    const Grid grid = test::makeGrid({33, 33, 33}, {1, 1, 1}, {0, 0, 0}, [](int i, int j, int k) {
        return i / 40.0 + 0.03 * std::sin(0.9 * j + 0.4 * k + 0.3 * i);
    });
    for (const double cut : {0.3, 0.65}) {
        const TransferFunction tf = TransferFunction::fromSigma({{cut, 0.0, 0.0, 0.0, 0.0},
                                                                 {cut + 0.01, 0.9, 0.5, 0.2, 0.4},
                                                                 {1.0, 0.3, 0.6, 1.0, 0.6}});
        const Scene scene = test::makeScene(grid, tf, 37, 37);
        for (const dense_test::View& v : dense_test::views(scene.grid, 37))
            for (const dense_test::PacketModel& m : dense_test::packetModels())
                for (int lanes : {4, raycast::detail::kPacketRays}) {
                    raycast::detail::limitPacketLanes(lanes);
                    INFO(v.name << " " << algorithmName(m.model) << " empty below " << cut
                                << " lanes " << raycast::detail::packetLanes());
                    const dense_test::PacketPair r =
                        dense_test::renderPacketPair(scene, v.camera, m.model, 0.0);
                    const double empty = 1.0 - r.packets.stats.at("bricks_nonempty") /
                                                   r.packets.stats.at("bricks_total");
                    CHECK(empty > (cut < 0.5 ? 0.15 : 0.5));
                    CHECK(dense_test::maxAlpha(r.one) > 0.2);
                    dense_test::checkSameBits(r.one, r.packets, r.exactOne, r.exactPackets,
                                              m.stats);
                    CHECK(r.packets.stats.at("embree_queries") > 0);
                }
    }
    // Uniform bricks (the constant 0 below x = 12 and the block, σ > 0 there): the packets
    // sample them (ray-regular) or walk their cells (ray-face-data), the one-ray loops take
    // each chord as one segment; equal to rounding. (That ray-face-data's packets equal
    // ray-exact where the field is linear along segments, uniform bricks included, is the
    // step-ramp test above.)
    const Scene uniform = test::makeScene(
        dense_test::stepRampGrid(true),
        TransferFunction::fromSigma(
            {{0.0, 0.2, 0.3, 0.9, 0.02}, {0.5, 0.9, 0.6, 0.1, 0.08}, {1.0, 1.0, 1.0, 1.0, 0.1}}),
        32, 32);
    for (const dense_test::View& v : dense_test::views(uniform.grid, 32))
        for (const dense_test::PacketModel& m : dense_test::packetModels()) {
            INFO(v.name << " " << algorithmName(m.model) << " uniform bricks");
            const dense_test::PacketPair r =
                dense_test::renderPacketPair(uniform, v.camera, m.model, 0.0);
            CHECK(dense_test::maxAlpha(r.one) > 0.2);
            CHECK(dense_test::maxRgbaDiff(r.packets, r.one) <= 1e-6);
            REQUIRE(r.exactPackets.size() == r.exactOne.size());
            double worst = 0;
            for (size_t i = 0; i < r.exactOne.size(); ++i)
                worst = std::max(worst, std::abs(r.exactPackets[i] - r.exactOne[i]));
            CHECK(worst <= 1e-12);
            CHECK(r.packets.stats.at("rays_hit") == r.one.stats.at("rays_hit"));
            if (m.model == SegmentModel::Regular) {
                CHECK(r.packets.stats.at("samples") == r.one.stats.at("samples"));
            } else if (raycast::detail::packetLanes() > 0) {
                // The one-ray loop took the chords: fewer segments than the cells walked.
                CHECK(r.one.stats.at("cells_visited") < 0.9 * r.packets.stats.at("cells_visited"));
            }
        }
}
