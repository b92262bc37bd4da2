#pragma once
// Helpers shared by the tests of every part: paths to the repo, the shared data and the built
// binary, a scratch folder, running the dvrx binary, grids from a function. Links dvrx::core
// only; test_scene.h (io and above) and test_registry.h (renderers and above) add the rest.

#include <filesystem>
#include <functional>
#include <string>

#include "core/grid.h"
#include "core/transfer_function.h"

namespace dvrx::test {

std::filesystem::path sourceDir();
/// ../shared/data, or "" when it is not there (tests that need it then SKIP via SUCCEED+return).
std::filesystem::path sharedData();
bool haveSharedData();
std::filesystem::path dvrxBinary();
/// A fresh empty folder under the system temp dir, unique per call.
std::filesystem::path scratchDir(const std::string& tag);

struct CommandResult {
    int exitCode = -1;
    std::string out; ///< stdout
    std::string err; ///< stderr
};
/// Run `dvrx <args>` through /bin/sh (args are passed as given: quote them yourself).
CommandResult runDvrx(const std::string& args);

void writeText(const std::filesystem::path& p, const std::string& text);
std::string readText(const std::filesystem::path& p);

/// A grid whose vertex (i,j,k) holds fn(i, j, k).
Grid makeGrid(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 origin,
              const std::function<double(int, int, int)>& fn);
} // namespace dvrx::test
