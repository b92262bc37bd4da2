#include "report/surface.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "io/exr.h"
#include "io/png_preview.h"

namespace dvrx::report {

double sculptedPixelSize(const LayeredImage& layers, const SurfaceOptions& options) {
    if (options.pixelSize != 0.0) {
        if (!(options.pixelSize > 0.0) || !std::isfinite(options.pixelSize))
            throw InputError("", "pixelSize", std::to_string(options.pixelSize),
                             "the sculpted surface's pixel size must be a positive number");
        return options.pixelSize;
    }
    const auto it = layers.attributes().find("dvrx:camera");
    if (it == layers.attributes().end() || layers.width() <= 0 || layers.height() <= 0)
        return 1.0;
    const nlohmann::json cam = nlohmann::json::parse(it->second, nullptr, false);
    double size = 0.0;
    if (cam.is_object() && cam.value("projection", "") == "orthographic" && cam.contains("width") &&
        cam["width"].is_number())
        size = cam["width"].get<double>() / layers.width();
    else if (cam.is_object() && cam.contains("fov_y") && cam["fov_y"].is_number() &&
             cam.contains("eye") && cam.contains("center") && cam["eye"].size() == 3 &&
             cam["center"].size() == 3) {
        double d2 = 0.0;
        for (int a = 0; a < 3; ++a) {
            const double d = cam["center"][a].get<double>() - cam["eye"][a].get<double>();
            d2 += d * d;
        }
        const double pi = 3.14159265358979323846;
        size = 2.0 * std::sqrt(d2) * std::tan(0.5 * cam["fov_y"].get<double>() * pi / 180.0) /
               layers.height();
    }
    return size > 0.0 && std::isfinite(size) ? size : 1.0;
}

namespace {

// The mesh both writers share (docs/report.md, "The sculpted surface"):
//  - one vertex per kept pixel (x, y), at the pixel centre in a plane centred on the image,
//    X = (x − (W−1)/2)·pixelSize, Y = ((H−1)/2 − y)·pixelSize (y flipped: image row 0 is the
//    top), Z = −depth, so a viewer looking along −Z sees the image the right way up and the
//    near parts (small depth) stand out towards it;
//  - two triangles per 2×2 block of pixels that are all kept, split along the diagonal from
//    the block's top-left to its bottom-right pixel, counter-clockwise seen from +Z;
//  - colours from the colour channel through the colour map over its range on kept pixels.
struct SculptedMesh {
    std::vector<std::array<float, 3>> positions;
    std::vector<std::array<unsigned char, 3>> colorsSrgb; ///< colour map bytes, sRGB-encoded
    std::vector<std::uint32_t> triangles;                 ///< 3 vertex indices per face
    double colorLo = 0.0, colorHi = 0.0;                  ///< range mapped to the map's ends
};

const std::vector<float>& requireChannel(const LayeredImage& layers, const std::string& name,
                                         const char* role) {
    const std::vector<float>* values = layers.find(name);
    if (!values)
        throw InputError("", "channel", name,
                         std::string("the image has no channel '") + name + "' to use as the " +
                             role + " of the sculpted surface");
    DVRX_CHECK_EQ(values->size(), layers.pixelCount());
    return *values;
}

SculptedMesh buildMesh(const LayeredImage& layers, const SurfaceOptions& options) {
    const std::vector<float>& depth = requireChannel(layers, options.depthChannel, "depth");
    const std::vector<float>& color = requireChannel(layers, options.colorChannel, "colour");
    const std::vector<float>* mask = options.maskChannel.empty()
                                         ? nullptr
                                         : &requireChannel(layers, options.maskChannel, "mask");
    const double pixelSize = sculptedPixelSize(layers, options);

    const int width = layers.width(), height = layers.height();
    const size_t pixels = layers.pixelCount();

    // Kept pixels and their vertex numbers (row-major order); a pixel with a non-finite depth
    // is left out too, so no vertex is ever NaN.
    constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
    std::vector<std::uint32_t> vertexOf(pixels, kNone);
    SculptedMesh mesh;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (size_t i = 0; i < pixels; ++i) {
        if ((mask && !((*mask)[i] != 0.0f)) || !std::isfinite(depth[i]))
            continue;
        vertexOf[i] = std::uint32_t(mesh.positions.size());
        const int x = int(i % size_t(width)), y = int(i / size_t(width));
        mesh.positions.push_back({float((x - 0.5 * (width - 1)) * pixelSize),
                                  float((0.5 * (height - 1) - y) * pixelSize), -depth[i]});
        if (std::isfinite(color[i])) {
            lo = std::min(lo, double(color[i]));
            hi = std::max(hi, double(color[i]));
        }
    }
    if (!(lo <= hi))
        lo = hi = 0.0;
    mesh.colorLo = lo;
    mesh.colorHi = hi;

    // Colours: f = (v − lo)/(hi − lo); a constant channel maps to the map's bottom end, NaN to 0.
    mesh.colorsSrgb.reserve(mesh.positions.size());
    for (size_t i = 0; i < pixels; ++i) {
        if (vertexOf[i] == kNone)
            continue;
        const double v = color[i];
        const double f = (hi > lo && std::isfinite(v)) ? (v - lo) / (hi - lo) : 0.0;
        mesh.colorsSrgb.push_back(colorMapLookup(options.map, f));
    }

    // Faces: blocks (x, y)…(x+1, y+1) whose four pixels are kept.
    for (int y = 0; y + 1 < height; ++y)
        for (int x = 0; x + 1 < width; ++x) {
            const size_t i00 = size_t(y) * size_t(width) + size_t(x);
            const std::uint32_t v00 = vertexOf[i00], v10 = vertexOf[i00 + 1],
                                v01 = vertexOf[i00 + size_t(width)],
                                v11 = vertexOf[i00 + size_t(width) + 1];
            if (v00 == kNone || v10 == kNone || v01 == kNone || v11 == kNone)
                continue;
            mesh.triangles.insert(mesh.triangles.end(), {v00, v01, v11, v00, v11, v10});
        }
    return mesh;
}

/// Per-vertex normals: the area-weighted sum of the adjacent faces' normals, normalised; +Z
/// for a vertex no face touches (or whose faces are degenerate).
std::vector<std::array<float, 3>> vertexNormals(const SculptedMesh& mesh) {
    std::vector<std::array<double, 3>> sum(mesh.positions.size(), {0.0, 0.0, 0.0});
    for (size_t t = 0; t + 2 < mesh.triangles.size(); t += 3) {
        const auto& p0 = mesh.positions[mesh.triangles[t]];
        const auto& p1 = mesh.positions[mesh.triangles[t + 1]];
        const auto& p2 = mesh.positions[mesh.triangles[t + 2]];
        const double e1[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
        const double e2[3] = {p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
        const double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                             e1[0] * e2[1] - e1[1] * e2[0]};
        for (int k = 0; k < 3; ++k)
            for (int c = 0; c < 3; ++c)
                sum[mesh.triangles[t + size_t(k)]][size_t(c)] += n[c];
    }
    std::vector<std::array<float, 3>> normals(sum.size());
    for (size_t i = 0; i < sum.size(); ++i) {
        const double len =
            std::sqrt(sum[i][0] * sum[i][0] + sum[i][1] * sum[i][1] + sum[i][2] * sum[i][2]);
        normals[i] = len > 0.0 && std::isfinite(len)
                         ? std::array<float, 3>{float(sum[i][0] / len), float(sum[i][1] / len),
                                                float(sum[i][2] / len)}
                         : std::array<float, 3>{0.0f, 0.0f, 1.0f};
    }
    return normals;
}

/// sRGB byte → linear [0, 1] (glTF vertex colours are linear; VRML's are written as displayed).
float srgbToLinear(unsigned char byte) {
    const double v = byte / 255.0;
    return float(v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4));
}

std::string formatFloat(double v) {
    char buffer[32];
    std::snprintf(buffer, sizeof(buffer), "%.7g", v);
    return buffer;
}

void writeText(const std::filesystem::path& path, const std::string& text) {
    writeFileAtomically(path, [&](const std::filesystem::path& tmp) {
        std::ofstream os(tmp, std::ios::binary);
        os.write(text.data(), std::streamsize(text.size()));
        os.close();
        if (!os)
            throw InputError("", "-o", path.string(), "cannot write the surface file");
    });
}

// GLB is little-endian; the vertex and index arrays are copied as they lie in memory.
static_assert(std::endian::native == std::endian::little, "GLB writing assumes little-endian");

template <typename T> void appendBytes(std::string& out, const T* data, size_t count) {
    out.append(reinterpret_cast<const char*>(data), count * sizeof(T));
}

void appendUint32(std::string& out, std::uint32_t v) {
    const unsigned char bytes[4] = {
        static_cast<unsigned char>(v & 0xff), static_cast<unsigned char>((v >> 8) & 0xff),
        static_cast<unsigned char>((v >> 16) & 0xff), static_cast<unsigned char>((v >> 24) & 0xff)};
    out.append(reinterpret_cast<const char*>(bytes), 4);
}

std::string meshName(const SurfaceOptions& options) {
    return "sculpted " + options.depthChannel + " coloured by " + options.colorChannel;
}

} // namespace

void writeSculptedVrml(const LayeredImage& layers, const SurfaceOptions& options,
                       const std::filesystem::path& path) {
    const SculptedMesh mesh = buildMesh(layers, options);
    std::string out;
    out.reserve(64 * mesh.positions.size() + 32 * mesh.triangles.size() + 1024);
    out += "#VRML V2.0 utf8\n";
    out += "# dvrx sculpted surface (SPEC 7): height = -" + options.depthChannel +
           ", colour = " + options.colorChannel + " through " + colorMapName(options.map) +
           " over [" + formatFloat(mesh.colorLo) + ", " + formatFloat(mesh.colorHi) + "]\n";
    out += "# one vertex per kept pixel (mask '" + options.maskChannel + "'), " +
           std::to_string(mesh.positions.size()) + " vertices, " +
           std::to_string(mesh.triangles.size() / 3) + " triangles\n";
    out += "WorldInfo { title \"" + meshName(options) + "\" }\n";
    out += "NavigationInfo { type [ \"EXAMINE\", \"ANY\" ] }\n";

    // A viewpoint on +Z looking along −Z at the image plane, far enough back to see it whole.
    const double extent =
        std::max(layers.width(), layers.height()) * sculptedPixelSize(layers, options);
    out += "Viewpoint { position 0 0 " + formatFloat(1.2 * extent + 1.0) +
           " description \"front (the camera's view)\" }\n";

    out += "Shape {\n  appearance Appearance { material Material { diffuseColor 0.8 0.8 0.8 } }\n";
    out += "  geometry IndexedFaceSet {\n    solid FALSE\n    creaseAngle 1.0\n";
    out += "    coord Coordinate { point [\n";
    for (const auto& p : mesh.positions)
        out += "      " + formatFloat(p[0]) + " " + formatFloat(p[1]) + " " + formatFloat(p[2]) +
               ",\n";
    out += "    ] }\n    color Color { color [\n";
    for (const auto& c : mesh.colorsSrgb)
        out += "      " + formatFloat(c[0] / 255.0) + " " + formatFloat(c[1] / 255.0) + " " +
               formatFloat(c[2] / 255.0) + ",\n";
    out += "    ] }\n    colorPerVertex TRUE\n    coordIndex [\n";
    for (size_t t = 0; t + 2 < mesh.triangles.size(); t += 3)
        out += "      " + std::to_string(mesh.triangles[t]) + " " +
               std::to_string(mesh.triangles[t + 1]) + " " + std::to_string(mesh.triangles[t + 2]) +
               " -1,\n";
    out += "    ]\n  }\n}\n";
    writeText(path, out);
}

void writeSculptedGlb(const LayeredImage& layers, const SurfaceOptions& options,
                      const std::filesystem::path& path) {
    const SculptedMesh mesh = buildMesh(layers, options);
    using nlohmann::json;

    json gltf = {{"asset", {{"version", "2.0"}, {"generator", "dvrx " DVRX_VERSION}}},
                 {"scene", 0}};
    std::string bin;

    if (mesh.triangles.empty()) {
        // glTF accessors need at least one element: a surface without faces is an empty scene.
        gltf["scenes"] = json::array({{{"nodes", json::array()}, {"name", meshName(options)}}});
    } else {
        // Binary buffer: positions, normals, colours (float32 VEC3 each), then indices (uint32);
        // every view starts at a multiple of 4 bytes because every element is 4 bytes.
        const std::vector<std::array<float, 3>> normals = vertexNormals(mesh);
        std::vector<std::array<float, 3>> colorsLinear(mesh.colorsSrgb.size());
        for (size_t i = 0; i < colorsLinear.size(); ++i)
            colorsLinear[i] = {srgbToLinear(mesh.colorsSrgb[i][0]),
                               srgbToLinear(mesh.colorsSrgb[i][1]),
                               srgbToLinear(mesh.colorsSrgb[i][2])};
        const size_t vertexCount = mesh.positions.size();
        json views = json::array();
        const auto addView = [&](const std::string& bytes, int target) {
            views.push_back({{"buffer", 0},
                             {"byteOffset", bin.size()},
                             {"byteLength", bytes.size()},
                             {"target", target}});
            bin += bytes;
        };
        std::string chunk;
        appendBytes(chunk, mesh.positions.data(), vertexCount);
        addView(chunk, 34962); // ARRAY_BUFFER
        chunk.clear();
        appendBytes(chunk, normals.data(), vertexCount);
        addView(chunk, 34962);
        chunk.clear();
        appendBytes(chunk, colorsLinear.data(), vertexCount);
        addView(chunk, 34962);
        chunk.clear();
        appendBytes(chunk, mesh.triangles.data(), mesh.triangles.size());
        addView(chunk, 34963); // ELEMENT_ARRAY_BUFFER

        std::array<float, 3> lo = mesh.positions[0], hi = mesh.positions[0];
        for (const auto& p : mesh.positions)
            for (size_t c = 0; c < 3; ++c) {
                lo[c] = std::min(lo[c], p[c]);
                hi[c] = std::max(hi[c], p[c]);
            }
        constexpr int kFloat = 5126, kUint32 = 5125;
        gltf["accessors"] = json::array({{{"bufferView", 0},
                                          {"componentType", kFloat},
                                          {"count", vertexCount},
                                          {"type", "VEC3"},
                                          {"min", {lo[0], lo[1], lo[2]}},
                                          {"max", {hi[0], hi[1], hi[2]}}},
                                         {{"bufferView", 1},
                                          {"componentType", kFloat},
                                          {"count", vertexCount},
                                          {"type", "VEC3"}},
                                         {{"bufferView", 2},
                                          {"componentType", kFloat},
                                          {"count", vertexCount},
                                          {"type", "VEC3"}},
                                         {{"bufferView", 3},
                                          {"componentType", kUint32},
                                          {"count", mesh.triangles.size()},
                                          {"type", "SCALAR"}}});
        gltf["bufferViews"] = views;
        gltf["buffers"] = json::array({{{"byteLength", bin.size()}}});
        gltf["materials"] = json::array({{{"name", "vertex colours"},
                                          {"pbrMetallicRoughness",
                                           {{"baseColorFactor", {1.0, 1.0, 1.0, 1.0}},
                                            {"metallicFactor", 0.0},
                                            {"roughnessFactor", 1.0}}},
                                          {"doubleSided", true}}});
        gltf["meshes"] = json::array(
            {{{"name", meshName(options)},
              {"primitives",
               json::array({{{"attributes", {{"POSITION", 0}, {"NORMAL", 1}, {"COLOR_0", 2}}},
                             {"indices", 3},
                             {"material", 0},
                             {"mode", 4}}})}}}); // TRIANGLES
        gltf["nodes"] = json::array({{{"mesh", 0}, {"name", meshName(options)}}});
        gltf["scenes"] = json::array({{{"nodes", {0}}}});
        gltf["extras"] = {{"depthChannel", options.depthChannel},
                          {"colorChannel", options.colorChannel},
                          {"maskChannel", options.maskChannel},
                          {"colorMap", colorMapName(options.map)},
                          {"colorRange", {mesh.colorLo, mesh.colorHi}},
                          {"pixelSize", sculptedPixelSize(layers, options)}};
    }

    // GLB container: 12-byte header, JSON chunk (padded with spaces), BIN chunk (padded with
    // zeros); every chunk length is a multiple of 4.
    std::string jsonText = gltf.dump();
    jsonText.append((4 - jsonText.size() % 4) % 4, ' ');
    bin.append((4 - bin.size() % 4) % 4, '\0');
    const size_t total = 12 + 8 + jsonText.size() + (bin.empty() ? 0 : 8 + bin.size());
    if (total > std::numeric_limits<std::uint32_t>::max())
        throw InputError("", "-o", path.string(), "the surface is too large for one GLB file");
    std::string out;
    out.reserve(total);
    appendUint32(out, 0x46546C67u); // "glTF"
    appendUint32(out, 2u);
    appendUint32(out, std::uint32_t(total));
    appendUint32(out, std::uint32_t(jsonText.size()));
    appendUint32(out, 0x4E4F534Au); // "JSON"
    out += jsonText;
    if (!bin.empty()) {
        appendUint32(out, std::uint32_t(bin.size()));
        appendUint32(out, 0x004E4942u); // "BIN\0"
        out += bin;
    }
    writeText(path, out);
}

void writeSculptedPreviewPng(const LayeredImage& layers, const SurfaceOptions& options,
                             const SurfacePreviewOptions& view, const std::filesystem::path& path) {
    if (view.width <= 0 || view.height <= 0 || view.width > 8192 || view.height > 8192)
        throw InputError("", "preview size",
                         std::to_string(view.width) + "x" + std::to_string(view.height),
                         "the surface preview must be 1 to 8192 pixels on each side");
    SculptedMesh mesh = buildMesh(layers, options);

    // Normalise: the image plane to [−1, 1] along its larger side, the depth range to
    // `relief` · 2 (near parts up, towards +Z), whatever the pixel size.
    float zLo = std::numeric_limits<float>::infinity(), zHi = -zLo;
    for (const auto& p : mesh.positions) {
        zLo = std::min(zLo, p[2]);
        zHi = std::max(zHi, p[2]);
    }
    const double planeHalf = 0.5 * std::max(1, std::max(layers.width(), layers.height()) - 1) *
                             sculptedPixelSize(layers, options);
    const double zScale = zHi > zLo ? 2.0 * view.relief / double(zHi - zLo) : 0.0;
    for (auto& p : mesh.positions)
        p = {float(p[0] / planeHalf), float(p[1] / planeHalf),
             float((p[2] - 0.5 * (zLo + zHi)) * zScale)};
    const std::vector<std::array<float, 3>> normals = vertexNormals(mesh);

    // The viewer's frame: `toViewer` points from the surface to the eye (orthographic view).
    constexpr double kDeg = 3.14159265358979323846 / 180.0;
    const double az = view.azimuthDeg * kDeg, el = view.elevationDeg * kDeg;
    const std::array<double, 3> toViewer = {std::sin(az) * std::cos(el), std::sin(el),
                                            std::cos(az) * std::cos(el)};
    // right = normalize(up × toViewer) with up = +Y; screenUp = toViewer × right.
    std::array<double, 3> right = {toViewer[2], 0.0, -toViewer[0]};
    const double rightLen = std::hypot(right[0], right[2]);
    right = rightLen > 1e-9 ? std::array<double, 3>{right[0] / rightLen, 0.0, right[2] / rightLen}
                            : std::array<double, 3>{1.0, 0.0, 0.0};
    const std::array<double, 3> screenUp = {toViewer[1] * right[2] - toViewer[2] * right[1],
                                            toViewer[2] * right[0] - toViewer[0] * right[2],
                                            toViewer[0] * right[1] - toViewer[1] * right[0]};
    const auto dot = [](const std::array<double, 3>& a, const auto& b) {
        return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    };

    // Render at twice the size (2×2 supersampling), fit the projected mesh with a margin.
    const int ss = 2, rw = view.width * ss, rh = view.height * ss;
    const std::array<unsigned char, 3> background = {30, 32, 36};
    std::vector<float> rgb(size_t(rw) * size_t(rh) * 3);
    for (size_t i = 0; i < size_t(rw) * size_t(rh); ++i)
        for (size_t c = 0; c < 3; ++c)
            rgb[3 * i + c] = float(background[c]);
    std::vector<float> zbuf(size_t(rw) * size_t(rh), -std::numeric_limits<float>::infinity());

    if (!mesh.triangles.empty()) {
        std::vector<std::array<double, 3>> screen(mesh.positions.size());
        double xLo = 1e300, xHi = -1e300, yLo = 1e300, yHi = -1e300;
        for (size_t i = 0; i < screen.size(); ++i) {
            const auto& p = mesh.positions[i];
            screen[i] = {dot(right, p), dot(screenUp, p), dot(toViewer, p)};
            xLo = std::min(xLo, screen[i][0]);
            xHi = std::max(xHi, screen[i][0]);
            yLo = std::min(yLo, screen[i][1]);
            yHi = std::max(yHi, screen[i][1]);
        }
        const double margin = 0.06;
        const double scale = std::min(rw * (1 - 2 * margin) / std::max(xHi - xLo, 1e-9),
                                      rh * (1 - 2 * margin) / std::max(yHi - yLo, 1e-9));
        const double cx = 0.5 * (xLo + xHi), cy = 0.5 * (yLo + yHi);
        for (auto& s : screen)
            s = {0.5 * rw + (s[0] - cx) * scale, 0.5 * rh - (s[1] - cy) * scale, s[2]};

        // Light from the upper left, over the viewer's shoulder (view space).
        std::array<double, 3> light = {-0.45, 0.6, 1.0};
        const double lightLen = std::sqrt(dot(light, light));
        for (double& v : light)
            v /= lightLen;
        std::vector<float> shade(normals.size());
        for (size_t i = 0; i < normals.size(); ++i) {
            const std::array<double, 3> n = {dot(right, normals[i]), dot(screenUp, normals[i]),
                                             dot(toViewer, normals[i])};
            shade[i] = float(0.3 + 0.7 * std::abs(dot(light, n)));
        }

        // Z-buffered triangles, colour and shade interpolated over each (pixel centres).
        for (size_t t = 0; t + 2 < mesh.triangles.size(); t += 3) {
            const std::uint32_t i0 = mesh.triangles[t], i1 = mesh.triangles[t + 1],
                                i2 = mesh.triangles[t + 2];
            const auto &a = screen[i0], &b = screen[i1], &c = screen[i2];
            const double area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
            if (std::abs(area) < 1e-12)
                continue;
            const int x0 = std::max(0, int(std::floor(std::min({a[0], b[0], c[0]}))));
            const int x1 = std::min(rw - 1, int(std::ceil(std::max({a[0], b[0], c[0]}))));
            const int y0 = std::max(0, int(std::floor(std::min({a[1], b[1], c[1]}))));
            const int y1 = std::min(rh - 1, int(std::ceil(std::max({a[1], b[1], c[1]}))));
            for (int y = y0; y <= y1; ++y)
                for (int x = x0; x <= x1; ++x) {
                    const double px = x + 0.5, py = y + 0.5;
                    const double w0 =
                        ((b[0] - px) * (c[1] - py) - (b[1] - py) * (c[0] - px)) / area;
                    const double w1 =
                        ((c[0] - px) * (a[1] - py) - (c[1] - py) * (a[0] - px)) / area;
                    const double w2 = 1.0 - w0 - w1;
                    if (w0 < 0 || w1 < 0 || w2 < 0)
                        continue;
                    const float z = float(w0 * a[2] + w1 * b[2] + w2 * c[2]);
                    const size_t pi = size_t(y) * size_t(rw) + size_t(x);
                    if (z <= zbuf[pi])
                        continue;
                    zbuf[pi] = z;
                    const double s = w0 * shade[i0] + w1 * shade[i1] + w2 * shade[i2];
                    for (size_t k = 0; k < 3; ++k)
                        rgb[3 * pi + k] =
                            float(s * (w0 * mesh.colorsSrgb[i0][k] + w1 * mesh.colorsSrgb[i1][k] +
                                       w2 * mesh.colorsSrgb[i2][k]));
                }
        }
    }

    // Box-filter down and hand the sRGB bytes to the PNG writer as linear values (its sRGB
    // encoding gives the same bytes back).
    LayeredImage out(view.width, view.height);
    std::array<std::vector<float>*, 3> channels = {&out.addChannel("R"), &out.addChannel("G"),
                                                   &out.addChannel("B")};
    out.addChannel("A", 1.0f);
    for (int y = 0; y < view.height; ++y)
        for (int x = 0; x < view.width; ++x)
            for (size_t k = 0; k < 3; ++k) {
                double sum = 0;
                for (int dy = 0; dy < ss; ++dy)
                    for (int dx = 0; dx < ss; ++dx)
                        sum +=
                            rgb[3 * (size_t(y * ss + dy) * size_t(rw) + size_t(x * ss + dx)) + k];
                const auto byte =
                    static_cast<unsigned char>(std::clamp(std::lround(sum / (ss * ss)), 0L, 255L));
                (*channels[k])[size_t(y) * size_t(view.width) + size_t(x)] = srgbToLinear(byte);
            }
    writeImagePng(out, path);
}

} // namespace dvrx::report
