// libFuzzer target: the input is a scene's JSON text, parsed by nlohmann and validated by
// parseScene with small limits. The scene "lives" in the scratch folder next to a small raw
// volume (vol.raw with its sidecar vol.json, 4×4×4 uint8) and a copy of itself (scene.json), so
// file references, relative paths and self-references are exercised. Scenes naming a file
// outside that folder (absolute, or with "..") are skipped: they would read the fuzzing
// machine's files, not test the parser.

#include <cmath>
#include <string>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "fuzz/fuzz_support.h"
#include "io/scene.h"

namespace {

bool namesOutsideFile(const nlohmann::json& j) {
    if (!j.is_object() || !j.contains("volume") || !j["volume"].is_object() ||
        !j["volume"].contains("file") || !j["volume"]["file"].is_string())
        return false;
    const std::string f = j["volume"]["file"].get<std::string>();
    return f.empty() || f[0] == '/' || f.find("..") != std::string::npos;
}

void prepareFolder() {
    static const bool done = [] {
        std::string raw;
        for (int n = 0; n < 64; ++n)
            raw += char(n * 4);
        dvrx::fuzz::writeFile(dvrx::fuzz::scratchDir() / "vol.raw", raw);
        dvrx::fuzz::writeFile(dvrx::fuzz::scratchDir() / "vol.json",
                              R"({"dims": [4, 4, 4], "dtype": "uint8", "spacing": [1, 2, 0.5]})");
        return true;
    }();
    (void)done;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    prepareFolder();
    const auto text = dvrx::fuzz::asText(data, size);
    const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded() || namesOutsideFile(j))
        return 0;
    const auto scenePath = dvrx::fuzz::scratchDir() / "scene.json";
    dvrx::fuzz::writeFile(scenePath, text);
    dvrx::SceneOverrides overrides;
    overrides.limits = dvrx::fuzz::smallLimits();
    try {
        const dvrx::Scene s = dvrx::parseScene(j, scenePath, overrides);
        // What a parsed scene promises the renderers.
        const bool ok = s.width >= 1 && s.height >= 1 &&
                        int64_t(s.width) * s.height <= overrides.limits.maxPixels &&
                        s.render.threshold > 0 && s.render.threshold <= 1 &&
                        s.grid.vertexCount() <= overrides.limits.maxVoxels &&
                        !s.tf.points().empty();
        if (!ok)
            std::abort();
        (void)s.makeCamera();
    } catch (const dvrx::InputError&) {
        // the expected answer to a bad scene
    }
    return 0;
}
