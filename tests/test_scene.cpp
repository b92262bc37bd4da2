#include "tests/test_scene.h"

namespace dvrx::test {

Scene makeScene(Grid grid, TransferFunction tf, int w, int h) {
    Scene s;
    s.grid = std::move(grid);
    s.tf = std::move(tf);
    s.width = w;
    s.height = h;
    return s;
}

} // namespace dvrx::test
