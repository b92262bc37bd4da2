// Ctrl-C and SIGTERM leave no debris (docs/outputs.md, "Atomic outputs and interrupts"): a
// `dvrx render` (EXR, PNG, metric PNGs, --report), a `dvrx compare --report` and a `dvrx judge
// --report` get SIGINT after k ms for k spread over their whole run (loading, rendering, writing
// each file, the report, the renames). After each: no `.tmp-*` anywhere, no report folder without
// index.html, and either the run finished (every output complete and new) or it exited 130 with
// "interrupted" on a line of its own and every previous output byte for byte as it was (a previous
// report folder included). SIGTERM exits 143 the same way.

#include <catch2/catch.hpp>

#include <chrono>
#include <csignal>
#include <fcntl.h>
#include <map>
#include <spawn.h>
#include <string>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

#include "io/exr.h"
#include "tests/test_support.h"

extern char** environ;

namespace fs = std::filesystem;
using dvrx::test::readText;
using dvrx::test::scratchDir;

namespace {

struct Outcome {
    int exitCode = -1;   ///< 128 + signal when the child died of one
    bool killed = false; ///< died of the signal: it came before main installed the handler
    std::string err;
    double seconds = 0;
};

/// Run dvrx with `args` in `dir`; send `signal` after `delayMs` (none when < 0).
Outcome runAndSignal(const fs::path& dir, const std::vector<std::string>& args, double delayMs,
                     int signal = SIGINT) {
    std::vector<std::string> argv = {dvrx::test::dvrxBinary().string()};
    argv.insert(argv.end(), args.begin(), args.end());
    std::vector<char*> cargv;
    for (auto& a : argv)
        cargv.push_back(a.data());
    cargv.push_back(nullptr);
    const fs::path errFile = dir.parent_path() / (dir.filename().string() + ".stderr");
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 2, errFile.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    const std::string cwd = dir.string();
    posix_spawn_file_actions_addchdir_np(&fa, cwd.c_str());
    pid_t pid = -1;
    const auto t0 = std::chrono::steady_clock::now();
    const int rc = posix_spawn(&pid, cargv[0], &fa, nullptr, cargv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    REQUIRE(rc == 0);
    if (delayMs >= 0) {
        std::this_thread::sleep_until(t0 + std::chrono::microseconds(int64_t(delayMs * 1000)));
        ::kill(pid, signal);
    }
    int status = 0;
    ::waitpid(pid, &status, 0);
    Outcome o;
    o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    o.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    o.killed = WIFSIGNALED(status);
    o.err = readText(errFile);
    fs::remove(errFile);
    return o;
}

/// Every file under `dir` (relative path → bytes).
std::map<std::string, std::string> snapshot(const fs::path& dir) {
    std::map<std::string, std::string> files;
    for (const auto& e : fs::recursive_directory_iterator(dir))
        if (e.is_regular_file())
            files[fs::relative(e.path(), dir).string()] = readText(e.path());
    return files;
}

/// Names under `dir` holding ".tmp-" (temporary outputs left behind).
std::vector<std::string> debris(const fs::path& dir) {
    std::vector<std::string> out;
    for (const auto& e : fs::recursive_directory_iterator(dir))
        if (e.path().filename().string().find(".tmp-") != std::string::npos)
            out.push_back(fs::relative(e.path(), dir).string());
    return out;
}

/// Folders under `dir` named like a report (`rep*`) without index.html.
std::vector<std::string> reportsWithoutIndex(const fs::path& dir) {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(dir))
        if (e.is_directory() && e.path().filename().string().rfind("rep", 0) == 0 &&
            !fs::exists(e.path() / "index.html"))
            out.push_back(e.path().filename().string());
    return out;
}

/// "interrupted" on a line of its own, as the last line of stderr.
bool saysInterrupted(const std::string& err) {
    const std::string line = "dvrx: interrupted\n";
    return err.size() >= line.size() &&
           err.compare(err.size() - line.size(), line.size(), line) == 0 &&
           (err.size() == line.size() || err[err.size() - line.size() - 1] == '\n');
}

struct Sweep {
    int points = 0, interrupted = 0, finished = 0, beforeHandler = 0;
};

/// Interrupt `args` (run in `dir`, whose outputs a first complete run wrote) after k ms for
/// `points` values of k from 0 to 1.2 × the complete run's time; check every outcome.
Sweep sweep(const fs::path& dir, const std::vector<std::string>& args, int points,
            const std::vector<std::string>& outputs, const std::string& reportDir) {
    // A first complete run: the previous outputs every interrupted run must leave intact.
    const Outcome full = runAndSignal(dir, args, -1);
    INFO(full.err);
    REQUIRE((full.exitCode == 0 || full.exitCode == 1));
    if (!reportDir.empty()) // a file only the previous report has: gone once a new one replaces it
        dvrx::test::writeText(dir / reportDir / "previous-report.txt", "old");
    auto before = snapshot(dir);
    Sweep s;
    for (int i = 0; i < points; ++i) {
        const double delayMs = 1.2 * full.seconds * 1000.0 * i / (points - 1);
        const Outcome o = runAndSignal(dir, args, delayMs);
        ++s.points;
        INFO("signal after " << delayMs << " ms (a full run takes " << full.seconds * 1000
                             << " ms): exit " << o.exitCode << ", stderr: " << o.err);
        CHECK(debris(dir).empty());
        CHECK(reportsWithoutIndex(dir).empty());
        if (o.killed) {
            ++s.beforeHandler; // so early that nothing had started: nothing may have changed
            CHECK(o.exitCode == 130);
            CHECK(snapshot(dir) == before);
        } else if (o.exitCode == 130) {
            ++s.interrupted;
            CHECK(saysInterrupted(o.err));
            CHECK(snapshot(dir) == before); // every previous output byte for byte
        } else {
            ++s.finished; // the signal came after the run: every output complete and new
            CHECK((o.exitCode == 0 || o.exitCode == 1));
            for (const std::string& f : outputs)
                CHECK(fs::is_regular_file(dir / f));
            CHECK_NOTHROW(dvrx::readExr(dir / outputs.front()));
            if (!reportDir.empty()) {
                CHECK(fs::exists(dir / reportDir / "index.html"));
                CHECK_FALSE(fs::exists(dir / reportDir / "previous-report.txt"));
                dvrx::test::writeText(dir / reportDir / "previous-report.txt", "old");
            }
            const auto now = snapshot(dir);
            CHECK(now.size() == before.size());
            before = now; // the new outputs are the previous ones of the next run
        }
    }
    return s;
}

} // namespace

TEST_CASE("SIGINT at any point of render and compare and judge --report leaves no debris",
          "[apps][interrupt][heavy]") {
    const fs::path root = scratchDir("interrupt");
    const std::string scene = (dvrx::test::sourceDir() / "scenes" / "demo.json").string();

    const fs::path r = root / "render";
    fs::create_directories(r);
    const Sweep render =
        sweep(r,
              {"render", scene, "--algo", "ray-exact", "--size", "96x96", "--metric-pngs", "-o",
               "out.exr", "--report", "rep"},
              24, {"out.exr", "out.png", "out.ncells.png", "rep/index.html"}, "rep");

    const fs::path c = root / "compare";
    fs::create_directories(c);
    const Sweep compare =
        sweep(c, {"compare", scene, "--size", "32x32", "-o", "cmp.exr", "--report", "rep"}, 24,
              {"cmp.exr", "rep/index.html"}, "rep");

    // judge -o --report: an outside image (a proj-gouraud render), judged and fitted.
    const fs::path jd = root / "judge";
    fs::create_directories(jd);
    REQUIRE(runAndSignal(jd,
                         {"render", scene, "--algo", "proj-gouraud", "--size", "32x32", "--no-png",
                          "-o", "outside.exr"},
                         -1)
                .exitCode == 0);
    const Sweep judge = sweep(
        jd, {"judge", scene, "outside.exr", "--size", "32x32", "-o", "j.exr", "--report", "rep"},
        12, {"j.exr", "rep/index.html"}, "rep");
    CHECK(judge.interrupted >= 2);

    WARN("interrupt: " << render.points + compare.points << " signal points tried (render "
                       << render.points << ": " << render.interrupted << " interrupted, "
                       << render.finished << " finished, " << render.beforeHandler
                       << " before the handler; compare --report " << compare.points << ": "
                       << compare.interrupted << " interrupted, " << compare.finished
                       << " finished, " << compare.beforeHandler << " before the handler)");
    // Both sweeps caught runs in flight and let some finish.
    CHECK(render.interrupted >= 3);
    CHECK(compare.interrupted >= 3);
    CHECK(render.finished + compare.finished >= 1);
    fs::remove_all(root);
}

TEST_CASE("SIGTERM cancels like Ctrl-C: exit 143, nothing partial, old outputs intact",
          "[apps][interrupt]") {
    const fs::path dir = scratchDir("sigterm");
    const std::string scene = (dvrx::test::sourceDir() / "scenes" / "demo.json").string();
    const std::vector<std::string> args = {"compare", scene,     "--size",   "24x24",
                                           "-o",      "cmp.exr", "--report", "rep"};
    const Outcome full = runAndSignal(dir, args, -1);
    INFO(full.err);
    REQUIRE((full.exitCode == 0 || full.exitCode == 1));
    const auto before = snapshot(dir);
    // Early enough to land inside the run (loading or rendering) on any machine.
    const Outcome o = runAndSignal(dir, args, 1000.0 * full.seconds / 4, SIGTERM);
    INFO(o.err);
    CHECK(o.exitCode == 143);
    CHECK(saysInterrupted(o.err));
    CHECK(debris(dir).empty());
    CHECK(snapshot(dir) == before);
    fs::remove_all(dir);
}
