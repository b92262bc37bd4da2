#include "serve/datasets.h"

#include <algorithm>
#include <fstream>
#include <random>
#include <sstream>

#include "core/error.h"
#include "io/sha256.h"

namespace dvrx::serve {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

/// Extensions the volume readers know (io/volume_io.h), longest first so ".raw.gz" wins.
const std::vector<std::string>& volumeExtensions() {
    static const std::vector<std::string> e = {".raw.gz", ".nii.gz", ".raw", ".nrrd", ".nhdr",
                                               ".mha",    ".mhd",    ".nii", ".vtk"};
    return e;
}
/// What an upload may be: single files only (a detached header needs a second file).
const std::vector<std::string>& uploadExtensions() {
    static const std::vector<std::string> e = {".raw.gz", ".nii.gz", ".raw", ".nrrd",
                                               ".mha",    ".nii",    ".vtk"};
    return e;
}

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
    return s;
}

std::string matchExtension(const std::string& name, const std::vector<std::string>& exts) {
    const std::string l = lower(name);
    for (const auto& e : exts)
        if (l.size() > e.size() && l.compare(l.size() - e.size(), e.size(), e) == 0)
            return e;
    return "";
}

std::string stemOf(const std::string& name, const std::string& ext) {
    return name.substr(0, name.size() - ext.size());
}

/// An id made of [A-Za-z0-9._-] only.
std::string idPart(const std::string& s) {
    std::string out;
    for (unsigned char c : s)
        out += std::isalnum(c) || c == '.' || c == '_' || c == '-' ? char(c) : '_';
    return out.empty() ? std::string("_") : out;
}

std::string fileVersion(const fs::path& p) {
    std::error_code ec;
    const auto size = fs::file_size(p, ec);
    const auto time = fs::last_write_time(p, ec);
    return std::to_string(ec ? 0 : size) + ":" +
           std::to_string(ec ? 0 : time.time_since_epoch().count());
}

void writeFile(const fs::path& p, const std::string& bytes) {
    std::ofstream out(p, std::ios::binary);
    out.write(bytes.data(), std::streamsize(bytes.size()));
    if (!out)
        throw std::runtime_error("cannot write " + p.string());
}

std::string readText(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

/// The default scene around a bare volume: a grey ramp over its value range, an oblique view.
json volumeScene(const std::string& name, const fs::path& file) {
    return {{"name", name},
            {"volume", {{"file", file.string()}}},
            {"transfer_function", {{"preset", "grey-ramp"}}},
            {"camera", {{"azimuth", 30}, {"elevation", 20}}}};
}

/// The other file a header names for its data, "" when the data are inside the file: NRRD's
/// "data file:" (or "datafile:") and MetaImage's "ElementDataFile" other than LOCAL. An upload
/// must carry its data: a header naming a path would read a file of the server's.
std::string externalDataReference(const std::string& bytes, const std::string& ext) {
    if (ext != ".nrrd" && ext != ".mha")
        return "";
    std::istringstream in(bytes.substr(0, size_t(1) << 20));
    std::string line;
    while (std::getline(in, line)) {
        if (!line.empty() && line.back() == '\r')
            line.pop_back();
        if (ext == ".nrrd" && line.empty())
            break; // the end of the NRRD header
        const std::string l = lower(line);
        const auto sep = l.find(ext == ".nrrd" ? ':' : '=');
        if (sep == std::string::npos)
            continue;
        std::string key = l.substr(0, sep);
        key.erase(std::remove(key.begin(), key.end(), ' '), key.end());
        std::string value = line.substr(sep + 1);
        value.erase(0, value.find_first_not_of(" \t"));
        if (ext == ".nrrd" && key == "datafile")
            return value.empty() ? std::string("?") : value;
        if (ext == ".mha" && key == "elementdatafile")
            return lower(value) == "local" ? "" : (value.empty() ? std::string("?") : value);
    }
    return "";
}

} // namespace

const char* datasetKindName(DatasetKind k) {
    switch (k) {
    case DatasetKind::Scene:
        return "scene";
    case DatasetKind::Volume:
        return "volume";
    case DatasetKind::Upload:
        return "upload";
    }
    return "?";
}

Datasets::Datasets(const fs::path& sceneDir, const std::vector<fs::path>& dataDirs,
                   const fs::path& workDir, ResourceLimits limits, int64_t gridCacheBytes)
    : m_uploadDir(workDir / "uploads"), m_limits(limits), m_gridCacheBytes(gridCacheBytes) {
    fs::create_directories(m_uploadDir);
    if (!sceneDir.empty())
        scanScenes(sceneDir);
    for (const auto& d : dataDirs)
        scanData(d);
    scanUploads();
}

void Datasets::scanScenes(const fs::path& dir) {
    std::vector<fs::path> files;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec))
        if (e.is_regular_file() && e.path().extension() == ".json")
            files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
        json j;
        try {
            j = json::parse(readText(f));
        } catch (const json::exception&) {
            continue; // not a scene (loadScene would say why)
        }
        if (!j.is_object() || !j.contains("volume"))
            continue;
        Dataset d;
        d.id = "scene:" + idPart(f.stem().string());
        d.name = j.value("name", f.stem().string());
        d.kind = DatasetKind::Scene;
        d.description = j.contains("description") && j["description"].is_string()
                            ? j["description"].get<std::string>()
                            : "";
        d.scenePath = fs::absolute(f);
        d.scene = j;
        d.version = fileVersion(f);
        if (!m_datasets.count(d.id))
            m_order.push_back(d.id);
        m_datasets[d.id] = d;
    }
}

Dataset Datasets::volumeDataset(const std::string& id, const std::string& name,
                                const fs::path& file, DatasetKind kind) const {
    Dataset d;
    d.id = id;
    d.name = name;
    d.kind = kind;
    d.description = kind == DatasetKind::Upload ? "uploaded volume" : "volume file";
    d.scenePath = file;
    d.scene = volumeScene(name, file);
    d.version = fileVersion(file);
    return d;
}

void Datasets::scanData(const fs::path& dir) {
    std::vector<fs::path> files;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec))
        if (e.is_regular_file())
            files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
        const std::string name = f.filename().string();
        const std::string ext = matchExtension(name, volumeExtensions());
        if (ext.empty())
            continue;
        const std::string stem = stemOf(name, ext);
        // A raw file is offered only with its sidecar (dims and dtype).
        if ((ext == ".raw" || ext == ".raw.gz") && !fs::exists(f.parent_path() / (stem + ".json")))
            continue;
        std::string id = "volume:" + idPart(stem);
        for (int n = 2; m_datasets.count(id); ++n)
            id = "volume:" + idPart(stem) + "-" + std::to_string(n);
        m_datasets[id] = volumeDataset(id, stem, fs::absolute(f), DatasetKind::Volume);
        m_order.push_back(id);
    }
}

void Datasets::scanUploads() {
    std::error_code ec;
    std::vector<fs::path> dirs;
    for (const auto& e : fs::directory_iterator(m_uploadDir, ec))
        if (e.is_directory() && e.path().filename().string().front() != '.')
            dirs.push_back(e.path());
    std::sort(dirs.begin(), dirs.end());
    for (const auto& dir : dirs) {
        json meta;
        try {
            meta = json::parse(readText(dir / "meta.json"));
            const std::string ext = meta.at("ext").get<std::string>();
            if (std::find(uploadExtensions().begin(), uploadExtensions().end(), ext) ==
                uploadExtensions().end())
                continue;
            const std::string hash = dir.filename().string();
            const std::string id = "upload:" + hash.substr(0, 16);
            m_datasets[id] = volumeDataset(id, meta.at("name").get<std::string>(),
                                           dir / ("volume" + ext), DatasetKind::Upload);
            m_order.push_back(id);
        } catch (const std::exception&) {
            continue; // an incomplete folder: not offered
        }
    }
}

std::vector<Dataset> Datasets::list() const {
    std::lock_guard lock(m_mutex);
    std::vector<Dataset> out;
    for (const auto& id : m_order)
        out.push_back(m_datasets.at(id));
    return out;
}

std::optional<Dataset> Datasets::find(const std::string& id) const {
    std::lock_guard lock(m_mutex);
    const auto it = m_datasets.find(id);
    if (it == m_datasets.end())
        return std::nullopt;
    return it->second;
}

Grid Datasets::cachedGrid(const json& volume, const std::string& version,
                          const std::function<Grid()>& read) {
    const std::string key =
        volume.dump() + "|" + version + "|" + std::to_string(m_limits.maxVoxels);
    {
        std::lock_guard lock(m_gridMutex);
        for (auto it = m_grids.begin(); it != m_grids.end(); ++it)
            if (it->key == key) {
                m_grids.splice(m_grids.begin(), m_grids, it);
                return *it->grid;
            }
    }
    auto grid = std::make_shared<const Grid>(read());
    const int64_t bytes = grid->vertexCount() * int64_t(sizeof(float));
    std::lock_guard lock(m_gridMutex);
    m_grids.push_front({key, grid});
    m_gridBytes += bytes;
    while (m_grids.size() > 1 && m_gridBytes > m_gridCacheBytes) {
        m_gridBytes -= m_grids.back().grid->vertexCount() * int64_t(sizeof(float));
        m_grids.pop_back();
    }
    return *grid;
}

Scene Datasets::load(const Dataset& d, const json& patch, const SceneOverrides& overrides) {
    json j = d.scene;
    for (const auto& [k, v] : patch.items())
        j[k] = v;
    SceneOverrides o = overrides;
    o.limits = m_limits;
    return parseScene(j, d.scenePath, o,
                      [&](const json& volume, const std::function<Grid()>& read) {
                          return cachedGrid(volume, d.version, read);
                      });
}

std::string Datasets::uploadExtension(const std::string& clientName) {
    return matchExtension(displayName(clientName), uploadExtensions());
}

std::string Datasets::displayName(const std::string& clientName) {
    std::string base = clientName;
    const auto slash = base.find_last_of("/\\");
    if (slash != std::string::npos)
        base = base.substr(slash + 1);
    std::string out;
    for (unsigned char c : base)
        if (c >= 0x20 && c < 0x7f)
            out += char(c);
    if (out.size() > 80)
        out = out.substr(0, 40) + "..." + out.substr(out.size() - 37);
    return out.empty() ? std::string("upload") : out;
}

std::variant<Dataset, UploadError> Datasets::addUpload(const std::string& clientName,
                                                       const std::string& bytes,
                                                       const std::string& sidecar) {
    const std::string shown = displayName(clientName);
    const std::string ext = uploadExtension(clientName);
    if (ext.empty())
        return UploadError{shown + ": volume: unsupported file type (one of .raw + a JSON sidecar, "
                                   ".raw.gz, .nrrd, .mha, .nii, .nii.gz, .vtk)",
                           "volume"};
    const bool raw = ext == ".raw" || ext == ".raw.gz";
    if (raw && sidecar.empty())
        return UploadError{shown + ": sidecar: a raw volume needs its JSON sidecar (dims, dtype)",
                           "sidecar"};
    if (!raw && !sidecar.empty())
        return UploadError{shown + ": sidecar: only a raw volume takes a sidecar", "sidecar"};

    if (const std::string ref = externalDataReference(bytes, ext); !ref.empty()) {
        const std::string key = ext == ".nrrd" ? "data file" : "ElementDataFile";
        return UploadError{shown + ": " + key + " = " + displayName(ref) +
                               ": an upload must hold its data (a header naming another file is "
                               "not taken)",
                           key};
    }

    const std::string hash =
        sha256Hex(bytes.data(), bytes.size()) + sha256Hex(sidecar.data(), sidecar.size());
    const std::string key = sha256Hex(hash.data(), hash.size());
    const std::string id = "upload:" + key.substr(0, 16);

    // Written to a private temporary folder, read there by the CLI's readers, and moved in
    // place only when it reads.
    static std::mutex tmpMutex;
    static std::mt19937_64 rng{std::random_device{}()};
    std::string tmpName;
    {
        std::lock_guard lock(tmpMutex);
        tmpName = ".tmp-" + std::to_string(rng());
    }
    const fs::path tmp = m_uploadDir / tmpName;
    const fs::path file = tmp / ("volume" + ext);
    auto discard = [&] {
        std::error_code ec;
        fs::remove_all(tmp, ec);
    };
    try {
        fs::create_directories(tmp);
        writeFile(file, bytes);
        if (raw)
            writeFile(tmp / "volume.json", sidecar);
        VolumeFileRequest req;
        req.file = file;
        req.limits = m_limits;
        (void)loadVolumeFile(req);
        writeFile(tmp / "meta.json",
                  json{{"name", stemOf(shown, ext)}, {"ext", ext}, {"bytes", bytes.size()}}.dump());
    } catch (const InputError& e) {
        discard();
        // Name the client's file, never the server's folder.
        const std::string where =
            e.file().find("volume.json") != std::string::npos ? shown + " (sidecar)" : shown;
        std::string msg = InputError(where, e.field(), e.value(), e.reason()).message();
        for (const std::string& p : {file.string(), (tmp / "volume.json").string(), tmp.string()})
            for (size_t at; !p.empty() && (at = msg.find(p)) != std::string::npos;)
                msg.replace(at, p.size(), shown);
        return UploadError{msg, e.field()};
    } catch (const std::exception& e) {
        discard();
        return UploadError{shown + ": " + e.what(), "volume"};
    }

    const fs::path dest = m_uploadDir / key;
    std::lock_guard lock(m_mutex);
    std::error_code ec;
    if (fs::exists(dest))
        discard(); // the same bytes were uploaded before
    else
        fs::rename(tmp, dest, ec);
    if (ec) {
        discard();
        return UploadError{shown + ": cannot store the upload: " + ec.message(), "volume"};
    }
    if (!m_datasets.count(id)) {
        json meta = json::parse(readText(dest / "meta.json"));
        m_datasets[id] = volumeDataset(id, meta.at("name").get<std::string>(),
                                       dest / ("volume" + ext), DatasetKind::Upload);
        m_order.push_back(id);
    }
    return m_datasets.at(id);
}

} // namespace dvrx::serve
