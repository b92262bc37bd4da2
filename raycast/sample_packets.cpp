// ray-regular's dense loop over packets of rays (RayCaster::tracePacket): kPacketRays rays side
// by side in the lanes of AVX2 vectors, each lane the samples of its own ray with the operations
// of denseSamplePairs (sample_pairs.cpp) in the same order, so each lane's result is that loop's
// for its ray bit for bit. Vectors are GCC's vector extensions (GCC and clang), compiled for
// AVX2 in the functions marked DVRX_AVX2 only and chosen at run time (docs/raycast.md, "Ray
// packets"); every header is included before them, so no inline function of a header is
// compiled for AVX2 here. In its own translation unit outside the unity batch, like
// sample_pairs.cpp.
#include "raycast/sample_packets.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cstring>
#include <utility>

#include <immintrin.h>

#include "core/algorithm.h"
#include "core/segment.h"
#include "core/segment_models.h"
#include "raycast/brick_map.h"
#include "raycast/sample_cells.h"
#include "raycast/sample_pairs.h"

namespace dvrx::raycast::detail {

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))

namespace {

#define DVRX_PK_KERNEL "raycast/sample_packets_kernel.inc"
#include "raycast/packet_isas.inc"
#undef DVRX_PK_KERNEL

/// The lanes this CPU runs: 8 with AVX-512 (F and DQ), 4 with AVX2, else 0.
int detectLanes() {
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq"))
        return 8;
    return __builtin_cpu_supports("avx2") ? 4 : 0;
}

std::atomic<int> g_laneLimit{kPacketRays};

} // namespace

int packetLanes() {
    static const int lanes = detectLanes();
    return std::min(lanes, g_laneLimit.load(std::memory_order_relaxed));
}

void limitPacketLanes(int lanes) {
    g_laneLimit.store(lanes, std::memory_order_relaxed);
}

void denseSamplePacket(const Grid& grid, const TransferFunction& tf, const BrickMap* bricks,
                       const PacketRay* rays, int n, bool earlyExit, CasterRayResult* out) {
    const int lanes = packetLanes();
    if (lanes == 8 && n > 4) {
        avx512::packet(grid, tf, bricks, rays, n, earlyExit, out);
        return;
    }
    if (lanes >= 4) {
        for (int i = 0; i < n; i += 4)
            avx2::packet(grid, tf, bricks, rays + i, std::min(4, n - i), earlyExit, out + i);
        return;
    }
    for (int l = 0; l < n; ++l)
        out[l] = denseSamplePairs(grid, tf, rays[l].o, rays[l].d, rays[l].planes, earlyExit);
}

#else

int packetLanes() {
    return 0;
}

void limitPacketLanes(int) {}

void denseSamplePacket(const Grid& grid, const TransferFunction& tf, const BrickMap*,
                       const PacketRay* rays, int n, bool earlyExit, CasterRayResult* out) {
    for (int l = 0; l < n; ++l)
        out[l] = denseSamplePairs(grid, tf, rays[l].o, rays[l].d, rays[l].planes, earlyExit);
}

#endif

} // namespace dvrx::raycast::detail
