#pragma once
/// \file core_json.h
/// JSON forms of the core types, for EXR headers, reports and `--json` (core/ itself does not
/// link a JSON library).

#include <nlohmann/json.hpp>

#include "core/camera.h"
#include "core/transfer_function.h"

namespace dvrx {

/// Everything needed to reproduce the camera: projection, eye, center, true up, width or
/// fov_y, image size.
nlohmann::json toJson(const Camera& camera);

/// {"points": [[v, r, g, b, σ], ...]} — the scene form of SPEC §9.
nlohmann::json toJson(const TransferFunction& tf);

} // namespace dvrx
