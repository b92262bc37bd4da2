#include "core/parallel.h"

#include <cstdint>
#include <thread>

#include <tbb/blocked_range.h>
#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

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
    arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range2d<int>(0, tilesY, 1, 0, tilesX, 1),
                          [&](const tbb::blocked_range2d<int>& r) {
                              for (int ty = r.rows().begin(); ty < r.rows().end(); ++ty)
                                  for (int tx = r.cols().begin(); tx < r.cols().end(); ++tx)
                                      runTile(tx, ty);
                          });
    });
}

void parallelFor(int64_t n, int threads, const std::function<void(int64_t)>& fn) {
    const int nt = resolveThreads(threads);
    if (nt == 1) {
        for (int64_t i = 0; i < n; ++i)
            fn(i);
        return;
    }
    tbb::task_arena arena(nt);
    arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<int64_t>(0, n), [&](const tbb::blocked_range<int64_t>& r) {
            for (int64_t i = r.begin(); i < r.end(); ++i)
                fn(i);
        });
    });
}

} // namespace dvrx
