// ray-face-data's image render over packets of rays (RayCaster::render): packetLanes() rays side
// by side in the lanes of AVX2 or AVX-512 vectors, each lane its own ray's cell walk and
// segments with the operations of CellWalk::forEachCell and RayCaster::traceDataImage in the
// same order, so each lane's result is that loop's for its ray bit for bit where no brick is
// uniform (docs/raycast.md, "Sixth round: ray-face-data in packets"). Vectors are GCC's vector
// extensions, compiled for AVX2 or AVX-512 in the functions of face_packets_kernel.inc only and
// chosen at run time, as in sample_packets.cpp; every header is included before them. Its own
// translation unit, outside the unity batch, with -ffp-contract=off (no fused multiply-adds: the
// scalar loop's bits).
#include "raycast/face_packets.h"

#include <algorithm>
#include <array>
#include <bit>
#include <optional>

#include <immintrin.h>

#include "core/segment.h"
#include "core/segment_models.h"
#include "raycast/cell_walk.h"
#include "raycast/infinity.h"
#include "raycast/sample_packets.h"

namespace dvrx::raycast::detail {

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))

namespace {

#define DVRX_PK_KERNEL "raycast/face_packets_kernel.inc"
#include "raycast/packet_isas.inc"
#undef DVRX_PK_KERNEL

} // namespace

bool faceDataPacketsFit(const Grid& grid) {
    return packetLanes() > 0 && grid.values().size() < (size_t(1) << 31);
}

void faceDataPackets(const FaceDataScene& scene, const glm::dvec3* origins, const glm::dvec3* dirs,
                     int n, CasterRayResult* out) {
    if (packetLanes() == 8)
        avx512::packets(scene, origins, dirs, n, out);
    else
        avx2::packets(scene, origins, dirs, n, out);
}

#else

bool faceDataPacketsFit(const Grid&) {
    return false;
}

void faceDataPackets(const FaceDataScene&, const glm::dvec3*, const glm::dvec3*, int,
                     CasterRayResult*) {}

#endif

} // namespace dvrx::raycast::detail
