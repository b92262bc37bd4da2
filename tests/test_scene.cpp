#include "tests/test_scene.h"

#include "tests/test_support.h"

namespace dvrx::test {

Scene makeScene(Grid grid, TransferFunction tf, int w, int h) {
    Scene s;
    s.grid = std::move(grid);
    s.tf = std::move(tf);
    s.width = w;
    s.height = h;
    return s;
}

void writeSweepScene(const std::filesystem::path& dir) {
    const nlohmann::json scene = {
        {"volume", {{"generator", "marschner-lobb"}, {"dims", {10, 9, 8}}}},
        {"transfer_function",
         {{"points",
           {{0.0, 0.2, 0.4, 1.0, 0.0}, {0.5, 1.0, 0.6, 0.2, 1.5}, {1.0, 1.0, 1.0, 1.0, 3.0}}}}},
        {"camera", {{"azimuth", 30}, {"elevation", 20}}},
        {"image", {{"width", 16}, {"height", 16}}},
        {"compare", {{"a", "proj-face-data"}, {"b", "ray-face-data"}}}};
    writeText(dir / "scene.json", scene.dump(2));
}

nlohmann::json fiftyItemSweep() {
    return {{"name", "fifty"},
            {"defaults", {{"size", "16x16"}}},
            {"product",
             {{"scenes", {"scene.json"}},
              {"views", {"0,0", "10,0", "20,5", "30,10", "40,20", "45,35.26", "90,0"}},
              {"thresholds", {0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 0.9}}}},
            {"items", {{{"scene", "no-such-scene.json"}, {"view", "0,0"}}}}};
}

} // namespace dvrx::test
