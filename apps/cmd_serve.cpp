// `dvrx serve`: the web workbench (docs/serve.md). Parses the options, starts serve::Server on
// loopback unless told otherwise, prints the URL (the start URL with the access token when one
// is required) and serves until Ctrl-C.

#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>

#include "apps/commands.h"
#include "apps/interrupt.h"
#include "core/error.h"
#include "serve/server.h"

namespace dvrx::app {
namespace {

struct ServeArgs {
    serve::ServeOptions options;
    std::vector<std::string> dataDirs;
    std::string sceneDir, webDir, workDir;
    double maxUploadMb = 512, cacheMb = 1024;
};

int runServe(ServeArgs& args) {
    serve::ServeOptions o = args.options;
    for (const auto& d : args.dataDirs)
        o.dataDirs.emplace_back(d);
    o.sceneDir =
        args.sceneDir == "none" ? std::filesystem::path() : std::filesystem::path(args.sceneDir);
    o.webDir = args.webDir;
    o.workDir = args.workDir; // "": a fresh temporary folder, removed at exit
    if (!(args.maxUploadMb > 0))
        throw InputError("", "--max-upload-mb", std::to_string(args.maxUploadMb), "must be > 0");
    if (!(args.cacheMb > 0))
        throw InputError("", "--cache-mb", std::to_string(args.cacheMb), "must be > 0");
    o.maxUploadBytes = int64_t(args.maxUploadMb * 1048576.0);
    o.cacheBytes = int64_t(args.cacheMb * 1048576.0);

    serve::Server server(o);
    server.bind();
    std::printf("dvrx serve: listening on %s\n", server.url().c_str());
    if (!server.token().empty())
        std::printf("  open %s\n  (every request needs this access token: the link sets it as a "
                    "cookie; or send \"Authorization: Bearer %s\")\n",
                    server.startUrl().c_str(), server.token().c_str());
    std::printf("  workdir (uploads, result files): %s%s\n  Ctrl-C stops it.\n",
                server.workDir().string().c_str(),
                server.workDirIsTemporary() ? " (temporary: removed at exit)" : "");
    std::fflush(stdout);
    // Ctrl-C cancels the process-wide token (apps/interrupt.h): stop serving then.
    std::atomic<bool> finished{false};
    std::thread watcher([&server, &finished] {
        while (!interruptToken().cancelled() && !finished)
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
        while (!finished) { // also when Ctrl-C came before the server was listening
            server.stop();
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
    });
    server.run();
    finished = true;
    watcher.join();
    std::printf("dvrx serve: stopped\n");
    return 0;
}

} // namespace

Command addServeCommand(CLI::App& app, const GlobalOptions&) {
    auto* cmd = app.add_subcommand(
        "serve", "The web workbench: choose, render, compare, probe (docs/serve.md)");
    auto args = std::make_shared<ServeArgs>();
    auto& o = args->options;
    args->sceneDir = serve::defaultSceneDir().string();
    args->webDir = serve::defaultWebDir().string();
    cmd->add_option("--host", o.host,
                    "Address to listen on (default 127.0.0.1: this machine only)");
    cmd->add_option("--port", o.port, "TCP port (default 8080; 0: any free port)");
    cmd->add_option("--data", args->dataDirs, "Folder whose volume files are offered (repeatable)");
    cmd->add_option(
        "--scenes", args->sceneDir,
        "Folder of scene files offered (default: the source tree's scenes/; none: no scenes)");
    cmd->add_option("--web", args->webDir,
                    "Folder of the page (default: the source tree's serve/web/)");
    cmd->add_option("--token", o.token,
                    "Access token every request must carry (default: none on loopback, a "
                    "generated one, printed, on any other --host)");
    cmd->add_option("--workdir,--state", args->workDir,
                    "Folder for uploads and result files, and nothing else (default: a fresh "
                    "temporary folder, removed at exit)");
    cmd->add_option("--workers", o.workers, "Renders that run at the same time (default 1)");
    cmd->add_option("--queue", o.maxQueued, "Jobs that may wait; more get HTTP 429 (default 8)");
    cmd->add_option("--max-upload-mb", args->maxUploadMb, "Largest upload in MiB (default 512)");
    cmd->add_option("--cache-mb", args->cacheMb, "Results kept in memory, MiB (default 1024)");
    cmd->add_option("--max-voxels", o.limits.maxVoxels,
                    "Most samples in one volume (default 2^30)");
    cmd->add_option("--max-pixels", o.limits.maxPixels, "Most pixels in one image (default 2^26)");
    return [args]() { return runServe(*args); };
}

} // namespace dvrx::app
