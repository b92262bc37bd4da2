#include "core/parallel.h"

#include <cstdint>
#include <thread>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

// Debian's TBB is not built for ThreadSanitizer, so TSan cannot see how TBB hands work to its
// threads and collects it back, and reports TBB's own task pool as racing. Under TSan the same
// contract runs on plain std::threads instead (every synchronisation visible to TSan), so the
// TSan build checks dvrx's own code, which is what it is for (docs/testing.md).
#if defined(__SANITIZE_THREAD__)
#define DVRX_PARALLEL_STD_THREADS 1
#include <atomic>
#include <vector>
#endif

namespace dvrx {

namespace {

/// Run fn(i) for i in [0, n) on `threads` threads; the caller's thread is one of them.
/// `oneByOne`: every index is its own task, handed out as threads free up (image tiles, whose
/// costs differ by orders of magnitude: TBB's default chunks left one thread finishing a
/// large last chunk alone, 0.2–1.8 ms of a 35 ms render, docs/raycast.md); otherwise TBB's
/// auto partitioner (many cheap, even items: bricks, rows).
void runIndexed(int64_t n, int threads, const std::function<void(int64_t)>& fn, bool oneByOne) {
#if defined(DVRX_PARALLEL_STD_THREADS)
    (void)oneByOne; // std::threads take the indices one by one anyway
    std::atomic<int64_t> next{0};
    auto worker = [&] {
        for (int64_t i = next.fetch_add(1); i < n; i = next.fetch_add(1))
            fn(i);
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads && t < n; ++t)
        pool.emplace_back(worker);
    worker();
    for (std::thread& t : pool)
        t.join();
#else
    tbb::task_arena arena(threads);
    arena.execute([&] {
        auto body = [&](const tbb::blocked_range<int64_t>& r) {
            for (int64_t i = r.begin(); i < r.end(); ++i)
                fn(i);
        };
        if (oneByOne)
            tbb::parallel_for(tbb::blocked_range<int64_t>(0, n, 1), body,
                              tbb::simple_partitioner());
        else
            tbb::parallel_for(tbb::blocked_range<int64_t>(0, n), body);
    });
#endif
}

} // namespace

int resolveThreads(int threads) {
    if (threads > 0)
        return threads;
    const int hw = int(std::thread::hardware_concurrency());
    return hw > 0 ? hw : 1;
}

void parallelFor2D(int width, int height, int tileSize, int threads,
                   const std::function<void(const Tile&)>& fn) {
    if (width <= 0 || height <= 0)
        return;
    const int tilesX = (width + tileSize - 1) / tileSize;
    const int tilesY = (height + tileSize - 1) / tileSize;
    auto runTile = [&](int tx, int ty) {
        Tile t{tx * tileSize, ty * tileSize, 0, 0};
        t.x1 = std::min(width, t.x0 + tileSize);
        t.y1 = std::min(height, t.y0 + tileSize);
        fn(t);
    };
    const int n = resolveThreads(threads);
    if (n == 1) {
        for (int ty = 0; ty < tilesY; ++ty)
            for (int tx = 0; tx < tilesX; ++tx)
                runTile(tx, ty);
        return;
    }
    // Tiles are handed out in row-major order; each tile is one unit of work.
    runIndexed(
        int64_t(tilesX) * tilesY, n, [&](int64_t i) { runTile(int(i % tilesX), int(i / tilesX)); },
        true);
}

void parallelFor(int64_t n, int threads, const std::function<void(int64_t)>& fn) {
    const int nt = resolveThreads(threads);
    if (nt == 1) {
        for (int64_t i = 0; i < n; ++i)
            fn(i);
        return;
    }
    runIndexed(n, nt, fn, false);
}

} // namespace dvrx
