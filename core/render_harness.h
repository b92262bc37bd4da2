#pragma once
/// \file render_harness.h
/// The tile loop every renderer runs (ray-exact, the ray caster, the cell projector): tiles
/// handed out one by one over parallelFor2D, per-tile scratch, per-tile counters merged once
/// per tile, progress reported per tile, and a cancellation token checked before each tile.
/// One loop, so that a cancelled web job or a Ctrl-C stops every algorithm the same way.
///
/// Cost: one std::function call per tile (parallelFor2D's), none per pixel: the tile function
/// is a template argument, called directly. Counters a tile keeps in its own locals and writes
/// to `counts` once at its end stay in registers in the pixel loop.

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <stdexcept>

#include "core/algorithm.h"
#include "core/parallel.h"
#include "core/progress.h"

namespace dvrx {

/// Asks running renders to stop. Thread-safe; cancel() may come from any thread (a signal
/// handler may call it too: it only stores to a lock-free atomic). The owner keeps it alive
/// while any render holds a pointer to it (RenderOptions::cancel).
class CancelToken {
public:
    void cancel() noexcept { m_cancelled.store(true, std::memory_order_relaxed); }
    bool cancelled() const noexcept { return m_cancelled.load(std::memory_order_relaxed); }
    void reset() noexcept { m_cancelled.store(false, std::memory_order_relaxed); }

private:
    std::atomic<bool> m_cancelled{false};
    static_assert(std::atomic<bool>::is_always_lock_free);
};

/// Thrown by a render whose CancelToken was cancelled: the render's result is incomplete and is
/// not returned. Not an input error (front ends report it as "cancelled", exit status 130).
class Cancelled : public std::runtime_error {
public:
    Cancelled() : std::runtime_error("cancelled") {}
};

/// Throw Cancelled when `opt.cancel` is set and cancelled. Renderers call it before and after
/// their expensive phases outside the tile loop (brick maps, BVH builds, coverage masks).
inline void throwIfCancelled(const RenderOptions& opt) {
    if (opt.cancel && opt.cancel->cancelled())
        throw Cancelled();
}

/// Run `tileFn(tile, scratch, counts)` on every tile of a width×height image, `tileSize`²
/// pixels a tile, on opt.threads threads (parallelFor2D: tiles handed out one by one; every
/// pixel lies in exactly one tile; an empty image has no tile). `makeScratch()` makes one
/// tile's scratch, passed by reference and reused by the tile's pixels. `counts` are the
/// tile's N counters, zero on entry; they are summed over the tiles and returned. After each
/// tile, opt.progress (when set) gets the tile's pixel count, so a finished render has added
/// width·height.
///
/// Cancellation (opt.cancel, when set): a token already cancelled at the call throws Cancelled
/// before any tile runs. The token is read again before each tile; once it reads cancelled the
/// remaining tiles are skipped (tiles already running finish) and, when the loop has drained,
/// Cancelled is thrown if the token reads cancelled, so a render never returns an image a
/// cancel reached. A tile function may therefore also stop early when it reads the token
/// cancelled (the projector does, between bricks): its pixels are never returned. An exception
/// from tileFn propagates.
///
/// Per-pixel work must not depend on the tile or thread (1 thread and N threads give the
/// same bits, core/parallel.h); the counters' sums do not depend on them either.
template <size_t N, class MakeScratch, class TileFn>
std::array<int64_t, N> renderTiles(int width, int height, int tileSize, const RenderOptions& opt,
                                   MakeScratch&& makeScratch, TileFn&& tileFn) {
    throwIfCancelled(opt);
    std::array<std::atomic<int64_t>, N> totals{};
    parallelFor2D(width, height, tileSize, opt.threads, [&](const Tile& tile) {
        if (opt.cancel && opt.cancel->cancelled())
            return;
        auto scratch = makeScratch();
        std::array<int64_t, N> counts{};
        tileFn(tile, scratch, counts);
        for (size_t i = 0; i < N; ++i)
            totals[i].fetch_add(counts[i], std::memory_order_relaxed);
        if (opt.progress)
            opt.progress->add(int64_t(tile.x1 - tile.x0) * (tile.y1 - tile.y0));
    });
    throwIfCancelled(opt);
    // parallelFor2D has joined every tile: the relaxed loads see every tile's additions.
    std::array<int64_t, N> out{};
    for (size_t i = 0; i < N; ++i)
        out[i] = totals[i].load(std::memory_order_relaxed);
    return out;
}

/// renderTiles for renderers without per-tile scratch: `tileFn(tile, counts)`.
template <size_t N, class TileFn>
std::array<int64_t, N> renderTiles(int width, int height, int tileSize, const RenderOptions& opt,
                                   TileFn&& tileFn) {
    struct NoScratch {};
    return renderTiles<N>(
        width, height, tileSize, opt, [] { return NoScratch{}; },
        [&](const Tile& tile, NoScratch&, std::array<int64_t, N>& counts) {
            tileFn(tile, counts);
        });
}

} // namespace dvrx
