// The sculpted surface (SPEC §7): a height field over the per-pixel depth, one vertex per kept
// pixel and two triangles per fully kept 2×2 block, coloured by a metric; as VRML97 and as
// glTF 2.0 binary (loaded back with tinygltf).

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <regex>
#include <string>

#include <set>

#include <stb/stb_image.h>
#include <tiny_gltf.h>

#include "core/error.h"
#include "io/colormap.h"
#include "report/surface.h"
#include "tests/test_support.h"

namespace fs = std::filesystem;
using Catch::Matchers::WithinAbs;
using dvrx::InputError;
using dvrx::LayeredImage;
using dvrx::report::SurfaceOptions;
using dvrx::report::writeSculptedGlb;
using dvrx::report::writeSculptedPreviewPng;
using dvrx::report::writeSculptedVrml;

namespace {

/// 4 × 3 pixels, depth = x + 2 (a plane sloping away in +x), ncells = x + 4y, reached = 1
/// except at the bottom-right pixel (3, 2). Kept: 11 pixels; full 2×2 blocks: 6 − 1 = 5, so 10
/// triangles.
LayeredImage knownLayers() {
    LayeredImage img(4, 3);
    auto& depth = img.addChannel("metrics.pdepth");
    auto& cells = img.addChannel("metrics.ncells");
    auto& reached = img.addChannel("metrics.reached", 1.0f);
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 4; ++x) {
            depth[size_t(y) * 4 + size_t(x)] = float(x + 2);
            cells[size_t(y) * 4 + size_t(x)] = float(x + 4 * y);
        }
    reached[2 * 4 + 3] = 0.0f;
    return img;
}

int countOf(const std::string& text, const std::string& what) {
    int n = 0;
    for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + what.size()))
        ++n;
    return n;
}

/// The text between `open` and the next "]" after it.
std::string listAfter(const std::string& text, const std::string& open) {
    const size_t start = text.find(open);
    REQUIRE(start != std::string::npos);
    const size_t from = start + open.size();
    return text.substr(from, text.find(']', from) - from);
}

int countTriples(const std::string& list) {
    // Each point or colour is written as "a b c," on its own line.
    return countOf(list, ",");
}

tinygltf::Model loadGlb(const fs::path& path) {
    tinygltf::TinyGLTF loader;
    tinygltf::Model model;
    std::string err, warn;
    const bool ok = loader.LoadBinaryFromFile(&model, &err, &warn, path.string());
    INFO("tinygltf error: " << err << " warning: " << warn);
    REQUIRE(ok);
    CHECK(err.empty());
    return model;
}

/// Element `i` of a float VEC3 accessor.
std::array<float, 3> vec3At(const tinygltf::Model& model, int accessorIndex, size_t i) {
    const tinygltf::Accessor& acc = model.accessors.at(size_t(accessorIndex));
    const tinygltf::BufferView& view = model.bufferViews.at(size_t(acc.bufferView));
    const tinygltf::Buffer& buffer = model.buffers.at(size_t(view.buffer));
    const size_t stride = view.byteStride ? view.byteStride : 12;
    std::array<float, 3> v{};
    std::memcpy(v.data(), buffer.data.data() + view.byteOffset + acc.byteOffset + i * stride, 12);
    return v;
}

float srgbToLinear(unsigned char byte) {
    const double v = byte / 255.0;
    return float(v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4));
}

} // namespace

TEST_CASE("surface: VRML97 header, IndexedFaceSet, per-vertex colours, faces of the mask",
          "[report][surface]") {
    const LayeredImage layers = knownLayers();
    const fs::path dir = dvrx::test::scratchDir("surface-wrl");
    SurfaceOptions options; // metrics.pdepth, metrics.ncells, rainbow, mask "metrics.reached"
    writeSculptedVrml(layers, options, dir / "s.wrl");
    const std::string wrl = dvrx::test::readText(dir / "s.wrl");

    CHECK(wrl.rfind("#VRML V2.0 utf8\n", 0) == 0);
    CHECK(wrl.find("IndexedFaceSet") != std::string::npos);
    CHECK(wrl.find("colorPerVertex TRUE") != std::string::npos);
    CHECK(countTriples(listAfter(wrl, "coord Coordinate { point [")) == 11);
    CHECK(countTriples(listAfter(wrl, "color Color { color [")) == 11);
    const std::string faces = listAfter(wrl, "coordIndex [");
    CHECK(countOf(faces, "-1") == 10);
    // Every face is a triangle of vertex numbers below 11.
    const std::regex faceRe("(\\d+) (\\d+) (\\d+) -1");
    int matched = 0;
    for (auto it = std::sregex_iterator(faces.begin(), faces.end(), faceRe);
         it != std::sregex_iterator(); ++it, ++matched)
        for (int k = 1; k <= 3; ++k)
            CHECK(std::stoi((*it)[k].str()) < 11);
    CHECK(matched == 10);
    // Braces balance (a cheap syntax check).
    CHECK(countOf(wrl, "{") == countOf(wrl, "}"));
    CHECK(countOf(wrl, "[") == countOf(wrl, "]"));

    SECTION("no mask keeps every pixel: 12 vertices, 6 blocks") {
        options.maskChannel = "";
        writeSculptedVrml(layers, options, dir / "all.wrl");
        const std::string all = dvrx::test::readText(dir / "all.wrl");
        CHECK(countTriples(listAfter(all, "coord Coordinate { point [")) == 12);
        CHECK(countOf(listAfter(all, "coordIndex ["), "-1") == 12);
    }
}

TEST_CASE("surface: glTF 2.0 binary loads with tinygltf", "[report][surface]") {
    const LayeredImage layers = knownLayers();
    const fs::path dir = dvrx::test::scratchDir("surface-glb");
    SurfaceOptions options;
    options.pixelSize = 0.5;
    writeSculptedGlb(layers, options, dir / "s.glb");

    // The container: magic, version 2, total length = file size, chunks 4-byte aligned.
    const std::string bytes = dvrx::test::readText(dir / "s.glb");
    REQUIRE(bytes.size() >= 20);
    std::uint32_t header[5];
    std::memcpy(header, bytes.data(), sizeof(header));
    CHECK(header[0] == 0x46546C67u);
    CHECK(header[1] == 2u);
    CHECK(header[2] == bytes.size());
    CHECK(header[3] % 4 == 0);
    CHECK(header[4] == 0x4E4F534Au);

    const tinygltf::Model model = loadGlb(dir / "s.glb");
    CHECK(model.asset.version == "2.0");
    REQUIRE(model.meshes.size() == 1);
    REQUIRE(model.nodes.size() == 1);
    REQUIRE(model.scenes.size() == 1);
    REQUIRE(model.meshes[0].primitives.size() == 1);
    const tinygltf::Primitive& prim = model.meshes[0].primitives[0];
    CHECK(prim.mode == TINYGLTF_MODE_TRIANGLES);
    REQUIRE(prim.attributes.count("POSITION"));
    REQUIRE(prim.attributes.count("NORMAL"));
    REQUIRE(prim.attributes.count("COLOR_0"));

    const tinygltf::Accessor& pos = model.accessors.at(size_t(prim.attributes.at("POSITION")));
    const tinygltf::Accessor& nrm = model.accessors.at(size_t(prim.attributes.at("NORMAL")));
    const tinygltf::Accessor& col = model.accessors.at(size_t(prim.attributes.at("COLOR_0")));
    const tinygltf::Accessor& idx = model.accessors.at(size_t(prim.indices));
    CHECK(pos.count == 11);
    CHECK(nrm.count == 11);
    CHECK(col.count == 11);
    CHECK(idx.count == 30);
    CHECK(pos.type == TINYGLTF_TYPE_VEC3);
    CHECK(col.type == TINYGLTF_TYPE_VEC3);
    CHECK(col.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT);
    CHECK(idx.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT);

    // Positions: pixel (x, y) at ((x − 1.5)·0.5, (1 − y)·0.5, −(x + 2)); POSITION min/max.
    REQUIRE(pos.minValues.size() == 3);
    REQUIRE(pos.maxValues.size() == 3);
    CHECK_THAT(pos.minValues[0], WithinAbs(-0.75, 1e-6));
    CHECK_THAT(pos.maxValues[0], WithinAbs(0.75, 1e-6));
    CHECK_THAT(pos.minValues[1], WithinAbs(-0.5, 1e-6));
    CHECK_THAT(pos.maxValues[1], WithinAbs(0.5, 1e-6));
    CHECK_THAT(pos.minValues[2], WithinAbs(-5.0, 1e-6));
    CHECK_THAT(pos.maxValues[2], WithinAbs(-2.0, 1e-6));
    const auto p0 = vec3At(model, prim.attributes.at("POSITION"), 0);
    CHECK_THAT(p0[0], WithinAbs(-0.75, 1e-6));
    CHECK_THAT(p0[1], WithinAbs(0.5, 1e-6));
    CHECK_THAT(p0[2], WithinAbs(-2.0, 1e-6));

    // Normals of the plane Z = −(X/0.5 + 3.5): ∝ (2, 0, 1), towards the viewer (+Z).
    for (size_t i = 0; i < 11; ++i) {
        const auto n = vec3At(model, prim.attributes.at("NORMAL"), i);
        INFO("vertex " << i);
        CHECK_THAT(n[0], WithinAbs(2.0 / std::sqrt(5.0), 1e-5));
        CHECK_THAT(n[1], WithinAbs(0.0, 1e-5));
        CHECK_THAT(n[2], WithinAbs(1.0 / std::sqrt(5.0), 1e-5));
    }

    // Colours: ncells 0 (vertex 0) is the rainbow's bottom, ncells 10 (pixel (2, 2), the last
    // kept vertex) its top, as linear values of the map's sRGB bytes.
    const auto c0 = vec3At(model, prim.attributes.at("COLOR_0"), 0);
    const auto c10 = vec3At(model, prim.attributes.at("COLOR_0"), 10);
    const auto lo = dvrx::colorMapLookup(dvrx::ColorMapKind::Rainbow, 0.0);
    const auto hi = dvrx::colorMapLookup(dvrx::ColorMapKind::Rainbow, 1.0);
    for (size_t c = 0; c < 3; ++c) {
        CHECK_THAT(c0[c], WithinAbs(srgbToLinear(lo[c]), 1e-6));
        CHECK_THAT(c10[c], WithinAbs(srgbToLinear(hi[c]), 1e-6));
    }
}

TEST_CASE("surface: empty masks, NaN depths and missing channels", "[report][surface]") {
    LayeredImage layers = knownLayers();
    const fs::path dir = dvrx::test::scratchDir("surface-edge");
    SurfaceOptions options;

    SECTION("nothing kept: a valid empty scene and an empty face set") {
        auto& reached = *layers.find("metrics.reached");
        std::fill(reached.begin(), reached.end(), 0.0f);
        writeSculptedGlb(layers, options, dir / "e.glb");
        writeSculptedVrml(layers, options, dir / "e.wrl");
        const tinygltf::Model model = loadGlb(dir / "e.glb");
        CHECK(model.meshes.empty());
        CHECK(model.scenes.size() == 1);
        const std::string wrl = dvrx::test::readText(dir / "e.wrl");
        CHECK(wrl.rfind("#VRML V2.0 utf8", 0) == 0);
        CHECK(countOf(listAfter(wrl, "coordIndex ["), "-1") == 0);
    }
    SECTION("a NaN depth leaves its pixel out") {
        (*layers.find("metrics.pdepth"))[0] = std::numeric_limits<float>::quiet_NaN();
        writeSculptedGlb(layers, options, dir / "n.glb");
        const tinygltf::Model model = loadGlb(dir / "n.glb");
        const tinygltf::Primitive& prim = model.meshes.at(0).primitives.at(0);
        CHECK(model.accessors.at(size_t(prim.attributes.at("POSITION"))).count == 10);
        CHECK(model.accessors.at(size_t(prim.indices)).count == 24);
    }
    SECTION("a missing channel is bad input naming it") {
        options.colorChannel = "a.ncells";
        try {
            writeSculptedVrml(layers, options, dir / "m.wrl");
            FAIL("no error");
        } catch (const InputError& e) {
            CHECK(e.field() == "channel");
            CHECK(e.value() == "a.ncells");
        }
        CHECK(!fs::exists(dir / "m.wrl"));
    }
}

TEST_CASE("surface: the preview picture shows the shaded mesh", "[report][surface]") {
    LayeredImage layers(24, 16);
    auto& depth = layers.addChannel("metrics.pdepth");
    auto& cells = layers.addChannel("metrics.ncells");
    layers.addChannel("metrics.reached", 1.0f);
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 24; ++x) {
            depth[size_t(y) * 24 + size_t(x)] = float(std::hypot(x - 12.0, y - 8.0));
            cells[size_t(y) * 24 + size_t(x)] = float(x);
        }
    const fs::path dir = dvrx::test::scratchDir("surface-preview");
    dvrx::report::SurfacePreviewOptions view;
    view.width = 200;
    view.height = 150;
    writeSculptedPreviewPng(layers, SurfaceOptions(), view, dir / "p.png");
    int w = 0, h = 0, n = 0;
    std::unique_ptr<unsigned char, void (*)(void*)> rgb(
        stbi_load((dir / "p.png").c_str(), &w, &h, &n, 3), stbi_image_free);
    REQUIRE(rgb);
    CHECK(w == 200);
    CHECK(h == 150);
    std::set<unsigned> colours;
    for (size_t i = 0; i < size_t(w) * size_t(h); ++i) {
        const unsigned char* p = rgb.get() + 3 * i;
        colours.insert((unsigned(p[0]) << 16) | (unsigned(p[1]) << 8) | p[2]);
    }
    CHECK(colours.size() > 100); // shaded rainbow, not one flat colour

    view.width = 0;
    CHECK_THROWS_AS(writeSculptedPreviewPng(layers, SurfaceOptions(), view, dir / "q.png"),
                    InputError);
}

TEST_CASE("surface: pixel size from the recorded camera, so the relief keeps its proportions",
          "[report][surface]") {
    LayeredImage layers = knownLayers(); // 4 × 3 pixels
    SurfaceOptions options;
    CHECK(sculptedPixelSize(layers, options) == 1.0); // no camera recorded
    layers.attributes()["dvrx:camera"] =
        R"({"projection":"orthographic","width":10.0,"eye":[0,0,5],"center":[0,0,0]})";
    CHECK(sculptedPixelSize(layers, options) == Approx(2.5)); // w / W
    layers.attributes()["dvrx:camera"] =
        R"({"projection":"perspective","fov_y":90.0,"eye":[0,0,6],"center":[0,0,0]})";
    // The image plane at the centre's distance 6 is 2·6·tan(45°) = 12 high, over 3 rows.
    CHECK(sculptedPixelSize(layers, options) == Approx(4.0));
    options.pixelSize = 0.5; // an explicit size wins
    CHECK(sculptedPixelSize(layers, options) == 0.5);
    options.pixelSize = -1.0;
    CHECK_THROWS_AS(sculptedPixelSize(layers, options), dvrx::InputError);

    // The mesh spans the view: x from −(W−1)/2 to +(W−1)/2 pixels at 2.5 world units each.
    options.pixelSize = 0.0;
    layers.attributes()["dvrx:camera"] = R"({"projection":"orthographic","width":10.0})";
    const fs::path dir = dvrx::test::scratchDir("surface-scale");
    writeSculptedVrml(layers, options, dir / "s.wrl");
    const std::string wrl = dvrx::test::readText(dir / "s.wrl");
    CHECK(wrl.find("-3.75 2.5 -2") != std::string::npos); // pixel (0,0): x −1.5·2.5, y 1·2.5
}
