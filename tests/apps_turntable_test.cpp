// `dvrx turntable` end to end (issue 18 item 4): the GIF it writes decoded with giflib's DGif*
// API — frame count, size, the NETSCAPE2.0 loop extension, one global palette and no local
// ones, the delay from --fps — the JSON summary (shared range of a metric layer, a pair's
// difference layer), and bad input (frames < 1, an unknown layer, ...) exiting 2 with nothing
// written and an older GIF left as it was; Ctrl-C mid-run exits 130 and leaves nothing.

#include <catch2/catch.hpp>

#include <chrono>
#include <csignal>
#include <cstring>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <thread>

#include <gif_lib.h>
#include <nlohmann/json.hpp>

#include "tests/test_support.h"

extern char** environ;

using namespace dvrx;
using namespace dvrx::test;
namespace fs = std::filesystem;

namespace {

std::string ttQuote(const fs::path& p) {
    return "'" + p.string() + "'";
}

std::string ttDemoScene() {
    return ttQuote(sourceDir() / "scenes" / "demo.json");
}

/// What giflib's decoder reads from the file.
struct GifFacts {
    int width = 0, height = 0, frames = 0;
    int globalColors = 0; ///< entries of the global colour table, 0 when none
    int localTables = 0;  ///< frames with their own colour table
    int loopCount = -1;   ///< NETSCAPE2.0 loop count, −1 when absent
    std::vector<int> delays;
};

GifFacts readGif(const fs::path& p) {
    int error = 0;
    GifFileType* gif = DGifOpenFileName(p.c_str(), &error);
    REQUIRE(gif != nullptr);
    REQUIRE(DGifSlurp(gif) == GIF_OK);
    GifFacts f;
    f.width = gif->SWidth;
    f.height = gif->SHeight;
    f.frames = gif->ImageCount;
    f.globalColors = gif->SColorMap ? gif->SColorMap->ColorCount : 0;
    for (int i = 0; i < gif->ImageCount; ++i) {
        const SavedImage& s = gif->SavedImages[i];
        f.localTables += s.ImageDesc.ColorMap ? 1 : 0;
        GraphicsControlBlock gcb;
        f.delays.push_back(DGifSavedExtensionToGCB(gif, i, &gcb) == GIF_OK ? gcb.DelayTime : -1);
        for (int e = 0; e + 1 < s.ExtensionBlockCount; ++e)
            if (s.ExtensionBlocks[e].Function == APPLICATION_EXT_FUNC_CODE &&
                s.ExtensionBlocks[e].ByteCount == 11 &&
                std::memcmp(s.ExtensionBlocks[e].Bytes, "NETSCAPE2.0", 11) == 0) {
                const ExtensionBlock& sub = s.ExtensionBlocks[e + 1];
                f.loopCount = sub.ByteCount == 3 && sub.Bytes[0] == 1
                                  ? sub.Bytes[1] | (sub.Bytes[2] << 8)
                                  : -2;
            }
    }
    DGifCloseFile(gif, &error);
    return f;
}

} // namespace

TEST_CASE("turntable: the GIF decodes with giflib: frames, size, loop, one palette",
          "[apps][turntable]") {
    const fs::path dir = scratchDir("turntable");
    const CommandResult r = runDvrx("turntable " + ttDemoScene() +
                                    " --algo ray-face-data --frames 6 --size 40x30 --fps 20 -o " +
                                    ttQuote(dir / "spin.gif") + " --json");
    INFO(r.err);
    REQUIRE(r.exitCode == 0);
    const GifFacts g = readGif(dir / "spin.gif");
    CHECK(g.width == 40);
    CHECK(g.height == 30);
    CHECK(g.frames == 6);
    CHECK(g.globalColors >= 2);
    CHECK(g.globalColors <= 256);
    CHECK(g.localTables == 0);
    CHECK(g.loopCount == 0);
    CHECK(g.delays == std::vector<int>(6, 5));
    const auto j = nlohmann::json::parse(r.out);
    CHECK(j["frames"] == 6);
    CHECK(j["layer"] == "image");
    CHECK(j["elevation"] == 20.0); // the demo scene's
    CHECK(j["bytes"] == fs::file_size(dir / "spin.gif"));
    CHECK(j["palette_colors"].get<int>() <= g.globalColors);
    CHECK_FALSE(j.contains("range"));
    // Nothing else is left in the folder (no temporary).
    CHECK(std::distance(fs::directory_iterator(dir), fs::directory_iterator()) == 1);
}

TEST_CASE("turntable: metric and difference layers carry one colour bar and range",
          "[apps][turntable]") {
    const fs::path dir = scratchDir("turntable-metric");
    const CommandResult m = runDvrx("turntable " + ttDemoScene() +
                                    " --algo proj-face-data --layer metrics.ncells --frames 3 "
                                    "--size 36x36 --elevation -30 --schedule sequential -o " +
                                    ttQuote(dir / "n.gif") + " --json");
    INFO(m.err);
    REQUIRE(m.exitCode == 0);
    const auto j = nlohmann::json::parse(m.out);
    CHECK(j["elevation"] == -30.0);
    CHECK(j["colormap"] == "rainbow");
    CHECK(j["schedule"] == "sequential");
    REQUIRE(j["range"].size() == 2);
    CHECK(j["range"][0] == 0.0); // rays that miss count no cells
    CHECK(j["range"][1].get<double>() > 0.0);
    const GifFacts g = readGif(dir / "n.gif");
    CHECK(g.frames == 3);
    CHECK(g.width > 36); // the colour bar's panel
    CHECK(g.width == j["gif_width"]);

    const CommandResult d =
        runDvrx("turntable " + ttDemoScene() +
                " --algo proj-gouraud --b ray-face-data --frames 2 --size 32x32 -o " +
                ttQuote(dir / "d.gif") + " --json");
    INFO(d.err);
    REQUIRE(d.exitCode == 0);
    const auto jd = nlohmann::json::parse(d.out);
    CHECK(jd["layer"] == "diff.A");
    CHECK(jd["colormap"] == "diverging");
    CHECK(jd["range"][0] == -jd["range"][1].get<double>());
    CHECK(readGif(dir / "d.gif").frames == 2);
}

TEST_CASE("turntable: bad input exits 2 and writes nothing", "[apps][turntable]") {
    const fs::path dir = scratchDir("turntable-bad");
    writeText(dir / "old.gif", "previous contents");
    const std::string out = " -o " + ttQuote(dir / "old.gif");
    const std::string base = "turntable " + ttDemoScene() + " --size 16x16 ";
    struct Case {
        std::string args, mentions;
    };
    for (const Case& c : {
             Case{"--algo ray-face-data --frames 0" + out, "--frames"},
             Case{"--algo ray-face-data --frames -3" + out, "--frames"},
             Case{"--algo ray-face-data --layer nonsense" + out, "--layer"},
             Case{"--algo ray-face-data --layer diff.A" + out, "--layer"},
             Case{"--algo ray-face-data --b proj-face-data --layer image" + out, "--layer"},
             Case{"--algo ray-face-data --b proj-face-data --layer diff.nope" + out, "--layer"},
             Case{"--algo ray-nope" + out, "--algo"},
             Case{"--algo ray-face-data --b nope" + out, "--b"},
             Case{"--algo ray-face-data --elevation 100" + out, "--elevation"},
             Case{"--algo ray-face-data --fps 0" + out, "--fps"},
             Case{"--algo ray-face-data --schedule sideways" + out, "--schedule"},
             Case{"--algo ray-face-data --colormap plaid" + out, "--colormap"},
             Case{"--algo ray-face-data -o " + ttQuote(dir / "x.png"), "-o"},
             Case{"--algo ray-face-data -o " + ttQuote(dir / "no" / "x.gif"), "-o"},
         }) {
        INFO(c.args);
        const CommandResult r = runDvrx(base + c.args);
        INFO(r.err);
        CHECK(r.exitCode == 2);
        CHECK(r.err.find(c.mentions) != std::string::npos);
        CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1); // one line
    }
    CHECK(readText(dir / "old.gif") == "previous contents");
    CHECK(std::distance(fs::directory_iterator(dir), fs::directory_iterator()) == 1);
}

TEST_CASE("turntable: Ctrl-C stops the frames and leaves the old GIF", "[apps][turntable]") {
    const fs::path dir = scratchDir("turntable-interrupt");
    writeText(dir / "spin.gif", "previous contents");
    // A pair's long orbit, so that the signal comes while frames render.
    std::vector<std::string> argv = {dvrxBinary().string(),
                                     "turntable",
                                     (sourceDir() / "scenes" / "demo.json").string(),
                                     "--algo",
                                     "proj-gouraud",
                                     "--b",
                                     "ray-face-data",
                                     "--frames",
                                     "400",
                                     "--size",
                                     "96x96",
                                     "-o",
                                     (dir / "spin.gif").string()};
    std::vector<char*> cargv;
    for (auto& a : argv)
        cargv.push_back(a.data());
    cargv.push_back(nullptr);
    const fs::path errFile = dir.parent_path() / (dir.filename().string() + ".stderr");
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 2, errFile.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    pid_t pid = -1;
    REQUIRE(posix_spawn(&pid, cargv[0], &fa, nullptr, cargv.data(), environ) == 0);
    posix_spawn_file_actions_destroy(&fa);
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    kill(pid, SIGINT);
    int status = 0;
    REQUIRE(waitpid(pid, &status, 0) == pid);
    const std::string err = readText(errFile);
    INFO(err);
    REQUIRE(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 130);
    CHECK(err.find("interrupted") != std::string::npos);
    CHECK(readText(dir / "spin.gif") == "previous contents");
    CHECK(std::distance(fs::directory_iterator(dir), fs::directory_iterator()) == 1);
}
