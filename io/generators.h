#pragma once
/// \file generators.h
/// Built-in deterministic volumes (SPEC §9), evaluated at vertices in world coordinates
/// p = origin + (i, j, k)·spacing.
///
///  - corners3: the paper's 3×3×3 example; 0 at vertices (0,0,0) and (2,2,2), 1 elsewhere.
///  - constant {value}
///  - ramp {axis, v0, slope}: v0 + slope·(p_axis − origin_axis) (trilinear is exact)
///  - sphere {radius}: distance from the box centre (radius is kept in the provenance only)
///  - marschner-lobb {fm = 6, alpha = 0.25} on the box mapped to [−1, 1]³
///  - orbital: a smooth stand-in for the HiPIP one-electron orbital (docs/generators.md)
///  - phantom: a 3D Shepp–Logan-style CT phantom (docs/generators.md)
///  - blobs: three Gaussian blobs, the benchmarks' smooth 64³ field (docs/generators.md)

#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json_fwd.hpp>

#include "core/grid.h"
#include "io/volume_io.h"

namespace dvrx {

struct GeneratorInfo {
    std::string name;
    std::string description;
    glm::ivec3 defaultDims;
    std::string params; ///< one-line parameter summary
};

/// Every built-in generator, for `dvrx list`.
const std::vector<GeneratorInfo>& generatorList();

/// Generate a volume. Unknown names, unknown parameter keys, bad dims or bad parameter values
/// throw InputError with fields under `fieldPrefix` ("volume.params.slope").
Grid generateVolume(const std::string& name, std::optional<glm::ivec3> dims,
                    const nlohmann::json& params, std::optional<glm::dvec3> spacing,
                    std::optional<glm::dvec3> origin, const std::string& fieldPrefix = "volume",
                    const ResourceLimits& limits = {});

} // namespace dvrx
