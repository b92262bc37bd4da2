#pragma once
/// \file reproduction.h
/// The EXR header attributes that record what is needed to reproduce a run (SPEC §7): dvrx
/// version, algorithm and parameters, volume source and its SHA-256, dims, spacing, origin, TF,
/// camera, stopping condition (threshold and kind), thread count, timings. All are strings
/// named "dvrx:<key>"; JSON where the value is structured. docs/outputs.md lists them.

#include <map>
#include <string>

#include "core/algorithm.h"
#include "core/camera.h"
#include "core/layered_image.h"
#include "io/scene.h"

namespace dvrx {

/// Version string of this build ("0.1.0").
const char* dvrxVersion();

/// Attributes describing the scene, camera and volume (shared by render and compare).
void addSceneAttributes(LayeredImage& image, const Scene& scene, const Camera& camera);

/// Attributes describing one algorithm run. `role` is "" for a single render, or "a"/"b" in a
/// comparison (keys then read "dvrx:a.algorithm", ...).
void addRunAttributes(LayeredImage& image, const std::string& role, const std::string& algorithm,
                      const RenderOptions& options, const RenderResult& result);

/// A word quoted for a POSIX shell when it needs it (the reproducing command lines).
std::string shellQuote(const std::string& s);

/// The command line as typed, for "dvrx:command".
void addCommandAttribute(LayeredImage& image, int argc, char** argv);

} // namespace dvrx
