// Writes the seed corpora of the fuzz targets: dvrx_fuzz_corpus SCENES_DIR DATA_DIR OUT_DIR.
//
//  - scene/: every scene of SCENES_DIR, made small (dims ≤ 8, image 16×16) and, for a file
//    volume, pointed at the fuzz target's own vol.raw;
//  - tf/: every scene's transfer_function object, and each preset;
//  - raw/, nrrd/, metaimage/, nifti/, vtk/: for every NAME.json sidecar in DATA_DIR (which may
//    be missing: then a built-in list), a 4×4×4 volume of its dtype and spacing in each format
//    and encoding the reader knows, with samples from the start of its raw file when that is
//    uncompressed (a ramp otherwise);
//  - outside/: four tiny outside-renderer images (.npy 1.0 RGBA float32 and 2.0 RGB float64,
//    PFM RGB little-endian and grey big-endian).
// Everything stays small (< 1 KiB a file), so a short run starts from many valid inputs.

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <zlib.h>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr int kN = 4; // vertices per axis of every generated volume
constexpr int kCount = kN * kN * kN;

int g_files = 0;

void put(const fs::path& dir, const std::string& name, const std::string& bytes) {
    fs::create_directories(dir);
    std::ofstream(dir / name, std::ios::binary) << bytes;
    ++g_files;
}

std::string readPrefix(const fs::path& p, size_t n) {
    std::ifstream f(p, std::ios::binary);
    std::string s(n, '\0');
    f.read(s.data(), std::streamsize(n));
    s.resize(size_t(f.gcount()));
    return s;
}

std::string gzip(const std::string& data, bool gzipHeader) {
    z_stream zs{};
    deflateInit2(&zs, 6, Z_DEFLATED, MAX_WBITS + (gzipHeader ? 16 : 0), 8, Z_DEFAULT_STRATEGY);
    std::string out(deflateBound(&zs, uLong(data.size())) + 32, '\0');
    zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
    zs.avail_in = uInt(data.size());
    zs.next_out = reinterpret_cast<Bytef*>(out.data());
    zs.avail_out = uInt(out.size());
    deflate(&zs, Z_FINISH);
    out.resize(zs.total_out);
    deflateEnd(&zs);
    return out;
}

struct Kind {
    std::string dtype; // dvrx name
    size_t bytes;
    const char* nrrd;
    const char* met;
    const char* vtk;
    int16_t niftiCode;
};
const std::vector<Kind> kKinds = {
    {"uint8", 1, "uchar", "MET_UCHAR", "unsigned_char", 2},
    {"int8", 1, "signed char", "MET_CHAR", "char", 256},
    {"uint16", 2, "ushort", "MET_USHORT", "unsigned_short", 512},
    {"int16", 2, "short", "MET_SHORT", "short", 4},
    {"uint32", 4, "uint", "MET_UINT", "unsigned_int", 768},
    {"int32", 4, "int", "MET_INT", "int", 8},
    {"float32", 4, "float", "MET_FLOAT", "float", 16},
    {"float64", 8, "double", "MET_DOUBLE", "double", 64},
};

const Kind* kindOf(const std::string& dtype) {
    for (const auto& k : kKinds)
        if (k.dtype == dtype)
            return &k;
    return nullptr;
}

/// One seed volume: little-endian samples plus their numeric values for text encodings.
struct Seed {
    std::string name;
    const Kind* kind;
    double spacing[3];
    std::string little;         // kCount samples, little-endian
    std::vector<double> values; // the same samples as numbers
};

double decode(const Kind& k, const char* p) {
    auto get = [&](auto t) {
        std::memcpy(&t, p, sizeof(t));
        return double(t);
    };
    if (k.dtype == "uint8")
        return get(uint8_t());
    if (k.dtype == "int8")
        return get(int8_t());
    if (k.dtype == "uint16")
        return get(uint16_t());
    if (k.dtype == "int16")
        return get(int16_t());
    if (k.dtype == "uint32")
        return get(uint32_t());
    if (k.dtype == "int32")
        return get(int32_t());
    if (k.dtype == "float32")
        return get(float());
    return get(double());
}

std::string encode(const Kind& k, double v) {
    std::string b(k.bytes, '\0');
    auto set = [&](auto t) { std::memcpy(b.data(), &t, sizeof(t)); };
    if (k.dtype == "uint8")
        set(uint8_t(v));
    else if (k.dtype == "int8")
        set(int8_t(v));
    else if (k.dtype == "uint16")
        set(uint16_t(v));
    else if (k.dtype == "int16")
        set(int16_t(v));
    else if (k.dtype == "uint32")
        set(uint32_t(v));
    else if (k.dtype == "int32")
        set(int32_t(v));
    else if (k.dtype == "float32")
        set(float(v));
    else
        set(double(v));
    return b;
}

std::string swapped(const Seed& s) {
    std::string b = s.little;
    for (size_t i = 0; i < b.size(); i += s.kind->bytes)
        std::reverse(b.begin() + long(i), b.begin() + long(i + s.kind->bytes));
    return b;
}

std::string textValues(const Seed& s) {
    std::ostringstream os;
    os.precision(9);
    for (size_t i = 0; i < s.values.size(); ++i)
        os << s.values[i] << ((i + 1) % 8 ? " " : "\n");
    return os.str();
}

std::string spacingText(const Seed& s, const char* sep = " ") {
    std::ostringstream os;
    os.precision(12);
    os << s.spacing[0] << sep << s.spacing[1] << sep << s.spacing[2];
    return os.str();
}

void writeRaw(const fs::path& out, const Seed& s) {
    json side = {{"dims", {kN, kN, kN}},
                 {"dtype", s.kind->dtype},
                 {"spacing", {s.spacing[0], s.spacing[1], s.spacing[2]}},
                 {"endianness", s.kind->bytes == 1 ? "n/a (1 byte)" : "little"}};
    put(out / "raw", s.name + ".bin", side.dump() + '\0' + s.little);
    put(out / "raw", s.name + "-gz.bin", side.dump() + '\0' + gzip(s.little, true));
    side["endianness"] = "big";
    if (s.kind->bytes > 1)
        put(out / "raw", s.name + "-big.bin", side.dump() + '\0' + swapped(s));
}

void writeNrrd(const fs::path& out, const Seed& s) {
    const std::string head = std::string("NRRD0004\ntype: ") + s.kind->nrrd +
                             "\ndimension: 3\nsizes: 4 4 4\nspacings: " + spacingText(s) + "\n";
    put(out / "nrrd", s.name + "-raw.nrrd", head + "endian: little\nencoding: raw\n\n" + s.little);
    put(out / "nrrd", s.name + "-big.nrrd", head + "endian: big\nencoding: raw\n\n" + swapped(s));
    put(out / "nrrd", s.name + "-ascii.nrrd", head + "encoding: ascii\n\n" + textValues(s));
    put(out / "nrrd", s.name + "-gz.nrrd",
        head + "endian: little\nencoding: gzip\n\n" + gzip(s.little, true));
    std::string hex;
    for (unsigned char c : s.little) {
        const char* digits = "0123456789abcdef";
        hex += digits[c >> 4];
        hex += digits[c & 15];
    }
    put(out / "nrrd", s.name + "-hex.nrrd", head + "endian: little\nencoding: hex\n\n" + hex);
    const std::string dir = "NRRD0005\ntype: " + std::string(s.kind->nrrd) +
                            "\ndimension: 3\nspace: right-anterior-superior\nsizes: 4 4 4\n"
                            "space directions: (" +
                            spacingText(s, ",0,0) (0,") +
                            ",0) (0,0,1)\nspace origin: (1,2,3)\nendian: little\nencoding: raw\n\n";
    put(out / "nrrd", s.name + "-space.nrrd", dir + s.little);
}

void writeMetaImage(const fs::path& out, const Seed& s) {
    const std::string head = "ObjectType = Image\nNDims = 3\nDimSize = 4 4 4\nElementType = " +
                             std::string(s.kind->met) + "\nElementSpacing = " + spacingText(s) +
                             "\nOffset = 0 0 0\n";
    put(out / "metaimage", s.name + ".mha",
        head + "BinaryDataByteOrderMSB = False\nElementDataFile = LOCAL\n" + s.little);
    put(out / "metaimage", s.name + "-msb.mha",
        head + "BinaryDataByteOrderMSB = True\nElementDataFile = LOCAL\n" + swapped(s));
    put(out / "metaimage", s.name + "-text.mha",
        head + "BinaryData = False\nElementDataFile = LOCAL\n" + textValues(s));
    const std::string z = gzip(s.little, false);
    put(out / "metaimage", s.name + "-zlib.mha",
        head + "CompressedData = True\nCompressedDataSize = " + std::to_string(z.size()) +
            "\nElementDataFile = LOCAL\n" + z);
}

void writeVtk(const fs::path& out, const Seed& s) {
    const std::string head = "# vtk DataFile Version 3.0\n" + s.name + "\n";
    const std::string body = "DATASET STRUCTURED_POINTS\nDIMENSIONS 4 4 4\nSPACING " +
                             spacingText(s) + "\nORIGIN 0 0 0\nPOINT_DATA 64\nSCALARS v " +
                             s.kind->vtk + " 1\nLOOKUP_TABLE default\n";
    put(out / "vtk", s.name + "-ascii.vtk", head + "ASCII\n" + body + textValues(s));
    put(out / "vtk", s.name + "-binary.vtk", head + "BINARY\n" + body + swapped(s));
}

std::string niftiHeader(const Seed& s, bool big) {
    std::string h(352, '\0');
    auto at = [&](size_t off, auto v) {
        char b[sizeof(v)];
        std::memcpy(b, &v, sizeof(v));
        if (big)
            std::reverse(b, b + sizeof(v));
        std::memcpy(&h[off], b, sizeof(v));
    };
    at(0, int32_t(348));
    const int16_t dim[8] = {3, kN, kN, kN, 1, 1, 1, 1};
    for (size_t i = 0; i < 8; ++i)
        at(40 + 2 * i, dim[i]);
    at(70, s.kind->niftiCode);
    at(72, int16_t(8 * s.kind->bytes));
    const float pixdim[8] = {
        1, float(s.spacing[0]), float(s.spacing[1]), float(s.spacing[2]), 1, 1, 1, 1};
    for (size_t i = 0; i < 8; ++i)
        at(76 + 4 * i, pixdim[i]);
    at(108, float(352));
    at(112, float(1.5)); // scl_slope
    at(116, float(-2));  // scl_inter
    std::memcpy(&h[344], "n+1\0", 4);
    return h;
}

void writeNifti(const fs::path& out, const Seed& s) {
    put(out / "nifti", s.name + ".nii", niftiHeader(s, false) + s.little);
    put(out / "nifti", s.name + "-big.nii", niftiHeader(s, true) + swapped(s));
    put(out / "nifti", s.name + ".nii.gz", gzip(niftiHeader(s, false) + s.little, true));
}

std::vector<Seed> seedsFrom(const fs::path& dataDir) {
    std::vector<Seed> seeds;
    std::set<std::string> dtypesSeen;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dataDir, ec)) {
        if (e.path().extension() != ".json")
            continue;
        json side;
        try {
            side = json::parse(readPrefix(e.path(), size_t(1) << 20));
        } catch (const json::exception&) {
            continue;
        }
        const Kind* kind = side.contains("dtype") && side["dtype"].is_string()
                               ? kindOf(side["dtype"].get<std::string>())
                               : nullptr;
        if (!kind)
            continue;
        Seed s{e.path().stem().string(), kind, {1, 1, 1}, "", {}};
        if (side.contains("spacing") && side["spacing"].is_array() && side["spacing"].size() == 3)
            for (size_t a = 0; a < 3; ++a)
                s.spacing[a] = side["spacing"][a].get<double>();
        // The first bytes of an uncompressed raw file are real data of that type.
        const fs::path raw = e.path().parent_path() / (s.name + ".raw");
        if (fs::exists(raw))
            s.little = readPrefix(raw, kCount * kind->bytes);
        seeds.push_back(std::move(s));
        dtypesSeen.insert(kind->dtype);
    }
    // Every type at least once, with a ramp.
    for (const auto& k : kKinds)
        if (!dtypesSeen.count(k.dtype))
            seeds.push_back({"ramp-" + k.dtype, &k, {1, 0.5, 2}, "", {}});
    for (auto& s : seeds) {
        if (s.little.size() != kCount * s.kind->bytes) {
            s.little.clear();
            for (int n = 0; n < kCount; ++n)
                s.little += encode(*s.kind, n * 3 % 100);
        }
        for (int n = 0; n < kCount; ++n)
            s.values.push_back(decode(*s.kind, s.little.data() + size_t(n) * s.kind->bytes));
    }
    return seeds;
}

void writeScenes(const fs::path& scenesDir, const fs::path& out) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(scenesDir, ec)) {
        if (e.path().extension() != ".json")
            continue;
        json j;
        try {
            j = json::parse(readPrefix(e.path(), size_t(1) << 20));
        } catch (const json::exception&) {
            continue;
        }
        if (!j.is_object())
            continue;
        const std::string name = e.path().stem().string();
        if (j.contains("transfer_function"))
            put(out / "tf", name + ".json", j["transfer_function"].dump());
        if (j.contains("image") && j["image"].is_object())
            j["image"] = {{"width", 16}, {"height", 16}};
        if (j.contains("volume") && j["volume"].is_object()) {
            json& v = j["volume"];
            if (v.contains("file")) {
                v = {{"file", "vol.raw"}};
            } else if (v.contains("dims") && v["dims"].is_array()) {
                for (auto& d : v["dims"])
                    if (d.is_number() && d.get<double>() > 8)
                        d = 8;
            }
        }
        put(out / "scene", name + ".json", j.dump());
    }
    for (const char* preset : {"grey-ramp", "hot", "cool-warm", "bone"})
        put(out / "tf", std::string("preset-") + preset + ".json",
            json{{"preset", preset}, {"range", {0, 1}}, {"sigma_max", 2}}.dump());
    put(out / "tf", "alpha.json",
        R"({"alpha_points": [[0, 1, 1, 1, 0], [0.5, 1, 0, 0, 0.5], [0.5, 0, 1, 0, 1]], "unit_distance": 0.5})");
}

/// Four bytes of a float32, or eight of a float64, in the byte order asked for.
template <class T> std::string floatBytes(T v, bool bigEndian) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    const uint16_t one = 1;
    const bool hostBig = *reinterpret_cast<const unsigned char*>(&one) == 0;
    if (hostBig != bigEndian)
        std::reverse(b, b + sizeof(T));
    return std::string(reinterpret_cast<const char*>(b), sizeof(T));
}

std::string npyFile(const std::string& dict, const std::string& data, int major) {
    std::string header = dict;
    const size_t fixed = major == 1 ? 10 : 12;
    while ((fixed + header.size() + 1) % 64 != 0)
        header += ' ';
    header += '\n';
    std::string out = std::string("\x93") + "NUMPY" + char(major) + char(0);
    for (size_t i = 0; i < fixed - 8; ++i)
        out += char((header.size() >> (8 * i)) & 0xff);
    return out + header + data;
}

void writeOutside(const fs::path& out) {
    std::string rgba, rgb, pfmRgb, pfmGrey;
    for (int i = 0; i < 2 * 2 * 4; ++i)
        rgba += floatBytes(float(i % 4 == 3 ? 0.5 : i / 16.0), false);
    for (int i = 0; i < 1 * 2 * 3; ++i)
        rgb += floatBytes(double(i) / 6.0, false);
    for (int i = 0; i < 2 * 2 * 3; ++i)
        pfmRgb += floatBytes(float(i) * 0.125f, false);
    for (int i = 0; i < 2; ++i)
        pfmGrey += floatBytes(float(i) + 0.5f, true);
    put(out / "outside", "rgba-v1.npy",
        npyFile("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2, 4), }", rgba, 1));
    put(out / "outside", "rgb-f8-v2.npy",
        npyFile("{'descr': '<f8', 'fortran_order': False, 'shape': (1, 2, 3), }", rgb, 2));
    put(out / "outside", "rgb-little.pfm", "PF\n2 2\n-1.0\n" + pfmRgb);
    put(out / "outside", "grey-big.pfm", "Pf\n2 1\n1.0\n" + pfmGrey);
}

} // namespace

int main(int argc, char** argv) {
    if (argc != 4) {
        std::cerr << "usage: dvrx_fuzz_corpus SCENES_DIR DATA_DIR OUT_DIR\n";
        return 2;
    }
    const fs::path out = argv[3];
    writeScenes(argv[1], out);
    writeOutside(out);
    for (const Seed& s : seedsFrom(argv[2])) {
        writeRaw(out, s);
        writeNrrd(out, s);
        writeMetaImage(out, s);
        writeVtk(out, s);
        writeNifti(out, s);
    }
    std::cout << "dvrx_fuzz_corpus: " << g_files << " seed files in " << out.string() << "\n";
    return 0;
}
