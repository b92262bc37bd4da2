// `mpirun -np N dvrx render` (docs/distributed.md) against the single-process render of the same
// build: images within the stated bound at 2, 3, 4 and 7 ranks (ray caster and projector), more
// ranks than cells, and bad input that stops every rank with one message and exit status 2;
// every metric channel bit for bit (also with --traversal embree-faces); Ctrl-C to mpirun stops
// every rank with no output; `mpirun -np 3 dvrx sweep` against the single-process sweep
// (mpi/sweep_items.h).
// Compiled only when dvrx is built with MPI; label `mpi` (left out of the ASan pass: Makefile).

#include <catch2/catch.hpp>

#ifdef DVRX_WITH_MPI

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <spawn.h>
#include <string>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/metrics.h"
#include "io/exr.h"
#include "tests/test_scene.h"
#include "tests/test_support.h"

extern char** environ;

using namespace dvrx;
namespace fs = std::filesystem;

namespace {

constexpr double kMpirunImageBound = 2e-6; // docs/distributed.md

/// `dvrx ARGS`, under `mpirun -np N` when n > 0, bounded by `timeout` so that a hang fails.
test::CommandResult mpirunDvrx(int n, const std::string& args) {
    const fs::path dir = test::scratchDir("mpirun");
    const fs::path out = dir / "stdout.txt", err = dir / "stderr.txt";
    std::string cmd = "timeout 60 ";
    if (n > 0)
        cmd += "mpirun --allow-run-as-root --oversubscribe --bind-to none -q -np " +
               std::to_string(n) + " ";
    cmd += "'" + test::dvrxBinary().string() + "' " + args + " >'" + out.string() + "' 2>'" +
           err.string() + "' </dev/null";
    const int status = std::system(cmd.c_str());
    test::CommandResult r;
    r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = test::readText(out);
    r.err = test::readText(err);
    fs::remove_all(dir);
    return r;
}

double mpirunMaxDifference(const fs::path& a, const fs::path& b) {
    const LayeredImage x = readExr(a), y = readExr(b);
    REQUIRE(x.width() == y.width());
    REQUIRE(x.height() == y.height());
    double worst = 0;
    for (const char* c : {"R", "G", "B", "A"})
        for (size_t i = 0; i < x.pixelCount(); ++i)
            worst = std::max(worst, std::abs(double(x.channel(c)[i]) - double(y.channel(c)[i])));
    return worst;
}

std::string mpirunScene(const std::string& name) {
    return "'" + (test::sourceDir() / "scenes" / (name + ".json")).string() + "'";
}

} // namespace

TEST_CASE("mpirun renders equal the single-process render at 2 3 4 and 7 ranks", "[mpi]") {
    const fs::path dir = test::scratchDir("mpirun-render");
    struct Case {
        const char* scene;
        const char* algo;
        std::vector<int> ranks;
    };
    for (const Case& c :
         {Case{"blobs", "ray-face-data", {2, 3, 4, 7}}, Case{"sphere", "ray-exact", {3}},
          Case{"blobs", "ray-regular", {2}}, Case{"marschner-lobb", "proj-face-data", {3}},
          Case{"blobs", "proj-texture", {4}}}) {
        const std::string common = mpirunScene(c.scene) + " --algo " + c.algo +
                                   " --metrics none --size 48x48 --threads 1 --no-png "
                                   "--quiet --view 31,17";
        const fs::path ref = dir / (std::string(c.scene) + "-" + c.algo + ".exr");
        const auto single = mpirunDvrx(0, "render " + common + " -o '" + ref.string() + "'");
        REQUIRE(single.exitCode == 0);
        for (int n : c.ranks) {
            const fs::path out = dir / (std::string(c.algo) + "-" + std::to_string(n) + ".exr");
            const auto r = mpirunDvrx(n, "render " + common + " -o '" + out.string() + "'");
            INFO(c.scene << " " << c.algo << " at " << n << " ranks: " << r.err);
            REQUIRE(r.exitCode == 0);
            CHECK(mpirunMaxDifference(out, ref) <= kMpirunImageBound);
        }
    }
    fs::remove_all(dir);
}

namespace {

/// Every metric channel of `algo` on blobs (40², view 31,17, `extra` options) under mpirun at
/// each of `ranks` against the single-process render: bit for bit; the image within the bound.
void checkMpirunMetricsExact(const std::string& algo, const std::string& extra,
                             const std::vector<int>& ranks) {
    const fs::path dir = test::scratchDir("mpirun-metrics");
    const std::string common = mpirunScene("blobs") + " --algo " + algo + " " + extra +
                               " --size 40x40 --threads 1 --no-png --quiet --view 31,17";
    const fs::path ref = dir / (algo + ".exr");
    REQUIRE(mpirunDvrx(0, "render " + common + " -o '" + ref.string() + "'").exitCode == 0);
    for (int n : ranks) {
        const fs::path out = dir / (algo + std::to_string(n) + ".exr");
        const auto r = mpirunDvrx(n, "render " + common + " -o '" + out.string() + "'");
        INFO(algo << " " << extra << " at " << n << " ranks: " << r.err);
        REQUIRE(r.exitCode == 0);
        const LayeredImage a = readExr(ref), b = readExr(out);
        CHECK(mpirunMaxDifference(out, ref) <= kMpirunImageBound);
        for (Metric m : kAllMetrics) {
            INFO(metricName(m));
            CHECK(a.channel(metricChannel(m)) == b.channel(metricChannel(m)));
        }
    }
    fs::remove_all(dir);
}

} // namespace

TEST_CASE("mpirun metrics equal the single-process metrics exactly at 3 and 4 ranks", "[mpi]") {
    for (const char* algo : {"ray-face-data", "proj-face-data"})
        checkMpirunMetricsExact(algo, "", {3, 4});
}

TEST_CASE("mpirun metrics with embree-faces traversal equal the single-process metrics exactly",
          "[mpi]") {
    // The Embree face traversal walks the cells of other regions as gaps it jumps over
    // (docs/distributed.md): every metric channel still equals the single-process run's.
    checkMpirunMetricsExact("ray-face-data", "--traversal embree-faces", {3});
}

TEST_CASE("mpirun compare gives the single-process comparison", "[mpi]") {
    const fs::path dir = test::scratchDir("mpirun-compare");
    // With the sim.* layers each rank loads the whole volume (they stream segments); with
    // --no-sim too, every render is distributed and each rank reads only its region.
    int64_t wholeBytes = 0;
    for (const char* extra : {"", " --no-sim"}) {
        const std::string common = "compare " + mpirunScene("blobs") +
                                   " --a ray-face-data --b proj-face-data --size 32x32 "
                                   "--threads 1 --view 31,17 --no-agree --json" +
                                   std::string(extra);
        const fs::path ref = dir / "1.exr", out = dir / "3.exr";
        const auto single = mpirunDvrx(0, common + " -o '" + ref.string() + "'");
        const auto r = mpirunDvrx(3, common + " -o '" + out.string() + "'");
        INFO("options" << extra << ": " << r.err);
        REQUIRE(single.exitCode <= 1);
        CHECK(r.exitCode == single.exitCode);
        const LayeredImage a = readExr(ref), b = readExr(out);
        // Every layer the comparison wrote: the two renders (within the image bound; their
        // metrics, and so every metric difference, exactly).
        for (const std::string& name : a.channelNames()) {
            INFO(name);
            REQUIRE(b.find(name));
            const auto& x = a.channel(name);
            const auto& y = b.channel(name);
            double worst = 0;
            for (size_t i = 0; i < x.size(); ++i)
                worst = std::max(worst, std::abs(double(x[i]) - double(y[i])));
            const bool metric = name.find("ncells") != std::string::npos ||
                                name.find("pdepth") != std::string::npos ||
                                name.find("reached") != std::string::npos;
            CHECK(worst <= (metric ? 0.0 : 1e-5));
        }
        const nlohmann::json j = nlohmann::json::parse(r.out);
        REQUIRE(j["ranks"].size() == 3);
        const int64_t stored = j["ranks"][0]["stored_bytes"];
        if (wholeBytes == 0)
            wholeBytes = stored;
        else
            CHECK(stored < wholeBytes / 2); // rank 0's region of 3, and its shared layers
    }
    fs::remove_all(dir);
}

TEST_CASE("mpirun with more ranks than cells leaves regions empty and the image unchanged",
          "[mpi]") {
    const fs::path dir = test::scratchDir("mpirun-tiny");
    // 3×3×2 vertices: 4 cells over 7 ranks (three regions hold no cell).
    const fs::path scene = dir / "tiny.json";
    test::writeText(scene, R"({"volume": {"generator": "sphere", "dims": [3, 3, 2]},
        "transfer_function": {"points": [[0, 1, 0.5, 0.2, 0.8], [3, 0.2, 0.9, 0.4, 1.5]]},
        "camera": {"projection": "orthographic", "azimuth": 20, "elevation": 30},
        "image": {"width": 24, "height": 24}})");
    const std::string common =
        "'" + scene.string() + "' --algo ray-face-data --metrics none --threads 1 --no-png --quiet";
    const auto single =
        mpirunDvrx(0, "render " + common + " -o '" + (dir / "1.exr").string() + "'");
    REQUIRE(single.exitCode == 0);
    const auto r = mpirunDvrx(7, "render " + common + " -o '" + (dir / "7.exr").string() + "'");
    INFO(r.err);
    REQUIRE(r.exitCode == 0);
    CHECK(mpirunMaxDifference(dir / "7.exr", dir / "1.exr") <= kMpirunImageBound);
    fs::remove_all(dir);
}

TEST_CASE("mpirun bad input stops every rank with one message and exit status 2", "[mpi]") {
    const fs::path dir = test::scratchDir("mpirun-bad");
    // A raw and a NRRD (raw encoding) volume one byte short of their 16³ uint8 voxels: each
    // rank reads only its region's rows, and every rank sees the truncation from the size.
    {
        std::ofstream f(dir / "short.raw", std::ios::binary);
        const std::string bytes(16 * 16 * 16 - 1, '\x40');
        f << bytes;
        std::ofstream g(dir / "short.nrrd", std::ios::binary);
        g << "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 16 16 16\nencoding: raw\n\n" << bytes;
    }
    test::writeText(dir / "short-raw.json",
                    R"({"volume": {"file": "short.raw", "dims": [16, 16, 16],
        "dtype": "uint8"}, "transfer_function": {"preset": "grey-ramp", "range": [0, 255]}})");
    test::writeText(dir / "short-nrrd.json", R"({"volume": {"file": "short.nrrd"},
        "transfer_function": {"preset": "grey-ramp", "range": [0, 255]}})");
    const fs::path out = dir / "out.exr";
    for (const char* kind : {"raw", "nrrd"}) {
        const auto r =
            mpirunDvrx(3, "render '" + (dir / ("short-" + std::string(kind) + ".json")).string() +
                              "' --metrics none --threads 1 -o '" + out.string() + "'");
        INFO(kind << ": " << r.err);
        CHECK(r.exitCode == 2);
        CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
        CHECK(r.err.rfind("dvrx: error: ", 0) == 0);
        CHECK(r.err.find("short." + std::string(kind)) != std::string::npos);
        CHECK(r.out.empty());
        CHECK_FALSE(fs::exists(out));
    }

    // What a distributed render does not do is refused before any work, once.
    const auto m = mpirunDvrx(2, "render " + mpirunScene("sphere") + " --spp 2 --threads 1 -o '" +
                                     out.string() + "'");
    INFO(m.err);
    CHECK(m.exitCode == 2);
    CHECK(std::count(m.err.begin(), m.err.end(), '\n') == 1);
    CHECK(m.err.find("--spp") != std::string::npos);
    CHECK_FALSE(fs::exists(out));
    fs::remove_all(dir);
}

namespace {

/// The 50-item sweep of tests/apps_sweep_test.cpp (test::fiftyItemSweep) in `dir`.
fs::path mpirunFiftyItemSweep(const fs::path& dir) {
    test::writeSweepScene(dir);
    test::writeText(dir / "fifty.json", test::fiftyItemSweep().dump(2));
    return dir / "fifty.json";
}

nlohmann::json mpirunSweepTable(const fs::path& out) {
    return nlohmann::json::parse(test::readText(out / "sweep.json"));
}

} // namespace

TEST_CASE("mpirun sweep of 50 items over 3 ranks gives the single-process table", "[mpi]") {
    const fs::path dir = test::scratchDir("mpirun-sweep");
    const fs::path file = mpirunFiftyItemSweep(dir);
    const fs::path one = dir / "one", three = dir / "three";
    const std::string common = "sweep '" + file.string() + "' --threads 1 --quiet -o ";
    const auto single = mpirunDvrx(0, common + "'" + one.string() + "'");
    INFO(single.err);
    REQUIRE(single.exitCode == 1); // the failing item
    const auto r = mpirunDvrx(3, common + "'" + three.string() + "'");
    INFO(r.err);
    CHECK(r.exitCode == 1);
    // The failure is printed once (by rank 0), as in the single-process run.
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK(r.err.find("no-such-scene.json") != std::string::npos);

    const auto a = mpirunSweepTable(one), b = mpirunSweepTable(three);
    REQUIRE(a["rows"].size() == 50);
    REQUIRE(b["rows"].size() == 50);
    int ok = 0, failed = 0;
    std::set<int> ranks;
    for (size_t i = 0; i < 50; ++i) {
        nlohmann::json x = a["rows"][i], y = b["rows"][i];
        INFO("row " << i << ": " << x["id"]);
        CHECK(x["rank"] == 0);
        ranks.insert(y["rank"].get<int>());
        CHECK(y["rank"].get<int>() >= 1); // rank 0 only schedules
        // Everything but the times and the rank: the same parameters, statuses and values.
        for (const char* k : {"seconds_a", "seconds_b", "seconds", "rank"}) {
            x.erase(k);
            y.erase(k);
        }
        CHECK(x == y);
        ok += y["status"] == "ok";
        failed += y["status"] == "failed";
        CHECK(fs::is_regular_file(three / "items" / y["id"].get<std::string>() / "row.json"));
    }
    CHECK(ok == 49);
    CHECK(failed == 1);
    CHECK(ranks.size() == 2); // ranks 1 and 2 both ran items
    CHECK(test::readText(one / "sweep.csv").substr(0, 200) ==
          test::readText(three / "sweep.csv").substr(0, 200)); // the same header

    // A rerun under mpirun skips every item (the failed one too, without --retry-failed), and
    // --retry-failed reruns only the failed one.
    const auto again = mpirunDvrx(3, "sweep '" + file.string() + "' --threads 1 --json -o '" +
                                         three.string() + "'");
    INFO(again.err);
    CHECK(again.exitCode == 1);
    const auto j = nlohmann::json::parse(again.out);
    CHECK(j["ran"] == 0);
    CHECK(j["skipped"] == 50);
    CHECK(j["failed"] == 1);
    const auto retry =
        mpirunDvrx(3, "sweep '" + file.string() + "' --threads 1 --json --retry-failed -o '" +
                          three.string() + "'");
    const auto rj = nlohmann::json::parse(retry.out);
    CHECK(retry.exitCode == 1);
    CHECK(rj["ran"] == 1);
    CHECK(rj["skipped"] == 49);
    fs::remove_all(dir);
}

TEST_CASE("mpirun sweep with a bad sweep file exits 2 on every rank with one message", "[mpi]") {
    const fs::path dir = test::scratchDir("mpirun-sweep-bad");
    test::writeText(dir / "bad.json", R"({"name": "bad", "product": {"scenes": ["s.json"],
        "views": ["0,0", "nine"]}})");
    const fs::path out = dir / "out";
    const auto r =
        mpirunDvrx(3, "sweep '" + (dir / "bad.json").string() + "' -o '" + out.string() + "'");
    INFO(r.err);
    CHECK(r.exitCode == 2);
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK(r.err.find("product.views[1]") != std::string::npos);
    CHECK_FALSE(fs::exists(out));
    fs::remove_all(dir);
}

namespace {

/// The processes whose command line holds `marker` (the ranks of one mpirun: its unique output
/// path), this test's own excluded.
std::vector<pid_t> mpirunProcessesWith(const std::string& marker) {
    std::vector<pid_t> pids;
    for (const auto& e : fs::directory_iterator("/proc")) {
        const std::string name = e.path().filename().string();
        if (name.empty() || !std::all_of(name.begin(), name.end(), ::isdigit))
            continue;
        std::ifstream f(e.path() / "cmdline", std::ios::binary);
        const std::string cmdline((std::istreambuf_iterator<char>(f)), {});
        const pid_t pid = pid_t(std::stol(name));
        if (pid != ::getpid() && cmdline.find(marker) != std::string::npos)
            pids.push_back(pid);
    }
    return pids;
}

/// True when process `pid` has a handler for `signal` (SigCgt of /proc/PID/status): dvrx has
/// installed its interrupt handler (apps/interrupt.h).
bool mpirunCatches(pid_t pid, int signal) {
    std::ifstream f("/proc/" + std::to_string(pid) + "/status");
    for (std::string line; std::getline(f, line);)
        if (line.rfind("SigCgt:", 0) == 0)
            return (std::stoull(line.substr(7), nullptr, 16) >> (signal - 1)) & 1u;
    return false;
}

} // namespace

TEST_CASE("mpirun Ctrl-C stops every rank with no output and dvrx interrupted", "[mpi]") {
    const fs::path dir = test::scratchDir("mpirun-sigint");
    const fs::path out = dir / "sigint-render.exr", errFile = dir / "stderr.txt";
    // Far over 10 s under 3 ranks on 2 cores: proj-gouraud (the slowest projector model, an
    // exact integral at every polygon vertex of every cell) on the dense 128³ scene at 640²
    // (proj-face-data took about 4 s here once it got faster: too close to the signal).
    // On SIGINT, mpirun (Open MPI 4.1) sends the ranks SIGTERM after odls_base_sigkill_timeout
    // seconds and SIGKILL after as long again; the default 1 s leaves a slow rank (a loaded
    // machine, the sanitizer builds) too little to stop by itself and print. 3 s here: what
    // stops the ranks is dvrx's own cancellation, and the render is still running.
    std::vector<std::string> argv = {
        "mpirun",
        "--mca",
        "odls_base_sigkill_timeout",
        "3",
        "--allow-run-as-root",
        "--oversubscribe",
        "--bind-to",
        "none",
        "-q",
        "-np",
        "3",
        test::dvrxBinary().string(),
        "render",
        (test::sourceDir() / "scenes" / "marschner-lobb-dense.json").string(),
        "--algo",
        "proj-gouraud",
        "--metrics",
        "none",
        "--size",
        "640x640",
        "--threads",
        "1",
        "--quiet",
        "-o",
        out.string()};
    std::vector<char*> cargv;
    for (auto& a : argv)
        cargv.push_back(a.data());
    cargv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 2, errFile.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    // Its own process group (killed whole if it does not stop), SIGINT at its default action
    // whatever this process inherited.
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    sigset_t defaults;
    sigemptyset(&defaults);
    sigaddset(&defaults, SIGINT);
    sigaddset(&defaults, SIGTERM);
    posix_spawnattr_setsigdefault(&attr, &defaults);
    posix_spawnattr_setpgroup(&attr, 0);
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGDEF);
    pid_t pid = -1;
    const int rc = posix_spawnp(&pid, "mpirun", &fa, &attr, cargv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    posix_spawnattr_destroy(&attr);
    REQUIRE(rc == 0);
    using clock = std::chrono::steady_clock;
    const auto waitFor = [](double seconds, const std::function<bool()>& done) {
        const auto end = clock::now() + std::chrono::duration<double>(seconds);
        while (!done() && clock::now() < end)
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        return done();
    };
    // The three ranks are up (they and mpirun name the output) and each has installed its
    // SIGINT handler (a signal before that would kill a rank, not cancel it); then half a second
    // into the run.
    const bool started = waitFor(30, [&] {
        int ready = 0;
        for (pid_t p : mpirunProcessesWith(out.string()))
            ready += p != pid && mpirunCatches(p, SIGINT);
        return ready >= 3;
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    ::kill(pid, SIGINT);
    int status = 0;
    bool exited = false;
    const auto signalled = clock::now();
    const bool mpirunGone = waitFor(15, [&] {
        exited = exited || ::waitpid(pid, &status, WNOHANG) == pid;
        return exited;
    });
    const bool ranksGone = waitFor(5, [&] { return mpirunProcessesWith(out.string()).empty(); });
    const double seconds = std::chrono::duration<double>(clock::now() - signalled).count();
    if (!mpirunGone || !ranksGone) { // never leave a process behind: the group, then the rest
        ::kill(-pid, SIGKILL);
        for (pid_t p : mpirunProcessesWith(out.string()))
            ::kill(p, SIGKILL);
        if (!exited)
            ::waitpid(pid, &status, 0);
    }
    const std::string err = test::readText(errFile);
    INFO("stderr: " << err << " (" << seconds << " s after the signal)");
    CHECK(started);
    CHECK(mpirunGone);
    CHECK(ranksGone);
    CHECK(WIFEXITED(status));
    CHECK((WIFEXITED(status) && WEXITSTATUS(status) != 0));
    CHECK(err.find("dvrx: interrupted") != std::string::npos);
    CHECK(err.find("dvrx: error") == std::string::npos);
    CHECK_FALSE(fs::exists(out));
    for (const auto& e : fs::directory_iterator(dir))
        CHECK(e.path().filename().string().rfind(".tmp-", 0) != 0);
    fs::remove_all(dir);
}

TEST_CASE("mpirun 512^3 volume: each rank reads its region, the image is the single-process one",
          "[mpi]") {
    const fs::path dir = test::scratchDir("mpirun-512");
    constexpr int kN = 512;
    {
        // 128 MiB of uint8: a ball whose value falls off from the centre.
        std::ofstream f(dir / "big.raw", std::ios::binary);
        std::vector<char> slice(size_t(kN) * kN);
        for (int k = 0; k < kN; ++k) {
            for (int j = 0; j < kN; ++j)
                for (int i = 0; i < kN; ++i) {
                    const int d2 =
                        (i - 256) * (i - 256) + (j - 256) * (j - 256) + (k - 256) * (k - 256);
                    slice[size_t(j) * kN + size_t(i)] =
                        char(uint8_t(d2 < 250 * 250 ? 255 - d2 / 246 : 0));
                }
            f.write(slice.data(), std::streamsize(slice.size()));
        }
    }
    test::writeText(dir / "big.json", R"({"volume": {"file": "big.raw", "dims": [512, 512, 512],
        "dtype": "uint8"}, "transfer_function": {"preset": "grey-ramp", "range": [0, 255]},
        "camera": {"projection": "orthographic", "azimuth": 31, "elevation": 17}})");
    const std::string common = "render '" + (dir / "big.json").string() +
                               "' --algo ray-face-data --metrics none --size 32x32 --threads 1 "
                               "--no-png --json";
    const auto single = mpirunDvrx(0, common + " -o '" + (dir / "1.exr").string() + "'");
    INFO(single.err);
    REQUIRE(single.exitCode == 0);
    const auto r = mpirunDvrx(4, common + " -o '" + (dir / "4.exr").string() + "'");
    INFO(r.err);
    REQUIRE(r.exitCode == 0);
    CHECK(mpirunMaxDifference(dir / "4.exr", dir / "1.exr") <= kMpirunImageBound);
    const nlohmann::json j = nlohmann::json::parse(r.out);
    REQUIRE(j["ranks"].size() == 4);
    const int64_t wholeFloat = int64_t(kN) * kN * kN * 4; // 512 MiB
    for (const auto& rank : j["ranks"]) {
        const int64_t stored = rank["stored_bytes"], rss = rank["peak_rss_bytes"];
        INFO("rank " << rank["rank"] << ": stored " << stored << ", peak RSS " << rss);
        // A quarter of the volume and its shared vertex layers, as float32.
        CHECK(stored <= int64_t(257) * 257 * 512 * 4);
        CHECK(rss <= stored + (int64_t(64) << 20));
        CHECK(rss < wholeFloat / 2);
    }
    fs::remove_all(dir);
}

#endif // DVRX_WITH_MPI
