#pragma once
// Test helper for the parts at or above io/: a Scene built in code.

#include <filesystem>

#include <nlohmann/json.hpp>

#include "core/grid.h"
#include "core/transfer_function.h"
#include "io/scene.h"

namespace dvrx::test {

/// A scene of grid, TF and a w×h image, everything else at its default.
Scene makeScene(Grid grid, TransferFunction tf, int w, int h);

/// DIR/scene.json: a small generated volume (marschner-lobb, 10x9x8) at 16x16 whose compare
/// pair is the reciprocal proj-face-data / ray-face-data (the sweep tests' scene).
void writeSweepScene(const std::filesystem::path& dir);

/// A sweep of scene.json (writeSweepScene): 7 views x 7 thresholds at 16x16 (49 items) and one
/// item whose scene does not exist: 50 items, one failing.
nlohmann::json fiftyItemSweep();

} // namespace dvrx::test
