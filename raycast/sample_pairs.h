#pragma once
// ray-regular's dense loop: sample_pairs.cpp. Internal to raycast/.

#include <glm/glm.hpp>

#include "core/grid.h"
#include "core/regular_samples.h"
#include "core/transfer_function.h"
#include "raycast/ray_caster.h"

namespace dvrx::raycast::detail {

#if defined(__SSE2__)
/// ray-regular along one ray (o relative to the grid's origin, unit d) where no brick is empty
/// or uniform: the samples of `planes` from the first on, two at a time in SSE2 lanes, the same
/// bits as RayCaster::traceSamples<false>'s one-at-a-time loop.
CasterRayResult denseSamplePairs(const Grid& grid, const TransferFunction& tf, glm::dvec3 o,
                                 glm::dvec3 d, const RegularSamples& planes, bool earlyExit);
#endif

} // namespace dvrx::raycast::detail
