#include "serve/server.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <semaphore>
#include <sstream>
#include <thread>

#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "crossval/comparison.h"
#include "crossval/probe.h"
#include "io/exr.h"
#include "io/png_preview.h"
#include "io/reproduction.h"
#include "renderers/renderers.h"
#include "report/report.h"
#include "report/surface.h"
#include "serve/access.h"
#include "serve/datasets.h"
#include "serve/jobs.h"
#include "serve/requests.h"

#ifndef DVRX_SOURCE_DIR
#define DVRX_SOURCE_DIR "."
#endif

namespace dvrx::serve {
namespace fs = std::filesystem;
using nlohmann::json;

fs::path defaultSceneDir() {
    return fs::path(DVRX_SOURCE_DIR) / "scenes";
}
fs::path defaultWebDir() {
    return fs::path(DVRX_SOURCE_DIR) / "serve" / "web";
}

namespace {

constexpr size_t kMaxJsonBody = size_t(1) << 20; ///< JSON bodies (jobs, previews)

/// An answer other than 200, raised inside a handler.
struct HttpError {
    int status;
    std::string message, field;
};

/// Invalid UTF-8 from a request (a path, a body) is replaced, never thrown on, when answered.
std::string dumpJson(const json& j) {
    return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

void sendJson(httplib::Response& res, const json& j, int status = 200) {
    res.status = status;
    res.set_content(dumpJson(j), "application/json");
}

void sendError(httplib::Response& res, int status, const std::string& message,
               const std::string& field = "") {
    sendJson(res, json{{"error", message}, {"field", field}}, status);
}

json parseBody(const httplib::Request& req) {
    if (req.body.size() > kMaxJsonBody)
        throw HttpError{413, "request body larger than 1 MiB", "body"};
    try {
        return json::parse(req.body);
    } catch (const json::parse_error& e) {
        std::string what = e.what();
        const auto close = what.find("] ");
        if (close != std::string::npos)
            what = what.substr(close + 2);
        throw HttpError{400, "malformed JSON: " + what, "body"};
    }
}

int intParam(const httplib::Request& req, const char* name) {
    if (!req.has_param(name))
        throw HttpError{400, std::string("missing query parameter ") + name, name};
    const std::string v = req.get_param_value(name);
    char* end = nullptr;
    const long n = std::strtol(v.c_str(), &end, 10);
    if (v.empty() || *end != '\0' || n < INT32_MIN || n > INT32_MAX)
        throw HttpError{400, std::string(name) + " = " + v + ": must be an integer", name};
    return int(n);
}

std::string readFile(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    if (!in)
        throw HttpError{404, "not found", ""};
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

json layerInfo(const LayeredImage& layers) {
    json out = json::array();
    for (const auto& name : layers.channelNames()) {
        const auto& c = layers.channel(name);
        double lo = INFINITY, hi = -INFINITY;
        for (float v : c)
            if (std::isfinite(v)) {
                lo = std::min(lo, double(v));
                hi = std::max(hi, double(v));
            }
        out.push_back({{"name", name},
                       {"min", std::isfinite(lo) ? json(lo) : json(nullptr)},
                       {"max", std::isfinite(hi) ? json(hi) : json(nullptr)}});
    }
    return out;
}

const std::vector<std::string>& downloadNames() {
    static const std::vector<std::string> n = {"result.exr",     "report.html",    "sculpted.a.wrl",
                                               "sculpted.a.glb", "sculpted.b.wrl", "sculpted.b.glb",
                                               "command.txt",    "scene.json"};
    return n;
}

} // namespace

/// The work folder when it is a temporary one: removed when the server goes, after everything
/// that writes into it (so it is the first member of Server::Impl).
struct OwnedFolder {
    fs::path path; ///< "": none owned
    OwnedFolder() = default;
    OwnedFolder(const OwnedFolder&) = delete;
    OwnedFolder& operator=(const OwnedFolder&) = delete;
    ~OwnedFolder() {
        std::error_code ec;
        if (!path.empty())
            fs::remove_all(path, ec);
    }
};

namespace {
/// A fresh folder $TMPDIR/dvrx-serve-XXXXXX (mode 0700, mkdtemp).
fs::path makeTemporaryFolder() {
    std::error_code ec;
    fs::path base = fs::temp_directory_path(ec);
    if (ec)
        base = "/tmp";
    std::string pattern = (base / "dvrx-serve-XXXXXX").string();
    if (!mkdtemp(pattern.data()))
        throw InputError("", "--workdir", "",
                         "cannot create a temporary folder under " + base.string() + ": " +
                             std::strerror(errno) + " (give --workdir DIR)");
    return pattern;
}
} // namespace

struct Server::Impl {
    OwnedFolder ownedWorkDir;
    ServeOptions opt;
    std::unique_ptr<Datasets> datasets;
    ResultCache results;
    std::unique_ptr<JobQueue> jobs;
    httplib::Server http;
    int port = 0;
    bool three = false;
    std::string threeReason;

    // Probes render both algorithms again on the HTTP threads: at most `workers` at once, and
    // the newest 256 answers kept, so that clicking the same pixel again is instant.
    std::counting_semaphore<1024> probeSlots;
    std::mutex probeMutex;
    std::list<std::pair<std::string, std::string>> probeCache; ///< key → JSON text, newest first

    explicit Impl(ServeOptions o)
        : opt(std::move(o)), results(opt.cacheBytes), probeSlots(std::clamp(opt.workers, 1, 1024)) {
    }

    /// `make()` under a probe slot, cached by `key`.
    std::string probe(const std::string& key, const std::function<json()>& make) {
        {
            std::lock_guard lock(probeMutex);
            for (auto it = probeCache.begin(); it != probeCache.end(); ++it)
                if (it->first == key) {
                    probeCache.splice(probeCache.begin(), probeCache, it);
                    return it->second;
                }
        }
        if (!probeSlots.try_acquire_for(std::chrono::seconds(60)))
            throw HttpError{503, "too many probes at once; retry shortly", ""};
        std::string text;
        try {
            text = dumpJson(make());
        } catch (...) {
            probeSlots.release();
            throw;
        }
        probeSlots.release();
        std::lock_guard lock(probeMutex);
        probeCache.emplace_front(key, text);
        if (probeCache.size() > 256)
            probeCache.pop_back();
        return text;
    }

    fs::path resultDir(const StoredResult& r) const { return opt.workDir / "results" / r.id; }

    std::shared_ptr<StoredResult> runJob(Job& job);
    void routes();
    void routeResults();
    void submitJob(const httplib::Request& req, httplib::Response& res);
    void sendEvents(const std::shared_ptr<Job>& job, httplib::Response& res);
    void sendFile(StoredResult& r, const std::string& name, httplib::Response& res);
    void upload(const httplib::Request& req, httplib::Response& res);
    bool checkAccess(const httplib::Request& req, httplib::Response& res) const;
    std::shared_ptr<StoredResult> result(const std::string& id) {
        auto r = results.byId(id);
        if (!r)
            throw HttpError{
                404, "unknown result " + id + " (results are kept while the cache has room)", "id"};
        return r;
    }
};

std::shared_ptr<StoredResult> Server::Impl::runJob(Job& job) {
    crossval::CompareRequest req = job.compare;
    req.options.progress = job.progress.get();
    req.options.cancel = &job.cancel;
    auto stored = std::make_shared<StoredResult>();
    stored->result = crossval::compare(builtAlgorithms(), *job.scene, req);
    stored->result.a.streams.reset(); // the pair layers are built: the streams are not needed
    stored->result.b.streams.reset();
    stored->key = job.key;
    stored->id = "r" + job.key.substr(0, 16);
    stored->scene = job.scene;
    req.options.progress = nullptr;
    req.options.cancel = nullptr;
    stored->request = req;

    // The reproducing scene file and command.
    const fs::path dir = resultDir(*stored);
    fs::create_directories(dir);
    const fs::path scenePath = dir / "scene.json";
    const std::string sceneText = sceneWithVolumePath(*job.scene, true).dump(2) + "\n";
    writeFileAtomically(scenePath, [&](const fs::path& tmp) {
        std::ofstream out(tmp, std::ios::binary);
        out << sceneText;
        if (!out)
            throw std::runtime_error("cannot write " + tmp.string());
    });
    std::string cmd =
        "dvrx compare " + shellQuote(scenePath.string()) + " --a " + req.a + " --b " + req.b;
    if (req.options.metrics.toString() != MetricSet::all().toString())
        cmd += " --metrics " + shellQuote(req.options.metrics.toString());
    if (req.reference)
        cmd += " --reference";
    cmd += " -o result.exr";
    stored->command = cmd;
    stored->result.layers.attributes()["dvrx:command"] = cmd;

    json j = crossval::toJson(stored->result);
    if (job.crossval) {
        // Every reciprocal pair cross-validated, as `dvrx crossval` does (its verdicts only).
        crossval::CompareRequest pairReq = job.compare;
        pairReq.options.progress = job.progress.get();
        pairReq.options.cancel = &job.cancel;
        j["crossval"] = json::array();
        for (const auto& [ray, proj] : reciprocalPairs()) {
            const crossval::PairVerdict v =
                crossval::validatePair(builtAlgorithms(), *job.scene, ray, proj, pairReq);
            j["crossval"].push_back(crossval::toJson(v));
        }
    }
    j["id"] = stored->id;
    j["command"] = cmd;
    j["dataset"] = job.request.value("dataset", "");
    j["layer_info"] = layerInfo(stored->result.layers);
    json downloads = json::object();
    for (const auto& n : downloadNames())
        downloads[n] = "/api/results/" + stored->id + "/files/" + n;
    j["downloads"] = downloads;
    stored->json = std::move(j);

    stored->bytes = int64_t(stored->result.layers.channelNames().size() *
                            stored->result.layers.pixelCount() * sizeof(float)) +
                    job.scene->grid.vertexCount() * int64_t(sizeof(float));
    results.put(stored);
    return stored;
}

void Server::Impl::submitJob(const httplib::Request& req, httplib::Response& res) {
    const json body = parseBody(req);
    JobSpec spec = parseJob(body, *datasets);
    auto job = std::make_shared<Job>();
    job->id = jobs->nextId();
    job->request = body;
    job->key = spec.key;
    if (auto cached = results.byKey(spec.key)) {
        job->status = JobStatus::Done;
        job->resultId = cached->id;
        jobs->record(job);
        json j = job->toJson();
        j["cached"] = true;
        sendJson(res, j, 200);
        return;
    }
    job->scene = spec.scene;
    job->compare = spec.compare;
    job->crossval = spec.crossval;
    job->total = ((spec.compare.reference ? 3 : 2) +
                  (spec.crossval ? 2 * int64_t(reciprocalPairs().size()) : 0)) *
                 int64_t(spec.scene->width) * spec.scene->height;
    job->progress = std::make_unique<Progress>("", job->total, false);
    if (!jobs->submit(job)) {
        res.set_header("Retry-After", "2");
        sendError(res, 429,
                  "the job queue is full (" + std::to_string(opt.maxQueued) +
                      " waiting); retry shortly",
                  "");
        return;
    }
    sendJson(res, json{{"id", job->id}, {"status", "queued"}}, 202);
}

void Server::Impl::sendEvents(const std::shared_ptr<Job>& job, httplib::Response& res) {
    res.set_header("Cache-Control", "no-cache");
    res.set_chunked_content_provider(
        "text/event-stream", [job, first = true](size_t, httplib::DataSink& sink) mutable {
            if (!first)
                std::this_thread::sleep_for(std::chrono::milliseconds(150));
            first = false;
            const json j = job->toJson();
            std::string msg;
            if (job->finished()) {
                msg =
                    "event: " + j["status"].get<std::string>() + "\ndata: " + dumpJson(j) + "\n\n";
                sink.write(msg.data(), msg.size());
                sink.done();
                return true;
            }
            msg = "event: progress\ndata: " +
                  dumpJson(json{{"progress", j["progress"]}, {"status", j["status"]}}) + "\n\n";
            return sink.write(msg.data(), msg.size());
        });
}

void Server::Impl::sendFile(StoredResult& r, const std::string& name, httplib::Response& res) {
    if (std::find(downloadNames().begin(), downloadNames().end(), name) == downloadNames().end())
        throw HttpError{
            404, "no file " + name + " (one of: result.exr, report.html, sculpted.a.wrl, ...)",
            "name"};
    const fs::path dir = resultDir(r);
    std::lock_guard lock(r.filesMutex);
    fs::create_directories(dir);
    if (name == "command.txt") {
        res.set_content(r.command + "\n", "text/plain; charset=utf-8");
        return;
    }
    if (name == "scene.json") {
        res.set_content(readFile(dir / "scene.json"), "application/json");
        return;
    }
    if (name == "result.exr") {
        const fs::path p = dir / "result.exr";
        if (!fs::exists(p))
            writeExr(r.result.layers, p);
        res.set_header("Content-Disposition", "attachment; filename=\"" + r.id + ".exr\"");
        res.set_content(readFile(p), "image/x-exr");
        return;
    }
    if (!r.reportWritten) {
        fs::create_directories(dir / "report");
        report::writeCompareReport(dir / "report", r.result, sceneWithVolumePath(*r.scene, true));
        r.reportWritten = true;
    }
    if (name == "report.html") {
        res.set_content(readFile(dir / "report" / "index.html"), "text/html; charset=utf-8");
        return;
    }
    const fs::path p = dir / "report" / name;
    if (!fs::exists(p))
        throw HttpError{404,
                        name + " was not written: the sculpted surface needs the pdepth, ncells "
                               "and reached metrics",
                        "name"};
    res.set_header("Content-Disposition", "attachment; filename=\"" + name + "\"");
    res.set_content(readFile(p), name.ends_with(".glb") ? "model/gltf-binary" : "model/vrml");
}

void Server::Impl::upload(const httplib::Request& req, httplib::Response& res) {
    if (!req.is_multipart_form_data() || !req.has_file("volume"))
        throw HttpError{400, "an upload is multipart/form-data with the file in field \"volume\"",
                        "volume"};
    const auto vol = req.get_file_value("volume");
    const std::string sidecar =
        req.has_file("sidecar") ? req.get_file_value("sidecar").content : "";
    auto r = datasets->addUpload(vol.filename, vol.content, sidecar);
    if (const auto* e = std::get_if<UploadError>(&r))
        throw HttpError{400, e->message, e->field};
    const Dataset& d = std::get<Dataset>(r);
    json j{{"id", d.id}, {"name", d.name}, {"kind", datasetKindName(d.kind)}};
    try {
        const Scene s = datasets->load(d, json::object(), {});
        const auto dims = s.grid.dims();
        j["dims"] = {dims.x, dims.y, dims.z};
    } catch (const InputError&) {
    }
    sendJson(res, j, 201);
}

/// true: on to the routes. false: answered here (401, or the start URL's cookie and redirect).
bool Server::Impl::checkAccess(const httplib::Request& req, httplib::Response& res) const {
    if (opt.token.empty())
        return true;
    AccessRequest a;
    a.method = req.method;
    a.path = req.path;
    a.hasQueryToken = req.has_param("token");
    if (a.hasQueryToken)
        a.queryToken = req.get_param_value("token");
    a.authorization = req.get_header_value("Authorization");
    for (size_t i = 0, n = req.get_header_value_count("Cookie"); i < n; ++i)
        a.cookieHeaders.push_back(req.get_header_value("Cookie", i));
    switch (decideAccess(opt.token, a)) {
    case Access::Allowed:
        return true;
    case Access::StartUrl:
        // The token moves into an HttpOnly cookie and out of the address bar and history.
        res.status = 303;
        res.set_header("Set-Cookie", tokenCookieHeader(opt.token));
        res.set_header("Location", "/");
        res.set_header("Cache-Control", "no-store");
        res.set_header("Referrer-Policy", "no-referrer");
        return false;
    case Access::Denied:
        break;
    }
    res.status = 401;
    res.set_header("WWW-Authenticate", "Bearer");
    // Its body (if any) is not read: the connection closes after the answer.
    res.set_header("Connection", "close");
    return false;
}

void Server::Impl::routes() {
    http.Get("/api/health", [this](const httplib::Request&, httplib::Response& res) {
        sendJson(res, {{"ok", true},
                       {"version", dvrxVersion()},
                       {"three", three},
                       {"three_reason", threeReason},
                       {"queued", jobs->queued()},
                       {"cache_bytes", results.bytes()}});
    });
    http.Get("/api/algorithms", [](const httplib::Request&, httplib::Response& res) {
        json out = json::array();
        for (const auto& a : builtAlgorithms().all()) {
            if (!a.built())
                continue;
            out.push_back({{"name", a.name},
                           {"basis", a.basis == Basis::Ray ? "ray" : "projection"},
                           {"basis_name", basisName(a.basis)},
                           {"interpolation", interpolationName(a.interpolation)},
                           {"sampling", samplingName(a.sampling)},
                           {"reciprocal", a.reciprocal},
                           {"pair", a.pairName},
                           {"takes_step", a.takesStep},
                           {"reference", a.isReference()},
                           {"description", a.description}});
        }
        sendJson(res, out);
    });
    http.Get("/api/presets", [](const httplib::Request&, httplib::Response& res) {
        sendJson(res, {{"presets", {"grey-ramp", "hot", "cool-warm", "bone"}}});
    });
    http.Get("/api/scenes", [this](const httplib::Request&, httplib::Response& res) {
        json out = json::array();
        for (const auto& d : datasets->list()) {
            json c = d.scene.contains("compare") && d.scene["compare"].is_object()
                         ? d.scene["compare"]
                         : json::object();
            out.push_back(
                {{"id", d.id},
                 {"name", d.name},
                 {"kind", datasetKindName(d.kind)},
                 {"description", d.description},
                 {"compare",
                  {{"a", c.value("a", "proj-gouraud")}, {"b", c.value("b", "ray-face-data")}}}});
        }
        sendJson(res, out);
    });
    http.Get(R"(/api/scenes/([A-Za-z0-9:._-]+))",
             [this](const httplib::Request& req, httplib::Response& res) {
                 const auto d = datasets->find(req.matches[1]);
                 if (!d)
                     throw HttpError{404, "unknown dataset " + std::string(req.matches[1]), "id"};
                 const Scene s = datasets->load(*d, json::object(), {});
                 const auto& v = s.grid.values();
                 const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
                 const double a = *lo, b = *hi;
                 std::vector<int64_t> counts(64, 0);
                 for (float x : v)
                     counts[size_t(std::clamp(b > a ? int((x - a) / (b - a) * 64) : 0, 0, 63))]++;
                 const auto dims = s.grid.dims();
                 const auto sp = s.grid.spacing();
                 sendJson(res, {{"id", d->id},
                                {"name", d->name},
                                {"kind", datasetKindName(d->kind)},
                                {"dims", {dims.x, dims.y, dims.z}},
                                {"spacing", {sp.x, sp.y, sp.z}},
                                {"value_range", {a, b}},
                                {"histogram", {{"range", {a, b}}, {"counts", counts}}},
                                {"width", s.width},
                                {"height", s.height},
                                {"scene", sceneWithVolumePath(s, false)}});
             });
    http.Post("/api/jobs",
              [this](const httplib::Request& req, httplib::Response& res) { submitJob(req, res); });
    http.Get("/api/jobs", [this](const httplib::Request&, httplib::Response& res) {
        json out = json::array();
        for (const auto& j : jobs->list())
            out.push_back(j->toJson());
        sendJson(res, out);
    });
    http.Get(R"(/api/jobs/([A-Za-z0-9]+))",
             [this](const httplib::Request& req, httplib::Response& res) {
                 const auto job = jobs->find(req.matches[1]);
                 if (!job)
                     throw HttpError{404, "unknown job " + std::string(req.matches[1]), "id"};
                 sendJson(res, job->toJson());
             });
    http.Delete(R"(/api/jobs/([A-Za-z0-9]+))",
                [this](const httplib::Request& req, httplib::Response& res) {
                    const auto job = jobs->find(req.matches[1]);
                    if (!job)
                        throw HttpError{404, "unknown job " + std::string(req.matches[1]), "id"};
                    jobs->cancel(job->id);
                    // A running job stops at its next tile; say so without waiting long.
                    for (int i = 0; i < 50 && !job->finished(); ++i)
                        std::this_thread::sleep_for(std::chrono::milliseconds(10));
                    json j = job->toJson();
                    if (!job->finished())
                        j["status"] = "cancelling";
                    sendJson(res, j);
                });
    http.Get(R"(/api/jobs/([A-Za-z0-9]+)/events)",
             [this](const httplib::Request& req, httplib::Response& res) {
                 const auto job = jobs->find(req.matches[1]);
                 if (!job)
                     throw HttpError{404, "unknown job " + std::string(req.matches[1]), "id"};
                 sendEvents(job, res);
             });
    http.Post("/api/preview", [this](const httplib::Request& req, httplib::Response& res) {
        const PreviewSpec spec = parsePreview(parseBody(req), *datasets);
        const AlgorithmInfo* a = builtAlgorithms().find(spec.algo);
        const RenderResult r =
            a->render(spec.scene->volume(), spec.scene->makeCamera(), spec.options);
        res.set_header("X-Render-Seconds", std::to_string(r.seconds));
        res.set_content(encodeImagePng(r.image, {0.08, 0.08, 0.08}), "image/png");
    });
    http.Post("/api/uploads", [this](const httplib::Request& req, httplib::Response& res) {
        // An upload body can be hundreds of MiB: give the memory back to the system after it.
        struct Trim {
            ~Trim() {
#if defined(__GLIBC__)
                malloc_trim(0);
#endif
            }
        } trim;
        upload(req, res);
    });
    routeResults();
}

void Server::Impl::routeResults() {
    http.Get(R"(/api/results/([A-Za-z0-9]+))",
             [this](const httplib::Request& req, httplib::Response& res) {
                 sendJson(res, result(req.matches[1])->json);
             });
    http.Get(R"(/api/results/([A-Za-z0-9]+)/layers/([A-Za-z0-9._-]+))",
             [this](const httplib::Request& req, httplib::Response& res) {
                 const auto r = result(req.matches[1]);
                 const auto* c = r->result.layers.find(req.matches[2]);
                 if (!c)
                     throw HttpError{
                         404, "no layer " + std::string(req.matches[2]) + " in result " + r->id,
                         "name"};
                 res.set_header("Cache-Control", "max-age=3600");
                 res.set_content(std::string(reinterpret_cast<const char*>(c->data()),
                                             c->size() * sizeof(float)),
                                 "application/octet-stream");
             });
    auto pixel = [this](const httplib::Request& req, const StoredResult& r) {
        const int x = intParam(req, "x"), y = intParam(req, "y");
        if (x < 0 || y < 0 || x >= r.result.layers.width() || y >= r.result.layers.height())
            throw HttpError{400,
                            "pixel (" + std::to_string(x) + "," + std::to_string(y) +
                                ") is outside the " + std::to_string(r.result.layers.width()) +
                                "x" + std::to_string(r.result.layers.height()) + " image",
                            "x"};
        return std::pair{x, y};
    };
    http.Get(R"(/api/results/([A-Za-z0-9]+)/pixel)",
             [this, pixel](const httplib::Request& req, httplib::Response& res) {
                 const auto r = result(req.matches[1]);
                 const auto [x, y] = pixel(req, *r);
                 json values = json::object();
                 for (const auto& n : r->result.layers.channelNames()) {
                     const float v = r->result.layers.at(n, x, y);
                     values[n] = std::isfinite(v) ? json(v) : json(nullptr);
                 }
                 sendJson(res, {{"x", x}, {"y", y}, {"values", values}});
             });
    http.Get(R"(/api/results/([A-Za-z0-9]+)/probe/pixel)",
             [this, pixel](const httplib::Request& req, httplib::Response& res) {
                 const auto r = result(req.matches[1]);
                 const auto [x, y] = pixel(req, *r);
                 const Camera cam = r->scene->makeCamera();
                 std::vector<crossval::PixelProbe> probes;
                 for (const auto& name : {r->request.a, r->request.b})
                     probes.push_back(crossval::probePixel(builtAlgorithms(), name, *r->scene, cam,
                                                           r->request.options, x, y));
                 sendJson(res, crossval::pixelProbeJson(probes, 1e-9));
             });
    http.Get(R"(/api/results/([A-Za-z0-9]+)/probe/cell)", [this](const httplib::Request& req,
                                                                 httplib::Response& res) {
        const auto r = result(req.matches[1]);
        const int i = intParam(req, "i"), j = intParam(req, "j"), k = intParam(req, "k");
        const auto cd = r->scene->grid.cellDims();
        if (i < 0 || j < 0 || k < 0 || i >= cd.x || j >= cd.y || k >= cd.z)
            throw HttpError{400,
                            "cell (" + std::to_string(i) + "," + std::to_string(j) + "," +
                                std::to_string(k) + ") is outside the grid's " +
                                std::to_string(cd.x) + "x" + std::to_string(cd.y) + "x" +
                                std::to_string(cd.z) + " cells",
                            "i"};
        const int64_t cell = r->scene->grid.cellId(i, j, k);
        auto make = [&] {
            const Camera cam = r->scene->makeCamera();
            json out{{"cell", cell},
                     {"ijk", {i, j, k}},
                     {"width", r->result.layers.width()},
                     {"height", r->result.layers.height()}};
            for (const auto& [role, name] :
                 {std::pair{"a", r->request.a}, std::pair{"b", r->request.b}}) {
                const auto w = crossval::probeCell(builtAlgorithms(), name, *r->scene, cam,
                                                   r->request.options, cell);
                double maxW = 0, sum = 0;
                for (float v : w) {
                    maxW = std::max(maxW, double(v));
                    sum += v;
                }
                const std::string png =
                    report::cellProbePng(w, r->result.layers.width(), r->result.layers.height(),
                                         name + " w of cell " + std::to_string(i) + "," +
                                             std::to_string(j) + "," + std::to_string(k));
                out[role] = {{"name", name},
                             {"max", maxW},
                             {"sum", sum},
                             {"png", "data:image/png;base64," + report::base64Encode(png)}};
            }
            return out;
        };
        res.set_content(probe(r->id + "/cell/" + std::to_string(cell), make), "application/json");
    });
    // The sculpted surface of a or b coloured by one of its metrics (SPEC §7), as glTF.
    http.Get(R"(/api/results/([A-Za-z0-9]+)/surface/(a|b)\.glb)", [this](
                                                                      const httplib::Request& req,
                                                                      httplib::Response& res) {
        const auto r = result(req.matches[1]);
        const std::string role = req.matches[2];
        const std::string metric =
            req.has_param("metric") ? req.get_param_value("metric") : "ncells";
        if (metric.empty() ||
            metric.find_first_not_of("abcdefghijklmnopqrstuvwxyz") != std::string::npos ||
            !r->result.layers.find(role + "." + metric))
            throw HttpError{400, "metric = " + metric + ": not a metric layer of this result",
                            "metric"};
        if (!r->result.layers.find(role + ".pdepth") || !r->result.layers.find(role + ".reached"))
            throw HttpError{404, "the sculpted surface needs the pdepth and reached metrics",
                            "metric"};
        const fs::path dir = resultDir(*r);
        const fs::path p = dir / ("surface." + role + "." + metric + ".glb");
        std::lock_guard lock(r->filesMutex);
        if (!fs::exists(p)) {
            fs::create_directories(dir);
            report::SurfaceOptions so;
            so.depthChannel = role + ".pdepth";
            so.colorChannel = role + "." + metric;
            so.maskChannel = role + ".reached";
            report::writeSculptedGlb(r->result.layers, so, p);
        }
        res.set_content(readFile(p), "model/gltf-binary");
    });
    http.Get(R"(/api/results/([A-Za-z0-9]+)/files/([A-Za-z0-9._-]+))",
             [this](const httplib::Request& req, httplib::Response& res) {
                 sendFile(*result(req.matches[1]), req.matches[2], res);
             });
}

Server::Server(ServeOptions options) : m(std::make_unique<Impl>(std::move(options))) {
    ServeOptions& o = m->opt;
    if (o.workers < 1 || o.workers > 64)
        throw InputError("", "--workers", std::to_string(o.workers), "must be in [1, 64]");
    if (o.maxQueued < 1)
        throw InputError("", "--queue", std::to_string(o.maxQueued), "must be >= 1");
    if (o.port < 0 || o.port > 65535)
        throw InputError("", "--port", std::to_string(o.port), "must be in [0, 65535]");
    for (const auto& d : o.dataDirs)
        if (!fs::is_directory(d))
            throw InputError("", "--data", d.string(), "not a folder");
    if (!o.sceneDir.empty() && !fs::is_directory(o.sceneDir))
        throw InputError("", "--scenes", o.sceneDir.string(), "not a folder");
    if (!fs::exists(o.webDir / "index.html"))
        throw InputError("", "--web", o.webDir.string(),
                         "has no index.html (the page of serve/web/)");
    if (!o.token.empty())
        validateToken(o.token);
    else if (tokenRequired(o.host, o.token))
        o.token = generateToken(); // not loopback: never without a token

    // Uploads and result files live only here; no client-supplied name becomes a path.
    if (o.workDir.empty()) {
        o.workDir = makeTemporaryFolder();
        m->ownedWorkDir.path = o.workDir;
    }
    std::error_code ec;
    fs::create_directories(o.workDir / "results", ec);
    if (ec)
        throw InputError("", "--workdir", o.workDir.string(),
                         "cannot create the folder: " + ec.message());
    fs::remove_all(o.workDir / "results", ec); // results live in memory; their files go with them
    fs::create_directories(o.workDir / "results", ec);

    m->datasets =
        std::make_unique<Datasets>(o.sceneDir, o.dataDirs, o.workDir, o.limits, o.cacheBytes / 2);
    m->jobs = std::make_unique<JobQueue>(o.workers, o.maxQueued,
                                         [this](Job& job) { return m->runJob(job); });
    m->three = fs::exists(o.threeDir / "build" / "three.module.js") &&
               fs::exists(o.threeDir / "examples" / "jsm" / "loaders" / "GLTFLoader.js");
    if (!m->three)
        m->threeReason = "Debian's three.js (package libjs-three) is not installed at " +
                         o.threeDir.string() +
                         ": the 3D surface view is off (the .wrl and .glb downloads still work)";

    httplib::Server& http = m->http;
    const int threads = 8 + 2 * o.workers + 16;
    http.new_task_queue = [threads] { return new httplib::ThreadPool(size_t(threads)); };
    // Answers go out at once (no Nagle delay on kept-alive connections); accepted sockets
    // inherit the option from the listening one.
    http.set_socket_options([](socket_t sock) {
        int yes = 1;
        setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
        setsockopt(sock, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof(yes));
    });
    http.set_payload_max_length(size_t(o.maxUploadBytes) + (size_t(1) << 20));
    http.set_read_timeout(30);
    http.set_write_timeout(30);
    http.set_exception_handler(
        [](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
            try {
                std::rethrow_exception(ep);
            } catch (const HttpError& e) {
                sendError(res, e.status, e.message, e.field);
            } catch (const InputError& e) {
                sendError(res, 400, e.message(), e.field());
            } catch (const Cancelled&) {
                sendError(res, 409, "cancelled", "");
            } catch (const std::bad_alloc&) {
                sendError(res, 500, "out of memory", "");
            } catch (const std::exception& e) {
                sendError(res, 500, e.what(), "");
            }
        });
    // The access check comes before the routes, the static files and reading any body.
    http.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
        return m->checkAccess(req, res) ? httplib::Server::HandlerResponse::Unhandled
                                        : httplib::Server::HandlerResponse::Handled;
    });
    http.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
        if (res.status == 401)
            return; // 401 and nothing else
        if (res.status == 404 && res.body.empty())
            sendError(res, 404, "no such resource: " + req.path, "path");
        else if (res.status == 413 && res.body.empty())
            sendError(res, 413, "request body too large (see --max-upload-mb)", "body");
        else if (res.body.empty())
            sendError(res, res.status, "HTTP " + std::to_string(res.status), "");
    });
    m->routes();
    const fs::path web = o.webDir;
    http.Get("/", [web](const httplib::Request&, httplib::Response& res) {
        res.set_content(readFile(web / "index.html"), "text/html; charset=utf-8");
    });
    http.set_mount_point("/web", web.string());
    if (m->three)
        http.set_mount_point("/three", o.threeDir.string());
    http.set_file_extension_and_mimetype_mapping("mjs", "text/javascript");
}

Server::~Server() {
    stop();
}

int Server::bind() {
    if (m->opt.port == 0) {
        m->port = m->http.bind_to_any_port(m->opt.host);
        if (m->port <= 0)
            throw InputError("", "--host", m->opt.host, "cannot bind to this address");
    } else {
        if (!m->http.bind_to_port(m->opt.host, m->opt.port))
            throw InputError("", "--port", std::to_string(m->opt.port),
                             "cannot listen on " + m->opt.host + ":" + std::to_string(m->opt.port) +
                                 " (in use, or not an address of this machine)");
        m->port = m->opt.port;
    }
    return m->port;
}

void Server::run() {
    m->http.listen_after_bind();
}

void Server::stop() {
    if (m->http.is_running())
        m->http.stop();
}

std::string Server::url() const {
    return serve::startUrl(m->opt.host, m->port, "");
}

std::string Server::startUrl() const {
    return serve::startUrl(m->opt.host, m->port, m->opt.token);
}

const std::string& Server::token() const {
    return m->opt.token;
}

const fs::path& Server::workDir() const {
    return m->opt.workDir;
}

bool Server::workDirIsTemporary() const {
    return !m->ownedWorkDir.path.empty();
}

} // namespace dvrx::serve
