#pragma once
/// \file requests.h
/// The bodies of POST /api/jobs and POST /api/preview (docs/serve.md) turned into what the
/// library takes: the scene as run (the dataset's scene with the body's TF and the CLI's
/// overrides), the CompareRequest, and the cache key. Every bad value is an InputError naming
/// the body's key, as the CLI names its option.

#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "crossval/comparison.h"
#include "io/scene.h"
#include "serve/datasets.h"

namespace dvrx::serve {

struct JobSpec {
    Dataset dataset;
    std::shared_ptr<const Scene> scene;
    crossval::CompareRequest compare; ///< a, b, options (threads, metrics, scene's threshold/step)
    std::string key;                  ///< same scene as run, algorithms and parameters: same key
    bool crossval = false;            ///< also cross-validate every reciprocal pair (SPEC §5)
};

/// Parse a POST /api/jobs body and load its scene (the volume through the datasets' cache).
/// Throws InputError: an unknown key, dataset or algorithm, a bad size, view, threshold, step,
/// projection, metrics list, thread count, or any error of the scene as patched.
JobSpec parseJob(const nlohmann::json& body, Datasets& datasets);

struct PreviewSpec {
    Dataset dataset;
    std::shared_ptr<const Scene> scene;
    std::string algo;
    RenderOptions options;
};

/// The same for POST /api/preview: one `algo` (default ray-face-color), at most 128×128 pixels.
PreviewSpec parsePreview(const nlohmann::json& body, Datasets& datasets);

/// The scene JSON with volume.file made absolute (for the reproducing scene file) or reduced to
/// its file name (for the page: no server path is shown).
nlohmann::json sceneWithVolumePath(const Scene& scene, bool absolute);

} // namespace dvrx::serve
