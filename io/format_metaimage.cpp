// MetaImage (.mha with the data inside, .mhd with a separate data file): our own parser of the
// "Key = Value" header, which ends at the ElementDataFile line.

#include <cmath>
#include <map>

#include "core/error.h"
#include "io/format_common.h"

namespace dvrx::io {

namespace fs = std::filesystem;

namespace {

struct HeaderEntry {
    std::string key; ///< as written (for messages)
    std::string value;
};

struct MetaHeader {
    std::map<std::string, HeaderEntry> entries; ///< by lower-case key
    size_t dataOffset = 0;                      ///< first byte after the ElementDataFile line

    const HeaderEntry* find(const std::string& lowerKey) const {
        auto it = entries.find(lowerKey);
        return it == entries.end() ? nullptr : &it->second;
    }
};

MetaHeader parseHeader(const std::string& text, bool wholeFile, const std::string& file) {
    MetaHeader h;
    size_t pos = 0;
    while (pos < text.size()) {
        size_t eol = text.find('\n', pos);
        const bool lastLine = eol == std::string::npos;
        if (lastLine && !wholeFile)
            fail({file, "", ""}, "the header is longer than 1 MiB or has no ElementDataFile line");
        if (lastLine)
            eol = text.size();
        if (eol - pos > kMaxLineBytes)
            fail({file, "", ""}, "header line at byte " + std::to_string(pos) +
                                     " is longer than 64 KiB: not a MetaImage header");
        const std::string_view line = trimView(std::string_view(text).substr(pos, eol - pos));
        pos = lastLine ? text.size() : eol + 1;
        if (line.empty())
            continue;
        const size_t eq = line.find('=');
        if (eq == std::string_view::npos)
            fail({file, "", std::string(line.substr(0, 60))},
                 "malformed header line: expected 'Key = Value'");
        HeaderEntry e{std::string(trimView(line.substr(0, eq))),
                      std::string(trimView(line.substr(eq + 1)))};
        if (e.key.empty())
            fail({file, "", std::string(line.substr(0, 60))}, "header line without a key");
        const std::string lower = lowerCase(e.key);
        h.entries[lower] = e;
        if (lower == "elementdatafile") {
            h.dataOffset = pos;
            return h;
        }
    }
    fail({file, "ElementDataFile", ""}, "the header has no ElementDataFile line");
}

bool parseBool(const MetaHeader& h, const std::string& lowerKey, bool fallback,
               const std::string& file) {
    const HeaderEntry* e = h.find(lowerKey);
    if (!e)
        return fallback;
    const std::string v = lowerCase(e->value);
    if (v == "true" || v == "1")
        return true;
    if (v == "false" || v == "0")
        return false;
    fail({file, e->key, e->value}, "expected True or False");
}

std::vector<double> parseNumbers(const HeaderEntry& e, size_t count, const std::string& file) {
    const auto words = splitWords(e.value);
    if (words.size() != count)
        fail({file, e.key, e.value}, "expected " + std::to_string(count) + " numbers");
    std::vector<double> v(count);
    for (size_t i = 0; i < count; ++i)
        if (!parseDouble(words[i], v[i]))
            fail({file, e.key, e.value}, "'" + words[i] + "' is not a number");
    return v;
}

std::optional<SampleType> fromMetType(const std::string& s) {
    static const std::map<std::string, SampleType> kMetaTypes = {
        {"MET_UCHAR", SampleType::UInt8},   {"MET_CHAR", SampleType::Int8},
        {"MET_USHORT", SampleType::UInt16}, {"MET_SHORT", SampleType::Int16},
        {"MET_UINT", SampleType::UInt32},   {"MET_INT", SampleType::Int32},
        {"MET_FLOAT", SampleType::Float32}, {"MET_DOUBLE", SampleType::Float64},
    };
    auto it = kMetaTypes.find(s);
    return it == kMetaTypes.end() ? std::nullopt : std::optional<SampleType>(it->second);
}

const HeaderEntry& required(const MetaHeader& h, const std::string& lowerKey,
                            const std::string& key, const std::string& file) {
    const HeaderEntry* e = h.find(lowerKey);
    if (!e)
        fail({file, key, ""}, "the MetaImage header has no " + key);
    return *e;
}

} // namespace

DecodedVolume readMetaImageVolume(const VolumeFileRequest& request) {
    const fs::path& path = request.file;
    const std::string file = path.string();
    const int64_t headerFileSize = regularFileSize(path, request.fieldPrefix);
    const std::string text = readFilePrefix(path, kMaxHeaderBytes);
    const MetaHeader h = parseHeader(text, int64_t(text.size()) == headerFileSize, file);

    // What kind of object, how many dimensions and channels.
    if (const HeaderEntry* e = h.find("objecttype"); e && lowerCase(e->value) != "image")
        fail({file, e->key, e->value}, "only ObjectType = Image is supported");
    const HeaderEntry& ndimsE = required(h, "ndims", "NDims", file);
    int64_t ndims = 0;
    if (!parseInt64(ndimsE.value, ndims) || ndims != 3)
        fail({file, ndimsE.key, ndimsE.value}, "a volume needs NDims = 3");
    if (const HeaderEntry* e = h.find("elementnumberofchannels")) {
        int64_t ch = 0;
        if (!parseInt64(e->value, ch) || ch != 1)
            fail({file, e->key, e->value}, "only scalar volumes (1 channel) are supported");
    }

    // Dims and type, checked before anything is read.
    const HeaderEntry& dimE = required(h, "dimsize", "DimSize", file);
    const auto dimWords = splitWords(dimE.value);
    std::array<int64_t, 3> dims{};
    if (dimWords.size() != 3)
        fail({file, dimE.key, dimE.value}, "expected 3 integers");
    for (size_t a = 0; a < 3; ++a)
        if (!parseInt64(dimWords[a], dims[a]))
            fail({file, dimE.key, dimE.value}, "'" + dimWords[a] + "' is not an integer");
    const FieldRef dimsRef{file, dimE.key, dimE.value};
    const HeaderEntry& typeE = required(h, "elementtype", "ElementType", file);
    const auto type = fromMetType(typeE.value);
    if (!type)
        fail({file, typeE.key, typeE.value},
             "unsupported ElementType; supported: MET_UCHAR MET_CHAR MET_USHORT MET_SHORT "
             "MET_UINT MET_INT MET_FLOAT MET_DOUBLE");
    const VoxelCount count = checkedVoxelCount(dims, sampleBytes(*type), request.limits, dimsRef);

    // Encoding of the data.
    const bool binary = parseBool(h, "binarydata", true, file);
    bool msb = parseBool(h, "binarydatabyteordermsb", false, file);
    msb = parseBool(h, "elementbyteordermsb", msb, file);
    const bool compressed = parseBool(h, "compresseddata", false, file);
    if (compressed && !binary)
        fail({file, "CompressedData", "True"}, "compressed ASCII data is not supported");

    // Where the data is: after the header (LOCAL) or in a file next to the header.
    const HeaderEntry& dataE = *h.find("elementdatafile");
    fs::path dataPath = path;
    int64_t dataOffset = int64_t(h.dataOffset);
    const std::string dataLower = lowerCase(dataE.value);
    if (dataLower != "local") {
        if (dataLower.rfind("list", 0) == 0 || dataE.value.find('%') != std::string::npos)
            fail({file, dataE.key, dataE.value},
                 "lists and patterns of data files are not supported; use one file or LOCAL");
        if (dataE.value.empty())
            fail({file, dataE.key, ""}, "empty data file name");
        const fs::path named(dataE.value);
        dataPath = named.is_absolute() ? named : path.parent_path() / named;
        std::error_code ec;
        if (!fs::is_regular_file(dataPath, ec))
            fail({file, dataE.key, dataE.value},
                 "the data file " + dataPath.string() + " does not exist");
        dataOffset = 0;
        if (const HeaderEntry* e = h.find("headersize")) {
            int64_t skip = 0;
            if (!parseInt64(e->value, skip) || skip < -1)
                fail({file, e->key, e->value}, "HeaderSize must be an integer >= 0 (or -1)");
            const int64_t size = regularFileSize(dataPath);
            // -1: the data are the last bytes of the file (MetaIO's convention).
            dataOffset = skip >= 0 ? skip : (compressed || !binary ? 0 : size - count.bytes);
            if (dataOffset < 0)
                dataOffset = 0; // too short: reported below as truncation
        }
    }
    const std::string dataFile = dataPath.string();
    const int64_t dataSize = regularFileSize(dataPath);
    const int64_t avail = std::max<int64_t>(0, dataSize - dataOffset);

    DecodedVolume out;
    out.dims = glm::ivec3(int(dims[0]), int(dims[1]), int(dims[2]));
    out.dimsSource = dimsRef;
    if (!binary) {
        const std::vector<uint8_t> rest = readFileRange(dataPath, dataOffset, avail);
        std::vector<uint8_t> samples;
        parseTextSamples(std::string_view(reinterpret_cast<const char*>(rest.data()), rest.size()),
                         count.voxels, *type, samples, {dataFile, "data", ""});
        decodeSamples(samples.data(), count.voxels, *type, hostBigEndian(), false, std::nullopt,
                      dataFile, out);
    } else if (compressed) {
        int64_t compSize = avail;
        if (const HeaderEntry* e = h.find("compresseddatasize")) {
            if (!parseInt64(e->value, compSize) || compSize < 0)
                fail({file, e->key, e->value}, "expected a byte count");
            if (compSize > avail)
                fail({file, e->key, e->value}, "the file holds only " + std::to_string(avail) +
                                                   " bytes of compressed data (truncated?)");
        }
        if (count.bytes > maxInflatedBytes(compSize))
            fail(dimsRef, "compressed data of " + std::to_string(compSize) +
                              " bytes cannot hold the " + std::to_string(count.bytes) +
                              " bytes that DimSize and ElementType need");
        const std::vector<uint8_t> packed = readFileRange(dataPath, dataOffset, compSize);
        bool exceeded = false;
        const std::vector<uint8_t> bytes =
            inflateBuffer(packed.data(), packed.size(), count.bytes, exceeded, dataFile);
        if (exceeded)
            fail(dimsRef, "the decompressed data are larger than the " +
                              std::to_string(count.bytes) + " bytes DimSize and ElementType say");
        if (int64_t(bytes.size()) != count.bytes)
            fail(dimsRef, sizeMismatchReason(dims, *type, count.bytes, int64_t(bytes.size()),
                                             "the decompressed data are too short"));
        decodeSamples(bytes.data(), count.voxels, *type, msb, msb, std::nullopt, dataFile, out);
    } else {
        if (avail < count.bytes)
            fail(dimsRef, sizeMismatchReason(dims, *type, count.bytes, avail,
                                             "the data are too short (truncated?)"));
        if (seekRegion(request)) { // uncompressed binary: only the region's rows
            readRegionSamples(dataPath, dataOffset, *type, msb, *request.region, dataFile, out);
        } else {
            const std::vector<uint8_t> bytes = readFileRange(dataPath, dataOffset, count.bytes);
            decodeSamples(bytes.data(), count.voxels, *type, msb, msb, std::nullopt, dataFile, out);
        }
    }

    // Geometry: ElementSpacing (else ElementSize) and Offset/Position/Origin. TransformMatrix,
    // CenterOfRotation and AnatomicalOrientation are not applied (docs/inputs.md).
    const HeaderEntry* spE = h.find("elementspacing");
    if (!spE)
        spE = h.find("elementsize");
    if (spE) {
        const auto v = parseNumbers(*spE, 3, file);
        out.spacing = glm::dvec3(v[0], v[1], v[2]);
        out.spacingSource = {file, spE->key, spE->value};
    }
    for (const char* key : {"offset", "position", "origin"}) {
        if (const HeaderEntry* e = h.find(key)) {
            const auto v = parseNumbers(*e, 3, file);
            out.origin = glm::dvec3(v[0], v[1], v[2]);
            break;
        }
    }
    return out;
}

} // namespace dvrx::io
