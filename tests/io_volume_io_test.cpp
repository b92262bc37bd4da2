// Volume readers (io/volume_io.h): every shared dataset against its sidecar, round trips of
// hand-written NRRD, MetaImage, VTK legacy and NIfTI-1 files (both byte orders), and every
// class of bad input giving an InputError with the expected file, field and value.

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include <nlohmann/json.hpp>
#include <zlib.h>

#include "core/error.h"
#include "io/sha256.h"
#include "io/volume_io.h"
#include "tests/test_support.h"

using namespace dvrx;
namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using dvrx::test::writeText;

namespace {

// --- Helpers: bytes, compression, expectations ------------------------------------------------

void writeBytes(const fs::path& p, const std::string& bytes) {
    dvrx::test::writeText(p, bytes);
}

std::string gzipString(const std::string& data) {
    z_stream zs{};
    REQUIRE(deflateInit2(&zs, 6, Z_DEFLATED, MAX_WBITS + 16, 8, Z_DEFAULT_STRATEGY) == Z_OK);
    std::string out(deflateBound(&zs, uLong(data.size())) + 32, '\0');
    zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
    zs.avail_in = uInt(data.size());
    zs.next_out = reinterpret_cast<Bytef*>(out.data());
    zs.avail_out = uInt(out.size());
    REQUIRE(deflate(&zs, Z_FINISH) == Z_STREAM_END);
    out.resize(zs.total_out);
    deflateEnd(&zs);
    return out;
}

std::string zlibString(const std::string& data) {
    uLongf size = compressBound(uLong(data.size()));
    std::string out(size, '\0');
    REQUIRE(compress2(reinterpret_cast<Bytef*>(out.data()), &size,
                      reinterpret_cast<const Bytef*>(data.data()), uLong(data.size()), 6) == Z_OK);
    out.resize(size);
    return out;
}

/// Samples of type T packed in little- or big-endian order.
template <class T> std::string pack(const std::vector<double>& values, bool bigEndian) {
    std::string out;
    for (double v : values) {
        const T t = T(v);
        char b[sizeof(T)];
        std::memcpy(b, &t, sizeof(T));
        if (bigEndian)
            std::reverse(b, b + sizeof(T));
        out.append(b, sizeof(T));
    }
    return out;
}

/// v(i,j,k) = scale·(i + 3j + 12k) + offset over dims, x fastest.
std::vector<double> ramp(glm::ivec3 d, double scale = 1.0, double offset = 0.0) {
    std::vector<double> v;
    for (int k = 0; k < d.z; ++k)
        for (int j = 0; j < d.y; ++j)
            for (int i = 0; i < d.x; ++i)
                v.push_back(scale * (i + 3 * j + 12 * k) + offset);
    return v;
}

std::string asText(const std::vector<double>& values) {
    std::string s;
    int n = 0;
    for (double v : values) {
        char buf[64];
        std::snprintf(buf, sizeof(buf), "%.9g", v);
        s += buf;
        s += (++n % 7 == 0) ? "\n" : " ";
    }
    return s + "\n";
}

void requireValues(const Grid& g, const std::vector<double>& want) {
    REQUIRE(g.values().size() == want.size());
    size_t bad = 0, firstBad = 0;
    for (size_t n = 0; n < want.size(); ++n)
        if (g.values()[n] != float(want[n]) && bad++ == 0)
            firstBad = n;
    INFO("first mismatch at " << firstBad << ": " << g.values()[firstBad] << " vs "
                              << want[firstBad]);
    REQUIRE(bad == 0);
}

std::string shaOf(const std::string& bytes) {
    return sha256Hex(bytes.data(), bytes.size());
}

InputError expectInputError(const std::function<void()>& f) {
    try {
        f();
    } catch (const InputError& e) {
        return e;
    }
    FAIL("no InputError was thrown");
    return InputError("", "", "", "");
}

InputError loadError(const VolumeFileRequest& r) {
    return expectInputError([&] { (void)loadVolumeFile(r); });
}

VolumeFileRequest request(const fs::path& p) {
    VolumeFileRequest r;
    r.file = p;
    return r;
}

VolumeFileRequest rawRequest(const fs::path& p, glm::ivec3 dims, const std::string& dtype) {
    VolumeFileRequest r = request(p);
    r.dims = dims;
    r.dtype = dtype;
    return r;
}

const glm::ivec3 kDims{3, 4, 5};

// --- NIfTI-1 header written by hand ---------------------------------------------------------

struct NiftiSpec {
    std::array<int16_t, 8> dim{3, 3, 4, 5, 1, 1, 1, 1};
    int16_t datatype = 2; // DT_UINT8
    int16_t bitpix = 8;
    std::array<float, 8> pixdim{1, 1, 1, 1, 1, 1, 1, 1};
    float slope = 0, inter = 0;
    bool bigEndian = false;
    int32_t sizeofHdr = 348;
};

/// The 348-byte header plus 4 bytes of extension flags (all zero): vox_offset 352.
std::string niftiHeader(const NiftiSpec& s) {
    std::string h(352, '\0');
    auto put = [&](size_t off, auto v) {
        char b[sizeof(v)];
        std::memcpy(b, &v, sizeof(v));
        if (s.bigEndian)
            std::reverse(b, b + sizeof(v));
        std::memcpy(&h[off], b, sizeof(v));
    };
    put(0, s.sizeofHdr);
    for (int i = 0; i < 8; ++i)
        put(40 + 2 * size_t(i), s.dim[size_t(i)]);
    put(70, s.datatype);
    put(72, s.bitpix);
    for (int i = 0; i < 8; ++i)
        put(76 + 4 * size_t(i), s.pixdim[size_t(i)]);
    put(108, float(352));
    put(112, s.slope);
    put(116, s.inter);
    std::memcpy(&h[344], "n+1\0", 4);
    return h;
}

std::string nrrdHeader(const std::string& type, const std::string& sizes,
                       const std::string& encoding, const std::string& extra) {
    return "NRRD0004\n# written by the dvrx tests\ntype: " + type +
           "\ndimension: 3\nsizes: " + sizes + "\nencoding: " + encoding + "\n" + extra;
}

} // namespace

// =============================================================================================
// Real data

TEST_CASE("every shared dataset loads with the dims, range and checksum of its sidecar",
          "[io][io]") {
    const auto dir = dvrx::test::sharedData();
    if (dir.empty()) {
        WARN("../shared/data not found: skipped");
        return;
    }
    int loaded = 0;
    std::set<std::string> dtypes;
    bool sawGzip = false;
    for (const auto& entry : fs::directory_iterator(dir)) {
        if (entry.path().extension() != ".json")
            continue;
        std::ifstream f(entry.path());
        const auto doc = nlohmann::json::parse(f);
        const fs::path file = dir / doc.at("file").get<std::string>();
        INFO(file.string());
        const Grid g = loadVolumeFile(request(file));
        const auto dims = doc.at("dims");
        CHECK(g.dims() == glm::ivec3(dims[0].get<int>(), dims[1].get<int>(), dims[2].get<int>()));
        const auto [lo, hi] = g.valueRange();
        CHECK(lo == Approx(doc.at("value_min").get<double>()).margin(1e-6));
        CHECK(hi == Approx(doc.at("value_max").get<double>()).epsilon(1e-6));
        CHECK(g.provenance().sha256 == doc.at("raw_sha256").get<std::string>());
        CHECK(g.provenance().dtype == doc.at("dtype").get<std::string>());
        CHECK(g.provenance().source == file.string());
        if (doc.contains("spacing")) {
            const auto sp = doc.at("spacing");
            CHECK(g.spacing() ==
                  glm::dvec3(sp[0].get<double>(), sp[1].get<double>(), sp[2].get<double>()));
        }
        CHECK(g.origin() == glm::dvec3(0.0));
        dtypes.insert(g.provenance().dtype);
        sawGzip |= file.extension() == ".gz";
        ++loaded;
    }
    CHECK(loaded >= 15);
    CHECK(sawGzip);
    CHECK(dtypes.count("uint8") == 1);
    CHECK(dtypes.count("uint16") == 1);
    CHECK(dtypes.count("float32") == 1);
    CHECK(dtypes.count("float64") == 1);
}

TEST_CASE("a shared .raw.gz gives the same grid as its gunzipped .raw", "[io][io]") {
    const auto dir = dvrx::test::sharedData();
    if (dir.empty()) {
        WARN("../shared/data not found: skipped");
        return;
    }
    const auto tmp = dvrx::test::scratchDir("io-gz");
    const fs::path gz = dir / "mri_t1_stroke_124x160x140_uint8.raw.gz";
    const auto bytes = readFileBytes(gz, int64_t(1) << 30);
    writeBytes(tmp / "mri.raw", std::string(bytes.begin(), bytes.end()));
    const Grid a = loadVolumeFile(request(gz));
    const Grid b = loadVolumeFile(rawRequest(tmp / "mri.raw", {124, 160, 140}, "uint8"));
    CHECK(a.values() == b.values());
    CHECK(a.provenance().sha256 == b.provenance().sha256);
}

// =============================================================================================
// Raw

TEST_CASE("raw volumes read every dtype in both byte orders", "[io][io]") {
    const auto tmp = dvrx::test::scratchDir("io-raw");
    const auto v = ramp(kDims);
    const auto vs = ramp(kDims, -100.0, 3000.0); // signed values for int16/int32
    struct Case {
        std::string dtype;
        std::string bytes;
        std::vector<double> values;
    };
    const std::vector<Case> cases = {
        {"uint8", pack<uint8_t>(v, false), v},
        {"int8", pack<int8_t>(ramp(kDims, -1.0), false), ramp(kDims, -1.0)},
        {"uint16", pack<uint16_t>(ramp(kDims, 1000.0), false), ramp(kDims, 1000.0)},
        {"int16", pack<int16_t>(vs, false), vs},
        {"uint32", pack<uint32_t>(ramp(kDims, 1e6), false), ramp(kDims, 1e6)},
        {"int32", pack<int32_t>(ramp(kDims, -1e6), false), ramp(kDims, -1e6)},
        {"float32", pack<float>(ramp(kDims, 0.25, -3.5), false), ramp(kDims, 0.25, -3.5)},
        {"float64", pack<double>(ramp(kDims, 0.125, 1e3), false), ramp(kDims, 0.125, 1e3)},
    };
    for (const auto& c : cases) {
        INFO(c.dtype);
        const fs::path p = tmp / (c.dtype + ".raw");
        writeBytes(p, c.bytes);
        const Grid g = loadVolumeFile(rawRequest(p, kDims, c.dtype));
        CHECK(g.dims() == kDims);
        requireValues(g, c.values);
        CHECK(g.provenance().sha256 == shaOf(c.bytes));
        CHECK(g.provenance().dtype == c.dtype);
        CHECK(g.spacing() == glm::dvec3(1.0));
        CHECK(g.origin() == glm::dvec3(0.0));
    }
    SECTION("a big-endian sidecar") {
        const std::string be = pack<int16_t>(vs, true);
        writeBytes(tmp / "be.raw", be);
        writeText(tmp / "be.json", R"({"dims": [3, 4, 5], "dtype": "int16", "endianness": "big",
                                       "spacing": [0.5, 2, 3], "origin": [1, -2, 1e6]})");
        const Grid g = loadVolumeFile(request(tmp / "be.raw"));
        requireValues(g, vs);
        CHECK(g.provenance().sha256 == shaOf(be));
        CHECK(g.spacing() == glm::dvec3(0.5, 2, 3));
        CHECK(g.origin() == glm::dvec3(1, -2, 1e6));
    }
}

TEST_CASE("raw sidecars: NAME.json next to NAME.raw and NAME.raw.gz", "[io][io]") {
    const auto tmp = dvrx::test::scratchDir("io-sidecar");
    const auto v = ramp(kDims, 100.0);
    const std::string bytes = pack<uint16_t>(v, false);
    const std::string sidecar = R"({"dims": [3, 4, 5], "dtype": "uint16", "endianness": "little",
        "spacing": [1.5, 1.5, 2.5], "raw_sha256": ")" +
                                shaOf(bytes) + R"("})";
    writeBytes(tmp / "vol.raw.gz", gzipString(bytes));
    writeText(tmp / "vol.json", sidecar);
    const Grid g = loadVolumeFile(request(tmp / "vol.raw.gz"));
    requireValues(g, v);
    CHECK(g.provenance().sha256 == shaOf(bytes)); // the uncompressed payload, not the .gz
    CHECK(g.spacing() == glm::dvec3(1.5, 1.5, 2.5));

    SECTION("request overrides spacing and origin; dims from the request win") {
        VolumeFileRequest r = request(tmp / "vol.raw.gz");
        r.spacing = glm::dvec3(2, 3, 4);
        r.origin = glm::dvec3(-1, 0, 5);
        const Grid o = loadVolumeFile(r);
        CHECK(o.spacing() == glm::dvec3(2, 3, 4));
        CHECK(o.origin() == glm::dvec3(-1, 0, 5));
        r.dims = glm::ivec3(5, 4, 3);
        CHECK(loadVolumeFile(r).dims() == glm::ivec3(5, 4, 3));
    }
    SECTION("a gzip file with another extension is raw") {
        writeBytes(tmp / "other.bin", gzipString(bytes));
        writeText(tmp / "other.json", sidecar);
        requireValues(loadVolumeFile(request(tmp / "other.bin")), v);
    }
    SECTION("a plain .raw whose content is gzip is decompressed") {
        writeBytes(tmp / "sneaky.raw", gzipString(bytes));
        requireValues(loadVolumeFile(rawRequest(tmp / "sneaky.raw", kDims, "uint16")), v);
    }
    SECTION("a sidecar checksum that does not match the payload") {
        writeText(tmp / "vol.json", R"({"dims": [3, 4, 5], "dtype": "uint16",
            "endianness": "little", "raw_sha256": "00"})");
        const auto e = loadError(request(tmp / "vol.raw.gz"));
        CHECK(e.file() == (tmp / "vol.json").string());
        CHECK(e.field() == "raw_sha256");
    }
}

TEST_CASE("raw input errors name the file, field and value", "[io][io]") {
    const auto tmp = dvrx::test::scratchDir("io-raw-err");
    const fs::path p = tmp / "v.raw";
    const std::string file = p.string();
    writeBytes(p, pack<uint16_t>(ramp(kDims), false)); // 120 bytes

    SECTION("missing file") {
        const auto e = loadError(rawRequest(tmp / "nope.raw", kDims, "uint16"));
        CHECK(e.file() == (tmp / "nope.raw").string());
        CHECK(e.field() == "volume.file");
        CHECK(e.value() == (tmp / "nope.raw").string());
        CHECK_THAT(e.reason(), Contains("no such file"));
    }
    SECTION("a directory is not a volume") {
        const auto e = loadError(rawRequest(tmp, kDims, "uint16"));
        CHECK_THAT(e.reason(), Contains("not a regular file"));
    }
    SECTION("truncated: expected vs got") {
        const auto e = loadError(rawRequest(p, {3, 4, 6}, "uint16"));
        CHECK(e.file() == file);
        CHECK(e.field() == "volume.dims");
        CHECK(e.value() == "[3, 4, 6]");
        CHECK_THAT(e.reason(), Contains("expected 144 bytes") && Contains("got 120"));
    }
    SECTION("too many bytes") {
        const auto e = loadError(rawRequest(p, {3, 4, 4}, "uint16"));
        CHECK(e.field() == "volume.dims");
        CHECK_THAT(e.reason(), Contains("expected 96 bytes") && Contains("got 120"));
        CHECK_THAT(e.reason(), Contains("larger"));
    }
    SECTION("dims that overflow 64 bits") {
        const int big = std::numeric_limits<int>::max();
        VolumeFileRequest r = rawRequest(p, {big, big, big}, "float64");
        r.limits.maxVoxels = std::numeric_limits<int64_t>::max();
        const auto e = loadError(r);
        CHECK(e.field() == "volume.dims");
        CHECK(e.value() == "[2147483647, 2147483647, 2147483647]");
        CHECK_THAT(e.reason(), Contains("overflow"));
    }
    SECTION("dims < 2") {
        for (glm::ivec3 d : {glm::ivec3(1, 4, 30), glm::ivec3(60, 0, 1), glm::ivec3(-3, 4, 5)}) {
            const auto e = loadError(rawRequest(p, d, "uint8"));
            CHECK(e.field() == "volume.dims");
            CHECK_THAT(e.reason(), Contains("at least 2"));
        }
    }
    SECTION("unknown dtype") {
        const auto e = loadError(rawRequest(p, kDims, "uint64"));
        CHECK(e.field() == "volume.dtype");
        CHECK(e.value() == "uint64");
        CHECK_THAT(e.reason(), Contains("float32"));
    }
    SECTION("zero, negative, NaN and infinite spacing") {
        for (glm::dvec3 s : {glm::dvec3(1, 0, 1), glm::dvec3(-1, 1, 1), glm::dvec3(1, 1, NAN),
                             glm::dvec3(INFINITY, 1, 1)}) {
            VolumeFileRequest r = rawRequest(p, kDims, "uint16");
            r.spacing = s;
            const auto e = loadError(r);
            CHECK(e.field() == "volume.spacing");
            CHECK_THAT(e.reason(), Contains("> 0"));
        }
        writeText(tmp / "v.json", R"({"dims": [3, 4, 5], "dtype": "uint16",
                                      "endianness": "little", "spacing": [1, 0, 1]})");
        const auto e = loadError(request(p));
        CHECK(e.file() == (tmp / "v.json").string());
        CHECK(e.field() == "spacing");
        CHECK(e.value() == "[1,0,1]");
    }
    SECTION("voxel count over the limit names --max-voxels") {
        VolumeFileRequest r = rawRequest(p, kDims, "uint16");
        r.limits.maxVoxels = 59;
        const auto e = loadError(r);
        CHECK(e.field() == "volume.dims");
        CHECK_THAT(e.reason(), Contains("--max-voxels") && Contains("59"));
        r.limits.maxVoxels = 60;
        CHECK(loadVolumeFile(r).vertexCount() == 60);
    }
    SECTION("no dims and no sidecar") {
        const auto e = loadError(request(p));
        CHECK(e.field() == "volume.dims");
        CHECK_THAT(e.reason(), Contains("v.json"));
    }
    SECTION("malformed and incomplete sidecars") {
        writeText(tmp / "v.json", "{\"dims\": [3, 4, 5], ");
        auto e = loadError(request(p));
        CHECK(e.file() == (tmp / "v.json").string());
        CHECK_THAT(e.reason(), Contains("malformed JSON"));
        writeText(tmp / "v.json", R"({"dims": [3, 4], "dtype": "uint16"})");
        e = loadError(request(p));
        CHECK(e.field() == "dims");
        CHECK(e.value() == "[3,4]");
        writeText(tmp / "v.json", R"({"dims": [3, 4, 5], "dtype": "half"})");
        e = loadError(request(p));
        CHECK(e.field() == "dtype");
        CHECK(e.value() == "half");
        writeText(tmp / "v.json", R"({"dims": [3, 4, 5], "dtype": "uint16", "endianness": "pdp"})");
        e = loadError(request(p));
        CHECK(e.field() == "endianness");
    }
    SECTION("the field prefix is used for request fields") {
        VolumeFileRequest r = rawRequest(p, {3, 4, 6}, "uint16");
        r.fieldPrefix = "volumes[1]";
        CHECK(loadError(r).field() == "volumes[1].dims");
    }
    SECTION("unknown extension without dims") {
        writeBytes(tmp / "v.xyz", "hello");
        const auto e = loadError(request(tmp / "v.xyz"));
        CHECK(e.field() == "volume.file");
        CHECK_THAT(e.reason(), Contains("unknown volume format") && Contains(".nrrd"));
    }
}

TEST_CASE("raw .gz errors: truncated, corrupt, too long, too short", "[io][io]") {
    const auto tmp = dvrx::test::scratchDir("io-gz-err");
    const std::string bytes = pack<float>(ramp(kDims, 0.5), false); // 240 bytes
    const std::string gz = gzipString(bytes);
    const fs::path p = tmp / "v.raw.gz";

    SECTION("truncated gzip stream") {
        for (size_t cut : {size_t(12), gz.size() / 2, gz.size() - 4, gz.size() - 1}) {
            INFO("cut at " << cut);
            writeBytes(p, gz.substr(0, cut));
            const auto e = loadError(rawRequest(p, kDims, "float32"));
            CHECK(e.file() == p.string());
            CHECK_THAT(e.reason(), Contains("truncated"));
        }
    }
    SECTION("corrupt CRC") {
        std::string bad = gz;
        bad[bad.size() - 6] ^= 0x55;
        writeBytes(p, bad);
        CHECK_THAT(loadError(rawRequest(p, kDims, "float32")).reason(), Contains("corrupt"));
    }
    SECTION("decompresses to more bytes than the dims say") {
        writeBytes(p, gz);
        const auto e = loadError(rawRequest(p, {3, 4, 4}, "float32"));
        CHECK(e.field() == "volume.dims");
        CHECK_THAT(e.reason(), Contains("larger"));
    }
    SECTION("decompresses to fewer bytes than the dims say") {
        writeBytes(p, gz);
        const auto e = loadError(rawRequest(p, {3, 4, 6}, "float32"));
        CHECK(e.field() == "volume.dims");
        CHECK_THAT(e.reason(), Contains("expected 288 bytes") && Contains("got 240"));
    }
    SECTION("a tiny .gz promising 65536^3 fails at once") {
        writeBytes(p, gz);
        VolumeFileRequest r = rawRequest(p, {65536, 65536, 65536}, "uint8");
        CHECK_THAT(loadError(r).reason(), Contains("--max-voxels"));
        r.limits.maxVoxels = std::numeric_limits<int64_t>::max();
        const auto e = loadError(r);
        CHECK(e.field() == "volume.dims");
        CHECK_THAT(e.reason(), Contains("cannot hold"));
    }
}

TEST_CASE("readFileBytes reads plain and gzip files and detects truncation", "[io][io]") {
    const auto tmp = dvrx::test::scratchDir("io-bytes");
    std::string data;
    for (uint32_t i = 0; i < 300000; ++i)
        data += char((i * 7919u) >> 5);
    writeBytes(tmp / "plain.bin", data);
    writeBytes(tmp / "z.gz", gzipString(data));
    writeBytes(tmp / "two.gz", gzipString(data.substr(0, 1000)) + gzipString(data.substr(1000)));
    const auto asString = [](const std::vector<uint8_t>& b) {
        return std::string(b.begin(), b.end());
    };
    CHECK(asString(readFileBytes(tmp / "plain.bin", 1 << 20)) == data);
    CHECK(asString(readFileBytes(tmp / "z.gz", 1 << 20)) == data);
    CHECK(asString(readFileBytes(tmp / "two.gz", 1 << 20)) == data); // gzip members concatenated
    writeBytes(tmp / "empty.bin", "");
    CHECK(readFileBytes(tmp / "empty.bin", 10).empty());

    auto e = expectInputError([&] { readFileBytes(tmp / "z.gz", 1000); });
    CHECK(e.file() == (tmp / "z.gz").string());
    CHECK_THAT(e.reason(), Contains("limit of 1000 bytes"));
    e = expectInputError([&] { readFileBytes(tmp / "plain.bin", 1000); });
    CHECK_THAT(e.reason(), Contains("limit"));
    CHECK(readFileBytes(tmp / "z.gz", int64_t(data.size())).size() == data.size());

    const std::string gz = gzipString(data);
    writeBytes(tmp / "cut.gz", gz.substr(0, gz.size() - 3));
    e = expectInputError([&] { readFileBytes(tmp / "cut.gz", 1 << 20); });
    CHECK_THAT(e.reason(), Contains("truncated"));
    e = expectInputError([&] { readFileBytes(tmp / "missing.gz", 1 << 20); });
    CHECK_THAT(e.reason(), Contains("no such file"));
}

// =============================================================================================
// NaN handling and sub-volumes

TEST_CASE("NaN and Inf samples are an error naming the vertex unless nanAs maps them", "[io][io]") {
    const auto tmp = dvrx::test::scratchDir("io-nan");
    auto v = ramp(kDims);
    v[1 + 3 * (2 + 4 * 3)] = NAN;      // vertex (1, 2, 3)
    v[2 + 3 * (0 + 4 * 4)] = INFINITY; // vertex (2, 0, 4)
    writeBytes(tmp / "nan.raw", pack<float>(v, false));
    VolumeFileRequest r = rawRequest(tmp / "nan.raw", kDims, "float32");
    auto e = loadError(r);
    CHECK(e.file() == (tmp / "nan.raw").string());
    CHECK(e.field() == "data");
    CHECK(e.value() == "NaN");
    CHECK_THAT(e.reason(), Contains("(1, 2, 3)") && Contains("--nan-as"));

    r.nanAs = -7.0;
    const Grid g = loadVolumeFile(r);
    CHECK(g.value(1, 2, 3) == -7.0f);
    CHECK(g.value(2, 0, 4) == -7.0f);
    CHECK(g.value(0, 0, 1) == 12.0f);

    std::vector<float> vals{1, 2, -INFINITY, 4, 5, 6, 7, 8};
    e = expectInputError([&] { checkFinite(vals, {2, 2, 2}, std::nullopt, "f"); });
    CHECK(e.value() == "-Inf");
    CHECK_THAT(e.reason(), Contains("(0, 1, 0)"));
    e = expectInputError([&] { checkFinite(vals, {2, 2, 2}, double(NAN), "f"); });
    CHECK(e.field() == "nan_as");

    SECTION("float64 beyond the float32 range") {
        auto w = ramp(kDims);
        w[5] = 1e300;
        writeBytes(tmp / "big.raw", pack<double>(w, false));
        const auto e2 = loadError(rawRequest(tmp / "big.raw", kDims, "float64"));
        CHECK(e2.field() == "data");
        CHECK_THAT(e2.reason(), Contains("(2, 1, 0)") && Contains("float32 range"));
    }
}

TEST_CASE("sub-volumes keep world positions and provenance", "[io][io]") {
    const auto tmp = dvrx::test::scratchDir("io-sub");
    writeBytes(tmp / "v.raw", pack<uint8_t>(ramp(kDims), false));
    VolumeFileRequest r = rawRequest(tmp / "v.raw", kDims, "uint8");
    r.spacing = glm::dvec3(0.5, 2, 4);
    r.origin = glm::dvec3(10, 20, 30);
    const Grid full = loadVolumeFile(r);
    r.subvolume = SubVolume{{1, 2, 1}, {2, 2, 3}};
    const Grid sub = loadVolumeFile(r);
    CHECK(sub.dims() == glm::ivec3(2, 2, 3));
    CHECK(sub.origin() == glm::dvec3(10.5, 24, 34));
    CHECK(sub.spacing() == full.spacing());
    CHECK(sub.provenance().sha256 == full.provenance().sha256);
    for (int k = 0; k < 3; ++k)
        for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 2; ++i)
                CHECK(sub.value(i, j, k) == full.value(i + 1, j + 2, k + 1));
    // World positions are kept: the same point samples to the same value.
    CHECK(sub.sampleWorld({10.75, 25, 36}) == Approx(full.sampleWorld({10.75, 25, 36})));

    for (const SubVolume& bad : {SubVolume{{2, 0, 0}, {2, 2, 2}}, SubVolume{{0, 0, 0}, {1, 2, 2}},
                                 SubVolume{{-1, 0, 0}, {2, 2, 2}},
                                 SubVolume{{0, 0, std::numeric_limits<int>::max()}, {2, 2, 2}}}) {
        r.subvolume = bad;
        const auto e = loadError(r);
        CHECK(e.field() == "volume.subvolume");
        CHECK(e.file() == (tmp / "v.raw").string());
        CHECK_THAT(e.value(), Contains("offset"));
    }
    const auto e = expectInputError([&] { extractSubVolume(full, {{0, 0, 0}, {3, 4, 6}}, "vol"); });
    CHECK(e.field() == "vol.subvolume");
}

// =============================================================================================
// NRRD

TEST_CASE("NRRD files read back exactly (raw, gzip, ascii, detached)", "[io][io]") {
    const auto tmp = dvrx::test::scratchDir("io-nrrd");
    SECTION("attached raw, big-endian short, spacings") {
        const auto v = ramp(kDims, -100.0, 3000.0);
        const std::string payload = pack<int16_t>(v, true);
        writeBytes(tmp / "a.nrrd",
                   nrrdHeader("short", "3 4 5", "raw", "endian: big\nspacings: 0.5 1 2\n\n") +
                       payload);
        const Grid g = loadVolumeFile(request(tmp / "a.nrrd"));
        requireValues(g, v);
        CHECK(g.spacing() == glm::dvec3(0.5, 1, 2));
        CHECK(g.origin() == glm::dvec3(0.0));
        CHECK(g.provenance().dtype == "int16");
        CHECK(g.provenance().sha256 == shaOf(payload)); // the bytes in the file's order
    }
    SECTION("gzip float with space directions and space origin") {
        const auto v = ramp(kDims, 0.25, -1.0);
        const std::string payload = pack<float>(v, false);
        writeBytes(tmp / "b.nrrd", nrrdHeader("float", "3 4 5", "gzip",
                                              "endian: little\nspace dimension: 3\n"
                                              "space directions: (0.5,0,0) (0,-2,0) (0,0,3)\n"
                                              "space origin: (10,20,-30)\n\n") +
                                       gzipString(payload));
        const Grid g = loadVolumeFile(request(tmp / "b.nrrd"));
        requireValues(g, v);
        CHECK(g.spacing() == glm::dvec3(0.5, 2, 3)); // lengths; the flip is not applied
        CHECK(g.origin() == glm::dvec3(10, 20, -30));
        CHECK(g.provenance().sha256 == shaOf(payload));
    }
    SECTION("ascii double") {
        const auto v = ramp(kDims, 0.5, 1e3);
        writeBytes(tmp / "c.nrrd", nrrdHeader("double", "3 4 5", "ascii", "\n") + asText(v));
        const Grid g = loadVolumeFile(request(tmp / "c.nrrd"));
        requireValues(g, v);
        CHECK(g.provenance().sha256 == shaOf(pack<double>(v, false)));
    }
    SECTION("detached header with a relative data file") {
        const auto v = ramp(kDims);
        fs::create_directories(tmp / "d");
        writeBytes(tmp / "d" / "vol.raw", pack<uint8_t>(v, false));
        writeText(tmp / "d" / "vol.nhdr",
                  nrrdHeader("uchar", "3 4 5", "raw", "spacings: 2 2 2\ndata file: vol.raw\n"));
        const Grid g = loadVolumeFile(request(tmp / "d" / "vol.nhdr"));
        requireValues(g, v);
        CHECK(g.spacing() == glm::dvec3(2.0));
        writeText(tmp / "d" / "gone.nhdr",
                  nrrdHeader("uchar", "3 4 5", "raw", "data file: missing.raw\n"));
        const auto e = loadError(request(tmp / "d" / "gone.nhdr"));
        CHECK(e.field() == "data file");
        CHECK_THAT(e.value(), Contains("missing.raw"));
    }
    SECTION("every nrrd type") {
        const std::pair<const char*, const char*> types[] = {
            {"signed char", "int8"}, {"uchar", "uint8"},   {"short", "int16"},
            {"ushort", "uint16"},    {"int", "int32"},     {"uint", "uint32"},
            {"float", "float32"},    {"double", "float64"}};
        const auto v = ramp(kDims);
        for (const auto& [nrrdName, dtype] : types) {
            INFO(nrrdName);
            writeBytes(tmp / "t.nrrd", nrrdHeader(nrrdName, "3 4 5", "ascii", "\n") + asText(v));
            const Grid g = loadVolumeFile(request(tmp / "t.nrrd"));
            requireValues(g, v);
            CHECK(g.provenance().dtype == dtype);
        }
    }
}

TEST_CASE("NRRD errors name the header field", "[io][io]") {
    const auto tmp = dvrx::test::scratchDir("io-nrrd-err");
    const fs::path p = tmp / "e.nrrd";
    const std::string file = p.string();
    const std::string payload = pack<uint16_t>(ramp(kDims), false);
    SECTION("truncated raw data") {
        writeBytes(p, nrrdHeader("ushort", "3 4 5", "raw", "endian: little\n\n") +
                          payload.substr(0, 100));
        const auto e = loadError(request(p));
        CHECK(e.file() == file);
        CHECK(e.field() == "sizes");
        CHECK(e.value() == "3 4 5");
        CHECK_THAT(e.reason(), Contains("expected 120 bytes") && Contains("got 100"));
    }
    SECTION("truncated gzip data, even when only the trailer is missing") {
        const std::string gz = gzipString(payload);
        for (size_t cut : {gz.size() / 2, gz.size() - 4}) {
            writeBytes(p, nrrdHeader("ushort", "3 4 5", "gzip", "endian: little\n\n") +
                              gz.substr(0, cut));
            const auto e = loadError(request(p));
            CHECK(e.file() == file);
            CHECK_THAT(e.reason(), Contains("truncated") || Contains("too short"));
        }
    }
    SECTION("a header promising 65536^3 on a small file") {
        writeBytes(p, nrrdHeader("ushort", "65536 65536 65536", "raw", "endian: little\n\n") +
                          payload);
        VolumeFileRequest r = request(p);
        auto e = loadError(r);
        CHECK(e.field() == "sizes");
        CHECK_THAT(e.reason(), Contains("--max-voxels"));
        r.limits.maxVoxels = std::numeric_limits<int64_t>::max();
        e = loadError(r);
        CHECK(e.field() == "sizes");
        CHECK_THAT(e.reason(), Contains("too short"));
        writeBytes(p, nrrdHeader("ushort", "65536 65536 65536", "gzip", "endian: little\n\n") +
                          gzipString(payload));
        e = loadError(r);
        CHECK(e.field() == "sizes");
    }
    SECTION("malformed header fields") {
        writeBytes(p, nrrdHeader("ushort", "3 x 5", "raw", "endian: little\n\n") + payload);
        auto e = loadError(request(p));
        CHECK(e.field() == "sizes");
        CHECK(e.value() == "3 x 5");
        writeBytes(p, nrrdHeader("ushort", "3 4 5", "raw", "endian: little\nfrobnicate: 1\n\n") +
                          payload);
        e = loadError(request(p));
        CHECK(e.field() == "frobnicate");
        writeBytes(p, nrrdHeader("ushort", "3 4 5", "raw", "spacings: 0 1 1\n\n") + payload);
        e = loadError(request(p));
        CHECK(e.field() == "spacings");
        writeBytes(p, "P5\n3 4\n255\n" + payload);
        CHECK_THAT(loadError(request(p)).reason(), Contains("not a NRRD file"));
    }
    SECTION("unsupported shapes and types") {
        writeBytes(p, "NRRD0004\ntype: ushort\ndimension: 2\nsizes: 12 5\nencoding: raw\n"
                      "endian: little\n\n" +
                          payload);
        auto e = loadError(request(p));
        CHECK(e.field() == "dimension");
        CHECK(e.value() == "2");
        writeBytes(p, nrrdHeader("long long", "3 4 5", "ascii", "\n") + asText(ramp(kDims)));
        e = loadError(request(p));
        CHECK(e.field() == "type");
        writeBytes(p, nrrdHeader("ushort", "3 1 5", "raw", "endian: little\n\n") + payload);
        e = loadError(request(p));
        CHECK(e.field() == "sizes");
        CHECK_THAT(e.reason(), Contains("at least 2"));
    }
    SECTION("request dims that disagree with the file") {
        writeBytes(p, nrrdHeader("ushort", "3 4 5", "raw", "endian: little\n\n") + payload);
        VolumeFileRequest r = request(p);
        r.dims = glm::ivec3(5, 4, 3);
        CHECK(loadError(r).field() == "volume.dims");
    }
}

// =============================================================================================
// MetaImage

TEST_CASE("MetaImage files read back exactly (.mha LOCAL, .mhd + raw, MSB, compressed)",
          "[io][io]") {
    const auto tmp = dvrx::test::scratchDir("io-mha");
    SECTION(".mha LOCAL, ushort, spacing and offset") {
        const auto v = ramp(kDims, 1000.0);
        const std::string payload = pack<uint16_t>(v, false);
        writeBytes(tmp / "a.mha", "ObjectType = Image\nNDims = 3\nDimSize = 3 4 5\n"
                                  "ElementSpacing = 0.5 1 2\nOffset = 1 2 3\n"
                                  "TransformMatrix = 0 1 0 1 0 0 0 0 1\n"
                                  "BinaryData = True\nBinaryDataByteOrderMSB = False\n"
                                  "ElementType = MET_USHORT\nElementDataFile = LOCAL\n" +
                                      payload);
        const Grid g = loadVolumeFile(request(tmp / "a.mha"));
        requireValues(g, v);
        CHECK(g.spacing() == glm::dvec3(0.5, 1, 2));
        CHECK(g.origin() == glm::dvec3(1, 2, 3));
        CHECK(g.provenance().sha256 == shaOf(payload));
        CHECK(g.provenance().dtype == "uint16");
    }
    SECTION(".mhd with a separate big-endian data file, ElementSize, Position") {
        const auto v = ramp(kDims, -100.0, 3000.0);
        const std::string payload = pack<int16_t>(v, true);
        writeBytes(tmp / "b.raw", payload);
        writeText(tmp / "b.mhd", "NDims = 3\r\nDimSize = 3 4 5\r\nElementSize = 2 2 2\r\n"
                                 "Position = -1 -1 -1\r\nElementByteOrderMSB = True\r\n"
                                 "ElementType = MET_SHORT\r\nElementDataFile = b.raw\r\n");
        const Grid g = loadVolumeFile(request(tmp / "b.mhd"));
        requireValues(g, v);
        CHECK(g.spacing() == glm::dvec3(2.0));
        CHECK(g.origin() == glm::dvec3(-1.0));
        CHECK(g.provenance().sha256 == shaOf(payload));
    }
    SECTION("compressed .mha with and without CompressedDataSize") {
        const auto v = ramp(kDims, 0.25, -2.0);
        const std::string payload = pack<float>(v, false);
        const std::string z = zlibString(payload);
        for (bool withSize : {true, false}) {
            INFO("CompressedDataSize given: " << withSize);
            writeBytes(tmp / "c.mha",
                       "NDims = 3\nDimSize = 3 4 5\nElementType = MET_FLOAT\n"
                       "CompressedData = True\n" +
                           (withSize ? "CompressedDataSize = " + std::to_string(z.size()) + "\n"
                                     : std::string()) +
                           "ElementDataFile = LOCAL\n" + z);
            const Grid g = loadVolumeFile(request(tmp / "c.mha"));
            requireValues(g, v);
            CHECK(g.provenance().sha256 == shaOf(payload));
        }
    }
    SECTION("ASCII data and every element type") {
        const auto v = ramp(kDims);
        for (const char* t : {"MET_UCHAR", "MET_CHAR", "MET_USHORT", "MET_SHORT", "MET_UINT",
                              "MET_INT", "MET_FLOAT", "MET_DOUBLE"}) {
            INFO(t);
            writeBytes(tmp / "d.mha", std::string("NDims = 3\nDimSize = 3 4 5\nBinaryData = False\n"
                                                  "ElementType = ") +
                                          t + "\nElementDataFile = LOCAL\n" + asText(v));
            requireValues(loadVolumeFile(request(tmp / "d.mha")), v);
        }
    }
    SECTION("MET_DOUBLE big-endian") {
        const auto v = ramp(kDims, 0.1, 5.0);
        writeBytes(tmp / "e.mha", "NDims = 3\nDimSize = 3 4 5\nElementType = MET_DOUBLE\n"
                                  "BinaryDataByteOrderMSB = True\nElementDataFile = LOCAL\n" +
                                      pack<double>(v, true));
        requireValues(loadVolumeFile(request(tmp / "e.mha")), v);
    }
}

TEST_CASE("MetaImage errors name the header key and value", "[io][io]") {
    const auto tmp = dvrx::test::scratchDir("io-mha-err");
    const fs::path p = tmp / "e.mha";
    const std::string payload = pack<uint8_t>(ramp(kDims), false);
    const auto header = [](const std::string& body) { return body + "ElementDataFile = LOCAL\n"; };
    const std::string ok = "NDims = 3\nDimSize = 3 4 5\nElementType = MET_UCHAR\n";
    struct Case {
        std::string body;
        std::string field;
        std::string value;
    };
    const std::vector<Case> cases = {
        {"NDims = 2\nDimSize = 3 4\nElementType = MET_UCHAR\n", "NDims", "2"},
        {"NDims = 3\nDimSize = 3 4\nElementType = MET_UCHAR\n", "DimSize", "3 4"},
        {"NDims = 3\nDimSize = 3 four 5\nElementType = MET_UCHAR\n", "DimSize", "3 four 5"},
        {"NDims = 3\nDimSize = 3 4 1\nElementType = MET_UCHAR\n", "DimSize", "3 4 1"},
        {"NDims = 3\nDimSize = 3 4 5\nElementType = MET_LONG_LONG\n", "ElementType",
         "MET_LONG_LONG"},
        {ok + "ElementNumberOfChannels = 3\n", "ElementNumberOfChannels", "3"},
        {ok + "BinaryDataByteOrderMSB = maybe\n", "BinaryDataByteOrderMSB", "maybe"},
        {ok + "ElementSpacing = 1 1\n", "ElementSpacing", "1 1"},
        {ok + "ElementSpacing = 1 -1 1\n", "ElementSpacing", "1 -1 1"},
        {ok + "Offset = 0 0 zero\n", "Offset", "0 0 zero"},
        {ok + "ObjectType = Mesh\n", "ObjectType", "Mesh"},
        {"DimSize = 3 4 5\nElementType = MET_UCHAR\n", "NDims", ""},
        {"NDims = 3\nElementType = MET_UCHAR\n", "DimSize", ""},
        {ok + "this line has no equals sign\n", "", "this line has no equals sign"},
    };
    for (const auto& c : cases) {
        INFO(c.body);
        writeBytes(p, header(c.body) + payload);
        const auto e = loadError(request(p));
        CHECK(e.file() == p.string());
        CHECK(e.field() == c.field);
        CHECK(e.value() == c.value);
    }
    SECTION("no ElementDataFile") {
        writeBytes(p, ok);
        CHECK(loadError(request(p)).field() == "ElementDataFile");
    }
    SECTION("truncated LOCAL data") {
        writeBytes(p, header(ok) + payload.substr(0, 50));
        const auto e = loadError(request(p));
        CHECK(e.field() == "DimSize");
        CHECK(e.value() == "3 4 5");
        CHECK_THAT(e.reason(), Contains("expected 60 bytes") && Contains("got 50"));
    }
    SECTION("missing data file") {
        writeText(tmp / "m.mhd", ok + "ElementDataFile = nothere.raw\n");
        const auto e = loadError(request(tmp / "m.mhd"));
        CHECK(e.field() == "ElementDataFile");
        CHECK(e.value() == "nothere.raw");
    }
    SECTION("compressed data: truncated stream, CompressedDataSize too large, 65536^3") {
        const std::string z = zlibString(payload);
        writeBytes(p, header(ok + "CompressedData = True\n") + z.substr(0, z.size() - 3));
        CHECK_THAT(loadError(request(p)).reason(), Contains("truncated"));
        writeBytes(p, header(ok + "CompressedData = True\nCompressedDataSize = 9999\n") + z);
        CHECK(loadError(request(p)).field() == "CompressedDataSize");
        writeBytes(p, header("NDims = 3\nDimSize = 65536 65536 65536\nElementType = MET_UCHAR\n"
                             "CompressedData = True\n") +
                          z);
        VolumeFileRequest r = request(p);
        r.limits.maxVoxels = std::numeric_limits<int64_t>::max();
        const auto e = loadError(r);
        CHECK(e.field() == "DimSize");
        CHECK_THAT(e.reason(), Contains("cannot hold"));
    }
    SECTION("a header promising 65536^3 on a small file") {
        writeBytes(p, header("NDims = 3\nDimSize = 65536 65536 65536\nElementType = MET_UCHAR\n") +
                          payload);
        VolumeFileRequest r = request(p);
        CHECK_THAT(loadError(r).reason(), Contains("--max-voxels"));
        r.limits.maxVoxels = std::numeric_limits<int64_t>::max();
        CHECK_THAT(loadError(r).reason(), Contains("too short"));
    }
    SECTION("a binary file is not a header") {
        std::string junk(4096, '\x01');
        writeBytes(p, junk);
        CHECK_THAT(loadError(request(p)).reason(), Contains("Key = Value") || Contains("64 KiB"));
    }
}

// =============================================================================================
// VTK legacy

TEST_CASE("VTK legacy STRUCTURED_POINTS read back exactly (ASCII and BINARY)", "[io][io]") {
    const auto tmp = dvrx::test::scratchDir("io-vtk");
    SECTION("ASCII float with SPACING and ORIGIN") {
        const auto v = ramp(kDims, 0.5, -4.0);
        writeBytes(tmp / "a.vtk", "# vtk DataFile Version 3.0\nramp\nASCII\n"
                                  "DATASET STRUCTURED_POINTS\nDIMENSIONS 3 4 5\n"
                                  "SPACING 0.5 1 2\nORIGIN -1 0 7.5\nPOINT_DATA 60\n"
                                  "SCALARS values float 1\nLOOKUP_TABLE default\n" +
                                      asText(v));
        const Grid g = loadVolumeFile(request(tmp / "a.vtk"));
        requireValues(g, v);
        CHECK(g.spacing() == glm::dvec3(0.5, 1, 2));
        CHECK(g.origin() == glm::dvec3(-1, 0, 7.5));
        CHECK(g.provenance().dtype == "float32");
    }
    SECTION("BINARY short (big-endian) with ASPECT_RATIO") {
        const auto v = ramp(kDims, -100.0, 3000.0);
        const std::string payload = pack<int16_t>(v, true);
        writeBytes(tmp / "b.vtk", "# vtk DataFile Version 2.0\nbinary ramp\nBINARY\n"
                                  "DATASET STRUCTURED_POINTS\nDIMENSIONS 3 4 5\n"
                                  "ASPECT_RATIO 2 2 3\nORIGIN 0 0 0\nPOINT_DATA 60\n"
                                  "SCALARS s short\nLOOKUP_TABLE default\n" +
                                      payload + "\n");
        const Grid g = loadVolumeFile(request(tmp / "b.vtk"));
        requireValues(g, v);
        CHECK(g.spacing() == glm::dvec3(2, 2, 3));
        CHECK(g.provenance().sha256 == shaOf(payload));
    }
    SECTION("BINARY types and CRLF line ends, no LOOKUP_TABLE line") {
        const auto v = ramp(kDims, 0.125, 1.0);
        writeBytes(tmp / "c.vtk", "# vtk DataFile Version 3.0\r\nd\r\nBINARY\r\n"
                                  "DATASET STRUCTURED_POINTS\r\nDIMENSIONS 3 4 5\r\n"
                                  "POINT_DATA 60\r\nSCALARS d double\r\n" +
                                      pack<double>(v, true));
        requireValues(loadVolumeFile(request(tmp / "c.vtk")), v);
        const auto u = ramp(kDims);
        for (const char* t :
             {"unsigned_char", "char", "unsigned_short", "unsigned_int", "int", "float"}) {
            INFO(t);
            writeBytes(tmp / "t.vtk", std::string("# vtk DataFile Version 3.0\nt\nASCII\n"
                                                  "DATASET STRUCTURED_POINTS\nDIMENSIONS 3 4 5\n"
                                                  "POINT_DATA 60\nSCALARS x ") +
                                          t + "\nLOOKUP_TABLE default\n" + asText(u));
            requireValues(loadVolumeFile(request(tmp / "t.vtk")), u);
        }
    }
}

TEST_CASE("VTK legacy errors name the keyword", "[io][io]") {
    const auto tmp = dvrx::test::scratchDir("io-vtk-err");
    const fs::path p = tmp / "e.vtk";
    const std::string head = "# vtk DataFile Version 3.0\nt\nBINARY\n";
    const std::string grid = "DATASET STRUCTURED_POINTS\nDIMENSIONS 3 4 5\nPOINT_DATA 60\n";
    const std::string payload = pack<uint8_t>(ramp(kDims), false);
    SECTION("other datasets are rejected clearly") {
        writeBytes(p, head + "DATASET STRUCTURED_GRID\nDIMENSIONS 3 4 5\n");
        const auto e = loadError(request(p));
        CHECK(e.field() == "DATASET");
        CHECK(e.value() == "STRUCTURED_GRID");
        CHECK_THAT(e.reason(), Contains("STRUCTURED_POINTS"));
    }
    SECTION("truncated binary data") {
        writeBytes(p, head + grid + "SCALARS s unsigned_char\nLOOKUP_TABLE default\n" +
                          payload.substr(0, 40));
        const auto e = loadError(request(p));
        CHECK(e.field() == "DIMENSIONS");
        CHECK(e.value() == "3 4 5");
        CHECK_THAT(e.reason(), Contains("expected 60 bytes") && Contains("got 40"));
    }
    SECTION("too few ASCII values") {
        writeBytes(p, "# vtk DataFile Version 3.0\nt\nASCII\n" + grid +
                          "SCALARS s float\nLOOKUP_TABLE default\n1 2 3 4 5\n");
        const auto e = loadError(request(p));
        CHECK(e.field() == "data");
    }
    SECTION("a malformed ASCII value") {
        writeBytes(p, "# vtk DataFile Version 3.0\nt\nASCII\n" + grid +
                          "SCALARS s unsigned_char\nLOOKUP_TABLE default\n1 2 300" +
                          std::string(200, ' '));
        const auto e = loadError(request(p));
        CHECK(e.field() == "data");
        CHECK(e.value() == "300");
    }
    struct Case {
        std::string text;
        std::string field;
        std::string value;
    };
    const std::vector<Case> cases = {
        {"not vtk\nt\nASCII\n", "", "not vtk"},
        {"# vtk DataFile Version 3.0\nt\nXML\n", "format", "xml"},
        {head + grid + "SCALARS s unsigned_char 3\n", "SCALARS", "SCALARS s unsigned_char 3"},
        {head + grid + "SCALARS s bit\n", "SCALARS", "bit"},
        {head + "DATASET STRUCTURED_POINTS\nDIMENSIONS 3 4 5\nPOINT_DATA 59\nSCALARS s char\n",
         "POINT_DATA", "59"},
        {head + "DATASET STRUCTURED_POINTS\nDIMENSIONS 3 4 1\nPOINT_DATA 12\nSCALARS s char\n",
         "DIMENSIONS", "3 4 1"},
        {head + "DATASET STRUCTURED_POINTS\nDIMENSIONS 3 4\n", "DIMENSIONS", "DIMENSIONS 3 4"},
        {head + "DATASET STRUCTURED_POINTS\nSPACING 1 x 1\n", "SPACING", "SPACING 1 x 1"},
        {head + "DATASET STRUCTURED_POINTS\nDIMENSIONS 3 4 5\nCELL_DATA 24\n", "CELL_DATA",
         "CELL_DATA 24"},
        {head + grid + "VECTORS v float\n", "VECTORS", "VECTORS v float"},
        {head + grid, "SCALARS", ""},
    };
    for (const auto& c : cases) {
        INFO(c.text);
        writeBytes(p, c.text);
        const auto e = loadError(request(p));
        CHECK(e.file() == p.string());
        CHECK(e.field() == c.field);
        CHECK(e.value() == c.value);
    }
    SECTION("zero spacing in the file") {
        writeBytes(p, head +
                          "DATASET STRUCTURED_POINTS\nDIMENSIONS 3 4 5\nSPACING 1 0 1\n"
                          "POINT_DATA 60\nSCALARS s unsigned_char\n" +
                          payload);
        const auto e = loadError(request(p));
        CHECK(e.field() == "SPACING");
        VolumeFileRequest r = request(p);
        r.spacing = glm::dvec3(1.0); // an override makes the file's spacing irrelevant
        CHECK(loadVolumeFile(r).spacing() == glm::dvec3(1.0));
    }
    SECTION("a header promising 65536^3 on a small file") {
        writeBytes(p, head +
                          "DATASET STRUCTURED_POINTS\nDIMENSIONS 65536 65536 65536\n"
                          "POINT_DATA 281474976710656\nSCALARS s unsigned_char\n" +
                          payload);
        VolumeFileRequest r = request(p);
        CHECK_THAT(loadError(r).reason(), Contains("--max-voxels"));
        r.limits.maxVoxels = std::numeric_limits<int64_t>::max();
        const auto e = loadError(r);
        CHECK(e.field() == "DIMENSIONS");
        CHECK_THAT(e.reason(), Contains("too short"));
    }
}

// =============================================================================================
// NIfTI-1

TEST_CASE("NIfTI-1 files read back exactly in both byte orders, scaled", "[io][io]") {
    const auto tmp = dvrx::test::scratchDir("io-nii");
    SECTION("little-endian uint8 .nii, no scaling") {
        const auto v = ramp(kDims);
        NiftiSpec s;
        s.pixdim = {1, 0.5f, 2, 3, 1, 1, 1, 1};
        const std::string payload = pack<uint8_t>(v, false);
        writeBytes(tmp / "a.nii", niftiHeader(s) + payload);
        const Grid g = loadVolumeFile(request(tmp / "a.nii"));
        requireValues(g, v);
        CHECK(g.spacing() == glm::dvec3(0.5, 2, 3));
        CHECK(g.origin() == glm::dvec3(0.0));
        CHECK(g.provenance().sha256 == shaOf(payload));
        CHECK(g.provenance().dtype == "uint8");
    }
    SECTION("big-endian int16 written by hand, with scl_slope and scl_inter") {
        const auto raw = ramp(kDims, -100.0, 3000.0);
        NiftiSpec s;
        s.bigEndian = true;
        s.datatype = 4; // DT_INT16
        s.bitpix = 16;
        s.pixdim = {1, 1.5f, 2.5f, 4, 1, 1, 1, 1};
        s.slope = 0.5f;
        s.inter = -10.0f;
        const std::string payload = pack<int16_t>(raw, true);
        writeBytes(tmp / "be.nii", niftiHeader(s) + payload);
        const Grid g = loadVolumeFile(request(tmp / "be.nii"));
        std::vector<double> want;
        for (double x : raw)
            want.push_back(x * 0.5 - 10.0);
        requireValues(g, want);
        CHECK(g.spacing() == glm::dvec3(1.5, 2.5, 4));
        CHECK(g.provenance().sha256 == shaOf(payload)); // big-endian bytes as stored
        CHECK(g.provenance().dtype == "int16");
    }
    SECTION("big-endian float32 .nii.gz, 4D with one time point, negative pixdim") {
        const auto v = ramp(kDims, 0.25, -1.0);
        NiftiSpec s;
        s.bigEndian = true;
        s.dim = {4, 3, 4, 5, 1, 1, 1, 1};
        s.datatype = 16; // DT_FLOAT32
        s.bitpix = 32;
        s.pixdim = {-1, -2, 1, 1, 1, 1, 1, 1};
        s.slope = 1.0f; // slope 1, inter 0: no scaling
        const std::string payload = pack<float>(v, true);
        writeBytes(tmp / "f.nii.gz", gzipString(niftiHeader(s) + payload));
        const Grid g = loadVolumeFile(request(tmp / "f.nii.gz"));
        requireValues(g, v);
        CHECK(g.spacing() == glm::dvec3(2, 1, 1));
        CHECK(g.provenance().sha256 == shaOf(payload));
    }
    SECTION("little-endian uint16 .nii.gz with slope only") {
        const auto raw = ramp(kDims, 10.0);
        NiftiSpec s;
        s.datatype = 512; // DT_UINT16
        s.bitpix = 16;
        s.slope = 2.0f;
        writeBytes(tmp / "g.nii.gz", gzipString(niftiHeader(s) + pack<uint16_t>(raw, false)));
        std::vector<double> want;
        for (double x : raw)
            want.push_back(2.0 * x);
        requireValues(loadVolumeFile(request(tmp / "g.nii.gz")), want);
    }
    SECTION("every supported datatype, both byte orders") {
        const auto v = ramp(kDims);
        const std::tuple<int16_t, int16_t, std::function<std::string(bool)>> types[] = {
            {2, 8, [&](bool be) { return pack<uint8_t>(v, be); }},
            {256, 8, [&](bool be) { return pack<int8_t>(v, be); }},
            {4, 16, [&](bool be) { return pack<int16_t>(v, be); }},
            {512, 16, [&](bool be) { return pack<uint16_t>(v, be); }},
            {8, 32, [&](bool be) { return pack<int32_t>(v, be); }},
            {768, 32, [&](bool be) { return pack<uint32_t>(v, be); }},
            {16, 32, [&](bool be) { return pack<float>(v, be); }},
            {64, 64, [&](bool be) { return pack<double>(v, be); }},
        };
        for (const auto& [dt, bits, packer] : types)
            for (bool be : {false, true}) {
                INFO("datatype " << dt << (be ? " big" : " little"));
                NiftiSpec s;
                s.datatype = dt;
                s.bitpix = bits;
                s.bigEndian = be;
                writeBytes(tmp / "t.nii", niftiHeader(s) + packer(be));
                requireValues(loadVolumeFile(request(tmp / "t.nii")), v);
            }
    }
}

TEST_CASE("NIfTI-1 errors", "[io][io]") {
    const auto tmp = dvrx::test::scratchDir("io-nii-err");
    const fs::path p = tmp / "e.nii";
    const std::string payload = pack<uint8_t>(ramp(kDims), false);
    SECTION("truncated voxel data") {
        writeBytes(p, niftiHeader({}) + payload.substr(0, 30));
        const auto e = loadError(request(p));
        CHECK(e.file() == p.string());
        CHECK(e.field() == "dim");
        CHECK(e.value() == "3 4 5");
        CHECK_THAT(e.reason(), Contains("expected 60 bytes") && Contains("got 30"));
    }
    SECTION("truncated .nii.gz") {
        const std::string gz = gzipString(niftiHeader({}) + payload);
        writeBytes(tmp / "e.nii.gz", gz.substr(0, gz.size() - 20));
        const auto e = loadError(request(tmp / "e.nii.gz"));
        CHECK(e.file() == (tmp / "e.nii.gz").string());
    }
    SECTION("4D with several time points, 2D") {
        NiftiSpec s;
        s.dim = {4, 3, 4, 5, 2, 1, 1, 1};
        writeBytes(p, niftiHeader(s) + payload + payload);
        auto e = loadError(request(p));
        CHECK(e.field() == "dim");
        CHECK(e.value() == "4: 3 4 5 2");
        s.dim = {2, 12, 5, 1, 1, 1, 1, 1};
        writeBytes(p, niftiHeader(s) + payload);
        e = loadError(request(p));
        CHECK(e.field() == "dim");
    }
    SECTION("unsupported datatype") {
        NiftiSpec s;
        s.datatype = 32; // DT_COMPLEX64
        s.bitpix = 64;
        writeBytes(p, niftiHeader(s) + payload + payload + payload + payload + payload + payload +
                          payload + payload);
        const auto e = loadError(request(p));
        CHECK(e.field() == "datatype");
    }
    SECTION("zero pixdim unless overridden") {
        NiftiSpec s;
        s.pixdim = {1, 1, 0, 1, 1, 1, 1, 1};
        writeBytes(p, niftiHeader(s) + payload);
        const auto e = loadError(request(p));
        CHECK(e.field() == "pixdim");
        VolumeFileRequest r = request(p);
        r.spacing = glm::dvec3(1.0);
        CHECK(loadVolumeFile(r).dims() == kDims);
    }
    SECTION("not NIfTI-1") {
        NiftiSpec s;
        s.sizeofHdr = 540;
        writeBytes(p, niftiHeader(s) + payload);
        CHECK(loadError(request(p)).field() == "sizeof_hdr");
        writeBytes(p, "hello");
        CHECK(loadError(request(p)).file() == p.string());
    }
    SECTION("a header promising 32767^3 on a small file") {
        NiftiSpec s;
        s.dim = {3, 32767, 32767, 32767, 1, 1, 1, 1};
        writeBytes(p, niftiHeader(s) + payload);
        VolumeFileRequest r = request(p);
        CHECK_THAT(loadError(r).reason(), Contains("--max-voxels"));
        r.limits.maxVoxels = std::numeric_limits<int64_t>::max();
        auto e = loadError(r);
        CHECK(e.field() == "dim");
        CHECK_THAT(e.reason(), Contains("too short"));
        writeBytes(tmp / "big.nii.gz", gzipString(niftiHeader(s) + payload));
        r.file = tmp / "big.nii.gz";
        e = loadError(r);
        CHECK(e.field() == "dim");
        CHECK_THAT(e.reason(), Contains("cannot hold"));
    }
}

TEST_CASE("volumeFormats lists every reader", "[io][io]") {
    const auto formats = volumeFormats();
    std::string all;
    for (const auto& [ext, what] : formats) {
        CHECK(!what.empty());
        all += ext + " ";
    }
    for (const char* ext :
         {".raw", ".raw.gz", ".nrrd", ".nhdr", ".mha", ".mhd", ".nii", ".nii.gz", ".vtk"})
        CHECK_THAT(all, Contains(ext));
}
