#include "fuzz/fuzz_support.h"

#include <cmath>

#include "core/error.h"

namespace dvrx::fuzz {

namespace {
/// What every loaded grid must satisfy (SPEC §1); a violation aborts, which libFuzzer reports.
void checkGrid(const Grid& g) {
    const glm::ivec3 d = g.dims();
    bool ok = d.x >= 2 && d.y >= 2 && d.z >= 2 && int64_t(g.values().size()) == g.vertexCount() &&
              g.vertexCount() <= smallLimits().maxVoxels;
    for (int a = 0; a < 3; ++a)
        ok = ok && std::isfinite(g.spacing()[a]) && g.spacing()[a] > 0 &&
             std::isfinite(g.origin()[a]);
    for (float v : g.values())
        ok = ok && std::isfinite(v);
    if (!ok)
        std::abort();
}
} // namespace

void loadVolumeBytes(const std::string& name, std::string_view bytes) {
    const std::filesystem::path file = scratchDir() / name;
    writeFile(file, bytes);
    VolumeFileRequest request;
    request.file = file;
    request.limits = smallLimits();
    try {
        checkGrid(loadVolumeFile(request));
    } catch (const InputError&) {
        // the expected answer to bad input
    }
}

} // namespace dvrx::fuzz
