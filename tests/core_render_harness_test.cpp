// The render harness (core/render_harness.h): renderTiles visits every pixel exactly once
// whatever the image size and thread count, sums the tiles' counters, reports every pixel to
// the progress, and stops on a cancelled token (before the first tile, or between tiles) by
// throwing Cancelled.

#include <atomic>
#include <vector>

#include <catch2/catch.hpp>

#include "core/algorithm.h"
#include "core/progress.h"
#include "core/render_harness.h"

using namespace dvrx;

namespace {

int64_t tileCount(int width, int height, int tileSize) {
    if (width <= 0 || height <= 0)
        return 0;
    return int64_t((width + tileSize - 1) / tileSize) * ((height + tileSize - 1) / tileSize);
}

/// A tile's scratch that remembers whether another tile used it before.
struct CountingScratch {
    int uses = 0;
};

} // namespace

TEST_CASE("throwIfCancelled follows the token", "[core][harness]") {
    RenderOptions opt;
    CHECK_NOTHROW(throwIfCancelled(opt)); // no token
    CancelToken token;
    opt.cancel = &token;
    CHECK_NOTHROW(throwIfCancelled(opt));
    token.cancel();
    CHECK(token.cancelled());
    CHECK_THROWS_AS(throwIfCancelled(opt), Cancelled);
    token.reset();
    CHECK_NOTHROW(throwIfCancelled(opt));
}

TEST_CASE("renderTiles covers every pixel once, sums counters and reports progress",
          "[core][harness]") {
    struct Size {
        int w, h;
    };
    const Size sizes[] = {{37, 5}, {1, 1}, {0, 7}, {7, 0}, {0, 0}, {16, 16}, {33, 17}, {5, 64}};
    for (const Size sz : sizes)
        for (const int tileSize : {16, 5, 1})
            for (const int threads : {1, 2, 4}) {
                INFO(sz.w << "x" << sz.h << ", tiles " << tileSize << ", " << threads
                          << " threads");
                const size_t pixels = size_t(std::max(0, sz.w)) * size_t(std::max(0, sz.h));
                std::vector<std::atomic<int>> visits(pixels);
                std::atomic<int64_t> scratches{0};
                std::atomic<int> reused{0};
                Progress progress("", 1, false);
                RenderOptions opt;
                opt.threads = threads;
                opt.progress = &progress;
                const auto counts = renderTiles<3>(
                    sz.w, sz.h, tileSize, opt,
                    [&] {
                        ++scratches;
                        return CountingScratch{};
                    },
                    [&](const Tile& tile, CountingScratch& scratch,
                        std::array<int64_t, 3>& tileCounts) {
                        if (scratch.uses++ != 0)
                            ++reused;
                        // Counters are zero on entry.
                        if (tileCounts != std::array<int64_t, 3>{})
                            ++reused;
                        for (int y = tile.y0; y < tile.y1; ++y)
                            for (int x = tile.x0; x < tile.x1; ++x) {
                                ++visits[size_t(y) * size_t(sz.w) + size_t(x)];
                                ++tileCounts[0];
                                tileCounts[2] += x + y;
                            }
                        tileCounts[1] = 1;
                    });
                int64_t wrong = 0, coordSum = 0;
                for (int y = 0; y < sz.h; ++y)
                    for (int x = 0; x < sz.w; ++x) {
                        wrong += visits[size_t(y) * size_t(sz.w) + size_t(x)] != 1 ? 1 : 0;
                        coordSum += x + y;
                    }
                CHECK(wrong == 0);
                CHECK(reused == 0); // every tile gets a fresh scratch and zeroed counters
                CHECK(counts[0] == int64_t(pixels));
                CHECK(counts[1] == tileCount(sz.w, sz.h, tileSize));
                CHECK(counts[2] == coordSum);
                CHECK(scratches == tileCount(sz.w, sz.h, tileSize));
                CHECK(progress.count() == int64_t(pixels));
            }
}

TEST_CASE("renderTiles without scratch", "[core][harness]") {
    RenderOptions opt;
    opt.threads = 2;
    const auto counts = renderTiles<1>(20, 9, 4, opt, [](const Tile& t, std::array<int64_t, 1>& c) {
        c[0] = int64_t(t.x1 - t.x0) * (t.y1 - t.y0);
    });
    CHECK(counts[0] == 20 * 9);
}

TEST_CASE("a token cancelled before renderTiles runs no tile", "[core][harness]") {
    for (const int threads : {1, 2, 4})
        for (const int w : {37, 0}) {
            INFO(threads << " threads, width " << w);
            CancelToken token;
            token.cancel();
            Progress progress("", 1, false);
            RenderOptions opt;
            opt.threads = threads;
            opt.progress = &progress;
            opt.cancel = &token;
            std::atomic<int> scratches{0}, tiles{0};
            // Also an empty image: a cancelled render never returns a result.
            CHECK_THROWS_AS(renderTiles<1>(
                                w, 5, 16, opt, [&] { return ++scratches; },
                                [&](const Tile&, int&, std::array<int64_t, 1>&) { ++tiles; }),
                            Cancelled);
            CHECK(scratches == 0);
            CHECK(tiles == 0);
            CHECK(progress.count() == 0);
        }
}

TEST_CASE("a token cancelled inside a tile skips the remaining tiles", "[core][harness]") {
    const int width = 160, height = 160, tileSize = 16; // 100 tiles
    const int64_t total = tileCount(width, height, tileSize);
    for (const int threads : {1, 2, 4}) {
        INFO(threads << " threads");
        CancelToken token;
        Progress progress("", 1, false);
        RenderOptions opt;
        opt.threads = threads;
        opt.progress = &progress;
        opt.cancel = &token;
        std::atomic<int64_t> tiles{0};
        // The first tile to finish cancels: the tiles already running finish, no new one starts.
        CHECK_THROWS_AS(renderTiles<1>(width, height, tileSize, opt,
                                       [&](const Tile&, std::array<int64_t, 1>&) {
                                           if (++tiles == 1)
                                               token.cancel();
                                       }),
                        Cancelled);
        CHECK(tiles >= 1);
        CHECK(tiles < total);
        if (threads == 1)
            CHECK(tiles == 1); // one thread: the cancelling tile is the only one
        CHECK(progress.count() == tiles * tileSize * tileSize);
    }
}

TEST_CASE("a token cancelled in the last tile still throws Cancelled", "[core][harness]") {
    // One thread: tiles run in row-major order, so the bottom-right tile is the last; every
    // tile ran, but the cancel reached the render (a tile may stop early when it reads the
    // token, so a render a cancel reached is never returned).
    CancelToken token;
    Progress progress("", 1, false);
    RenderOptions opt;
    opt.threads = 1;
    opt.progress = &progress;
    opt.cancel = &token;
    const int width = 37, height = 21;
    std::atomic<int64_t> tiles{0};
    CHECK_THROWS_AS(renderTiles<1>(width, height, 16, opt,
                                   [&](const Tile& t, std::array<int64_t, 1>&) {
                                       ++tiles;
                                       if (t.x1 == width && t.y1 == height)
                                           token.cancel();
                                   }),
                    Cancelled);
    CHECK(tiles == tileCount(width, height, 16));
    CHECK(progress.count() == width * height);
}
