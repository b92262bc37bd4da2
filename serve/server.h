#pragma once
/// \file server.h
/// `dvrx serve` (docs/serve.md): the web workbench's HTTP server — a JSON API over the typed
/// library (datasets, the algorithm catalogue, jobs running crossval::compare, results with
/// every layer, probes, downloads, uploads) and the static page of serve/web/. Listens on
/// loopback unless told otherwise; elsewhere, or with a token given, every request must carry
/// the access token (serve/access.h). Uploads and result files live only under its work folder.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "io/volume_io.h"

namespace dvrx::serve {

struct ServeOptions {
    std::string host = "127.0.0.1";
    int port = 8080; ///< 0: any free port
    std::vector<std::filesystem::path> dataDirs;
    std::filesystem::path sceneDir; ///< "": none
    std::filesystem::path webDir;   ///< the page (serve/web)
    std::filesystem::path threeDir = "/usr/share/javascript/three";
    /// Uploads and result files, and nothing else of the server's; "": a fresh temporary
    /// folder (mkdtemp), removed with the server.
    std::filesystem::path workDir;
    /// The access token ("": none on loopback, a generated one on any other host).
    std::string token;
    int workers = 1;
    int maxQueued = 8;
    int64_t maxUploadBytes = int64_t(512) << 20;
    int64_t cacheBytes = int64_t(1024) << 20;
    ResourceLimits limits;
};

/// The source tree's folders, as built (the defaults of --scenes and the page).
std::filesystem::path defaultSceneDir();
std::filesystem::path defaultWebDir();

class Server {
public:
    /// Checks the options and scans the datasets; throws InputError naming the option.
    explicit Server(ServeOptions options);
    ~Server();
    Server(const Server&) = delete;
    Server& operator=(const Server&) = delete;

    /// Bind the socket; returns the port (the chosen one for port 0). Throws InputError
    /// (field "--port") when it cannot bind.
    int bind();
    /// Serve until stop() (call bind() first).
    void run();
    /// Stop serving (from any thread); running jobs are cancelled.
    void stop();
    /// http://HOST:PORT/ (after bind()).
    std::string url() const;
    /// The URL to open: url() with ?token=T when a token is required (it sets the cookie).
    std::string startUrl() const;
    /// The token every request must carry; "" when none is required.
    const std::string& token() const;
    /// The work folder in use, and whether it is a temporary one the server removes.
    const std::filesystem::path& workDir() const;
    bool workDirIsTemporary() const;

private:
    struct Impl;
    std::unique_ptr<Impl> m;
};

} // namespace dvrx::serve
