#pragma once
/// \file render_harness.h
/// The tile loop every renderer runs (ray-exact, the ray caster, the cell projector): tiles
/// handed out one by one over parallelFor2D, per-tile scratch, per-tile counters merged once
/// per tile, progress reported per tile, and a cancellation token checked before each tile.
/// One loop, so that a cancelled web job or a Ctrl-C stops every algorithm the same way.

#include <array>
#include <atomic>
#include <cstdint>
#include <stdexcept>

#include "core/algorithm.h"
#include "core/parallel.h"
#include "core/progress.h"

namespace dvrx {

/// Asks running renders to stop. Thread-safe; cancel() may come from any thread (a signal
/// handler may call it too: it only stores to a lock-free atomic).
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

/// Throw Cancelled when `opt.cancel` is set and cancelled.
inline void throwIfCancelled(const RenderOptions& opt) {
    if (opt.cancel && opt.cancel->cancelled())
        throw Cancelled();
}

/// Run `tileFn(tile, scratch, counts)` on every tile of a width×height image, `tileSize`²
/// pixels a tile, on opt.threads threads. `makeScratch()` makes one tile's scratch (reused by
/// the tile's pixels). `counts` are the tile's N counters, summed over tiles and returned. After
/// each tile, opt.progress (when set) gets the tile's pixel count. Before each tile the cancel
/// token is read; once it is cancelled the remaining tiles are skipped and Cancelled is thrown
/// when the loop has drained. Per-pixel work must not depend on the tile or thread (1 thread
/// and N threads give the same bits, core/parallel.h).
template <size_t N, class MakeScratch, class TileFn>
std::array<int64_t, N> renderTiles(int width, int height, int tileSize, const RenderOptions& opt,
                                   MakeScratch&& makeScratch, TileFn&& tileFn) {
    std::array<std::atomic<int64_t>, N> totals{};
    std::atomic<bool> stopped{false};
    parallelFor2D(width, height, tileSize, opt.threads, [&](const Tile& tile) {
        if (opt.cancel && opt.cancel->cancelled()) {
            stopped.store(true, std::memory_order_relaxed);
            return;
        }
        auto scratch = makeScratch();
        std::array<int64_t, N> counts{};
        tileFn(tile, scratch, counts);
        for (size_t i = 0; i < N; ++i)
            totals[i].fetch_add(counts[i], std::memory_order_relaxed);
        if (opt.progress)
            opt.progress->add(int64_t(tile.x1 - tile.x0) * (tile.y1 - tile.y0));
    });
    if (stopped.load())
        throw Cancelled();
    std::array<int64_t, N> out{};
    for (size_t i = 0; i < N; ++i)
        out[i] = totals[i].load();
    return out;
}

} // namespace dvrx
