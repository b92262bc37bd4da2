#pragma once
/// \file volume_io.h
/// Volume readers (SPEC §1, §9): raw (+ dims/dtype or a NAME.json sidecar as in
/// ../shared/data, also .raw.gz), NRRD (.nrrd/.nhdr, through teem), MetaImage (.mha/.mhd),
/// NIfTI-1 (.nii/.nii.gz, through niftilib; both byte orders; scl_slope/scl_inter applied) and
/// VTK legacy STRUCTURED_POINTS (.vtk). Every reader returns float32 samples, x fastest, and the
/// SHA-256 of the payload as stored (uncompressed bytes, before conversion).
///
/// Every failure is an InputError naming the file, the field (header key, "dims", "dtype", ...)
/// and the value.

#include <cstdint>
#include <exception>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/grid.h"

namespace dvrx {

/// Bounds on what one run may allocate (SPEC §10, documented in docs/inputs.md).
struct ResourceLimits {
    int64_t maxVoxels = int64_t(1) << 30; ///< samples in one volume (4 GiB of float32)
    int64_t maxPixels = int64_t(1) << 26; ///< pixels in one image
};

/// A selection of a sub-volume in vertex indices: vertices [offset, offset + dims).
struct SubVolume {
    glm::ivec3 offset{0};
    glm::ivec3 dims{0};
};

/// Reading only a box of a volume's vertices: one rank of a distributed render
/// (docs/distributed.md, "Reading only the region"). The readers that can seek (raw, NRRD with
/// raw encoding, attached or detached data, and uncompressed binary MetaImage) read only the
/// rows of the box; the others read the whole volume and cut the box out. The result is a
/// region grid (core/grid.h).
struct VolumeRegion {
    /// The box of vertices to keep for a volume of `dims` vertices (asked once the dims are
    /// known, after any sub-volume).
    std::function<VertexBox(glm::ivec3 dims)> box;
    /// Collective over every reader of the volume (every rank): called exactly once by each,
    /// after its read, with the error it met (null: none) and its box's value range. Returns
    /// the whole volume's range; throws one error on every reader when any failed.
    std::function<std::pair<float, float>(std::exception_ptr error, std::pair<float, float>)>
        combine;
    /// This reader computes the provenance SHA-256 of the whole payload (rank 0, which writes
    /// the outputs): a seeking reader then streams the whole payload through the hash (reading
    /// the file, keeping 1 MiB of it). Otherwise a seeking read records sha256 "region".
    bool hashWhole = false;
};

/// What the scene (or the command line) says about a volume file.
struct VolumeFileRequest {
    std::filesystem::path file;
    std::optional<glm::ivec3> dims;     ///< raw only: required unless a sidecar gives them
    std::optional<std::string> dtype;   ///< raw only
    std::optional<glm::dvec3> spacing;  ///< overrides the file's
    std::optional<glm::dvec3> origin;   ///< overrides the file's
    std::optional<SubVolume> subvolume; ///< applied after reading
    std::optional<double> nanAs;        ///< map NaN/±Inf samples to this value instead of failing
    std::string fieldPrefix = "volume"; ///< for messages: "volume.dims"
    ResourceLimits limits;
    /// Keep only a box of the vertices (a region grid; its value range is the box's until
    /// VolumeRegion::combine is applied: readRegionGrid in io/scene.cpp). Null: the whole grid.
    const VolumeRegion* region = nullptr;
};

/// Read a volume file; the format comes from the extension. Throws InputError.
Grid loadVolumeFile(const VolumeFileRequest& request);

/// The formats loadVolumeFile understands, for `dvrx list`: {extension list, description}.
std::vector<std::pair<std::string, std::string>> volumeFormats();

/// Cut a sub-volume out of a grid (origin moved so world positions are kept). Throws
/// InputError (field "<prefix>.subvolume") when it does not fit or is smaller than 2 per axis.
Grid extractSubVolume(const Grid& grid, const SubVolume& sub, const std::string& fieldPrefix);

/// The box `box` of a whole grid as a region grid (the readers that cannot seek, generators);
/// its value range is the whole grid's.
Grid cutRegion(const Grid& grid, const VertexBox& box);

/// Replace NaN/±Inf by `nanAs` when given, otherwise throw InputError naming the first such
/// sample's vertex index.
void checkFinite(std::vector<float>& values, glm::ivec3 dims, const std::optional<double>& nanAs,
                 const std::string& file);
/// The same for the vertices of `box` (x fastest), naming the vertex by its global indices.
void checkFinite(std::vector<float>& values, const VertexBox& box,
                 const std::optional<double>& nanAs, const std::string& file);

/// Read a whole file, transparently gunzipping when it starts with the gzip magic. Throws
/// InputError for a missing, unreadable or truncated file.
std::vector<uint8_t> readFileBytes(const std::filesystem::path& path, int64_t maxBytes);

} // namespace dvrx
