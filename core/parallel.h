#pragma once
/// \file parallel.h
/// The one parallel primitive of dvrx (STYLE point 9): parallelFor2D over screen tiles on TBB,
/// with an explicit thread count. Work per pixel must not depend on the tile or thread that
/// runs it, so 1 thread and N threads give bit-identical results.

#include <functional>

namespace dvrx {

/// A half-open rectangle of pixels [x0, x1) × [y0, y1).
struct Tile {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

/// Run fn on every tile of a width×height image, tiles of `tileSize`² pixels, with at most
/// `threads` threads (0: all hardware threads). Blocks until every tile is done.
void parallelFor2D(int width, int height, int tileSize, int threads,
                   const std::function<void(const Tile&)>& fn);

/// Run fn(i) for i in [0, n) with at most `threads` threads.
void parallelFor(int64_t n, int threads, const std::function<void(int64_t)>& fn);

/// The thread count a request for `threads` resolves to (0 → hardware concurrency).
int resolveThreads(int threads);

} // namespace dvrx
