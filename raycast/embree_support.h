#pragma once
/// \file embree_support.h
/// The Embree plumbing shared by the ray caster's two BVHs (brick_map.h, face_mesh.h; internal
/// to raycast/): one device setup with the error callback registered once, and one way to fill
/// a single-ray query from the float64 ray.

#include <embree3/rtcore.h>
#include <glm/glm.hpp>

namespace dvrx::raycast {

/// A new Embree device that reports errors on stderr. Default configuration: no "threads=",
/// which would install a process-wide TBB limit. Never null (checked); the caller releases it.
RTCDevice newEmbreeDevice();

/// A single-ray query from `o` along `d` (float32 copies of the float64 ray, which the callers'
/// callbacks keep for the exact decisions) over [tNear, tFar], all masks on, no hit yet.
RTCRayHit embreeRayHit(glm::dvec3 o, glm::dvec3 d, float tNear, float tFar);

} // namespace dvrx::raycast
