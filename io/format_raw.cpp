// Headerless raw volumes (.raw, .raw.gz): dims and dtype from the request or from a NAME.json
// sidecar as in ../shared/data.

#include <cmath>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "io/format_common.h"

namespace dvrx::io {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

/// x.raw → x.json, x.raw.gz → x.json, x.gz → x.json, x → x.json.
fs::path sidecarPath(const fs::path& file) {
    fs::path p = file;
    if (p.extension() == ".gz")
        p.replace_extension();
    p.replace_extension(".json");
    return p;
}

struct Sidecar {
    std::string file;
    json doc;
};

std::optional<Sidecar> readSidecar(const fs::path& dataFile) {
    const fs::path path = sidecarPath(dataFile);
    std::error_code ec;
    if (path == dataFile || !fs::is_regular_file(path, ec))
        return std::nullopt;
    constexpr size_t kMaxSidecar = size_t(16) << 20;
    const std::string text = readFilePrefix(path, kMaxSidecar + 1);
    if (text.size() > kMaxSidecar)
        fail({path.string(), "", ""}, "the sidecar is larger than 16 MiB");
    Sidecar s{path.string(), {}};
    try {
        s.doc = json::parse(text);
    } catch (const json::exception& e) {
        fail({s.file, "", ""}, std::string("malformed JSON: ") + e.what());
    }
    if (!s.doc.is_object())
        fail({s.file, "", ""}, "the sidecar must be a JSON object");
    // A scene named like its volume (vol.json beside vol.raw) is not that volume's sidecar.
    if (s.doc.contains("volume"))
        return std::nullopt;
    return s;
}

/// True when NAME.json beside the data file is a scene (it has a "volume" key), not a sidecar.
bool sidecarIsScene(const fs::path& dataFile) {
    const fs::path path = sidecarPath(dataFile);
    std::error_code ec;
    if (path == dataFile || !fs::is_regular_file(path, ec))
        return false;
    const json doc = json::parse(readFilePrefix(path, size_t(16) << 20), nullptr, false);
    return doc.is_object() && doc.contains("volume");
}

std::string jsonText(const json& j) {
    std::string t = j.dump();
    return t.size() > 80 ? t.substr(0, 77) + "..." : t;
}

std::array<int64_t, 3> sidecarDims(const Sidecar& s) {
    const json& j = s.doc.at("dims");
    std::array<int64_t, 3> d{};
    if (!j.is_array() || j.size() != 3)
        fail({s.file, "dims", jsonText(j)}, "dims must be an array of 3 integers [nx, ny, nz]");
    for (size_t a = 0; a < 3; ++a) {
        if (!j[a].is_number_integer())
            fail({s.file, "dims", jsonText(j)}, "dims must be an array of 3 integers");
        d[a] = j[a].is_number_unsigned() && j[a].get<uint64_t>() > uint64_t(INT64_MAX)
                   ? INT64_MAX
                   : j[a].get<int64_t>();
    }
    return d;
}

std::optional<glm::dvec3> sidecarVec(const Sidecar& s, const char* key) {
    if (!s.doc.contains(key) || s.doc.at(key).is_null())
        return std::nullopt;
    const json& j = s.doc.at(key);
    if (!j.is_array() || j.size() != 3)
        fail({s.file, key, jsonText(j)}, std::string(key) + " must be an array of 3 numbers");
    glm::dvec3 v;
    for (size_t a = 0; a < 3; ++a) {
        if (!j[a].is_number())
            fail({s.file, key, jsonText(j)}, std::string(key) + " must be an array of 3 numbers");
        v[int(a)] = j[a].get<double>();
    }
    return v;
}

} // namespace

DecodedVolume readRawVolume(const VolumeFileRequest& request) {
    const fs::path& path = request.file;
    const std::string file = path.string();
    const std::string& prefix = request.fieldPrefix;
    regularFileSize(path, prefix);

    // Where dims and dtype come from: the request first, the sidecar for what it leaves open.
    const std::optional<Sidecar> side = readSidecar(path);
    if ((!request.dims || !request.dtype) && !side)
        fail({file, prefix + (request.dims ? ".dtype" : ".dims"), ""},
             "a raw volume needs dims and dtype: give them (volume.dims, volume.dtype) or put "
             "a sidecar " +
                 sidecarPath(path).filename().string() + " next to it" +
                 (sidecarIsScene(path) ? " (the " + sidecarPath(path).filename().string() +
                                             " there is a scene, not a sidecar: it is not read "
                                             "for dims and dtype)"
                                       : ""));

    std::array<int64_t, 3> dims{};
    FieldRef dimsRef;
    if (request.dims) {
        dims = {request.dims->x, request.dims->y, request.dims->z};
        dimsRef = {file, prefix + ".dims",
                   "[" + std::to_string(dims[0]) + ", " + std::to_string(dims[1]) + ", " +
                       std::to_string(dims[2]) + "]"};
    } else {
        if (!side->doc.contains("dims"))
            fail({side->file, "dims", ""}, "the sidecar has no dims");
        dims = sidecarDims(*side);
        dimsRef = {side->file, "dims", jsonText(side->doc.at("dims"))};
    }

    std::string typeName;
    FieldRef typeRef;
    if (request.dtype) {
        typeName = *request.dtype;
        typeRef = {file, prefix + ".dtype", typeName};
    } else {
        if (!side->doc.contains("dtype") || !side->doc.at("dtype").is_string())
            fail({side->file, "dtype",
                  side->doc.contains("dtype") ? jsonText(side->doc["dtype"]) : ""},
                 "the sidecar needs a dtype string");
        typeName = side->doc.at("dtype").get<std::string>();
        typeRef = {side->file, "dtype", typeName};
    }
    const std::optional<SampleType> type = sampleTypeFromName(typeName);
    if (!type)
        fail(typeRef, "unknown dtype; use one of " + sampleTypeNames());

    // Byte order: SPEC §9 says little-endian; a sidecar may say "big". "n/a ..." is what the
    // shared data writes for 1-byte types.
    bool bigEndian = false;
    if (side && side->doc.contains("endianness")) {
        const json& e = side->doc.at("endianness");
        const std::string s = e.is_string() ? lowerCase(e.get<std::string>()) : "";
        if (s == "big")
            bigEndian = true;
        else if (s != "little" && s.rfind("n/a", 0) != 0)
            fail({side->file, "endianness", jsonText(e)},
                 "endianness must be \"little\", \"big\" or \"n/a\"");
        else if (s.rfind("n/a", 0) == 0 && sampleBytes(*type) > 1)
            fail({side->file, "endianness", jsonText(e)},
                 std::string("a byte order is needed for ") + sampleTypeName(*type));
    }

    const VoxelCount count = checkedVoxelCount(dims, sampleBytes(*type), request.limits, dimsRef);
    const FieldRef sizeRef{file, dimsRef.field, dimsRef.value};

    // Compare with what the file can hold before reading or allocating anything of that size.
    const int64_t onDisk = regularFileSize(path, prefix);
    Payload payload;
    DecodedVolume out;
    out.dims = glm::ivec3(int(dims[0]), int(dims[1]), int(dims[2]));
    out.dimsSource = dimsRef;
    const std::string head = readFilePrefix(path, 2);
    const bool gzip = head.size() == 2 && uint8_t(head[0]) == 0x1f && uint8_t(head[1]) == 0x8b;
    if (!gzip && onDisk != count.bytes)
        fail(sizeRef,
             sizeMismatchReason(dims, *type, count.bytes, onDisk,
                                onDisk < count.bytes ? "the file is too short (truncated?)"
                                                     : "the file is larger than the dims say"));
    if (!gzip && seekRegion(request)) {
        // A region: only the rows of its box (the file's size is checked above).
        readRegionSamples(path, 0, *type, bigEndian, *request.region, file, out);
    } else {
        if (gzip && count.bytes > maxInflatedBytes(onDisk))
            fail(sizeRef, "a gzip file of " + std::to_string(onDisk) + " bytes cannot hold the " +
                              std::to_string(count.bytes) + " bytes the dims and dtype need");
        payload = readPayload(path, count.bytes);
        if (payload.exceeded)
            fail(sizeRef, "the decompressed file is larger than the " +
                              std::to_string(count.bytes) + " bytes that " + dimsText(dims) + " " +
                              sampleTypeName(*type) + " needs");
        if (int64_t(payload.bytes.size()) != count.bytes)
            fail(sizeRef,
                 sizeMismatchReason(dims, *type, count.bytes, int64_t(payload.bytes.size()),
                                    "the decompressed file is too short (truncated?)"));

        decodeSamples(payload.bytes.data(), count.voxels, *type, bigEndian, bigEndian, std::nullopt,
                      file, out);
    }

    if (side) {
        out.spacing = sidecarVec(*side, "spacing");
        if (out.spacing)
            out.spacingSource = {side->file, "spacing", jsonText(side->doc.at("spacing"))};
        out.origin = sidecarVec(*side, "origin");
        if (out.origin && !(std::isfinite(out.origin->x) && std::isfinite(out.origin->y) &&
                            std::isfinite(out.origin->z)))
            fail({side->file, "origin", jsonText(side->doc.at("origin"))}, "origin must be finite");
        // The sidecar's checksum, when present, guards against a damaged or different payload.
        // A region read that did not hash the whole payload (sha256 "region") leaves the check
        // to the rank that did (rank 0; its error stops every rank: VolumeRegion::combine).
        if (side->doc.contains("raw_sha256") && side->doc.at("raw_sha256").is_string() &&
            !request.dims && !request.dtype && out.sha256 != "region") {
            const std::string want = lowerCase(side->doc.at("raw_sha256").get<std::string>());
            if (want != out.sha256)
                fail({side->file, "raw_sha256", want}, "the payload of " + file + " has SHA-256 " +
                                                           out.sha256 +
                                                           ", not the one the sidecar records");
        }
    }
    return out;
}

} // namespace dvrx::io
