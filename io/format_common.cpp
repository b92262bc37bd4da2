#include "io/format_common.h"

#include <algorithm>
#include <bit>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <limits>
#include <memory>
#include <sstream>
#include <system_error>
#include <unistd.h>

#include <zlib.h>

#include "core/error.h"
#include "io/sha256.h"

namespace dvrx::io {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// Sample types

namespace {
struct TypeInfo {
    SampleType type;
    const char* name;
    size_t bytes;
};
constexpr TypeInfo kTypes[] = {
    {SampleType::UInt8, "uint8", 1},     {SampleType::UInt16, "uint16", 2},
    {SampleType::Int16, "int16", 2},     {SampleType::Float32, "float32", 4},
    {SampleType::Float64, "float64", 8}, {SampleType::Int8, "int8", 1},
    {SampleType::UInt32, "uint32", 4},   {SampleType::Int32, "int32", 4},
};
const TypeInfo& info(SampleType t) {
    for (const auto& i : kTypes)
        if (i.type == t)
            return i;
    DVRX_CHECK(false);
    return kTypes[0];
}
} // namespace

size_t sampleBytes(SampleType t) {
    return info(t).bytes;
}
const char* sampleTypeName(SampleType t) {
    return info(t).name;
}

std::optional<SampleType> sampleTypeFromName(std::string_view name) {
    for (const auto& i : kTypes)
        if (name == i.name)
            return i.type;
    return std::nullopt;
}

std::string sampleTypeNames() {
    std::string s;
    for (const auto& i : kTypes)
        s += (s.empty() ? "" : " ") + std::string(i.name);
    return s;
}

void fail(const FieldRef& where, const std::string& reason) {
    throw InputError(where.file, where.field, where.value, reason);
}

bool hostBigEndian() {
    return std::endian::native == std::endian::big;
}

// ---------------------------------------------------------------------------------------------
// Sizes

VoxelCount checkedVoxelCount(const std::array<int64_t, 3>& dims, size_t elementBytes,
                             const ResourceLimits& limits, const FieldRef& where) {
    for (int a = 0; a < 3; ++a) {
        if (dims[a] < 2)
            fail(where, "every axis needs at least 2 samples (vertices); axis " +
                            std::to_string(a) + " has " + std::to_string(dims[a]));
        if (dims[a] > std::numeric_limits<int32_t>::max())
            fail(where, "axis " + std::to_string(a) + " has " + std::to_string(dims[a]) +
                            " samples, more than the supported 2147483647");
    }
    int64_t n = 0, bytes = 0;
    if (__builtin_mul_overflow(dims[0], dims[1], &n) || __builtin_mul_overflow(n, dims[2], &n) ||
        __builtin_mul_overflow(n, int64_t(elementBytes), &bytes))
        fail(where, "the voxel count " + dimsText(dims) + " overflows a 64-bit byte count");
    if (n > limits.maxVoxels)
        fail(where, std::to_string(n) + " voxels exceed the limit of " +
                        std::to_string(limits.maxVoxels) +
                        " voxels per volume (raise it with --max-voxels N)");
    return {n, bytes};
}

std::string sizeMismatchReason(const std::array<int64_t, 3>& dims, SampleType t,
                               int64_t expectedBytes, int64_t gotBytes, const std::string& what) {
    std::ostringstream os;
    os << what << ": expected " << expectedBytes << " bytes (" << dims[0] << " x " << dims[1]
       << " x " << dims[2] << " samples of " << sampleBytes(t) << "-byte " << sampleTypeName(t)
       << "), got " << gotBytes;
    return os.str();
}

// ---------------------------------------------------------------------------------------------
// Conversion and hashing

namespace {

template <class T> T loadSample(const uint8_t* p, bool swap) {
    uint8_t tmp[sizeof(T)];
    if (swap)
        for (size_t b = 0; b < sizeof(T); ++b)
            tmp[b] = p[sizeof(T) - 1 - b];
    else
        std::memcpy(tmp, p, sizeof(T));
    T v;
    std::memcpy(&v, tmp, sizeof(T));
    return v;
}

glm::ivec3 vertexOf(int64_t index, glm::ivec3 dims) {
    const int64_t nx = dims.x, ny = dims.y;
    return {int(index % nx), int((index / nx) % ny), int(index / (nx * ny))};
}

[[noreturn]] void failRange(const std::string& file, double v, int64_t index,
                            const DecodedVolume& out) {
    const glm::ivec3 p = out.box.count() > 0 ? out.box.lo + vertexOf(index, out.box.dims())
                                             : vertexOf(index, out.dims);
    fail({file, "data", numberText(v)}, "the sample at vertex (" + std::to_string(p.x) + ", " +
                                            std::to_string(p.y) + ", " + std::to_string(p.z) +
                                            ") is beyond the float32 range");
}

/// Samples [first, first + count) of out.values from `bytes`.
template <class T>
void convertTyped(const uint8_t* bytes, int64_t count, bool swap,
                  const std::optional<LinearScale>& scale, const std::string& file,
                  DecodedVolume& out, int64_t first) {
    float* dst = out.values.data() + first;
    constexpr double kMax = std::numeric_limits<float>::max();
    // Integer types of ≤ 16 bits always fit float exactly; wider ones round (documented).
    const bool mayOverflow = scale.has_value() || std::is_same_v<T, double>;
    for (int64_t i = 0; i < count; ++i) {
        const T raw = loadSample<T>(bytes + size_t(i) * sizeof(T), swap);
        if (!mayOverflow) {
            dst[i] = float(raw);
            continue;
        }
        double v = double(raw);
        if (scale)
            v = v * scale->slope + scale->inter;
        // Converting an out-of-range double to float is undefined behaviour: check first.
        if (std::isfinite(v) && std::fabs(v) > kMax)
            failRange(file, v, first + i, out);
        dst[i] = float(v);
    }
}

/// Hash the samples in their stored byte order; swap through a small buffer when the bytes we
/// hold are in the other order, so no second copy of the volume is made.
std::string hashSamples(const uint8_t* bytes, int64_t count, size_t elementBytes, bool swap) {
    Sha256 h;
    const size_t total = size_t(count) * elementBytes;
    if (!swap || elementBytes == 1) {
        h.update(bytes, total);
        return h.hexDigest();
    }
    std::vector<uint8_t> chunk(size_t(1) << 16);
    const size_t perChunk = chunk.size() / elementBytes * elementBytes;
    for (size_t pos = 0; pos < total; pos += perChunk) {
        const size_t n = std::min(perChunk, total - pos);
        for (size_t e = 0; e < n; e += elementBytes)
            for (size_t b = 0; b < elementBytes; ++b)
                chunk[e + b] = bytes[pos + e + elementBytes - 1 - b];
        h.update(chunk.data(), n);
    }
    return h.hexDigest();
}

} // namespace

namespace {
/// Samples [first, first + count) of out.values (allocated by the caller) from `bytes`.
void convertSamples(const uint8_t* bytes, int64_t count, SampleType t, bool bytesBigEndian,
                    const std::optional<LinearScale>& scale, const std::string& file,
                    DecodedVolume& out, int64_t first);
} // namespace

void decodeSamples(const uint8_t* bytes, int64_t count, SampleType t, bool bytesBigEndian,
                   bool storedBigEndian, const std::optional<LinearScale>& scale,
                   const std::string& file, DecodedVolume& out) {
    DVRX_CHECK_EQ(int64_t(out.dims.x) * out.dims.y * out.dims.z, count);
    out.dtype = sampleTypeName(t);
    out.sha256 = hashSamples(bytes, count, sampleBytes(t), bytesBigEndian != storedBigEndian);
    out.values.assign(size_t(count), 0.0f);
    convertSamples(bytes, count, t, bytesBigEndian, scale, file, out, 0);
}

bool seekRegion(const VolumeFileRequest& request) {
    return request.region && !request.subvolume;
}

void readRegionSamples(int fd, int64_t offset, SampleType t, bool storedBigEndian,
                       const VolumeRegion& region, const std::string& file, DecodedVolume& out) {
    const glm::ivec3 dims = out.dims;
    const VertexBox box = region.box(dims);
    DVRX_CHECK(box.count() > 0);
    const size_t b = sampleBytes(t);
    const int64_t nx = dims.x, ny = dims.y;
    out.dtype = sampleTypeName(t);
    auto readAt = [&](uint8_t* dst, size_t bytes, int64_t at) {
        while (bytes > 0) {
            const ssize_t got = ::pread(fd, dst, bytes, off_t(at));
            if (got < 0 && errno == EINTR)
                continue;
            if (got <= 0)
                fail({file, "", ""},
                     std::string("read error: ") +
                         (got < 0 ? std::strerror(errno) : "unexpected end of file"));
            dst += got;
            bytes -= size_t(got);
            at += got;
        }
    };
    if (region.hashWhole) {
        // The provenance of the whole payload, as a whole read records it (its stored bytes).
        Sha256 h;
        std::vector<uint8_t> chunk(size_t(1) << 20);
        const int64_t total = int64_t(nx) * ny * dims.z * int64_t(b);
        for (int64_t pos = 0; pos < total; pos += int64_t(chunk.size())) {
            const size_t n = size_t(std::min<int64_t>(int64_t(chunk.size()), total - pos));
            readAt(chunk.data(), n, offset + pos);
            h.update(chunk.data(), n);
        }
        out.sha256 = h.hexDigest();
    } else {
        out.sha256 = "region";
    }
    // Rows of the box; where the box spans whole rows, one read per slice of it. Converted
    // slice by slice, so that no more than one slice of stored bytes is held beside the floats.
    const glm::ivec3 n = box.dims();
    const bool wholeRows = box.lo.x == 0 && n.x == dims.x;
    const size_t rowBytes = size_t(n.x) * b, sliceSamples = size_t(n.x) * size_t(n.y);
    std::vector<uint8_t> slice(sliceSamples * b);
    out.box = box;
    out.values.assign(size_t(box.count()), 0.0f);
    for (int k = box.lo.z; k < box.hi.z; ++k) {
        for (int j = box.lo.y; j < box.hi.y; j += wholeRows ? n.y : 1) {
            const int64_t first = (int64_t(k) * ny + j) * nx + box.lo.x;
            readAt(slice.data() + size_t(j - box.lo.y) * rowBytes,
                   wholeRows ? slice.size() : rowBytes, offset + first * int64_t(b));
        }
        convertSamples(slice.data(), int64_t(sliceSamples), t, storedBigEndian, std::nullopt, file,
                       out, int64_t(k - box.lo.z) * int64_t(sliceSamples));
    }
}

void readRegionSamples(const fs::path& path, int64_t offset, SampleType t, bool storedBigEndian,
                       const VolumeRegion& region, const std::string& file, DecodedVolume& out) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        fail({path.string(), "", ""}, std::string("cannot open: ") + std::strerror(errno));
    try {
        readRegionSamples(fd, offset, t, storedBigEndian, region, file, out);
    } catch (...) {
        ::close(fd);
        throw;
    }
    ::close(fd);
}

namespace {
void convertSamples(const uint8_t* bytes, int64_t count, SampleType t, bool bytesBigEndian,
                    const std::optional<LinearScale>& scale, const std::string& file,
                    DecodedVolume& out, int64_t first) {
    const bool swap = bytesBigEndian != hostBigEndian();
    switch (t) {
    case SampleType::UInt8:
        convertTyped<uint8_t>(bytes, count, swap, scale, file, out, first);
        break;
    case SampleType::Int8:
        convertTyped<int8_t>(bytes, count, swap, scale, file, out, first);
        break;
    case SampleType::UInt16:
        convertTyped<uint16_t>(bytes, count, swap, scale, file, out, first);
        break;
    case SampleType::Int16:
        convertTyped<int16_t>(bytes, count, swap, scale, file, out, first);
        break;
    case SampleType::UInt32:
        convertTyped<uint32_t>(bytes, count, swap, scale, file, out, first);
        break;
    case SampleType::Int32:
        convertTyped<int32_t>(bytes, count, swap, scale, file, out, first);
        break;
    case SampleType::Float32:
        convertTyped<float>(bytes, count, swap, scale, file, out, first);
        break;
    case SampleType::Float64:
        convertTyped<double>(bytes, count, swap, scale, file, out, first);
        break;
    }
}
} // namespace

// ---------------------------------------------------------------------------------------------
// Files

namespace {
struct FileCloser {
    void operator()(std::FILE* f) const {
        if (f)
            std::fclose(f);
    }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

FilePtr openForRead(const fs::path& path) {
    FilePtr f(std::fopen(path.c_str(), "rb"));
    if (!f)
        fail({path.string(), "", ""}, std::string("cannot open: ") + std::strerror(errno));
    return f;
}

[[noreturn]] void failRead(const fs::path& path, std::FILE* f) {
    const std::string why = std::ferror(f) ? std::strerror(errno) : "unexpected end of file";
    fail({path.string(), "", ""}, "read error: " + why);
}
} // namespace

int64_t regularFileSize(const fs::path& path, const std::string& fieldPrefix) {
    const FieldRef where{path.string(), fieldPrefix.empty() ? "" : fieldPrefix + ".file",
                         fieldPrefix.empty() ? "" : path.string()};
    std::error_code ec;
    const auto st = fs::status(path, ec);
    if (ec || !fs::exists(st))
        fail(where, ec && ec != std::errc::no_such_file_or_directory
                        ? "cannot examine the file: " + ec.message()
                        : "no such file");
    if (!fs::is_regular_file(st))
        fail(where, "not a regular file");
    const auto size = fs::file_size(path, ec);
    if (ec)
        fail(where, "cannot get the file size: " + ec.message());
    return int64_t(size);
}

std::vector<uint8_t> readFileRange(const fs::path& path, int64_t offset, int64_t count) {
    const int64_t size = regularFileSize(path);
    if (offset < 0 || count < 0 || offset > size || count > size - offset)
        fail({path.string(), "", ""}, "the file has " + std::to_string(size) + " bytes; reading " +
                                          std::to_string(count) + " bytes at offset " +
                                          std::to_string(offset) + " would run past its end");
    FilePtr f = openForRead(path);
    if (std::fseek(f.get(), long(offset), SEEK_SET) != 0)
        fail({path.string(), "", ""}, std::string("cannot seek: ") + std::strerror(errno));
    std::vector<uint8_t> out{};
    out.resize(size_t(count));
    if (count > 0 && std::fread(out.data(), 1, out.size(), f.get()) != out.size())
        failRead(path, f.get());
    return out;
}

std::string readFilePrefix(const fs::path& path, size_t maxBytes) {
    const int64_t size = regularFileSize(path);
    FilePtr f = openForRead(path);
    std::string out(std::min<uint64_t>(uint64_t(size), maxBytes), '\0');
    if (!out.empty() && std::fread(out.data(), 1, out.size(), f.get()) != out.size())
        failRead(path, f.get());
    return out;
}

// ---------------------------------------------------------------------------------------------
// Inflate

int64_t maxInflatedBytes(int64_t compressedBytes) {
    // deflate's best case is 1032:1; a little slack covers headers and tiny streams.
    int64_t r = 0;
    if (__builtin_mul_overflow(compressedBytes, int64_t(1040), &r))
        return std::numeric_limits<int64_t>::max();
    return r + 4096;
}

namespace {

/// One inflate loop for files and buffers. `source(buf, n)` returns up to n compressed bytes
/// (0 at the end). gzip members may follow one another; anything else after a member ends the
/// stream.
std::vector<uint8_t> inflateFrom(const std::function<size_t(uint8_t*, size_t)>& source,
                                 int windowBits, bool multiMember, int64_t maxBytes, bool& exceeded,
                                 const std::string& file, size_t sizeHint,
                                 int64_t* discardedBytes = nullptr) {
    exceeded = false;
    z_stream zs{};
    if (inflateInit2(&zs, windowBits) != Z_OK)
        fail({file, "", ""}, "zlib could not be initialised");
    struct End {
        z_stream* z;
        ~End() { inflateEnd(z); }
    } end{&zs};

    // Keep one byte of room beyond maxBytes so "larger than maxBytes" can be told apart from
    // "exactly maxBytes".
    const uint64_t cap = uint64_t(std::max<int64_t>(maxBytes, 0)) + 1;
    std::vector<uint8_t> out(size_t(std::min<uint64_t>(cap, std::max<size_t>(sizeHint, 1 << 16))));
    std::vector<uint8_t> in(size_t(1) << 20);
    size_t produced = 0;
    uint64_t consumed = 0;
    bool eof = false;

    auto refill = [&](size_t keep) {
        // Move what inflate has not used yet to the front, then top up.
        if (keep > 0)
            std::memmove(in.data(), zs.next_in, keep);
        const size_t got = eof ? 0 : source(in.data() + keep, in.size() - keep);
        if (got == 0)
            eof = true;
        zs.next_in = in.data();
        zs.avail_in = uInt(keep + got);
    };
    zs.next_in = in.data();
    zs.avail_in = 0;

    for (;;) {
        if (zs.avail_in == 0)
            refill(0);
        if (zs.avail_in == 0 && eof)
            fail({file, "", ""}, "truncated compressed stream: it ends after " +
                                     std::to_string(consumed) + " compressed bytes (" +
                                     std::to_string(produced) +
                                     " bytes decompressed) without its end marker");
        if (produced == out.size() && discardedBytes) {
            // Verification only: count the output and reuse the buffer.
            *discardedBytes += int64_t(produced);
            produced = 0;
        }
        if (produced == out.size()) {
            if (out.size() == cap) {
                exceeded = true;
                break;
            }
            out.resize(size_t(std::min<uint64_t>(cap, uint64_t(out.size()) * 2)));
        }
        const size_t room = std::min<size_t>(out.size() - produced, 1u << 30);
        zs.next_out = out.data() + produced;
        zs.avail_out = uInt(room);
        const uInt availIn = zs.avail_in;
        const int rc = inflate(&zs, Z_NO_FLUSH);
        produced += room - zs.avail_out;
        consumed += availIn - zs.avail_in;
        if (rc == Z_STREAM_END) {
            // Another gzip member may follow (as `cat a.gz b.gz` makes); peek at two bytes.
            if (zs.avail_in < 2)
                refill(zs.avail_in);
            if (multiMember && zs.avail_in >= 2 && zs.next_in[0] == 0x1f && zs.next_in[1] == 0x8b) {
                inflateReset(&zs);
                continue;
            }
            break;
        }
        if (rc == Z_BUF_ERROR)
            continue; // no progress possible this round: more input or room follows
        if (rc != Z_OK)
            fail({file, "", ""}, std::string("corrupt compressed data: ") +
                                     (zs.msg ? zs.msg : "zlib error " + std::to_string(rc)));
    }
    if (discardedBytes) {
        *discardedBytes += int64_t(produced);
        return {};
    }
    if (produced > cap - 1)
        exceeded = true;
    out.resize(std::min<size_t>(produced, size_t(cap - 1)));
    return out;
}

} // namespace

std::vector<uint8_t> inflateBuffer(const uint8_t* data, size_t size, int64_t maxBytes,
                                   bool& exceeded, const std::string& file) {
    size_t pos = 0;
    auto source = [&](uint8_t* buf, size_t n) {
        const size_t take = std::min(n, size - pos);
        if (take > 0) // an empty buffer may be a null pointer, which memcpy must not get
            std::memcpy(buf, data + pos, take);
        pos += take;
        return take;
    };
    // 15 + 32: zlib or gzip header, detected by zlib.
    return inflateFrom(source, MAX_WBITS + 32, false, maxBytes, exceeded, file, size * 4);
}

int64_t verifyGzipStream(std::FILE* f, const std::string& file) {
    auto source = [&](uint8_t* buf, size_t n) {
        const size_t r = std::fread(buf, 1, n, f);
        if (r == 0 && std::ferror(f))
            fail({file, "", ""}, std::string("read error: ") + std::strerror(errno));
        return r;
    };
    bool exceeded = false;
    int64_t total = 0;
    inflateFrom(source, MAX_WBITS + 16, true, std::numeric_limits<int64_t>::max() - 1, exceeded,
                file, size_t(1) << 20, &total);
    return total;
}

Payload readPayload(const fs::path& path, int64_t maxBytes) {
    Payload p;
    p.fileBytes = regularFileSize(path);
    FilePtr f = openForRead(path);
    uint8_t magic[2] = {0, 0};
    const size_t got = std::fread(magic, 1, 2, f.get());
    p.gzip = got == 2 && magic[0] == 0x1f && magic[1] == 0x8b;
    std::rewind(f.get());

    if (!p.gzip) {
        if (p.fileBytes > maxBytes) {
            p.exceeded = true;
            return p;
        }
        p.bytes.resize(size_t(p.fileBytes));
        if (!p.bytes.empty() &&
            std::fread(p.bytes.data(), 1, p.bytes.size(), f.get()) != p.bytes.size())
            failRead(path, f.get());
        return p;
    }
    auto source = [&](uint8_t* buf, size_t n) {
        const size_t r = std::fread(buf, 1, n, f.get());
        if (r == 0 && std::ferror(f.get()))
            failRead(path, f.get());
        return r;
    };
    const size_t hint = size_t(std::min<int64_t>(p.fileBytes, int64_t(1) << 28)) * 4;
    p.bytes = inflateFrom(source, MAX_WBITS + 16, true, maxBytes, p.exceeded, path.string(), hint);
    return p;
}

// ---------------------------------------------------------------------------------------------
// Text

namespace {
bool isSpace(char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}

template <class T> bool integerFits(double v) {
    return v >= double(std::numeric_limits<T>::min()) && v <= double(std::numeric_limits<T>::max());
}
} // namespace

std::string_view trimView(std::string_view s) {
    while (!s.empty() && isSpace(s.front()))
        s.remove_prefix(1);
    while (!s.empty() && isSpace(s.back()))
        s.remove_suffix(1);
    return s;
}

std::string lowerCase(std::string_view s) {
    std::string r(s);
    for (char& c : r)
        if (c >= 'A' && c <= 'Z')
            c = char(c - 'A' + 'a');
    return r;
}

std::vector<std::string> splitWords(std::string_view s) {
    std::vector<std::string> words;
    size_t i = 0;
    while (i < s.size()) {
        while (i < s.size() && isSpace(s[i]))
            ++i;
        size_t j = i;
        while (j < s.size() && !isSpace(s[j]))
            ++j;
        if (j > i)
            words.emplace_back(s.substr(i, j - i));
        i = j;
    }
    return words;
}

bool parseInt64(std::string_view s, int64_t& out) {
    s = trimView(s);
    if (!s.empty() && s.front() == '+')
        s.remove_prefix(1);
    const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
    return r.ec == std::errc() && r.ptr == s.data() + s.size() && !s.empty();
}

bool parseDouble(std::string_view s, double& out) {
    s = trimView(s);
    if (!s.empty() && s.front() == '+')
        s.remove_prefix(1);
    const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
    return r.ec == std::errc() && r.ptr == s.data() + s.size() && !s.empty();
}

std::string numberText(double v) {
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof(buf), v);
    return std::string(buf, r.ptr);
}

std::string vecText(const glm::dvec3& v) {
    return "[" + numberText(v.x) + ", " + numberText(v.y) + ", " + numberText(v.z) + "]";
}

std::string dimsText(const std::array<int64_t, 3>& d) {
    return std::to_string(d[0]) + " x " + std::to_string(d[1]) + " x " + std::to_string(d[2]);
}

void parseTextSamples(std::string_view text, int64_t count, SampleType t, std::vector<uint8_t>& out,
                      const FieldRef& where) {
    const size_t eb = sampleBytes(t);
    // Every number takes at least one character and one separator: reject before allocating.
    if (count > int64_t(text.size() / 2 + 1))
        fail(where, "the text holds at most " + std::to_string(text.size() / 2 + 1) +
                        " numbers but " + std::to_string(count) + " samples are needed");
    const size_t start = out.size();
    out.resize(start + size_t(count) * eb);
    uint8_t* dst = out.data() + start;
    const char* p = text.data();
    const char* end = text.data() + text.size();
    for (int64_t i = 0; i < count; ++i) {
        while (p < end && isSpace(*p))
            ++p;
        const char* q = p;
        while (q < end && !isSpace(*q))
            ++q;
        if (q == p)
            fail(where, "too few numbers: expected " + std::to_string(count) + ", found " +
                            std::to_string(i));
        const std::string_view tok(p, size_t(q - p));
        double v = 0;
        if (!parseDouble(tok, v))
            fail({where.file, where.field, std::string(tok.substr(0, 40))},
                 "sample " + std::to_string(i) + " is not a number");
        const bool isFloat = t == SampleType::Float32 || t == SampleType::Float64;
        if (!isFloat && (std::floor(v) != v))
            fail({where.file, where.field, std::string(tok.substr(0, 40))},
                 "sample " + std::to_string(i) + " is not a whole number, but the type is " +
                     sampleTypeName(t));
        bool fits = true;
        switch (t) {
        case SampleType::UInt8:
            fits = integerFits<uint8_t>(v);
            break;
        case SampleType::Int8:
            fits = integerFits<int8_t>(v);
            break;
        case SampleType::UInt16:
            fits = integerFits<uint16_t>(v);
            break;
        case SampleType::Int16:
            fits = integerFits<int16_t>(v);
            break;
        case SampleType::UInt32:
            fits = integerFits<uint32_t>(v);
            break;
        case SampleType::Int32:
            fits = integerFits<int32_t>(v);
            break;
        case SampleType::Float32:
            fits = !std::isfinite(v) || std::fabs(v) <= std::numeric_limits<float>::max();
            break;
        case SampleType::Float64:
            break;
        }
        if (!fits)
            fail({where.file, where.field, std::string(tok.substr(0, 40))},
                 "sample " + std::to_string(i) + " does not fit " + sampleTypeName(t));
        uint8_t* d = dst + size_t(i) * eb;
        auto store = [&](auto x) { std::memcpy(d, &x, sizeof(x)); };
        switch (t) {
        case SampleType::UInt8:
            store(uint8_t(v));
            break;
        case SampleType::Int8:
            store(int8_t(v));
            break;
        case SampleType::UInt16:
            store(uint16_t(v));
            break;
        case SampleType::Int16:
            store(int16_t(v));
            break;
        case SampleType::UInt32:
            store(uint32_t(v));
            break;
        case SampleType::Int32:
            store(int32_t(v));
            break;
        case SampleType::Float32:
            store(float(v));
            break;
        case SampleType::Float64:
            store(v);
            break;
        }
        p = q;
    }
}

} // namespace dvrx::io
