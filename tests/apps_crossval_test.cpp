// The compare, crossval and probe commands end to end: exit codes, the layers of SPEC §7 in the
// EXR (also as oiiotool lists them), the replay line of a failure, probes and the contribution
// volume. Every run is small (--size 24x24 or a tiny scene) so the suite stays fast.

#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include "core/layered_image.h"
#include "io/exr.h"
#include "io/volume_io.h"
#include "tests/test_support.h"

using namespace dvrx;
namespace fs = std::filesystem;

namespace {

/// A small analytic scene in a scratch folder (no shared data needed).
fs::path writeTinyScene(const fs::path& dir) {
    const nlohmann::json j = {
        {"volume", {{"generator", "marschner-lobb"}, {"dims", {10, 9, 8}}}},
        {"transfer_function",
         {{"points",
           {{0.0, 0.2, 0.4, 1.0, 0.0}, {0.5, 1.0, 0.6, 0.2, 1.5}, {1.0, 1.0, 1.0, 1.0, 3.0}}}}},
        {"camera", {{"azimuth", 30}, {"elevation", 20}}},
        {"image", {{"width", 24}, {"height", 20}}},
        {"threshold", 0.2},
        {"compare", {{"a", "proj-gouraud"}, {"b", "ray-face-data"}}}};
    const fs::path p = dir / "tiny.json";
    test::writeText(p, j.dump(2));
    return p;
}

std::string q(const fs::path& p) {
    return "'" + p.string() + "'";
}

bool sceneNeedsSharedData(const fs::path& scene) {
    const auto j = nlohmann::json::parse(test::readText(scene));
    return j.at("volume").contains("file");
}

/// Cells of a scene's volume as its file says (0 when it does not say).
int64_t sceneCells(const fs::path& scene) {
    const auto v = nlohmann::json::parse(test::readText(scene)).at("volume");
    const auto& dims =
        v.contains("subvolume") ? v["subvolume"].at("dims") : v.value("dims", nlohmann::json());
    if (!dims.is_array() || dims.size() != 3)
        return 0;
    int64_t n = 1;
    for (const auto& d : dims)
        n *= d.get<int64_t>() - 1;
    return n;
}

} // namespace

TEST_CASE("crossval exits 0 on every scene at oblique, axis-aligned and perspective views",
          "[apps][crossval][heavy]") {
    const char* views[] = {"--view 30,20", "--view 0,0", "--view 30,20 --projection perspective"};
    int ran = 0;
    for (const auto& entry : fs::directory_iterator(test::sourceDir() / "scenes")) {
        if (entry.path().extension() != ".json")
            continue;
        if (sceneNeedsSharedData(entry.path()) && !test::haveSharedData()) {
            WARN("skipped (no ../shared/data): " << entry.path().filename());
            continue;
        }
        // Volumes of more than 2^21 cells: contributing segments only (--empty-skip), so that
        // the projectors need not project every transparent cell; the others: every segment.
        const bool large = sceneCells(entry.path()) > (int64_t(1) << 21);
        // Under ASan (about 10× slower; this test was 385 s of a CI run, 192 s with the real
        // volumes at one view) the release build has covered every scene and view: the
        // sanitizer runs the same code paths on the generated volumes up to 64³ (the real ones
        // are read and cross-validated under ASan by the core and projection tests).
#if defined(__SANITIZE_ADDRESS__)
        if (sceneCells(entry.path()) > (int64_t(1) << 18) || sceneNeedsSharedData(entry.path()))
            continue;
#endif
        for (const char* view : views) {
            const std::string args = "crossval " + q(entry.path()) + " --size 24x24 --threads 2 " +
                                     view + (large ? " --empty-skip" : "") + " --json";
            const test::CommandResult r = test::runDvrx(args);
            INFO("dvrx " << args << "\n" << r.out << r.err);
            CHECK(r.exitCode == 0);
            if (r.exitCode == 0) {
                const auto j = nlohmann::json::parse(r.out);
                CHECK(j["pass"].get<bool>());
                CHECK(j["pairs"].size() == 3u);
            }
            ++ran;
        }
    }
    CHECK(ran > 0);
}

TEST_CASE("crossval fails on a non-reciprocal pair and prints the replay line",
          "[apps][crossval]") {
    const auto dir = test::scratchDir("crossval-fail");
    const fs::path scene = writeTinyScene(dir);
    const test::CommandResult r =
        test::runDvrx("crossval " + q(scene) + " --a proj-gouraud --b ray-face-data");
    INFO(r.out << r.err);
    CHECK(r.exitCode == 1);
    CHECK(r.out.find("FAIL") != std::string::npos);
    CHECK(r.out.find("worst pixel (") != std::string::npos);
    CHECK(r.out.find(" cell ") != std::string::npos);
    const auto at = r.out.find("replay: ");
    REQUIRE(at != std::string::npos);
    std::string replay = r.out.substr(at + 8, r.out.find('\n', at) - at - 8);
    CHECK(replay.find("--pixel ") != std::string::npos);
    CHECK(replay.find("--threads 1") != std::string::npos);
    // The replay runs and prints both segment lists.
    REQUIRE(replay.rfind("dvrx ", 0) == 0);
    const test::CommandResult p = test::runDvrx(replay.substr(5));
    INFO(replay << "\n" << p.err);
    CHECK(p.exitCode == 0);
    const auto j = nlohmann::json::parse(p.out);
    CHECK(j["algorithms"].size() == 2);
    CHECK(j["algorithms"][0]["segments"].size() > 0);

    // JSON names the same pixel.
    const test::CommandResult rj =
        test::runDvrx("crossval " + q(scene) + " --a proj-gouraud --b ray-face-data --json");
    CHECK(rj.exitCode == 1);
    const auto jj = nlohmann::json::parse(rj.out);
    CHECK_FALSE(jj["pass"].get<bool>());
    CHECK(jj["pairs"][0]["worst"]["pixel"].size() == 2);
}

TEST_CASE("crossval writes agree layers and rejects bad input", "[apps][crossval]") {
    const auto dir = test::scratchDir("crossval-out");
    const fs::path scene = writeTinyScene(dir);
    const test::CommandResult r =
        test::runDvrx("crossval " + q(scene) + " --pair face-data -o " + q(dir / "cv.exr"));
    INFO(r.out << r.err);
    REQUIRE(r.exitCode == 0);
    const LayeredImage img = readExr(dir / "cv.exr");
    for (const char* name : {"agree.cells", "agree.tie", "agree.depth", "agree.rgba", "a.R", "b.A"})
        CHECK(img.find(name) != nullptr);
    for (float v : img.channel("agree.cells"))
        CHECK(v == 1.0f);
    CHECK(img.attributes().at("dvrx:a.algorithm") == "ray-face-data");
    CHECK(img.attributes().at("dvrx:b.algorithm") == "proj-face-data");

    CHECK(test::runDvrx("crossval " + q(scene) + " --pair nope").exitCode == 2);
    CHECK(test::runDvrx("crossval " + q(scene) + " --a ray-face-data").exitCode == 2);
    CHECK(test::runDvrx("crossval " + q(dir / "missing.json")).exitCode == 2);
}

TEST_CASE("compare writes every layer of SPEC 7 and diff = a - b", "[apps][crossval]") {
    const auto dir = test::scratchDir("compare");
    const fs::path scene = writeTinyScene(dir);
    const fs::path out = dir / "cmp.exr";
    const test::CommandResult r = test::runDvrx(
        "compare " + q(scene) + " --a ray-face-data --b proj-face-data --reference --json -o " +
        q(out) + " --contribution " + q(dir / "contrib") + " --iso 0.01 --fail 1e-5");
    INFO(r.out << r.err);
    REQUIRE(r.exitCode == 0);
    const auto j = nlohmann::json::parse(r.out);
    CHECK(j["pass"].get<bool>());
    CHECK(j["agreement"]["cells_agree"] == j["agreement"]["pixels"]);

    const LayeredImage img = readExr(out);
    for (const char* c : {"R", "G", "B", "A"})
        for (const char* l : {"a.", "b.", "diff."})
            CHECK(img.find(std::string(l) + c) != nullptr);
    for (const char* m :
         {"ncells", "vdist", "pdepth", "nsamples", "reached", "vmax", "vmin", "first"}) {
        const std::string name = m;
        REQUIRE(img.find("a." + name));
        REQUIRE(img.find("b." + name));
        REQUIRE(img.find("diff." + name));
        const auto& a = img.channel("a." + name);
        const auto& b = img.channel("b." + name);
        const auto& d = img.channel("diff." + name);
        for (size_t i = 0; i < d.size(); ++i)
            CHECK(d[i] == float(double(a[i]) - double(b[i])));
    }
    for (const char* l : {"sim.jaccard", "sim.corr", "sim.std", "agree.cells", "agree.tie",
                          "agree.depth", "agree.rgba", "a.err", "b.err"})
        CHECK(img.find(l) != nullptr);
    CHECK(img.attributes().count("dvrx:a.algorithm"));
    CHECK(img.attributes().count("dvrx:b.stats"));

    // The contribution volumes read back; their isosurfaces load.
    for (const char* algo : {"ray-face-data", "proj-face-data"}) {
        VolumeFileRequest vr;
        vr.file = dir / "contrib" / (std::string(algo) + ".contribution.nrrd");
        const Grid g = loadVolumeFile(vr);
        CHECK(g.dims() == glm::ivec3(9, 8, 7));
        double sum = 0;
        for (float w : g.values())
            sum += w;
        double sumA = 0;
        for (float a : img.channel(std::string(algo) == "ray-face-data" ? "a.A" : "b.A"))
            sumA += a;
        CHECK(sum == Approx(sumA).epsilon(1e-4));
        tinygltf::Model model;
        tinygltf::TinyGLTF loader;
        std::string err, warn;
        CHECK(loader.LoadBinaryFromFile(
            &model, &err, &warn, (dir / "contrib" / (std::string(algo) + ".iso.glb")).string()));
    }

    // oiiotool lists the layer names (skip when it is not installed).
    if (std::system("command -v oiiotool >/dev/null 2>&1") != 0) {
        WARN("oiiotool not found (Debian package openimageio-tools): layer listing not checked");
    } else {
        const fs::path listing = dir / "info.txt";
        const std::string cmd = "oiiotool --info -v " + q(out) + " > " + q(listing) + " 2>&1";
        REQUIRE(std::system(cmd.c_str()) == 0);
        const std::string info = test::readText(listing);
        for (const char* name : {"a.R", "b.A", "diff.G", "diff.ncells", "sim.jaccard",
                                 "agree.cells", "a.err", "dvrx:a.algorithm"})
            CHECK(info.find(name) != std::string::npos);
    }
}

TEST_CASE("compare exits 1 over tolerance, 0 within, 2 on bad input", "[apps][crossval]") {
    const auto dir = test::scratchDir("compare-exit");
    const fs::path scene = writeTinyScene(dir);
    // The scene's default pair (proj-gouraud vs ray-face-data) differs visibly.
    const test::CommandResult over = test::runDvrx("compare " + q(scene) + " --metrics none");
    INFO(over.out << over.err);
    CHECK(over.exitCode == 1);
    CHECK(over.out.find("diff.R") != std::string::npos);
    CHECK(over.out.find("PSNR") != std::string::npos);
    CHECK(test::runDvrx("compare " + q(scene) + " --metrics none --fail 1 --quiet").exitCode == 0);
    CHECK(test::runDvrx("compare " + q(scene) + " --metrics none --fail-percent 100 --quiet")
              .exitCode == 0);
    CHECK(test::runDvrx("compare " + q(scene) + " --a nope").exitCode == 2);
    CHECK(test::runDvrx("compare " + q(scene) + " --iso 0.5").exitCode == 2);
    CHECK(test::runDvrx("compare " + q(scene) + " -o " + q(dir / "x.png")).exitCode == 2);
    CHECK_FALSE(fs::exists(dir / "x.png"));
}

TEST_CASE("probe: identical segment lists for ray-face-data / proj-face-data, SVG and data probe",
          "[apps][crossval]") {
    const auto dir = test::scratchDir("probe");
    const fs::path scene = writeTinyScene(dir);
    const test::CommandResult r =
        test::runDvrx("probe " + q(scene) +
                      " --a ray-face-data --b proj-face-data --pixel 12,10 --threads 1 "
                      "--no-empty-skip --no-early-exit --json -o " +
                      q(dir / "p.json"));
    INFO(r.out << r.err);
    REQUIRE(r.exitCode == 0);
    const auto j = nlohmann::json::parse(r.out);
    CHECK(j["identical"].get<bool>());
    const auto& sa = j["algorithms"][0]["segments"];
    const auto& sb = j["algorithms"][1]["segments"];
    REQUIRE(sa.size() > 2);
    REQUIRE(sa.size() == sb.size());
    for (size_t k = 0; k < sa.size(); ++k) {
        CHECK(sa[k]["cell"] == sb[k]["cell"]);
        for (const char* key : {"i", "j", "k", "t_in", "t_out", "s_in", "s_out", "alpha", "A"})
            CHECK(sa[k].contains(key));
    }
    CHECK(fs::exists(dir / "p.json"));
    const std::string svg = test::readText(dir / "p.svg");
    CHECK(svg.find("<svg") != std::string::npos);
    CHECK(svg.find("depth t") != std::string::npos);
    CHECK(svg.find("accumulated A") != std::string::npos);

    const test::CommandResult c = test::runDvrx(
        "probe " + q(scene) + " --a ray-face-data --b proj-gouraud --cell 4,4,3 --quiet -o " +
        q(dir / "cell.exr"));
    INFO(c.out << c.err);
    REQUIRE(c.exitCode == 0);
    const LayeredImage img = readExr(dir / "cell.exr");
    for (const char* l : {"a.w", "b.w", "diff.w"}) {
        CHECK(img.find(l) != nullptr);
        CHECK(fs::exists(dir / (std::string("cell.") + l + ".png")));
    }
    double sum = 0;
    for (float w : img.channel("a.w"))
        sum += w;
    CHECK(sum > 0);

    CHECK(test::runDvrx("probe " + q(scene) + " --pixel 99,0").exitCode == 2);
    CHECK(test::runDvrx("probe " + q(scene) + " --pixel 1").exitCode == 2);
    CHECK(test::runDvrx("probe " + q(scene) + " --cell 100,0,0 -o " + q(dir / "c.exr")).exitCode ==
          2);
    CHECK(test::runDvrx("probe " + q(scene)).exitCode == 2);
}
