#pragma once
/// \file core_json.h
/// JSON forms of the core types, for EXR headers, reports and `--json` (core/ itself does not
/// link a JSON library).

#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "core/camera.h"
#include "core/transfer_function.h"

namespace dvrx {

/// Everything needed to reproduce the camera: projection, eye, center, true up, width or
/// fov_y, image size.
nlohmann::json toJson(const Camera& camera);

/// {"points": [[v, r, g, b, σ], ...]} — the scene form of SPEC §9.
nlohmann::json toJson(const TransferFunction& tf);

/// A renderer's counters (RenderResult::stats) as a JSON object: a value that is a whole number
/// (cells visited, rays stopped, ...) as a JSON integer, any other as a number, a non-finite
/// one as null — so that `--json` readers get integers for counts (issue 18).
nlohmann::json statsJson(const std::map<std::string, double>& stats);

} // namespace dvrx
