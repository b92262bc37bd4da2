// NRRD (.nrrd, .nhdr) through teem. teem parses the header and decodes every encoding (raw,
// gzip, bzip2, ascii, hex) and detached data files; we bound sizes first and convert after.

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <sys/stat.h>

#include <air.h>
#include <biff.h>
#include <nrrd.h>

#include "core/error.h"
#include "io/format_common.h"

namespace dvrx::io {

namespace fs = std::filesystem;

namespace {

// biff keeps its messages in process-global state; one NRRD load at a time.
std::mutex g_teemMutex;

/// Take (and free) what teem has said through biff, as one line.
std::string takeBiffMessage() {
    char* err = biffGetDone(NRRD);
    std::string s = err ? err : "";
    std::free(err);
    std::string line;
    for (char c : trimView(s))
        line += c == '\n' ? ' ' : c;
    return line.empty() ? "unknown teem error" : line;
}

/// The text between `open` and `close` after `after` in msg, or "".
std::string between(const std::string& msg, const std::string& after, char open, char close) {
    size_t p = msg.find(after);
    if (p == std::string::npos)
        return "";
    p = msg.find(open, p + after.size());
    if (p == std::string::npos)
        return "";
    const size_t q = msg.find(close, p + 1);
    return q == std::string::npos ? "" : msg.substr(p + 1, q - p - 1);
}

/// teem's message names the header field it could not parse ("trouble parsing sizes info
/// |3 x 5|"); lift that into the InputError's field and value.
[[noreturn]] void failFromBiff(const std::string& file, const std::string& what) {
    const std::string msg = takeBiffMessage();
    FieldRef where{file, "", ""};
    if (msg.find("as field identifier") != std::string::npos) {
        where.field = between(msg, "failed to parse", '"', '"');
        where.value = between(msg, "NRRD field identifier from in", '"', '"');
    } else if (size_t p = msg.find("trouble parsing "); p != std::string::npos) {
        const size_t start = p + 16;
        const size_t end = msg.find(" info", start);
        if (end != std::string::npos && end > start) {
            where.field = msg.substr(start, end - start);
            where.value = between(msg, "trouble parsing " + where.field + " info", '|', '|');
        }
    } else if (msg.find("couldn't open") != std::string::npos) {
        where.field = "data file";
        where.value = between(msg, "couldn't open", '"', '"');
    }
    fail(where, what + msg);
}

struct NrrdHolder {
    Nrrd* nrrd = nrrdNew();
    NrrdIoState* nio = nrrdIoStateNew();
    ~NrrdHolder() {
        if (nio && nio->dataFile) {
            std::fclose(nio->dataFile);
            nio->dataFile = nullptr;
        }
        nrrdIoStateNix(nio);
        nrrdNuke(nrrd);
    }
};

std::optional<SampleType> fromNrrdType(int t) {
    switch (t) {
    case nrrdTypeChar:
        return SampleType::Int8;
    case nrrdTypeUChar:
        return SampleType::UInt8;
    case nrrdTypeShort:
        return SampleType::Int16;
    case nrrdTypeUShort:
        return SampleType::UInt16;
    case nrrdTypeInt:
        return SampleType::Int32;
    case nrrdTypeUInt:
        return SampleType::UInt32;
    case nrrdTypeFloat:
        return SampleType::Float32;
    case nrrdTypeDouble:
        return SampleType::Float64;
    default:
        return std::nullopt;
    }
}

/// Header checks shared by both passes: 3 axes, a supported type, sizes within limits.
struct NrrdShape {
    std::array<int64_t, 3> dims{};
    SampleType type = SampleType::UInt8;
    VoxelCount count;
    FieldRef dimsRef;
};
NrrdShape checkShape(const Nrrd* n, const std::string& file, const ResourceLimits& limits) {
    if (n->dim != 3)
        fail({file, "dimension", std::to_string(n->dim)}, "a scalar volume needs exactly 3 axes");
    NrrdShape s;
    std::string sizes;
    for (unsigned a = 0; a < 3; ++a) {
        const size_t size = n->axis[a].size;
        s.dims[a] = size > size_t(INT64_MAX) ? INT64_MAX : int64_t(size);
        sizes.append(a ? " " : "").append(std::to_string(size));
    }
    s.dimsRef = {file, "sizes", sizes};
    const auto type = fromNrrdType(n->type);
    if (!type)
        fail({file, "type", airEnumStr(nrrdType, n->type)},
             "unsupported NRRD type; supported: signed char, uchar, short, ushort, int, uint, "
             "float, double");
    s.type = *type;
    s.count = checkedVoxelCount(s.dims, sampleBytes(s.type), limits, s.dimsRef);
    return s;
}

std::string directionText(const Nrrd* n) {
    std::string t;
    for (unsigned a = 0; a < 3; ++a) {
        t += a ? " (" : "(";
        for (unsigned c = 0; c < n->spaceDim; ++c)
            t.append(c ? "," : "").append(numberText(n->axis[a].spaceDirection[c]));
        t += ")";
    }
    return t;
}

/// The per-axis fields of a NRRD header: each needs the dimension, so it must come after the
/// "dimension" field (NRRD format definition, "Per-axis field specifications").
constexpr std::array<std::string_view, 12> kPerAxisFields = {
    "sizes",    "spacings", "thicknesses", "axis mins", "axismins", "axis maxs",
    "axismaxs", "centers",  "centerings",  "kinds",     "labels",   "units"};

/// The longest field line teem may quote in an error message: it formats "trouble parsing NRRD
/// field identifier from in \"<line>\"" (and a bad value of "space", …) into a fixed buffer of
/// 1025 bytes and overflows it from about 960 bytes on (found by nrrd_fuzz: the process aborts
/// with "buffer overflow detected").
constexpr size_t kMaxFieldLineBytes = 900;

/// One header line after the magic, before teem reads it. Refused: a field line longer than
/// kMaxFieldLineBytes (comments and key/value pairs, which teem never quotes, may be longer),
/// and a field that needs the dimension seen before the dimension — teem refuses that too, but
/// on "centers" and "kinds" it leaks its parse state (an airMop) doing so (found by nrrd_fuzz).
void checkHeaderLine(const std::string& file, std::string_view line, bool& haveDimension) {
    if (line.empty() || line.front() == '#' || line.find(":=") != std::string_view::npos)
        return; // a comment, or a key/value pair
    if (line.size() > kMaxFieldLineBytes)
        fail({file, "header", std::string(line.substr(0, 40)) + "…"},
             "a header field line of " + std::to_string(line.size()) +
                 " bytes; teem reads field lines of up to " + std::to_string(kMaxFieldLineBytes));
    const size_t colon = line.find(": ");
    if (colon == std::string_view::npos)
        return; // not a field: teem says what is wrong with it
    // teem matches field names in any case.
    std::string field(line.substr(0, colon));
    for (char& c : field)
        c = char(std::tolower(static_cast<unsigned char>(c)));
    if (field == "dimension") {
        haveDimension = true;
        return;
    }
    if (haveDimension ||
        std::find(kPerAxisFields.begin(), kPerAxisFields.end(), field) == kPerAxisFields.end())
        return;
    std::string value(trimView(line.substr(colon + 2)));
    fail({file, std::string(line.substr(0, colon)), value},
         "this per-axis field comes before the \"dimension\" field; a NRRD header gives the "
         "dimension first");
}

/// teem reads header lines of any length and any number of them. A NRRD header is a few hundred
/// bytes, so bound it (1 MiB) and every line (64 KiB) before teem sees the file; the header ends
/// at the first empty line (attached data) or at the end of the file (a detached header). Also
/// checks each line (checkHeaderLine).
void checkHeader(const fs::path& path, int64_t fileSize) {
    const std::string file = path.string();
    const std::string text = readFilePrefix(path, kMaxHeaderBytes + 1);
    size_t pos = 0;
    bool haveDimension = false;
    while (pos < text.size()) {
        size_t eol = text.find('\n', pos);
        if (eol == std::string::npos)
            eol = text.size();
        if (eol - pos > kMaxLineBytes)
            fail({file, "header", "line at byte " + std::to_string(pos)},
                 "a header line longer than 64 KiB: not a NRRD header");
        std::string_view line = std::string_view(text).substr(pos, eol - pos);
        if (!line.empty() && line.back() == '\r')
            line.remove_suffix(1);
        if (line.empty())
            return;
        if (pos > 0)
            checkHeaderLine(file, line, haveDimension);
        pos = eol + 1;
    }
    if (int64_t(text.size()) < fileSize)
        fail({file, "header", std::to_string(fileSize) + " bytes"},
             "the header is longer than 1 MiB (no empty line ends it): not a NRRD header");
}

/// The file's spacing and origin (the header's: the same with or without the data).
void nrrdGeometry(const Nrrd* n, const std::string& file, DecodedVolume& out) {
    // Spacing: "spacings", or the lengths of "space directions" (orientation not applied).
    glm::dvec3 spacing(1.0);
    bool haveSpacing = false, fromDirections = false;
    std::string spacingText;
    for (unsigned a = 0; a < 3; ++a) {
        double sp = NAN;
        double vec[NRRD_SPACE_DIM_MAX];
        const int status = nrrdSpacingCalculate(n, a, &sp, vec);
        if (status == nrrdSpacingStatusScalarNoSpace ||
            status == nrrdSpacingStatusScalarWithSpace || status == nrrdSpacingStatusDirection) {
            spacing[int(a)] = sp;
            haveSpacing = true;
            fromDirections |= status == nrrdSpacingStatusDirection;
        }
        spacingText.append(a ? " " : "").append(numberText(n->axis[a].spacing));
    }
    if (haveSpacing) {
        out.spacing = spacing;
        out.spacingSource = fromDirections ? FieldRef{file, "space directions", directionText(n)}
                                           : FieldRef{file, "spacings", spacingText};
    }
    if (n->spaceDim == 3 && std::isfinite(n->spaceOrigin[0]) && std::isfinite(n->spaceOrigin[1]) &&
        std::isfinite(n->spaceOrigin[2]))
        out.origin = glm::dvec3(n->spaceOrigin[0], n->spaceOrigin[1], n->spaceOrigin[2]);
}

} // namespace

DecodedVolume readNrrdVolume(const VolumeFileRequest& request) {
    const fs::path& path = request.file;
    const std::string file = path.string();
    const int64_t fileSize = regularFileSize(path, request.fieldPrefix);
    // The whole first line is the magic: with anything else teem tries its other formats
    // (plain text, PNM, VTK) on the file, and leaks memory when those fail (found by fuzzing:
    // "NRRD0004nan" followed by a "type:" line). So the line must be exactly NRRD000x.
    const std::string magic = readFilePrefix(path, 10);
    const bool lineEnds =
        magic.size() >= 9 &&
        (magic[8] == '\n' || (magic.size() == 10 && magic.compare(8, 2, "\r\n") == 0));
    if (magic.size() < 9 || magic.compare(0, 7, "NRRD000") != 0 || magic[7] < '1' ||
        magic[7] > '9' || !lineEnds)
        fail({file, "", ""}, "not a NRRD file: its first line is not the NRRD000x magic");
    checkHeader(path, fileSize);

    std::lock_guard<std::mutex> lock(g_teemMutex);

    // Pass 1: the header alone (no data read or allocated), with the single data file left
    // open at the start of its data so we can see how many bytes it holds.
    {
        NrrdHolder head;
        head.nio->skipData = 1;
        head.nio->keepNrrdDataFileOpen = 1;
        if (nrrdLoad(head.nrrd, path.c_str(), head.nio))
            failFromBiff(file, "teem cannot read the NRRD header: ");
        const NrrdShape shape = checkShape(head.nrrd, file, request.limits);
        std::FILE* data = head.nio->dataFile;
        struct stat st {};
        const long pos = data ? std::ftell(data) : -1;
        if (data && pos >= 0 && fstat(fileno(data), &st) == 0 && S_ISREG(st.st_mode)) {
            const int64_t avail = int64_t(st.st_size) - pos;
            const NrrdEncoding* enc = head.nio->encoding;
            const int64_t need = shape.count.bytes;
            bool fits = true;
            if (enc == nrrdEncodingRaw)
                fits = avail >= need;
            else if (enc == nrrdEncodingGzip)
                fits = need <= maxInflatedBytes(avail);
            else if (enc == nrrdEncodingHex)
                fits = need <= avail / 2;
            else if (enc == nrrdEncodingAscii)
                fits = shape.count.voxels <= avail / 2 + 1;
            if (!fits)
                fail(shape.dimsRef,
                     sizeMismatchReason(shape.dims, shape.type, need, avail,
                                        std::string("the ") + enc->name +
                                            "-encoded data is too short (truncated?)"));
            // A region of raw-encoded data in one data file (attached or detached): only the
            // rows of its box, read at their offsets from the data's start.
            if (enc == nrrdEncodingRaw && seekRegion(request) && head.nio->lineSkip == 0 &&
                head.nio->byteSkip == 0 && !head.nio->dataFSkip && !head.nio->dataFNFormat &&
                head.nio->dataFNArr->len <= 1) {
                DecodedVolume out;
                out.dims = glm::ivec3(int(shape.dims[0]), int(shape.dims[1]), int(shape.dims[2]));
                out.dimsSource = shape.dimsRef;
                const bool big = sampleBytes(shape.type) > 1 && head.nio->endian == airEndianBig;
                readRegionSamples(fileno(data), pos, shape.type, big, *request.region, file, out);
                nrrdGeometry(head.nrrd, file, out);
                return out;
            }
            // teem stops inflating once it has its bytes and checks neither the end marker nor
            // the CRC, so a cut-off gzip payload would pass: check the stream ourselves.
            if (enc == nrrdEncodingGzip && head.nio->lineSkip == 0 && head.nio->byteSkip == 0) {
                const int64_t got = verifyGzipStream(data, file);
                if (got < need)
                    fail(shape.dimsRef, sizeMismatchReason(shape.dims, shape.type, need, got,
                                                           "the gzip data are too short"));
            }
        }
    }

    // Pass 2: the whole file.
    NrrdHolder full;
    if (nrrdLoad(full.nrrd, path.c_str(), full.nio))
        failFromBiff(file, "teem cannot read the NRRD file: ");
    const Nrrd* n = full.nrrd;
    const NrrdShape shape = checkShape(n, file, request.limits);
    if (!n->data)
        fail({file, "", ""}, "teem returned no data");

    DecodedVolume out;
    out.dims = glm::ivec3(int(shape.dims[0]), int(shape.dims[1]), int(shape.dims[2]));
    out.dimsSource = shape.dimsRef;
    // teem swaps to host order on read; the hash is of the samples in the file's order.
    const bool storedBig =
        full.nio->encoding && full.nio->encoding->endianMatters && full.nio->endian == airEndianBig;
    decodeSamples(static_cast<const uint8_t*>(n->data), shape.count.voxels, shape.type,
                  hostBigEndian(), sampleBytes(shape.type) > 1 && storedBig, std::nullopt, file,
                  out);

    nrrdGeometry(n, file, out);
    return out;
}

} // namespace dvrx::io
