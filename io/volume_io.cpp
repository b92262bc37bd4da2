#include "io/volume_io.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "io/format_common.h"

namespace dvrx {

namespace fs = std::filesystem;

namespace {

enum class Format { Raw, Nrrd, MetaImage, Nifti, Vtk };

bool endsWith(const std::string& s, const std::string& suffix) {
    return s.size() >= suffix.size() &&
           s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

Format formatOf(const VolumeFileRequest& request) {
    const std::string name = io::lowerCase(request.file.filename().string());
    if (endsWith(name, ".nii") || endsWith(name, ".nii.gz"))
        return Format::Nifti;
    if (endsWith(name, ".nrrd") || endsWith(name, ".nhdr"))
        return Format::Nrrd;
    if (endsWith(name, ".mha") || endsWith(name, ".mhd"))
        return Format::MetaImage;
    if (endsWith(name, ".vtk"))
        return Format::Vtk;
    if (endsWith(name, ".raw") || endsWith(name, ".raw.gz"))
        return Format::Raw;
    // Any other name: raw when the request describes it or the file is gzip (a gzip of raw
    // voxels is the only compressed container we take without a header).
    const std::string head = io::readFilePrefix(request.file, 2);
    const bool gzip = head.size() == 2 && uint8_t(head[0]) == 0x1f && uint8_t(head[1]) == 0x8b;
    if (gzip || request.dims || request.dtype)
        return Format::Raw;
    std::string known;
    for (const auto& [ext, what] : volumeFormats())
        known += (known.empty() ? "" : ", ") + ext;
    throw InputError(request.file.string(), request.fieldPrefix + ".file", request.file.string(),
                     "unknown volume format '" + request.file.extension().string() +
                         "'; known: " + known + " (or give dims and dtype for raw voxels)");
}

void checkSpacing(const glm::dvec3& s, const io::FieldRef& where) {
    for (int a = 0; a < 3; ++a)
        if (!std::isfinite(s[a]) || s[a] <= 0.0)
            io::fail(where, "spacing must be finite and > 0 on every axis (axis " +
                                std::to_string(a) + " is " + io::numberText(s[a]) + ")");
}

void checkOrigin(const glm::dvec3& o, const io::FieldRef& where) {
    for (int a = 0; a < 3; ++a)
        if (!std::isfinite(o[a]))
            io::fail(where, "origin must be finite (axis " + std::to_string(a) + " is " +
                                io::numberText(o[a]) + ")");
}

} // namespace

Grid loadVolumeFile(const VolumeFileRequest& request) {
    const std::string file = request.file.string();
    const std::string& prefix = request.fieldPrefix;
    io::regularFileSize(request.file, prefix);

    io::DecodedVolume v;
    const Format format = formatOf(request);
    switch (format) {
    case Format::Raw:
        v = io::readRawVolume(request);
        break;
    case Format::Nrrd:
        v = io::readNrrdVolume(request);
        break;
    case Format::MetaImage:
        v = io::readMetaImageVolume(request);
        break;
    case Format::Nifti:
        v = io::readNiftiVolume(request);
        break;
    case Format::Vtk:
        v = io::readVtkVolume(request);
        break;
    }

    // A header format states its own dims and type; a request that says otherwise is a
    // mistake in the scene, not something to override.
    if (format != Format::Raw && request.dims && *request.dims != v.dims)
        throw InputError(file, prefix + ".dims", io::vecText(glm::dvec3(*request.dims)),
                         "the file's dims are " + io::vecText(glm::dvec3(v.dims)));
    if (format != Format::Raw && request.dtype && *request.dtype != v.dtype)
        throw InputError(file, prefix + ".dtype", *request.dtype, "the file stores " + v.dtype);

    // Spacing and origin: the request's, else the file's, else 1 and 0 (SPEC §9).
    glm::dvec3 spacing(1.0), origin(0.0);
    if (request.spacing) {
        spacing = *request.spacing;
        checkSpacing(spacing, {file, prefix + ".spacing", io::vecText(spacing)});
    } else if (v.spacing) {
        spacing = *v.spacing;
        io::FieldRef where = v.spacingSource;
        if (where.file.empty())
            where.file = file;
        if (where.value.empty())
            where.value = io::vecText(spacing);
        checkSpacing(spacing, where);
    }
    if (request.origin) {
        origin = *request.origin;
        checkOrigin(origin, {file, prefix + ".origin", io::vecText(origin)});
    } else if (v.origin) {
        origin = *v.origin;
        checkOrigin(origin, {file, "origin", io::vecText(origin)});
    }

    if (v.box.count() > 0) { // a seeking reader read the region's box only
        checkFinite(v.values, v.box, request.nanAs, file);
        std::vector<float>& values = v.values;
        const auto range =
            values.empty()
                ? std::pair<float, float>{0.0f, 0.0f}
                : std::pair<float, float>{*std::min_element(values.begin(), values.end()),
                                          *std::max_element(values.begin(), values.end())};
        return Grid(v.dims, spacing, origin, v.box, std::move(values), range,
                    GridProvenance{file, v.sha256, v.dtype});
    }
    checkFinite(v.values, v.dims, request.nanAs, file);
    Grid grid(v.dims, spacing, origin, std::move(v.values),
              GridProvenance{file, v.sha256, v.dtype});
    if (request.subvolume)
        grid = extractSubVolume(grid, *request.subvolume, prefix);
    if (request.region) // a reader that cannot seek: the whole volume, then its box
        return cutRegion(grid, request.region->box(grid.dims()));
    return grid;
}

Grid cutRegion(const Grid& grid, const VertexBox& box) {
    DVRX_CHECK(grid.storesAll());
    const glm::ivec3 n = box.dims();
    std::vector<float> values(size_t(box.count()));
    size_t at = 0;
    for (int k = box.lo.z; k < box.hi.z; ++k)
        for (int j = box.lo.y; j < box.hi.y; ++j) {
            const float* row = grid.values().data() + grid.vertexIndex(box.lo.x, j, k);
            std::copy(row, row + n.x, values.begin() + ptrdiff_t(at));
            at += size_t(n.x);
        }
    return Grid(grid.dims(), grid.spacing(), grid.origin(), box, std::move(values),
                grid.valueRange(), grid.provenance());
}

std::vector<std::pair<std::string, std::string>> volumeFormats() {
    return {
        {".raw .raw.gz", "headerless voxels, x fastest; dims and dtype from the scene or a "
                         "NAME.json sidecar (uint8 uint16 int16 float32 float64 int8 uint32 "
                         "int32); gzip detected by its magic"},
        {".nrrd .nhdr", "NRRD through teem (raw, gzip, ascii, hex encodings; detached data)"},
        {".mha .mhd", "MetaImage (LOCAL or separate data file; zlib CompressedData; both byte "
                      "orders)"},
        {".nii .nii.gz", "NIfTI-1 through niftilib (both byte orders; scl_slope/scl_inter "
                         "applied; qform/sform not applied)"},
        {".vtk", "VTK legacy STRUCTURED_POINTS, ASCII or BINARY, one scalar component"},
    };
}

Grid extractSubVolume(const Grid& grid, const SubVolume& sub, const std::string& fieldPrefix) {
    const std::string value = "offset " + io::vecText(glm::dvec3(sub.offset)) + ", dims " +
                              io::vecText(glm::dvec3(sub.dims));
    const glm::ivec3 d = grid.dims();
    for (int a = 0; a < 3; ++a) {
        if (sub.dims[a] < 2)
            throw InputError(grid.provenance().source, fieldPrefix + ".subvolume", value,
                             "a sub-volume needs at least 2 vertices per axis");
        // 64-bit sums: offset + dims of two large ints must not wrap.
        if (sub.offset[a] < 0 || int64_t(sub.offset[a]) + sub.dims[a] > d[a])
            throw InputError(grid.provenance().source, fieldPrefix + ".subvolume", value,
                             "does not fit inside the volume of " + io::dimsText({d.x, d.y, d.z}) +
                                 " vertices (axis " + std::to_string(a) + ")");
    }
    std::vector<float> values(size_t(sub.dims.x) * size_t(sub.dims.y) * size_t(sub.dims.z));
    size_t n = 0;
    for (int k = 0; k < sub.dims.z; ++k)
        for (int j = 0; j < sub.dims.y; ++j) {
            const size_t row = grid.vertexIndex(sub.offset.x, sub.offset.y + j, sub.offset.z + k);
            for (int i = 0; i < sub.dims.x; ++i)
                values[n++] = grid.values()[row + size_t(i)];
        }
    const glm::dvec3 origin = grid.origin() + glm::dvec3(sub.offset) * grid.spacing();
    return Grid(sub.dims, grid.spacing(), origin, std::move(values), grid.provenance());
}

void checkFinite(std::vector<float>& values, glm::ivec3 dims, const std::optional<double>& nanAs,
                 const std::string& file) {
    checkFinite(values, VertexBox{glm::ivec3(0), dims}, nanAs, file);
}

void checkFinite(std::vector<float>& values, const VertexBox& box,
                 const std::optional<double>& nanAs, const std::string& file) {
    const glm::ivec3 dims = box.dims();
    if (nanAs) {
        if (!std::isfinite(*nanAs) || std::fabs(*nanAs) > std::numeric_limits<float>::max())
            throw InputError(file, "nan_as", io::numberText(*nanAs),
                             "the replacement for NaN/Inf samples must be a finite float32");
        const float repl = float(*nanAs);
        for (float& x : values)
            if (!std::isfinite(x))
                x = repl;
        return;
    }
    for (size_t n = 0; n < values.size(); ++n) {
        if (std::isfinite(values[n]))
            continue;
        const size_t nx = size_t(dims.x), ny = size_t(dims.y);
        const std::string at = "(" + std::to_string(size_t(box.lo.x) + n % nx) + ", " +
                               std::to_string(size_t(box.lo.y) + (n / nx) % ny) + ", " +
                               std::to_string(size_t(box.lo.z) + n / (nx * ny)) + ")";
        const float x = values[n];
        throw InputError(file, "data", std::isnan(x) ? "NaN" : (x > 0 ? "+Inf" : "-Inf"),
                         "the sample at vertex " + at +
                             " is not finite (the first one); map NaN/Inf samples to a value "
                             "with --nan-as V (scene: volume.nan_as)");
    }
}

std::vector<uint8_t> readFileBytes(const fs::path& path, int64_t maxBytes) {
    io::Payload p = io::readPayload(path, maxBytes);
    if (p.exceeded)
        throw InputError(path.string(), "", "",
                         std::string(p.gzip ? "the decompressed file" : "the file") +
                             " is larger than the limit of " + std::to_string(maxBytes) + " bytes");
    return std::move(p.bytes);
}

} // namespace dvrx
