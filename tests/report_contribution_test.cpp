// The contribution-factor volume (NRRD written by hand, read back by dvrx's own reader) and its
// isosurface (marching tetrahedra → glTF 2.0 binary, loaded back with tinygltf).

#include <catch2/catch.hpp>

#include <cmath>
#include <map>

#include <tiny_gltf.h>

#include "crossval/contribution.h"
#include "io/volume_io.h"
#include "report/mesh_glb.h"
#include "tests/test_support.h"

using namespace dvrx;
using namespace dvrx::crossval;
using namespace dvrx::report;

namespace {

/// A grid of 11×9×8 vertices (10×8×7 cells) with anisotropic spacing and a far origin.
Grid testGrid() {
    const glm::ivec3 dims(11, 9, 8);
    return Grid(dims, glm::dvec3(0.5, 1.0, 2.0), glm::dvec3(1e6, -3.0, 7.0),
                std::vector<float>(size_t(dims.x * dims.y * dims.z), 0.0f));
}

} // namespace

TEST_CASE("the contribution volume reads back with loadVolumeFile", "[report]") {
    const Grid grid = testGrid();
    std::vector<double> perCell(size_t(grid.cellCount()));
    for (size_t c = 0; c < perCell.size(); ++c)
        perCell[c] = 0.001 * double(c) + 0.25;
    const ContributionVolume vol = makeContributionVolume(grid, perCell);
    CHECK(vol.dims == grid.cellDims());
    const auto dir = test::scratchDir("contribution");
    const auto path = dir / "w.nrrd";
    writeContributionNrrd(vol, path, {{"dvrx_algorithm", "ray-face-data"}});

    VolumeFileRequest req;
    req.file = path;
    const Grid back = loadVolumeFile(req);
    CHECK(back.dims() == vol.dims);
    CHECK(back.spacing().x == Approx(0.5));
    CHECK(back.spacing().y == Approx(1.0));
    CHECK(back.spacing().z == Approx(2.0));
    CHECK(back.origin().x == Approx(1e6 + 0.25));
    CHECK(back.origin().y == Approx(-3.0 + 0.5));
    CHECK(back.origin().z == Approx(7.0 + 1.0));
    REQUIRE(back.values().size() == perCell.size());
    for (size_t c = 0; c < perCell.size(); ++c)
        CHECK(back.values()[c] == float(perCell[c]));
    // Sample (i, j, k) is cell (i, j, k): same id order.
    const glm::ivec3 ijk = grid.cellCoords(123);
    CHECK(back.value(ijk.x, ijk.y, ijk.z) == float(perCell[123]));
}

TEST_CASE("the isosurface of a distance field is a closed surface at that distance", "[report]") {
    ContributionVolume vol;
    vol.dims = glm::ivec3(17, 17, 17);
    vol.spacing = glm::dvec3(1.0);
    vol.origin = glm::dvec3(-8.0);
    vol.w.resize(17 * 17 * 17);
    for (int z = 0; z < 17; ++z)
        for (int y = 0; y < 17; ++y)
            for (int x = 0; x < 17; ++x) {
                const glm::dvec3 p = vol.origin + glm::dvec3(x, y, z);
                // High inside: 6 − |p|, surface at radius 6.
                vol.w[size_t(x + 17 * (y + 17 * z))] = float(6.0 - glm::length(p));
            }
    const TriangleMesh mesh = isosurface(vol, 0.0);
    REQUIRE(mesh.indices.size() >= 300);
    CHECK(mesh.indices.size() % 3 == 0);
    for (const auto& p : mesh.positions)
        CHECK(std::abs(glm::length(glm::dvec3(p)) - 6.0) < 0.2);
    // Closed: every edge is shared by exactly two triangles, once in each direction.
    std::map<std::pair<uint32_t, uint32_t>, int> edges;
    for (size_t t = 0; t < mesh.indices.size(); t += 3)
        for (int e = 0; e < 3; ++e)
            ++edges[{mesh.indices[t + size_t(e)], mesh.indices[t + size_t((e + 1) % 3)]}];
    int bad = 0;
    for (const auto& [e, n] : edges) {
        const auto rev = edges.find({e.second, e.first});
        bad += (n != 1 || rev == edges.end() || rev->second != 1) ? 1 : 0;
    }
    CHECK(bad == 0);
    // Normals point outwards (towards lower values).
    for (size_t v = 0; v < mesh.positions.size(); ++v)
        CHECK(glm::dot(mesh.normals[v], mesh.positions[v]) > 0.0f);

    const auto dir = test::scratchDir("iso");
    const auto glb = dir / "iso.glb";
    writeMeshGlb(mesh, glb, "sphere");
    tinygltf::Model model;
    tinygltf::TinyGLTF loader;
    std::string err, warn;
    REQUIRE(loader.LoadBinaryFromFile(&model, &err, &warn, glb.string()));
    INFO(err << warn);
    REQUIRE(model.meshes.size() == 1);
    const auto& prim = model.meshes[0].primitives.at(0);
    CHECK(prim.attributes.count("POSITION") == 1);
    CHECK(prim.attributes.count("NORMAL") == 1);
    CHECK(model.accessors[size_t(prim.indices)].count == mesh.indices.size());
    CHECK(model.accessors[size_t(prim.attributes.at("POSITION"))].count == mesh.positions.size());

    // An empty isosurface still gives a valid file.
    const auto empty = dir / "empty.glb";
    writeMeshGlb(isosurface(vol, 100.0), empty, "none");
    tinygltf::Model m2;
    REQUIRE(loader.LoadBinaryFromFile(&m2, &err, &warn, empty.string()));
    CHECK(m2.meshes.empty());
}
