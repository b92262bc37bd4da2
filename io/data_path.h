#pragma once
/// \file data_path.h
/// Where a scene's data files are found (SPEC §9): a relative `volume.file` is looked up next to
/// the scene file, then in each folder of the environment variable DVRX_DATA (colon-separated,
/// empty entries ignored), then in the project's own data folder — the one compiled in
/// (CMake cache variable DVRX_DATA_DIR, by default the source tree's `data/`, which `make data`
/// fills). An absolute path is used as it is. docs/inputs.md "Where data files are found".

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace dvrx {

/// The project's own data folder (DVRX_DATA_DIR at build time); "" when it was configured empty.
std::filesystem::path projectDataDir();

/// The folders searched for a relative data file of the scene at `scenePath`, in order: the
/// scene's folder ("." for a scene without a folder or path), each DVRX_DATA folder, the
/// project's data folder. Read from the environment at each call.
std::vector<std::filesystem::path> dataSearchPath(const std::filesystem::path& scenePath);

/// The first folder of dataSearchPath(scenePath) holding `file` (anything by that name, so that
/// a folder named like a volume still gets the reader's "is a directory"); `file` itself when
/// absolute; nullopt when no folder holds it.
std::optional<std::filesystem::path> findDataFile(const std::filesystem::path& file,
                                                  const std::filesystem::path& scenePath);

/// findDataFile, or InputError(sceneFile, field, file) naming every folder searched and saying
/// that `make data` fetches the datasets the scenes use. An absolute path is returned unchanged
/// (the reader says when it is missing).
std::filesystem::path resolveDataFile(const std::filesystem::path& file,
                                      const std::filesystem::path& scenePath,
                                      const std::string& sceneFile, const std::string& field);

} // namespace dvrx
