#include "io/data_path.h"

#include <cstdlib>
#include <system_error>

#include "core/error.h"

#ifndef DVRX_DATA_DIR
#define DVRX_DATA_DIR ""
#endif

namespace dvrx {

namespace fs = std::filesystem;

fs::path projectDataDir() {
    return fs::path(DVRX_DATA_DIR);
}

std::vector<fs::path> dataSearchPath(const fs::path& scenePath) {
    std::vector<fs::path> dirs;
    const fs::path sceneDir = scenePath.parent_path();
    dirs.push_back(sceneDir.empty() ? fs::path(".") : sceneDir);
    // DVRX_DATA: colon-separated like PATH; an empty entry names no folder.
    if (const char* env = std::getenv("DVRX_DATA")) {
        const std::string list = env;
        size_t begin = 0;
        while (begin <= list.size()) {
            const size_t end = std::min(list.find(':', begin), list.size());
            if (end > begin)
                dirs.emplace_back(list.substr(begin, end - begin));
            begin = end + 1;
        }
    }
    if (const fs::path own = projectDataDir(); !own.empty())
        dirs.push_back(own);
    return dirs;
}

std::optional<fs::path> findDataFile(const fs::path& file, const fs::path& scenePath) {
    if (file.is_absolute())
        return file;
    for (const fs::path& dir : dataSearchPath(scenePath)) {
        fs::path candidate = dir == "." ? file : dir / file;
        std::error_code ec;
        if (fs::exists(candidate, ec))
            return candidate;
    }
    return std::nullopt;
}

fs::path resolveDataFile(const fs::path& file, const fs::path& scenePath,
                         const std::string& sceneFile, const std::string& field) {
    if (std::optional<fs::path> found = findDataFile(file, scenePath))
        return *found;
    std::string searched;
    for (const fs::path& dir : dataSearchPath(scenePath))
        searched += (searched.empty() ? "" : ", ") + dir.string();
    const fs::path own = projectDataDir();
    throw InputError(
        sceneFile, field, file.string(),
        "file not found in any data folder (searched " + searched + "): `make data` " +
            (own.empty() ? std::string("in the dvrx source folder") : "fills " + own.string()) +
            " with the datasets the scenes use, or set DVRX_DATA to a folder that "
            "holds the file (docs/inputs.md)");
}

} // namespace dvrx
