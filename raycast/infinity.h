#pragma once
// +∞ in double, the "no crossing" value of every ray parameter in raycast/.
#include <limits>

namespace dvrx::raycast {
inline constexpr double kInf = std::numeric_limits<double>::infinity();
} // namespace dvrx::raycast
