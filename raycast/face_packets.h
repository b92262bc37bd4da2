#pragma once
// ray-face-data's image render over packets of rays: face_packets.cpp. Internal to raycast/.

#include <glm/glm.hpp>

#include "core/cell_count.h"
#include "core/grid.h"
#include "core/lanes.h"
#include "core/transfer_function.h"
#include "raycast/brick_map.h"
#include "raycast/ray_caster.h"

namespace dvrx::raycast::detail {

/// What the face-data packets read: the grid and its walk box, the bricks the walks skip
/// (null: none is empty), the TF with its lanes' piece table, and whether rays stop once
/// opaque.
struct FaceDataScene {
    const Grid* grid = nullptr;
    const WalkBox* box = nullptr;
    const BrickMap* skip = nullptr;
    const TransferFunction* tf = nullptr;
    const dvrx::detail::DataPieceLanes* pieces = nullptr;
    bool earlyExit = true;
};

/// Whether faceDataPackets runs on this grid and CPU: packetLanes() > 0 (AVX2 or AVX-512) and
/// every float of the grid has a 32-bit index (the corners are gathered).
bool faceDataPacketsFit(const Grid& grid);

/// ray-face-data's image along n rays (origins relative to the grid's origin, unit
/// directions), streamed through the lanes of packetLanes()-wide vectors: a lane takes the
/// next ray as soon as its own is done. Where no brick is uniform, out[i] is
/// RayCaster::traceDataImage's result for ray i bit for bit: colour, opacity, cells visited,
/// early stop and Embree queries. Each lane walks its cells with CellWalk's operations in its
/// order (the common step — no tie, not the last cell, the cell read off the planes — in the
/// vectors, every other step in CellWalk's own stepIn), and its segments go to core/lanes.h
/// side by side with the other lanes'. Uniform bricks are walked cell by cell like the others
/// (traceDataImage takes each chord through one as one segment, which costs the lanes more
/// than the cells: an exact constant segment either way, equal to rounding).
void faceDataPackets(const FaceDataScene& scene, const glm::dvec3* origins, const glm::dvec3* dirs,
                     int n, CasterRayResult* out);

} // namespace dvrx::raycast::detail
