#include "raycast/ray_exact.h"

#include <stdexcept>

namespace dvrx::raycast {

// Placeholder until the implementation lands (same session); never reached by tests.
RenderResult renderRayExact(const Scene&, const Camera&, const RenderOptions&) {
    throw std::logic_error("ray-exact: not implemented yet");
}

} // namespace dvrx::raycast
