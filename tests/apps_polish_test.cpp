// What a new user trips over (issue 18 items 11–13), end to end: compare's verdict says what it
// judged, the probe says which cells differ, --help shows defaults, an unknown command says so,
// --background outside [0, 1] is refused, a slow load says so on a terminal, a scene named like
// its raw volume is not read as the sidecar, --json counts are integers, the metric PNGs of one
// render share a width.

#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <set>

#include <nlohmann/json.hpp>

#include "tests/test_support.h"

using namespace dvrx::test;
namespace fs = std::filesystem;

namespace {

std::string polishQ(const fs::path& p) {
    return "'" + p.string() + "'";
}

int pngWidth(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    unsigned char h[24] = {};
    f.read(reinterpret_cast<char*>(h), 24);
    return int(h[16]) << 24 | int(h[17]) << 16 | int(h[18]) << 8 | int(h[19]);
}

const char* kPolishScene =
    R"({"volume": {"generator": "sphere", "dims": [9, 9, 9]},
        "transfer_function": {"points": [[0, 1, 0.5, 0.2, 0.5], [8, 1, 1, 1, 0]]},
        "image": {"width": 16, "height": 12}})";

} // namespace

TEST_CASE("compare: the verdict says what was judged, rows not judged show no count",
          "[apps][polish]") {
    const fs::path dir = scratchDir("verdict");
    writeText(dir / "s.json", kPolishScene);
    // The default pair (proj-gouraud vs ray-face-data) differs: FAIL, judged on the image.
    const CommandResult r = runDvrx("compare " + polishQ(dir / "s.json") + " --threads 2");
    INFO(r.out << r.err);
    REQUIRE(r.exitCode == 1);
    CHECK(r.out.find("FAIL, judged on the image only (diff.R, diff.G, diff.B, diff.A), "
                     "tolerance 1e-6") != std::string::npos);
    CHECK(r.out.find("FAIL because of the pixels over the tolerance: diff.") != std::string::npos);
    // Each metric row ends in "-" where the colour rows show their count.
    for (const std::string row : {"diff.ncells", "diff.vdist", "diff.first"}) {
        const size_t at = r.out.find("  " + row + " ");
        REQUIRE(at != std::string::npos);
        const std::string line = r.out.substr(at, r.out.find('\n', at) - at);
        INFO(line);
        CHECK(line.substr(line.find_last_not_of(' ')) == "-");
    }
    const size_t a = r.out.find("  diff.A ");
    const std::string lineA = r.out.substr(a, r.out.find('\n', a) - a);
    CHECK(lineA.back() != '-');
    // A reciprocal pair that agrees: PASS with the same wording.
    const CommandResult p = runDvrx("compare " + polishQ(dir / "s.json") +
                                    " --a proj-face-data --b ray-face-data --threads 2");
    CHECK(p.exitCode == 0);
    CHECK(p.out.find("PASS, judged on the image only") != std::string::npos);
    CHECK(p.out.find("tolerance 1e-6") != std::string::npos);
    // Other tolerances are named when given.
    const CommandResult t =
        runDvrx("compare " + polishQ(dir / "s.json") + " --fail 0.5 --fail-percent 2 --threads 2");
    CHECK(t.exitCode == 0);
    CHECK(t.out.find("tolerance 0.5, up to 2% of pixels over it") != std::string::npos);
    // The demo's two pairs (Makefile `demo`): the paper's pair differs by design, the reciprocal
    // pair it shows next agrees.
    const std::string demo = "compare " + polishQ(sourceDir() / "scenes/demo.json") +
                             " --size 32x32 --threads 2 --metrics none";
    CHECK(runDvrx(demo).exitCode == 1);
    CHECK(runDvrx(demo + " --a proj-face-data --b ray-face-data").exitCode == 0);
    fs::remove_all(dir);
}

TEST_CASE("probe: lists that differ say which cells, and max_difference only for equal cells",
          "[apps][polish]") {
    const fs::path dir = scratchDir("probe-wording");
    writeText(dir / "s.json", kPolishScene);
    // The same algorithm twice: the same cells, max difference 0.
    const CommandResult same = runDvrx("probe " + polishQ(dir / "s.json") +
                                       " --a ray-face-data --b ray-face-data --pixel 8,6");
    INFO(same.out << same.err);
    REQUIRE(same.exitCode == 0);
    CHECK(same.out.find("the same") != std::string::npos);
    CHECK(same.out.find("identical") != std::string::npos);
    // ray-exact against ray-regular: other segments (regular samples), so the cells differ
    // somewhere; the JSON then has no max_difference and lists the differences.
    const auto j =
        nlohmann::json::parse(runDvrx("probe " + polishQ(dir / "s.json") +
                                      " --a ray-exact --b ray-regular --pixel 8,6 --json")
                                  .out);
    if (j["same_cells"] == false) {
        CHECK(j["max_difference"].is_null());
        CHECK(j.contains("cell_differences"));
        const CommandResult t = runDvrx("probe " + polishQ(dir / "s.json") +
                                        " --a ray-exact --b ray-regular --pixel 8,6");
        CHECK(t.out.find("segment lists: different cells") != std::string::npos);
    } else {
        CHECK(j["max_difference"].is_number());
    }
    fs::remove_all(dir);
}

TEST_CASE("cli: --help shows defaults, an unknown command says so, --background is checked",
          "[apps][polish]") {
    const CommandResult help = runDvrx("render --help");
    CHECK(help.exitCode == 0);
    CHECK(help.out.find("--threads INT=0") != std::string::npos);
    CHECK(help.out.find("--algo TEXT=ray-exact") != std::string::npos);
    CHECK(help.out.find("--metrics TEXT=all") != std::string::npos);

    const CommandResult typo = runDvrx("rendr scenes/demo.json");
    CHECK(typo.exitCode == 2);
    CHECK(typo.err.find("unknown command 'rendr'") != std::string::npos);
    CHECK(typo.err.find("did you mean 'render'?") != std::string::npos);
    for (const char* c : {"render", "compare", "crossval", "probe", "info", "inspect"})
        CHECK(typo.err.find(c) != std::string::npos);
    CHECK(std::count(typo.err.begin(), typo.err.end(), '\n') == 1);
    CHECK(runDvrx("xyzzy").err.find("did you mean") == std::string::npos);

    const fs::path dir = scratchDir("background");
    writeText(dir / "s.json", kPolishScene);
    for (const char* bg : {"2,0,0", "0,-0.1,0", "0,0,nan"}) {
        INFO(bg);
        const CommandResult r = runDvrx("render " + polishQ(dir / "s.json") + " -o " +
                                        polishQ(dir / "o.exr") + " --background " + bg);
        CHECK(r.exitCode == 2);
        CHECK(r.err.find("--background") != std::string::npos);
        CHECK_FALSE(fs::exists(dir / "o.exr"));
    }
    CHECK(runDvrx("render " + polishQ(dir / "s.json") + " -o " + polishQ(dir / "o.exr") +
                  " --background 1,0.5,0 --quiet")
              .exitCode == 0);
    fs::remove_all(dir);
}

TEST_CASE("cli: --json numbers are numbers, counters integers, metric PNGs share a width",
          "[apps][polish]") {
    const fs::path dir = scratchDir("json-numbers");
    writeText(dir / "s.json", kPolishScene);
    const CommandResult r =
        runDvrx("render " + polishQ(dir / "s.json") + " --algo ray-face-data -o " +
                polishQ(dir / "o.exr") + " --threads 2 --stats --metric-pngs --json");
    INFO(r.err);
    REQUIRE(r.exitCode == 0);
    const auto j = nlohmann::json::parse(r.out);
    CHECK(j["threads"].is_number_integer());
    CHECK(j["threads"] == 2);
    REQUIRE_FALSE(j["stats"].empty());
    for (const auto& [name, v] : j["stats"].items()) {
        INFO(name);
        CHECK(v.is_number());
        if (name == "segments" || name == "rays_hit")
            CHECK(v.is_number_integer());
    }
    std::set<int> widths;
    for (const char* m :
         {"ncells", "vdist", "pdepth", "nsamples", "reached", "vmax", "vmin", "first"})
        widths.insert(pngWidth(dir / (std::string("o.") + m + ".png")));
    CHECK(widths.size() == 1);
    fs::remove_all(dir);
}

TEST_CASE("cli: a scene named like its raw volume is not its sidecar", "[apps][polish]") {
    const fs::path dir = scratchDir("scene-sidecar");
    {
        std::ofstream f(dir / "vol.raw", std::ios::binary);
        for (int i = 0; i < 64; ++i)
            f.put(char(i * 4));
    }
    const std::string tf = R"("transfer_function": {"points": [[0, 1, 1, 1, 0], [255, 1, 1, 1, 1]]},
                              "image": {"width": 8, "height": 8})";
    // Without dims: the error says that vol.json is a scene, not a sidecar.
    writeText(dir / "vol.json", R"({"volume": {"file": "vol.raw"}, )" + tf + "}");
    const CommandResult r = runDvrx("render " + polishQ(dir / "vol.json") + " -o " +
                                    polishQ(dir / "o.exr") + " --quiet");
    CHECK(r.exitCode == 2);
    CHECK(r.err.find("is a scene, not a sidecar") != std::string::npos);
    // With dims and dtype in the scene it renders (the scene is not read as a sidecar).
    writeText(dir / "vol.json",
              R"({"volume": {"file": "vol.raw", "dims": [4, 4, 4], "dtype": "uint8"}, )" + tf +
                  "}");
    const CommandResult ok = runDvrx("render " + polishQ(dir / "vol.json") + " -o " +
                                     polishQ(dir / "o.exr") + " --quiet");
    INFO(ok.err);
    CHECK(ok.exitCode == 0);
    fs::remove_all(dir);
}

TEST_CASE("cli: a slow load prints a loading line on a terminal, and not in --json",
          "[apps][polish]") {
    if (std::system("command -v script >/dev/null 2>&1") != 0) {
        WARN("script (util-linux) not installed: no terminal to test on");
        return;
    }
    const fs::path dir = scratchDir("loading");
    writeText(dir / "s.json", kPolishScene);
    // DVRX_NOTICE_DELAY=0: every load counts as slow; `script` gives dvrx a terminal.
    auto onTty = [&](const std::string& args) {
        const fs::path out = dir / "tty.txt";
        const std::string cmd = "DVRX_NOTICE_DELAY=0 script -qec \"'" + dvrxBinary().string() +
                                "' " + args + "\" /dev/null > '" + out.string() + "' 2>&1";
        CHECK(std::system(cmd.c_str()) == 0);
        return readText(out);
    };
    const std::string shown = onTty("render " + polishQ(dir / "s.json") + " -o " +
                                    polishQ(dir / "o.exr") + " --threads 2");
    CHECK(shown.find("dvrx: loading volume of") != std::string::npos);
    CHECK(shown.find(" done (") != std::string::npos);
    const std::string json = onTty("render " + polishQ(dir / "s.json") + " -o " +
                                   polishQ(dir / "o.exr") + " --threads 2 --json");
    CHECK(json.find("loading volume") == std::string::npos);
    // Not on a terminal: never.
    CHECK(runDvrx("render " + polishQ(dir / "s.json") + " -o " + polishQ(dir / "o.exr"))
              .err.find("loading") == std::string::npos);
    fs::remove_all(dir);
}
