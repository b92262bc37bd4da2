#pragma once
/// \file datasets.h
/// What the workbench offers to render (docs/serve.md): the scenes of a folder, the volume files
/// of the data folders, and the volumes users uploaded (stored by content hash under the
/// server's own folder; no client-supplied name ever becomes a path). Loaded volumes are kept
/// (LRU by bytes) so that a new view or TF does not read the file again.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/grid.h"
#include "io/scene.h"
#include "io/volume_io.h"

namespace dvrx::serve {

enum class DatasetKind { Scene, Volume, Upload };
const char* datasetKindName(DatasetKind k);

struct Dataset {
    std::string id; ///< "scene:demo", "volume:neghip_64x64x64_uint8", "upload:<hash prefix>"
    std::string name;
    DatasetKind kind = DatasetKind::Scene;
    std::string description;
    std::filesystem::path
        scenePath;        ///< what parseScene gets as the path (messages, relative paths)
    nlohmann::json scene; ///< the scene JSON the server runs (volumes: a default TF)
    std::string version;  ///< changes when the file on disk changes (cache keys)
};

/// An upload refused: the CLI's one-line error, and the field.
struct UploadError {
    std::string message, field;
};

class Datasets {
public:
    /// Scan `sceneDir` (*.json), every folder of `dataDirs` (volume files; a .raw needs its
    /// NAME.json sidecar) and `workDir`/uploads (earlier uploads).
    Datasets(const std::filesystem::path& sceneDir,
             const std::vector<std::filesystem::path>& dataDirs,
             const std::filesystem::path& workDir, ResourceLimits limits, int64_t gridCacheBytes);

    std::vector<Dataset> list() const;
    std::optional<Dataset> find(const std::string& id) const;

    /// Parse the dataset's scene with `patch` merged over its top-level keys and the overrides
    /// applied; the volume comes from the grid cache when it was read before. Throws InputError.
    Scene load(const Dataset& d, const nlohmann::json& patch, const SceneOverrides& overrides);

    /// Store an upload: `ext` one of uploadExtensions(), the bytes, and for a raw file its
    /// sidecar. Read by the CLI's readers before it is kept. `clientName` (sanitised) is only
    /// shown in messages. Returns the dataset, or the error (nothing is kept then).
    std::variant<Dataset, UploadError>
    addUpload(const std::string& clientName, const std::string& bytes, const std::string& sidecar);

    /// The accepted extension of a client's file name (".raw", ".raw.gz", ".nrrd", ".mha",
    /// ".nii", ".nii.gz", ".vtk"), or "" when it has none of them.
    static std::string uploadExtension(const std::string& clientName);
    /// A client's file name made safe to show: its last component, printable ASCII, ≤ 80 chars.
    static std::string displayName(const std::string& clientName);

    const ResourceLimits& limits() const { return m_limits; }

private:
    void scanScenes(const std::filesystem::path& dir);
    void scanData(const std::filesystem::path& dir);
    void scanUploads();
    Dataset volumeDataset(const std::string& id, const std::string& name,
                          const std::filesystem::path& file, DatasetKind kind) const;
    Grid cachedGrid(const nlohmann::json& volume, const std::string& version,
                    const std::function<Grid()>& read);

    std::filesystem::path m_uploadDir;
    ResourceLimits m_limits;
    mutable std::mutex m_mutex;
    std::map<std::string, Dataset> m_datasets;
    std::vector<std::string> m_order; ///< ids in listing order

    // Loaded grids, most recently used first.
    std::mutex m_gridMutex;
    struct CachedGrid {
        std::string key;
        std::shared_ptr<const Grid> grid;
    };
    std::list<CachedGrid> m_grids;
    int64_t m_gridBytes = 0, m_gridCacheBytes = 0;
};

} // namespace dvrx::serve
