#pragma once
// ray-regular's dense loop over packets of rays: sample_packets.cpp. Internal to raycast/.

#include <glm/glm.hpp>

#include "core/grid.h"
#include "core/regular_samples.h"
#include "core/transfer_function.h"
#include "raycast/brick_map.h"
#include "raycast/ray_caster.h"

namespace dvrx::raycast::detail {

/// The most rays a packet holds: the lanes of an AVX-512 vector of doubles.
inline constexpr int kPacketRays = 8;

/// One ray of a packet: o relative to the grid's origin, unit d, and its samples (at least one
/// sample's planes; a ray without samples is an inactive lane).
struct PacketRay {
    glm::dvec3 o{0.0}, d{0.0};
    RegularSamples planes;
    double eps = 0; ///< the chord's tie tolerance (RayChord::eps), for the bricks' queries
};

/// The rays this CPU traces at once in vector lanes: 8 with AVX-512 (F, DQ), 4 with AVX2, 0
/// without (denseSamplePacket then traces them one by one with denseSamplePairs); at most the
/// limit set by limitPacketLanes.
int packetLanes();
/// Use at most `lanes` lanes from now on (tests of the narrower sets; kPacketRays: all).
void limitPacketLanes(int lanes);

/// ray-regular along n ≤ kPacketRays rays, all with the same step, in the lanes of
/// packetLanes()-wide vectors. Without `bricks` (null: none is empty) out[l] is
/// denseSamplePairs(grid, tf, rays[l].o, rays[l].d, rays[l].planes, earlyExit) bit for bit;
/// with them each lane skips empty bricks as RayCaster::traceSamples does (the same samples,
/// the same Embree queries) and samples uniform bricks like the others.
void denseSamplePacket(const Grid& grid, const TransferFunction& tf, const BrickMap* bricks,
                       const PacketRay* rays, int n, bool earlyExit, CasterRayResult* out);

} // namespace dvrx::raycast::detail
