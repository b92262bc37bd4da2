#pragma once
/// \file format_common.h
/// Internal to the volume readers (core/format_*.cpp, core/volume_io.cpp); not a public API.
///
/// Every reader turns its file into a DecodedVolume: dims, float32 samples (x fastest), the
/// SHA-256 of the payload and whatever spacing/origin the file states. loadVolumeFile then
/// applies the request's overrides, checks spacing and finiteness and builds the Grid.
///
/// Memory rule shared by all readers: the voxel count is checked (overflow, ≥ 2 per axis,
/// ResourceLimits::maxVoxels) and compared with what the file can hold *before* anything of
/// that size is allocated, so a header that promises 65536³ samples fails at once.

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

#include "io/volume_io.h"

namespace dvrx::io {

/// Stored sample types (SPEC §1 lists uint8 uint16 int16 float32 float64; int8, uint32 and
/// int32 are accepted too because NRRD, MetaImage, NIfTI and VTK all have them).
enum class SampleType { UInt8, Int8, UInt16, Int16, UInt32, Int32, Float32, Float64 };

size_t sampleBytes(SampleType t);
/// The dvrx name ("uint8", "float32", ...), also used for GridProvenance::dtype.
const char* sampleTypeName(SampleType t);
/// Parse a dvrx dtype name; nullopt when unknown.
std::optional<SampleType> sampleTypeFromName(std::string_view name);
/// "uint8 uint16 int16 float32 float64 int8 uint32 int32", for error messages.
std::string sampleTypeNames();

/// Where a value came from, for the InputError thrown when it is bad.
struct FieldRef {
    std::string file;
    std::string field;
    std::string value;
};
[[noreturn]] void fail(const FieldRef& where, const std::string& reason);

/// What one reader found in its file, before request overrides.
struct DecodedVolume {
    glm::ivec3 dims{0};
    std::vector<float> values; ///< nx·ny·nz samples, x fastest
    std::string sha256;        ///< of the payload as stored (see decodeSamples)
    std::string dtype;         ///< stored type, dvrx name
    std::optional<glm::dvec3> spacing;
    std::optional<glm::dvec3> origin;
    FieldRef spacingSource; ///< header key and text of the file's spacing, for its errors
    FieldRef dimsSource;    ///< header key and text of the dims
    /// A seeking region read (VolumeFileRequest::region): the box `values` holds. Empty (the
    /// default): `values` holds every vertex.
    VertexBox box;
};

struct VoxelCount {
    int64_t voxels = 0;
    int64_t bytes = 0; ///< voxels · sample size
};
/// Check dims before anything is allocated: every axis ≥ 2 and ≤ INT32_MAX, no 64-bit overflow
/// of nx·ny·nz·elementBytes, and nx·ny·nz ≤ limits.maxVoxels (the message names --max-voxels).
VoxelCount checkedVoxelCount(const std::array<int64_t, 3>& dims, size_t elementBytes,
                             const ResourceLimits& limits, const FieldRef& where);

/// "expected E bytes (nx × ny × nz × B-byte dtype), got G": the size-mismatch reason text.
std::string sizeMismatchReason(const std::array<int64_t, 3>& dims, SampleType t,
                               int64_t expectedBytes, int64_t gotBytes, const std::string& what);

/// Convert `count` stored samples to float32 into out.values and hash them.
///  - `bytesBigEndian`: the byte order of `bytes` as passed in (libraries that swap on read
///    hand over host order);
///  - `storedBigEndian`: the byte order in the file; the hash is of the samples in that order,
///    i.e. exactly the payload bytes of an uncompressed binary file;
///  - `scale`: NIfTI's scl_slope/scl_inter, applied in double before rounding to float.
/// A finite sample that does not fit float32 (a float64 of 1e300) is an InputError naming its
/// vertex. out.dims must be set before the call.
struct LinearScale {
    double slope = 1.0;
    double inter = 0.0;
};
void decodeSamples(const uint8_t* bytes, int64_t count, SampleType t, bool bytesBigEndian,
                   bool storedBigEndian, const std::optional<LinearScale>& scale,
                   const std::string& file, DecodedVolume& out);

bool hostBigEndian();

/// True when a reader may read only the region's box by seeking: a region is asked for and no
/// sub-volume (whose box would be relative to the sub-volume's dims).
bool seekRegion(const VolumeFileRequest& request);

/// The region read of an uncompressed binary payload of out.dims samples of type t in stored
/// byte order `storedBigEndian`, starting at byte `offset` of the open file `fd`: only the rows
/// of the box `region.box(out.dims)` are read (pread, one per run of contiguous rows), then
/// converted; out.box is set. The payload's size must have been checked. out.sha256 is the
/// whole payload's, streamed in 1 MiB pieces, when region.hashWhole, else "region".
void readRegionSamples(int fd, int64_t offset, SampleType t, bool storedBigEndian,
                       const VolumeRegion& region, const std::string& file, DecodedVolume& out);
/// The same from the file at `path` (opened and closed here).
void readRegionSamples(const std::filesystem::path& path, int64_t offset, SampleType t,
                       bool storedBigEndian, const VolumeRegion& region, const std::string& file,
                       DecodedVolume& out);

/// Size of a regular file; InputError (field "<fieldPrefix>.file" when given) when it is
/// missing, not a regular file or cannot be examined.
int64_t regularFileSize(const std::filesystem::path& path, const std::string& fieldPrefix = "");

/// Exactly `count` bytes from `offset`; InputError when the file is shorter or unreadable.
std::vector<uint8_t> readFileRange(const std::filesystem::path& path, int64_t offset,
                                   int64_t count);

/// The most header text the text-header parsers (NRRD, MetaImage, VTK) read: 1 MiB, and the
/// longest header line NRRD and MetaImage accept: 64 KiB.
inline constexpr size_t kMaxHeaderBytes = size_t(1) << 20;
inline constexpr size_t kMaxLineBytes = size_t(1) << 16;

/// The first min(file size, maxBytes) bytes: header text for the parsers.
std::string readFilePrefix(const std::filesystem::path& path, size_t maxBytes);

/// A file's payload with gzip removed when it starts with the gzip magic (1f 8b).
struct Payload {
    std::vector<uint8_t> bytes; ///< at most maxBytes
    bool gzip = false;
    bool exceeded = false; ///< the (decompressed) payload is larger than maxBytes
    int64_t fileBytes = 0; ///< size on disk
};
/// Read the whole payload, decompressing gzip (several members allowed; bytes after the last
/// member that are not a gzip member are ignored, as gzip/zlib do). When the payload is larger
/// than maxBytes, nothing beyond maxBytes is kept and `exceeded` is set (an uncompressed file is
/// then not read at all). InputError for a missing, unreadable, corrupt or truncated file.
Payload readPayload(const std::filesystem::path& path, int64_t maxBytes);

/// Inflate an in-memory zlib or gzip stream (auto-detected) into at most maxBytes bytes;
/// `exceeded` as for Payload. InputError (naming `file`) for corrupt or truncated data.
std::vector<uint8_t> inflateBuffer(const uint8_t* data, size_t size, int64_t maxBytes,
                                   bool& exceeded, const std::string& file);

/// Decompress a gzip stream from the current position of `f` to its end without keeping the
/// output, and return its length: proves the stream is complete (end marker, CRC, length).
int64_t verifyGzipStream(std::FILE* f, const std::string& file);

/// The most that deflate can expand `compressedBytes` to (its limit is about 1032:1), used to
/// reject a compressed file that cannot hold what its header promises before allocating.
int64_t maxInflatedBytes(int64_t compressedBytes);

/// Parse whitespace-separated numbers as `count` samples of type t, appended as host-order
/// bytes to `out`. Integers must be whole and in range. InputError naming `where` when there
/// are fewer than `count` numbers or one is malformed. Text after the count-th number is left.
void parseTextSamples(std::string_view text, int64_t count, SampleType t, std::vector<uint8_t>& out,
                      const FieldRef& where);

// Small text helpers for the header parsers.
std::string_view trimView(std::string_view s);
std::string lowerCase(std::string_view s);
std::vector<std::string> splitWords(std::string_view s);
bool parseInt64(std::string_view s, int64_t& out);
bool parseDouble(std::string_view s, double& out);
/// Shortest text that reads back as the same double.
std::string numberText(double v);
/// "[a, b, c]"
std::string vecText(const glm::dvec3& v);
std::string dimsText(const std::array<int64_t, 3>& d);

// The readers; each applies the request's limits and field prefix but not its overrides.
DecodedVolume readRawVolume(const VolumeFileRequest& request);
DecodedVolume readNrrdVolume(const VolumeFileRequest& request);
DecodedVolume readMetaImageVolume(const VolumeFileRequest& request);
DecodedVolume readNiftiVolume(const VolumeFileRequest& request);
DecodedVolume readVtkVolume(const VolumeFileRequest& request);

} // namespace dvrx::io
