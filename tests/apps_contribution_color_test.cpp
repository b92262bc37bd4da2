// `dvrx compare --contribution DIR` per colour channel (issue 18 item 2, the paper's §8.3 item
// 3): beside each algorithm's w volume, <algo>.contribution.R/.G/.B.nrrd hold w_c =
// T_before·C_k,c per cell; read back with dvrx's NRRD reader they sum to the EXR's a.R, a.G,
// a.B (b.*) over pixels (closed form of compositing), and --iso writes their isosurfaces.

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include "io/exr.h"
#include "io/volume_io.h"
#include "tests/test_support.h"

using namespace dvrx;
namespace fs = std::filesystem;

namespace {

std::string ccQuote(const fs::path& p) {
    return "'" + p.string() + "'";
}

} // namespace

TEST_CASE("compare --contribution writes w_R, w_G, w_B that sum to the channels of the image",
          "[apps][contribution]") {
    const fs::path dir = test::scratchDir("contribution-color");
    test::writeText(dir / "s.json", R"({
        "volume": {"generator": "marschner-lobb", "dims": [10, 9, 8]},
        "transfer_function": {"points": [[0, 0.2, 0.4, 1.0, 0.0], [0.5, 1.5, 0.6, 0.2, 1.5],
                                         [1.0, 1.0, 1.0, 1.0, 3.0]]},
        "camera": {"azimuth": 30, "elevation": 20},
        "image": {"width": 24, "height": 20},
        "threshold": 0.3})");
    const test::CommandResult r = test::runDvrx(
        "compare " + ccQuote(dir / "s.json") + " --a ray-face-color --b proj-gouraud --json -o " +
        ccQuote(dir / "c.exr") + " --contribution " + ccQuote(dir / "contrib") + " --iso 0.05");
    INFO(r.err);
    REQUIRE(r.exitCode <= 1); // the pair differs: exit 1 is the verdict, not an error
    const auto j = nlohmann::json::parse(r.out);
    const LayeredImage img = readExr(dir / "c.exr");
    for (const auto& [role, algo] :
         {std::pair{"a", "ray-face-color"}, std::pair{"b", "proj-gouraud"}}) {
        for (const char* c : {"R", "G", "B"}) {
            INFO(algo << " " << c);
            const fs::path nrrd =
                dir / "contrib" / (std::string(algo) + ".contribution." + c + ".nrrd");
            REQUIRE(fs::exists(nrrd));
            CHECK(test::readText(nrrd).find(std::string("w_") + c + " = T_before*C_k," + c) !=
                  std::string::npos);
            VolumeFileRequest vr;
            vr.file = nrrd;
            const Grid g = loadVolumeFile(vr);
            CHECK(g.dims() == glm::ivec3(9, 8, 7)); // the cells of the 10×9×8 grid
            double cells = 0, pixels = 0;
            for (float w : g.values())
                cells += w;
            for (float v : img.channel(std::string(role) + "." + c))
                pixels += v;
            REQUIRE(pixels > 1.0);
            CHECK(std::abs(cells - pixels) <= 1e-6 * pixels);
            const fs::path glb = dir / "contrib" / (std::string(algo) + ".iso." + c + ".glb");
            CHECK(fs::file_size(glb) > 100);
            CHECK(test::readText(glb).substr(0, 4) == "glTF");
            CHECK(j["contribution_color"][algo][c]["file"] == nrrd.string());
            CHECK(j["contribution_color"][algo][c]["isosurface"]["triangles"].get<int>() > 0);
        }
        CHECK(fs::exists(dir / "contrib" / (std::string(algo) + ".contribution.nrrd")));
        CHECK(fs::exists(dir / "contrib" / (std::string(algo) + ".iso.glb")));
    }
    // 2 algorithms × (w, R, G, B) × (NRRD, glTF), nothing else.
    CHECK(std::distance(fs::directory_iterator(dir / "contrib"), fs::directory_iterator()) == 16);
}
