// NIfTI-1 (.nii, .nii.gz) through niftilib, which detects and swaps either byte order. We read
// the header alone first, bound the size, then let niftilib load and swap the voxels.

#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>

#include <nifti1_io.h>

#include "core/error.h"
#include "io/format_common.h"

namespace dvrx::io {

namespace fs = std::filesystem;

namespace {

// niftilib keeps its options (debug level, ...) in globals.
std::mutex g_niftiMutex;

struct NiftiFree {
    void operator()(nifti_image* n) const { nifti_image_free(n); }
};

std::optional<SampleType> fromNiftiType(int dt) {
    switch (dt) {
    case DT_UINT8:
        return SampleType::UInt8;
    case DT_INT8:
        return SampleType::Int8;
    case DT_UINT16:
        return SampleType::UInt16;
    case DT_INT16:
        return SampleType::Int16;
    case DT_UINT32:
        return SampleType::UInt32;
    case DT_INT32:
        return SampleType::Int32;
    case DT_FLOAT32:
        return SampleType::Float32;
    case DT_FLOAT64:
        return SampleType::Float64;
    default:
        return std::nullopt;
    }
}

} // namespace

DecodedVolume readNiftiVolume(const VolumeFileRequest& request) {
    const fs::path& path = request.file;
    const std::string file = path.string();
    regularFileSize(path, request.fieldPrefix);

    // Our own look at the header: sizeof_hdr tells NIfTI-1 (348) from NIfTI-2 (540) in either
    // byte order (niftilib's failure would only say "cannot read"), and pixdim is taken from
    // here because niftilib silently turns a pixdim of 0 into 1.
    glm::dvec3 pixdim(1.0);
    {
        constexpr size_t kHeaderBytes = 348;
        Payload head = readPayload(path, kHeaderBytes);
        if (!head.gzip) {
            const std::string h = readFilePrefix(path, kHeaderBytes);
            head.bytes.assign(h.begin(), h.end());
        }
        const auto& b = head.bytes;
        if (b.size() < 4)
            fail({file, "", ""}, "too short for a NIfTI-1 header");
        const uint32_t le =
            uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24;
        const uint32_t be =
            uint32_t(b[3]) | uint32_t(b[2]) << 8 | uint32_t(b[1]) << 16 | uint32_t(b[0]) << 24;
        if (le == 540 || be == 540)
            fail({file, "sizeof_hdr", "540"}, "NIfTI-2 files are not supported");
        if (le != 348 && be != 348)
            fail({file, "sizeof_hdr", std::to_string(le)},
                 "not a NIfTI-1 file (sizeof_hdr must be 348)");
        if (b.size() < kHeaderBytes)
            fail({file, "", ""}, "the NIfTI-1 header is truncated");
        // pixdim[1..3] are floats at bytes 80, 84, 88.
        const bool swap = (le != 348) != hostBigEndian();
        for (int a = 0; a < 3; ++a) {
            uint8_t f[4];
            for (size_t i = 0; i < 4; ++i)
                f[i] = b[80 + 4 * size_t(a) + (swap ? 3 - i : i)];
            float v;
            static_assert(sizeof(v) == 4);
            std::memcpy(&v, f, 4);
            pixdim[a] = double(v);
        }
    }

    std::lock_guard<std::mutex> lock(g_niftiMutex);
    nifti_set_debug_level(0); // errors come back as our InputError, not on stderr

    // Header only: nothing of the volume's size is allocated yet.
    std::unique_ptr<nifti_image, NiftiFree> nim(nifti_image_read(path.c_str(), 0));
    if (!nim)
        fail({file, "", ""}, "niftilib cannot read the NIfTI-1 header");

    const int ndim = nim->ndim;
    std::string dimText;
    for (int a = 1; a <= std::max(3, ndim) && a <= 7; ++a)
        dimText.append(a > 1 ? " " : "").append(std::to_string(nim->dim[a]));
    if (ndim < 3 || ndim > 4 || (ndim == 4 && nim->nt != 1))
        fail({file, "dim", std::to_string(ndim) + ": " + dimText},
             "only 3D volumes (or 4D with one time point) are supported");
    const std::array<int64_t, 3> dims{nim->nx, nim->ny, nim->nz};
    const FieldRef dimsRef{file, "dim", dimText};
    const auto type = fromNiftiType(nim->datatype);
    if (!type)
        fail({file, "datatype", nifti_datatype_string(nim->datatype)},
             "unsupported NIfTI datatype; supported: uint8 int8 uint16 int16 uint32 int32 "
             "float32 float64");
    if (size_t(nim->nbyper) != sampleBytes(*type))
        fail({file, "bitpix", std::to_string(nim->nbyper * 8)}, "does not match the datatype");
    const VoxelCount count = checkedVoxelCount(dims, sampleBytes(*type), request.limits, dimsRef);

    // Does the data file hold that much? (.nii: after vox_offset; .nii.gz: deflate's bound.)
    const fs::path dataPath = nim->iname ? fs::path(nim->iname) : path;
    const int64_t dataSize = regularFileSize(dataPath);
    if (nifti_is_gzfile(dataPath.c_str())) {
        if (count.bytes > maxInflatedBytes(dataSize))
            fail(dimsRef, "a gzip file of " + std::to_string(dataSize) + " bytes cannot hold the " +
                              std::to_string(count.bytes) + " bytes that dim and datatype need");
    } else {
        const int64_t avail = std::max<int64_t>(0, dataSize - int64_t(nim->iname_offset));
        if (avail < count.bytes)
            fail(dimsRef, sizeMismatchReason(dims, *type, count.bytes, avail,
                                             "the voxel data are too short (truncated?)"));
    }
    if (nifti_is_gzfile(dataPath.c_str())) {
        // zlib's gzread (inside niftilib) takes a cut-off stream as a short read at best and
        // does not fail on a missing trailer: check the whole stream first (no memory kept).
        std::FILE* f = std::fopen(dataPath.c_str(), "rb");
        if (!f)
            fail({dataPath.string(), "", ""}, "cannot open");
        int64_t got = 0;
        try {
            got = verifyGzipStream(f, dataPath.string());
        } catch (...) {
            std::fclose(f);
            throw;
        }
        std::fclose(f);
        const int64_t avail = std::max<int64_t>(0, got - int64_t(nim->iname_offset));
        if (avail < count.bytes)
            fail(dimsRef, sizeMismatchReason(dims, *type, count.bytes, avail,
                                             "the voxel data are too short (truncated?)"));
    }
    if (nifti_image_load(nim.get()) < 0 || !nim->data)
        fail({file, "", ""}, "niftilib could not read the voxel data (truncated or corrupt file)");

    DecodedVolume out;
    out.dims = glm::ivec3(nim->nx, nim->ny, nim->nz);
    out.dimsSource = dimsRef;
    // niftilib already replaced a non-finite scl_slope/scl_inter by 0; slope 0 means "none".
    std::optional<LinearScale> scale;
    const double slope = nim->scl_slope, inter = nim->scl_inter;
    if (slope != 0.0 && !(slope == 1.0 && inter == 0.0))
        scale = LinearScale{slope, inter};
    // nim->byteorder is the order on disk, compared with the host's order as niftilib sees it.
    const bool storedBig = hostBigEndian() != (nim->byteorder != nifti_short_order());
    decodeSamples(static_cast<const uint8_t*>(nim->data), count.voxels, *type, hostBigEndian(),
                  storedBig, scale, file, out);

    // pixdim[1..3]; its sign belongs to the orientation, which is not applied (qform/sform).
    out.spacing = glm::abs(pixdim);
    out.spacingSource = {file, "pixdim",
                         numberText(pixdim.x) + " " + numberText(pixdim.y) + " " +
                             numberText(pixdim.z)};
    return out;
}

} // namespace dvrx::io
