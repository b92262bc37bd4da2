// Reading only a region (docs/distributed.md, "Reading only the region"), without MPI: a region
// grid read from raw, NRRD (attached and detached raw data) and MetaImage (seeking readers) and
// from ascii NRRD and a generator (read whole and cut) holds exactly the whole grid's values on its
// box, for the boxes of uneven decompositions and boxes at the volume's edges; the seeking read
// reads about its box's bytes, not the file's; and every built algorithm renders a region grid with
// its region's window bit for bit as it renders the whole grid with that window (images,
// float64 A and I, every metric channel), each region grid stored in an allocation of exactly
// its box (so a read outside it is an ASan error, and a DVRX_DCHECK in debug builds).

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/algorithm.h"
#include "io/scene.h"
#include "io/volume_io.h"
#include "mpi/decomposition.h"
#include "mpi/distributed.h"
#include "tests/test_registry.h"
#include "tests/test_support.h"

using namespace dvrx;
namespace fs = std::filesystem;

namespace {

/// A VolumeRegion for one process: the given box (any dims), the range as it is.
VolumeRegion regionTestRead(const VertexBox& box, bool hashWhole = false) {
    VolumeRegion r;
    r.box = [box](glm::ivec3) { return box; };
    r.combine = [](std::exception_ptr error, std::pair<float, float> range) {
        if (error)
            std::rethrow_exception(error);
        return range;
    };
    r.hashWhole = hashWhole;
    return r;
}

/// uint16 samples, little-endian, distinct per vertex (x fastest).
std::vector<uint8_t> regionTestBytes(glm::ivec3 d) {
    std::vector<uint8_t> bytes;
    for (int k = 0; k < d.z; ++k)
        for (int j = 0; j < d.y; ++j)
            for (int i = 0; i < d.x; ++i) {
                const uint16_t v = uint16_t(i + 31 * j + 977 * k);
                bytes.push_back(uint8_t(v & 0xff));
                bytes.push_back(uint8_t(v >> 8));
            }
    return bytes;
}

void regionTestWrite(const fs::path& p, const std::string& head, const std::vector<uint8_t>& data) {
    std::ofstream f(p, std::ios::binary);
    f << head;
    f.write(reinterpret_cast<const char*>(data.data()), std::streamsize(data.size()));
}

/// The boxes to read: every region's of decompose(cells, n) for n = 1 … 7, and boxes at the
/// edges (one vertex layer at the far corner, a full-x slab, a corner box).
std::vector<VertexBox> regionTestBoxes(glm::ivec3 dims) {
    std::vector<VertexBox> boxes;
    for (int n = 1; n <= 7; ++n)
        for (const CellWindow& w : mpi::decompose(dims - 1, n).regions)
            boxes.push_back(mpi::regionBox(w, dims));
    boxes.push_back({dims - 1, dims});
    boxes.push_back({{0, 2, 3}, {dims.x, 5, dims.z}});
    boxes.push_back({{0, 0, 0}, {2, 2, 2}});
    boxes.push_back({{dims.x - 3, 1, dims.z - 2}, {dims.x, dims.y, dims.z}});
    return boxes;
}

void regionTestCompare(const Grid& whole, const Grid& region, const VertexBox& box) {
    INFO("box " << box.lo.x << "," << box.lo.y << "," << box.lo.z << " .. " << box.hi.x << ","
                << box.hi.y << "," << box.hi.z);
    REQUIRE(region.storedBox() == box);
    REQUIRE(region.values().size() == size_t(box.count()));
    CHECK(region.dims() == whole.dims());
    CHECK(region.spacing() == whole.spacing());
    CHECK(region.origin() == whole.origin());
    CHECK(region.storesAll() == (box == VertexBox{glm::ivec3(0), whole.dims()}));
    int bad = 0;
    for (int k = box.lo.z; k < box.hi.z; ++k)
        for (int j = box.lo.y; j < box.hi.y; ++j)
            for (int i = box.lo.x; i < box.hi.x; ++i)
                bad += region.value(i, j, k) == whole.value(i, j, k) ? 0 : 1;
    CHECK(bad == 0);
}

/// Bytes this process has read through read(2)/pread(2) so far (/proc/self/io rchar); −1 when
/// unknown.
int64_t regionTestBytesRead() {
    std::ifstream f("/proc/self/io");
    std::string key;
    int64_t value = -1;
    while (f >> key >> value)
        if (key == "rchar:")
            return value;
    return -1;
}

} // namespace

TEST_CASE("mpi region boxes hold every vertex and each region's cells") {
    const glm::ivec3 dims(9, 5, 12);
    for (int n = 1; n <= 9; ++n) {
        std::vector<int> covered(size_t(dims.x * dims.y * dims.z), 0);
        for (const CellWindow& w : mpi::decompose(dims - 1, n).regions) {
            const VertexBox b = mpi::regionBox(w, dims);
            CHECK(b.count() > 0);
            for (int a = 0; a < 3; ++a) {
                CHECK(b.lo[a] >= 0);
                CHECK(b.hi[a] <= dims[a]);
                if (w.hi[a] > w.lo[a]) { // the cells' vertices, exactly
                    CHECK(b.lo[a] == w.lo[a]);
                    CHECK(b.hi[a] == w.hi[a] + 1);
                }
            }
            for (int k = b.lo.z; k < b.hi.z; ++k)
                for (int j = b.lo.y; j < b.hi.y; ++j)
                    for (int i = b.lo.x; i < b.hi.x; ++i)
                        covered[size_t(i + dims.x * (j + dims.y * k))] = 1;
        }
        INFO(n << " regions");
        CHECK(std::all_of(covered.begin(), covered.end(), [](int c) { return c == 1; }));
    }
}

TEST_CASE("mpi region reads from raw and NRRD equal the whole grid on their box") {
    const fs::path dir = test::scratchDir("mpi-region-read");
    const glm::ivec3 dims(13, 9, 11);
    const std::vector<uint8_t> data = regionTestBytes(dims);
    regionTestWrite(dir / "v.raw", "", data);
    const std::string nrrdHead = "NRRD0004\ntype: unsigned short\ndimension: 3\nsizes: 13 9 11\n"
                                 "endian: little\nencoding: raw\nspacings: 0.5 1 2\n";
    regionTestWrite(dir / "v.nrrd", nrrdHead + "\n", data);
    regionTestWrite(dir / "d.nhdr", nrrdHead + "data file: v.raw\n", {});
    std::string text; // the same samples as text: NRRD's ascii encoding (read whole, cut)
    for (size_t n = 0; n < data.size(); n += 2)
        text += std::to_string(data[n] + 256 * data[n + 1]) + "\n";
    std::string asciiHead = nrrdHead;
    asciiHead.replace(asciiHead.find("encoding: raw"), 13, "encoding: ascii");
    regionTestWrite(dir / "a.nrrd", asciiHead + "\n" + text, {});
    regionTestWrite(dir / "v.mha",
                    "ObjectType = Image\nNDims = 3\nDimSize = 13 9 11\nElementType = MET_USHORT\n"
                    "ElementByteOrderMSB = False\nElementDataFile = LOCAL\n",
                    data);
    for (const char* name : {"v.raw", "v.nrrd", "d.nhdr", "v.mha", "a.nrrd"}) {
        VolumeFileRequest req;
        req.file = dir / name;
        if (std::string(name) == "v.raw") {
            req.dims = dims;
            req.dtype = "uint16";
        }
        const Grid whole = loadVolumeFile(req);
        REQUIRE(whole.dims() == dims);
        for (const VertexBox& box : regionTestBoxes(dims)) {
            INFO(name);
            const VolumeRegion region = regionTestRead(box);
            VolumeFileRequest r = req;
            r.region = &region;
            const Grid g = loadVolumeFile(r);
            regionTestCompare(whole, g, box);
            // The seeking readers record "region"; the others read (and hash) the whole file.
            const bool seeks = std::string(name) != "a.nrrd";
            CHECK(g.provenance().sha256 ==
                  (seeks ? std::string("region") : whole.provenance().sha256));
            // Rank 0's read hashes the whole payload: the whole read's provenance.
            const VolumeRegion hashing = regionTestRead(box, true);
            r.region = &hashing;
            CHECK(loadVolumeFile(r).provenance().sha256 == whole.provenance().sha256);
        }
    }
    fs::remove_all(dir);
}

TEST_CASE("mpi region read of a raw file reads about its box, not the file") {
    const int64_t before = regionTestBytesRead();
    if (before < 0)
        return; // no /proc/self/io here
    const fs::path dir = test::scratchDir("mpi-region-bytes");
    const glm::ivec3 dims(64, 64, 64);
    regionTestWrite(dir / "big.raw", "", std::vector<uint8_t>(size_t(64 * 64 * 64), 7));
    const VertexBox box{{0, 0, 0}, {33, 33, 33}}; // an eighth of the file
    const VolumeRegion region = regionTestRead(box);
    VolumeFileRequest req;
    req.file = dir / "big.raw";
    req.dims = dims;
    req.dtype = "uint8";
    req.region = &region;
    const int64_t start = regionTestBytesRead();
    const Grid g = loadVolumeFile(req);
    const int64_t read = regionTestBytesRead() - start;
    INFO(read << " bytes read for a box of " << box.count() << " of " << 64 * 64 * 64);
    CHECK(g.storedBox() == box);
    CHECK(read < 2 * box.count() + 4096);
    fs::remove_all(dir);
}

TEST_CASE("mpi region read bad input stays strict") {
    const fs::path dir = test::scratchDir("mpi-region-bad");
    const glm::ivec3 dims(13, 9, 11);
    std::vector<uint8_t> data = regionTestBytes(dims);
    data.pop_back(); // one byte short
    regionTestWrite(dir / "short.nrrd",
                    "NRRD0004\ntype: unsigned short\ndimension: 3\nsizes: 13 9 11\n"
                    "endian: little\nencoding: raw\n\n",
                    data);
    regionTestWrite(dir / "short.raw", "", data);
    // A box far from the missing byte: the size (stat) still says truncated.
    const VolumeRegion region = regionTestRead({{0, 0, 0}, {2, 2, 2}});
    for (const char* name : {"short.nrrd", "short.raw"}) {
        VolumeFileRequest req;
        req.file = dir / name;
        if (std::string(name) == "short.raw") {
            req.dims = dims;
            req.dtype = "uint16";
        }
        req.region = &region;
        INFO(name);
        try {
            loadVolumeFile(req);
            FAIL("no error");
        } catch (const InputError& e) {
            CHECK(e.message().find(name) != std::string::npos);
            CHECK(e.message().find("too short") != std::string::npos);
        }
    }
    fs::remove_all(dir);
}

TEST_CASE("mpi region scenes: generators cut, the value range is the combined one") {
    SceneOverrides o;
    o.width = 8;
    o.height = 8;
    const Scene whole = loadScene(test::sourceDir() / "scenes" / "blobs.json", o);
    const VertexBox box =
        mpi::regionBox(mpi::decompose(whole.grid.cellDims(), 3).regions[1], whole.grid.dims());
    VolumeRegion region = regionTestRead(box);
    region.combine = [](std::exception_ptr error, std::pair<float, float>) {
        if (error)
            std::rethrow_exception(error);
        return std::pair<float, float>{-1.0f, 7.0f}; // as if the other ranks had found it
    };
    o.region = &region;
    const Scene part = loadScene(test::sourceDir() / "scenes" / "blobs.json", o);
    regionTestCompare(whole.grid, part.grid, box);
    CHECK(part.grid.valueRange() == std::pair<float, float>{-1.0f, 7.0f});
}

namespace {

/// Every channel of two images, bit for bit: the number of channels that differ.
int regionTestImageMismatches(const LayeredImage& a, const LayeredImage& b) {
    REQUIRE(a.channelNames() == b.channelNames());
    int bad = 0;
    for (const std::string& name : a.channelNames()) {
        const bool same = a.channel(name) == b.channel(name);
        if (!same)
            UNSCOPED_INFO("channel " << name << " differs");
        bad += same ? 0 : 1;
    }
    return bad;
}

/// For each region of decompose(cells, n): the image pass (with float64 A, I) and the metric
/// pass (every metric, a front) of `algo` on the region grid against the same on the whole
/// grid, both with the region's window.
void regionTestRenders(const AlgorithmInfo& algo, const Scene& scene, const Camera& camera, int n,
                       RayTraversal traversal) {
    const mpi::Decomposition d = mpi::decompose(scene.grid.cellDims(), n);
    const size_t pixels = size_t(camera.imageWidth()) * size_t(camera.imageHeight());
    std::vector<double> front(2 * pixels);
    for (size_t p = 0; p < pixels; ++p) { // some opacity and intensity in front
        front[2 * p] = 0.1 + 0.3 * double(p % 7) / 7.0;
        front[2 * p + 1] = 0.02 * double(p % 3);
    }
    for (int r = 0; r < n; ++r) {
        const CellWindow& w = d.regions[size_t(r)];
        const Grid region = cutRegion(scene.grid, mpi::regionBox(w, scene.grid.dims()));
        const Volume full{scene.grid, scene.tf, w}, part{region, scene.tf, w};
        INFO(algo.name << ", " << n << " regions, region " << r);
        RenderOptions opt = scene.render;
        opt.threads = 2;
        opt.traversal = traversal;
        opt.metrics = MetricSet::none();
        std::vector<double> exactFull, exactPart;
        opt.exactAlphaOut = &exactFull;
        const LayeredImage a = algo.render(full, camera, opt).image;
        opt.exactAlphaOut = &exactPart;
        const LayeredImage b = algo.render(part, camera, opt).image;
        CHECK(regionTestImageMismatches(a, b) == 0);
        CHECK(exactFull == exactPart);
        if (traversal != RayTraversal::CellWalk)
            continue; // the metrics are tested with the cell walk (docs/distributed.md)
        RenderOptions m = scene.render;
        m.threads = 2;
        m.metrics = MetricSet::all();
        m.metricFront = &front;
        CHECK(regionTestImageMismatches(algo.render(full, camera, m).image,
                                        algo.render(part, camera, m).image) == 0);
    }
}

} // namespace

namespace {
Scene regionTestScene(const std::string& name, int size, OrbitView view, Projection projection) {
    SceneOverrides o;
    o.width = o.height = size;
    o.view = view;
    o.projection = projection;
    return loadScene(test::sourceDir() / "scenes" / (name + ".json"), o);
}
} // namespace

TEST_CASE("mpi region grids render bit for bit as the whole grid with the region's window") {
    std::vector<const AlgorithmInfo*> all;
    for (const AlgorithmInfo& a : test::testRegistry().all())
        if (a.built())
            all.push_back(&a);
    REQUIRE(all.size() >= 5);
    for (const char* name : {"blobs", "marschner-lobb"}) {
        const Scene scene = regionTestScene(name, 24, {31, 17, 0, 1}, Projection::Orthographic);
        for (const AlgorithmInfo* algo : all)
            for (int n : {3, 7})
                regionTestRenders(*algo, scene, scene.makeCamera(), n, RayTraversal::CellWalk);
    }
    // A perspective view, and the ray caster's face-mesh traversal.
    const Scene blobs = regionTestScene("blobs", 20, {37, 23, 11, 1}, Projection::Perspective);
    for (const AlgorithmInfo* algo : all)
        regionTestRenders(*algo, blobs, blobs.makeCamera(), 4, RayTraversal::CellWalk);
    for (const char* algo : {"ray-face-data", "ray-regular"})
        regionTestRenders(*test::testRegistry().find(algo), blobs, blobs.makeCamera(), 4,
                          RayTraversal::EmbreeFaces);
}

TEST_CASE("mpi comparisons read regions only when every render is distributed") {
    // `dvrx compare` under mpirun (docs/distributed.md): the images and metrics alone, yes;
    // agreement, similarity, probes, contribution volumes or sub-pixel rays need the whole
    // volume on every rank.
    CHECK(dvrx::mpi::regionsSuffice({}));
    auto with = [](auto set) {
        dvrx::mpi::ComparisonNeeds n;
        set(n);
        return dvrx::mpi::regionsSuffice(n);
    };
    CHECK_FALSE(with([](auto& n) { n.agreement = true; }));
    CHECK_FALSE(with([](auto& n) { n.similarity = true; }));
    CHECK_FALSE(with([](auto& n) { n.probes = true; }));
    CHECK_FALSE(with([](auto& n) { n.contributions = true; }));
    CHECK_FALSE(with([](auto& n) { n.spp = 2; }));
}
