#include "core/parallel.h"

#include <cstdint>
#include <thread>

#include <tbb/blocked_range.h>
#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

// Debian's TBB is not built for ThreadSanitizer, so TSan cannot see TBB hand work to its
// threads and collect it back: mark those two edges by hand (docs/testing.md).
#if defined(__SANITIZE_THREAD__)
#include <sanitizer/tsan_interface.h>
#define DVRX_TSAN_RELEASE(p) __tsan_release(p)
#define DVRX_TSAN_ACQUIRE(p) __tsan_acquire(p)
#else
#define DVRX_TSAN_RELEASE(p) ((void)(p))
#define DVRX_TSAN_ACQUIRE(p) ((void)(p))
#endif

namespace dvrx {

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
    tbb::task_arena arena(n);
    int handOver = 0, collect = 0; // addresses that carry the TSan happens-before edges
    DVRX_TSAN_RELEASE(&handOver);
    arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range2d<int>(0, tilesY, 1, 0, tilesX, 1),
                          [&](const tbb::blocked_range2d<int>& r) {
                              DVRX_TSAN_ACQUIRE(&handOver);
                              for (int ty = r.rows().begin(); ty < r.rows().end(); ++ty)
                                  for (int tx = r.cols().begin(); tx < r.cols().end(); ++tx)
                                      runTile(tx, ty);
                              DVRX_TSAN_RELEASE(&collect);
                          });
    });
    DVRX_TSAN_ACQUIRE(&collect);
}

void parallelFor(int64_t n, int threads, const std::function<void(int64_t)>& fn) {
    const int nt = resolveThreads(threads);
    if (nt == 1) {
        for (int64_t i = 0; i < n; ++i)
            fn(i);
        return;
    }
    tbb::task_arena arena(nt);
    int handOver = 0, collect = 0;
    DVRX_TSAN_RELEASE(&handOver);
    arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<int64_t>(0, n), [&](const tbb::blocked_range<int64_t>& r) {
            DVRX_TSAN_ACQUIRE(&handOver);
            for (int64_t i = r.begin(); i < r.end(); ++i)
                fn(i);
            DVRX_TSAN_RELEASE(&collect);
        });
    });
    DVRX_TSAN_ACQUIRE(&collect);
}

} // namespace dvrx
