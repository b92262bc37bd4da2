// Hostile input through the dvrx command (issue 7, docs/inputs.md "Limits and hostile input"):
// overflowing dims, headers that promise far more data than the file holds, bad spacing,
// NaN/Inf samples, truncated gzip, enormous headers, scenes that point at themselves or at a
// folder, images and volumes over the limits. Each class is one test case; each variant must
// exit with status 2 and one message naming the file, field and value, leave no output file,
// finish quickly, and stay within a 2 GiB address space (`ulimit -v`), so an attempted huge
// allocation fails loudly instead of passing on a machine with memory to spare.

#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <sys/wait.h>
#include <vector>

#include <zlib.h>

#include "tests/test_support.h"

using namespace dvrx::test;
namespace fs = std::filesystem;

namespace {

// --- Running dvrx with bounded memory ---------------------------------------------------------

#if defined(__SANITIZE_ADDRESS__)
#define DVRX_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define DVRX_TEST_ASAN 1
#endif
#endif

/// `ulimit -v` in KiB for the child. ASan reserves terabytes of address space for its shadow
/// memory, so an ASan build runs without it (ASan's own allocator then reports huge requests).
std::string addressLimit() {
#ifdef DVRX_TEST_ASAN
    return "";
#else
    return "ulimit -v 2097152 || exit 99; ";
#endif
}

struct Run {
    CommandResult result;
    double seconds = 0;
};

/// runDvrx's contract (args quoted by the caller, stdin closed), under the address limit.
Run runBounded(const std::string& args) {
    const fs::path dir = scratchDir("hostile-cmd");
    const fs::path out = dir / "stdout.txt", err = dir / "stderr.txt";
    const std::string cmd = addressLimit() + "exec '" + dvrxBinary().string() + "' " + args +
                            " >'" + out.string() + "' 2>'" + err.string() + "' </dev/null";
    const auto t0 = std::chrono::steady_clock::now();
    const int status = std::system(cmd.c_str());
    Run r;
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.result.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.result.out = readText(out);
    r.result.err = readText(err);
    fs::remove_all(dir);
    return r;
}

// --- Files ------------------------------------------------------------------------------------

std::string gzipBytes(const std::string& data) {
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

/// n bytes of a fixed, not very compressible pattern.
std::string pattern(size_t n) {
    std::string s(n, '\0');
    uint32_t x = 12345;
    for (auto& c : s) {
        x = x * 1664525u + 1013904223u;
        c = char(x >> 24);
    }
    return s;
}

std::string floats(const std::vector<float>& v) {
    std::string s(v.size() * 4, '\0');
    std::memcpy(s.data(), v.data(), s.size());
    return s;
}

/// " 1 1 ... 1": n text samples.
std::string ones(int n) {
    std::string s;
    for (int i = 0; i < n; ++i)
        s += " 1";
    return s + "\n";
}

struct NiftiHeader {
    int16_t dim[4] = {3, 4, 4, 4};
    float pixdim[3] = {1, 1, 1};
    float voxOffset = 352;
};

/// A little-endian NIfTI-1 uint8 header (348 bytes + 4 bytes of extension flags).
std::string niftiHeader(const NiftiHeader& n) {
    std::string h(352, '\0');
    auto put = [&](size_t off, auto v) { std::memcpy(&h[off], &v, sizeof(v)); };
    put(0, int32_t(348));
    for (size_t i = 0; i < 4; ++i)
        put(40 + 2 * i, n.dim[i]);
    for (size_t i = 4; i < 8; ++i)
        put(40 + 2 * i, int16_t(1));
    put(70, int16_t(2)); // DT_UINT8
    put(72, int16_t(8));
    put(76, float(1));
    for (size_t i = 0; i < 3; ++i)
        put(80 + 4 * i, n.pixdim[i]);
    put(108, n.voxOffset);
    std::memcpy(&h[344], "n+1\0", 4);
    return h;
}

std::string nrrd(const std::string& type, const std::string& sizes, const std::string& extra,
                 const std::string& encoding = "raw") {
    return "NRRD0004\ntype: " + type + "\ndimension: 3\nsizes: " + sizes +
           "\nencoding: " + encoding + "\nendian: little\n" + extra + "\n";
}

std::string mha(const std::string& dims, const std::string& type, const std::string& extra) {
    return "ObjectType = Image\nNDims = 3\nDimSize = " + dims + "\nElementType = " + type + "\n" +
           extra + "ElementDataFile = LOCAL\n";
}

std::string vtk(const std::string& dims, int64_t points, const std::string& mode,
                const std::string& extra = "", const std::string& type = "unsigned_char") {
    return "# vtk DataFile Version 3.0\nhostile\n" + mode +
           "\nDATASET STRUCTURED_POINTS\nDIMENSIONS " + dims + "\n" + extra + "POINT_DATA " +
           std::to_string(points) + "\nSCALARS v " + type + " 1\nLOOKUP_TABLE default\n";
}

// --- One hostile case -------------------------------------------------------------------------

const char* kTf =
    R"("transfer_function": {"points": [[0, 1, 1, 1, 0.0], [255, 1, 0.5, 0.2, 0.5]]})";

/// A scene around a volume JSON object, with an 8×8 image unless `image` says otherwise.
std::string scene(const std::string& volume,
                  const std::string& image = R"({"width": 8, "height": 8})") {
    return "{\"volume\": " + volume + ", " + kTf +
           ", \"camera\": {\"azimuth\": 30, \"elevation\": 20}" +
           (image.empty() ? "" : ", \"image\": " + image) + "}";
}
std::string fileScene(const std::string& file) {
    return scene("{\"file\": \"" + file + "\"}");
}

struct Case {
    std::string name;
    std::map<std::string, std::string> files; ///< name in the scratch folder → bytes
    std::string sceneText;                    ///< written as scene.json
    std::string args;                         ///< added to the command line
    std::vector<std::string> mention;         ///< the message must contain each
    int exitCode = 2;
};

std::set<std::string> listing(const fs::path& dir) {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(dir))
        names.insert(e.path().filename().string());
    return names;
}

void check(const Case& c) {
    INFO("case: " << c.name);
    const fs::path dir = scratchDir("hostile");
    for (const auto& [name, bytes] : c.files) {
        fs::create_directories((dir / name).parent_path());
        writeText(dir / name, bytes);
    }
    if (!c.sceneText.empty())
        writeText(dir / "scene.json", c.sceneText);
    const std::set<std::string> before = listing(dir);
    const fs::path out = dir / "out.exr";
    const Run r =
        runBounded("render '" + (dir / "scene.json").string() +
                   "' --algo ray-exact --threads 2 --quiet -o '" + out.string() + "' " + c.args);
    INFO("stderr: " << r.result.err);
    INFO("exit " << r.result.exitCode << " after " << r.seconds << " s");
    CHECK(r.result.exitCode == c.exitCode);
    CHECK(r.seconds < 30); // no hang; every case needs well under a second
    if (c.exitCode == 2) {
        CHECK(r.result.err.rfind("dvrx: error: ", 0) == 0);
        CHECK(std::count(r.result.err.begin(), r.result.err.end(), '\n') == 1);
        // A limit reached through bad_alloc would mean the checks came too late.
        CHECK(r.result.err.find("out of memory") == std::string::npos);
        for (const auto& s : c.mention) {
            INFO("must mention: " << s);
            CHECK(r.result.err.find(s) != std::string::npos);
        }
        CHECK(listing(dir) == before); // no output, not even a partial one
    } else {
        CHECK(fs::exists(out));
    }
    fs::remove_all(dir);
}

const std::string kMaxVoxelsHuge = "--max-voxels 4611686018427387904"; // 2^62: no limit

} // namespace

TEST_CASE("hostile: dims whose product overflows", "[apps][hostile]") {
    const std::string big = "2147483647 2147483647 2147483647";
    const std::vector<Case> cases = {
        {"scene dims for a raw file",
         {{"v.raw", pattern(64)}},
         scene(
             R"({"file": "v.raw", "dims": [2147483647, 2147483647, 2147483647], "dtype": "float64"})"),
         kMaxVoxelsHuge,
         {"scene.json", "volume.dims", "2147483647"}},
        {"raw sidecar",
         {{"v.raw", pattern(64)},
          {"v.json", R"({"dims": [2147483647, 2147483647, 2147483647], "dtype": "float64"})"}},
         fileScene("v.raw"),
         kMaxVoxelsHuge,
         {"v.json", "dims", "2147483647"}},
        {"raw sidecar beyond int64",
         {{"v.raw", pattern(64)},
          {"v.json", R"({"dims": [18446744073709551615, 4, 4], "dtype": "uint8"})"}},
         fileScene("v.raw"),
         kMaxVoxelsHuge,
         {"v.json", "dims"}},
        {"NRRD sizes",
         {{"v.nrrd", nrrd("double", big, "") + pattern(64)}},
         fileScene("v.nrrd"),
         kMaxVoxelsHuge,
         {"v.nrrd", "sizes"}},
        {"MetaImage DimSize",
         {{"v.mha", mha(big, "MET_DOUBLE", "") + pattern(64)}},
         fileScene("v.mha"),
         kMaxVoxelsHuge,
         {"v.mha", "DimSize", "2147483647"}},
        {"MetaImage DimSize beyond int64",
         {{"v.mha", mha("99999999999999999999 2 2", "MET_UCHAR", "") + pattern(64)}},
         fileScene("v.mha"),
         kMaxVoxelsHuge,
         {"v.mha", "DimSize", "99999999999999999999"}},
        {"VTK DIMENSIONS",
         {{"v.vtk", vtk(big, 1, "BINARY", "", "double") + pattern(64)}},
         fileScene("v.vtk"),
         kMaxVoxelsHuge,
         {"v.vtk", "DIMENSIONS", "2147483647"}},
    };
    for (const auto& c : cases)
        check(c);
}

TEST_CASE("hostile: a header promising 65536^3 samples in a small file", "[apps][hostile]") {
    const std::string d = "65536 65536 65536";
    NiftiHeader nh;
    nh.dim[1] = nh.dim[2] = nh.dim[3] = 32767; // NIfTI-1 dims are int16
    std::vector<Case> cases = {
        {"raw sidecar",
         {{"v.raw", pattern(4096)},
          {"v.json", R"({"dims": [65536, 65536, 65536], "dtype": "uint8"})"}},
         fileScene("v.raw"),
         "",
         {"v.json", "dims", "65536"}},
        {"raw.gz sidecar",
         {{"v.raw.gz", gzipBytes(pattern(4096))},
          {"v.json", R"({"dims": [65536, 65536, 65536], "dtype": "uint8"})"}},
         fileScene("v.raw.gz"),
         "",
         {"v.json", "dims", "65536"}},
        {"NRRD raw",
         {{"v.nrrd", nrrd("uchar", d, "") + pattern(4096)}},
         fileScene("v.nrrd"),
         "",
         {"v.nrrd", "sizes", "65536"}},
        {"NRRD gzip",
         {{"v.nrrd", nrrd("uchar", d, "", "gzip") + gzipBytes(pattern(4096))}},
         fileScene("v.nrrd"),
         "",
         {"v.nrrd", "sizes", "65536"}},
        {"MetaImage",
         {{"v.mha", mha(d, "MET_UCHAR", "") + pattern(4096)}},
         fileScene("v.mha"),
         "",
         {"v.mha", "DimSize", "65536"}},
        {"MetaImage zlib",
         {{"v.mha", mha(d, "MET_UCHAR", "CompressedData = True\n") + pattern(4096)}},
         fileScene("v.mha"),
         "",
         {"v.mha", "DimSize", "65536"}},
        {"VTK binary",
         {{"v.vtk", vtk(d, int64_t(1) << 48, "BINARY") + pattern(4096)}},
         fileScene("v.vtk"),
         "",
         {"v.vtk", "DIMENSIONS", "65536"}},
        {"VTK ASCII",
         {{"v.vtk", vtk(d, int64_t(1) << 48, "ASCII") + "1 2 3 4\n"}},
         fileScene("v.vtk"),
         "",
         {"v.vtk", "DIMENSIONS", "65536"}},
        {"NIfTI 32767^3",
         {{"v.nii", niftiHeader(nh) + pattern(4096)}},
         fileScene("v.nii"),
         "",
         {"v.nii", "dim", "32767"}},
        {"NIfTI 32767^3 gzip",
         {{"v.nii.gz", gzipBytes(niftiHeader(nh) + pattern(4096))}},
         fileScene("v.nii.gz"),
         "",
         {"v.nii.gz", "dim", "32767"}},
    };
    // With the default limit the voxel count fails first (and names --max-voxels); without a
    // limit the reader must still see that the file cannot hold the data, before allocating.
    for (Case c : cases) {
        c.mention.push_back("--max-voxels");
        check(c);
        c.name += ", no voxel limit";
        c.args = kMaxVoxelsHuge;
        c.mention.pop_back();
        if (c.name.find("sidecar") != std::string::npos)
            c.mention = {"v.raw", "dims = [65536,65536,65536]"}; // names the data file
        if (c.name.find("ASCII") != std::string::npos)
            c.mention = {"v.vtk", "data", "281474976710656 samples"}; // the text parser's check
        check(c);
    }
}

TEST_CASE("hostile: zero or negative spacing", "[apps][hostile]") {
    const std::string bytes = pattern(64);
    NiftiHeader zero;
    zero.pixdim[1] = 0;
    const std::vector<Case> cases = {
        {"raw sidecar zero",
         {{"v.raw", bytes},
          {"v.json", R"({"dims": [4, 4, 4], "dtype": "uint8", "spacing": [1, 0, 1]})"}},
         fileScene("v.raw"),
         "",
         {"v.json", "spacing", "[1,0,1]"}},
        {"raw sidecar negative",
         {{"v.raw", bytes},
          {"v.json", R"({"dims": [4, 4, 4], "dtype": "uint8", "spacing": [1, 1, -2]})"}},
         fileScene("v.raw"),
         "",
         {"v.json", "spacing", "-2"}},
        {"NRRD spacings zero",
         {{"v.nrrd", nrrd("uchar", "4 4 4", "spacings: 1 0 1\n") + bytes}},
         fileScene("v.nrrd"),
         "",
         {"v.nrrd", "spacings", "0"}},
        {"NRRD spacings negative",
         {{"v.nrrd", nrrd("uchar", "4 4 4", "spacings: 1 -2 1\n") + bytes}},
         fileScene("v.nrrd"),
         "",
         {"v.nrrd", "spacings", "-2"}},
        {"MetaImage zero",
         {{"v.mha", mha("4 4 4", "MET_UCHAR", "ElementSpacing = 1 1 0\n") + bytes}},
         fileScene("v.mha"),
         "",
         {"v.mha", "ElementSpacing", "1 1 0"}},
        {"MetaImage negative",
         {{"v.mha", mha("4 4 4", "MET_UCHAR", "ElementSpacing = -1 1 1\n") + bytes}},
         fileScene("v.mha"),
         "",
         {"v.mha", "ElementSpacing", "-1 1 1"}},
        {"NIfTI pixdim zero",
         {{"v.nii", niftiHeader(zero) + bytes}},
         fileScene("v.nii"),
         "",
         {"v.nii", "pixdim", "0"}},
        {"VTK SPACING zero",
         {{"v.vtk", vtk("4 4 4", 64, "BINARY", "SPACING 1 0 1\n") + bytes}},
         fileScene("v.vtk"),
         "",
         {"v.vtk", "SPACING", "1 0 1"}},
        {"scene spacing for a generator",
         {},
         scene(
             R"({"generator": "ramp", "dims": [4, 4, 4], "spacing": [1, 0, 1], "params": {"axis": "x", "v0": 0, "slope": 1}})"),
         "",
         {"scene.json", "volume.spacing[1]", "0"}},
    };
    for (const auto& c : cases)
        check(c);
}

TEST_CASE("hostile: NaN and Inf samples are an error unless --nan-as maps them",
          "[apps][hostile]") {
    std::vector<float> v(64, 1.0f);
    v[1 + 4 * (2 + 4 * 3)] = std::numeric_limits<float>::quiet_NaN(); // vertex (1, 2, 3)
    std::vector<float> w(64, 1.0f);
    w[5] = -std::numeric_limits<float>::infinity(); // vertex (1, 1, 0)
    const std::string side = R"({"dims": [4, 4, 4], "dtype": "float32", "endianness": "little"})";
    std::vector<Case> cases = {
        {"raw float32 NaN",
         {{"v.raw", floats(v)}, {"v.json", side}},
         fileScene("v.raw"),
         "",
         {"v.raw", "data = NaN", "(1, 2, 3)", "--nan-as"}},
        {"raw float32 -Inf",
         {{"v.raw", floats(w)}, {"v.json", side}},
         fileScene("v.raw"),
         "",
         {"v.raw", "data = -Inf", "(1, 1, 0)", "--nan-as"}},
        {"NRRD float NaN",
         {{"v.nrrd", nrrd("float", "4 4 4", "") + floats(v)}},
         fileScene("v.nrrd"),
         "",
         {"v.nrrd", "data = NaN", "(1, 2, 3)"}},
        {"MetaImage text inf",
         {{"v.mha", mha("4 4 4", "MET_FLOAT", "BinaryData = False\n") + "inf" + ones(63)}},
         fileScene("v.mha"),
         "",
         {"v.mha", "data = +Inf", "(0, 0, 0)"}},
    };
    for (Case c : cases) {
        check(c);
        c.name += ", --nan-as 0";
        c.args = "--nan-as 0";
        c.exitCode = 0;
        check(c);
    }
    check({"--nan-as not finite",
           {{"v.raw", floats(v)}, {"v.json", side}},
           fileScene("v.raw"),
           "--nan-as inf",
           {"--nan-as"}});
}

TEST_CASE("hostile: truncated gzip files", "[apps][hostile]") {
    const std::string data = pattern(16 * 16 * 16);
    const std::string gz = gzipBytes(data);
    const std::string cut = gz.substr(0, gz.size() / 2);
    NiftiHeader h;
    h.dim[1] = h.dim[2] = h.dim[3] = 16;
    const std::string niiGz = gzipBytes(niftiHeader(h) + data);
    const std::vector<Case> cases = {
        {"raw.gz cut in half",
         {{"v.raw.gz", cut}, {"v.json", R"({"dims": [16, 16, 16], "dtype": "uint8"})"}},
         fileScene("v.raw.gz"),
         "",
         {"v.raw.gz", "truncated"}},
        {"raw.gz without its trailer",
         {{"v.raw.gz", gz.substr(0, gz.size() - 4)},
          {"v.json", R"({"dims": [16, 16, 16], "dtype": "uint8"})"}},
         fileScene("v.raw.gz"),
         "",
         {"v.raw.gz"}},
        {"nii.gz cut in half",
         {{"v.nii.gz", niiGz.substr(0, niiGz.size() / 2)}},
         fileScene("v.nii.gz"),
         "",
         {"v.nii.gz", "truncated"}},
        {"nii.gz cut inside the header",
         {{"v.nii.gz", niiGz.substr(0, 40)}},
         fileScene("v.nii.gz"),
         "",
         {"v.nii.gz"}},
        {"NRRD gzip cut in half",
         {{"v.nrrd", nrrd("uchar", "16 16 16", "", "gzip") + cut}},
         fileScene("v.nrrd"),
         "",
         {"v.nrrd"}},
    };
    for (const auto& c : cases)
        check(c);
}

TEST_CASE("hostile: enormous header fields and headers", "[apps][hostile]") {
    const std::string bytes = pattern(64);
    const std::string longLine(10 << 20, 'x'); // one 10 MiB line
    std::string manyLines;
    for (int i = 0; i < 1000000; ++i)
        manyLines += "# c\n";
    std::string manyMeta;
    for (int i = 0; i < 500000; ++i)
        manyMeta += "Comment = x\n";
    std::string manyVtk;
    for (int i = 0; i < 500000; ++i)
        manyVtk += "ORIGIN 0 0 0\n";
    NiftiHeader far;
    far.voxOffset = 2.0e9f;
    const std::vector<Case> cases = {
        {"NRRD 10 MiB comment line",
         {{"v.nrrd",
           "NRRD0004\n#" + longLine + "\n" + nrrd("uchar", "4 4 4", "").substr(9) + bytes}},
         fileScene("v.nrrd"),
         "",
         {"v.nrrd", "header", "64 KiB"}},
        {"NRRD a million header lines",
         {{"v.nrrd", "NRRD0004\n" + manyLines + nrrd("uchar", "4 4 4", "").substr(9) + bytes}},
         fileScene("v.nrrd"),
         "",
         {"v.nrrd", "header", "1 MiB"}},
        {"MetaImage 10 MiB value",
         {{"v.mha", "NDims = " + longLine + "\n" + bytes}},
         fileScene("v.mha"),
         "",
         {"v.mha", "1 MiB"}},
        {"MetaImage 100 KiB line",
         {{"v.mha", "NDims = " + longLine.substr(0, 100 << 10) + "\n" + bytes}},
         fileScene("v.mha"),
         "",
         {"v.mha", "64 KiB"}},
        {"MetaImage half a million lines",
         {{"v.mha", manyMeta + mha("4 4 4", "MET_UCHAR", "") + bytes}},
         fileScene("v.mha"),
         "",
         {"v.mha", "1 MiB"}},
        {"VTK 10 MiB title",
         {{"v.vtk", "# vtk DataFile Version 3.0\n" + longLine + "\n"}},
         fileScene("v.vtk"),
         "",
         {"v.vtk", "1 MiB"}},
        {"VTK half a million lines",
         {{"v.vtk", vtk("4 4 4", 64, "BINARY", manyVtk) + bytes}},
         fileScene("v.vtk"),
         "",
         {"v.vtk", "1 MiB"}},
        {"NIfTI vox_offset 2e9",
         {{"v.nii", niftiHeader(far) + bytes}},
         fileScene("v.nii"),
         "",
         {"v.nii", "dim"}},
        {"raw sidecar of 20 MiB",
         {{"v.raw", bytes},
          {"v.json",
           R"({"dims": [4, 4, 4], "dtype": "uint8", "note": ")" + longLine + longLine + "\"}"}},
         fileScene("v.raw"),
         "",
         {"v.json", "16 MiB"}},
        {"scene of 20 MiB",
         {},
         R"({"name": ")" + longLine + longLine + "\"}",
         "",
         {"scene.json", "too large"}},
    };
    for (const auto& c : cases)
        check(c);
}

TEST_CASE("hostile: a scene whose volume is the scene itself or a folder", "[apps][hostile]") {
    const std::vector<Case> cases = {
        {"volume file is the scene",
         {},
         fileScene("scene.json"),
         "",
         {"scene.json", "volume.file", "unknown volume format"}},
        {"volume file is the scene, read as raw",
         {},
         scene(R"({"file": "scene.json", "dims": [4, 4, 4], "dtype": "uint8"})"),
         "",
         {"scene.json", "volume.dims", "[4, 4, 4]"}},
        {"volume file is a folder",
         {{"sub/keep", ""}},
         fileScene("sub"),
         "",
         {"sub", "volume.file", "not a regular file"}},
        {"volume file is a folder named .raw",
         {{"sub.raw/keep", ""}},
         scene(R"({"file": "sub.raw", "dims": [4, 4, 4], "dtype": "uint8"})"),
         "",
         {"sub.raw", "volume.file", "not a regular file"}},
        {"volume file is the scene's folder",
         {},
         fileScene("."),
         "",
         {"volume.file", "not a regular file"}},
        {"MetaImage data file is a folder",
         {{"v.mhd", "NDims = 3\nDimSize = 4 4 4\nElementType = MET_UCHAR\nElementDataFile = sub\n"},
          {"sub/keep", ""}},
         fileScene("v.mhd"),
         "",
         {"v.mhd", "ElementDataFile", "sub"}},
        {"NRRD data file is a folder",
         {{"v.nhdr", nrrd("uchar", "4 4 4", "data file: sub\n")}, {"sub/keep", ""}},
         fileScene("v.nhdr"),
         "",
         {"v.nhdr"}},
    };
    for (const auto& c : cases)
        check(c);

    // The scene argument itself a folder.
    const fs::path dir = scratchDir("hostile-dir");
    const Run r = runBounded("render '" + dir.string() + "' --algo ray-exact -o '" +
                             (dir / "out.exr").string() + "'");
    INFO(r.result.err);
    CHECK(r.result.exitCode == 2);
    CHECK(r.result.err.find(dir.string()) != std::string::npos);
    CHECK(r.result.err.find("directory") != std::string::npos);
    CHECK(fs::is_empty(dir));
    fs::remove_all(dir);
}

TEST_CASE("hostile: an image above --max-pixels", "[apps][hostile]") {
    const std::string ramp =
        R"({"generator": "ramp", "dims": [4, 4, 4], "params": {"axis": "x", "v0": 0, "slope": 60}})";
    const std::vector<Case> cases = {
        {"scene image over the limit",
         {},
         scene(ramp, R"({"width": 64, "height": 64})"),
         "--max-pixels 4000",
         {"scene.json", "image = 64x64", "--max-pixels"}},
        {"default image size over the limit",
         {},
         scene(ramp, ""),
         "--max-pixels 100",
         {"scene.json", "image = 256x256", "--max-pixels"}},
        {"--size over the default limit",
         {},
         scene(ramp),
         "--size 100000x100000",
         {"image = 100000x100000", "67108864", "--max-pixels"}},
        {"--max-pixels 0", {}, scene(ramp), "--max-pixels 0", {"--max-pixels", "0"}},
    };
    for (const auto& c : cases)
        check(c);
    check({"image at the limit",
           {},
           scene(ramp, R"({"width": 64, "height": 64})"),
           "--max-pixels 4096",
           {},
           0});
}

TEST_CASE("hostile: a volume above --max-voxels", "[apps][hostile]") {
    const std::string bytes = pattern(64);
    const std::vector<Case> cases = {
        {"generator",
         {},
         scene(R"({"generator": "sphere", "dims": [16, 16, 16], "params": {"radius": 5}})"),
         "--max-voxels 1000",
         {"scene.json", "volume.dims", "1000", "--max-voxels"}},
        {"raw with scene dims",
         {{"v.raw", bytes}},
         scene(R"({"file": "v.raw", "dims": [4, 4, 4], "dtype": "uint8"})"),
         "--max-voxels 63",
         {"volume.dims", "63", "--max-voxels"}},
        {"raw sidecar",
         {{"v.raw", bytes}, {"v.json", R"({"dims": [4, 4, 4], "dtype": "uint8"})"}},
         fileScene("v.raw"),
         "--max-voxels 63",
         {"v.json", "dims", "--max-voxels"}},
        {"NRRD",
         {{"v.nrrd", nrrd("uchar", "4 4 4", "") + bytes}},
         fileScene("v.nrrd"),
         "--max-voxels 63",
         {"v.nrrd", "sizes", "--max-voxels"}},
        {"MetaImage",
         {{"v.mha", mha("4 4 4", "MET_UCHAR", "") + bytes}},
         fileScene("v.mha"),
         "--max-voxels 63",
         {"v.mha", "DimSize", "--max-voxels"}},
        {"VTK",
         {{"v.vtk", vtk("4 4 4", 64, "BINARY") + bytes}},
         fileScene("v.vtk"),
         "--max-voxels 63",
         {"v.vtk", "DIMENSIONS", "--max-voxels"}},
        {"NIfTI",
         {{"v.nii", niftiHeader({}) + bytes}},
         fileScene("v.nii"),
         "--max-voxels 63",
         {"v.nii", "dim", "--max-voxels"}},
        {"--max-voxels below 8", {}, fileScene("v.raw"), "--max-voxels 7", {"--max-voxels", "7"}},
    };
    for (const auto& c : cases)
        check(c);
    check({"volume at the limit",
           {{"v.raw", bytes}, {"v.json", R"({"dims": [4, 4, 4], "dtype": "uint8"})"}},
           fileScene("v.raw"),
           "--max-voxels 64",
           {},
           0});
}
