#pragma once
// Test helper for the parts at or above io/: a Scene built in code.

#include "core/grid.h"
#include "core/transfer_function.h"
#include "io/scene.h"

namespace dvrx::test {

/// A scene of grid, TF and a w×h image, everything else at its default.
Scene makeScene(Grid grid, TransferFunction tf, int w, int h);

} // namespace dvrx::test
