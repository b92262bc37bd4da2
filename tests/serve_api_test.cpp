// The web workbench's JSON API (docs/serve.md), through a real HTTP client on loopback: every
// endpoint, every error status, hostile uploads and paths, cancellation, the bounded queue,
// concurrent submissions, that a job's layers are bit for bit crossval::compare's, and the
// access token (SPEC §8): 401 without it on every route class, the header, the start URL's
// cookie. Traffic goes to 127.0.0.1 only; the non-loopback decisions are tested as functions.

#include <array>
#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <thread>

#include <catch2/catch.hpp>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "crossval/comparison.h"
#include "io/reproduction.h"
#include "io/scene.h"
#include "renderers/renderers.h"
#include "serve/access.h"
#include "serve/server.h"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace dvrx;

namespace {

/// A server on 127.0.0.1, any free port, with its own work folder; stopped and removed at the
/// end of the test. With a token in the options, client() sends it as a Bearer header and
/// bareClient() sends nothing.
struct TestServer {
    fs::path state;
    std::string token;
    std::unique_ptr<serve::Server> server;
    std::thread thread;
    int port = 0;

    explicit TestServer(serve::ServeOptions o = {}) {
        std::random_device rd;
        state = fs::temp_directory_path() / ("dvrx-serve-test-" + std::to_string(rd()));
        o.workDir = state;
        token = o.token;
        o.port = 0;
        o.host = "127.0.0.1";
        o.sceneDir = fs::path(DVRX_SOURCE_DIR) / "scenes";
        o.webDir = fs::path(DVRX_SOURCE_DIR) / "serve" / "web";
        server = std::make_unique<serve::Server>(o);
        port = server->bind();
        thread = std::thread([this] { server->run(); });
        for (int i = 0; i < 200; ++i) { // until it answers
            if (auto r = client().Get("/api/health"); r && r->status == 200)
                return;
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
        FAIL("the server did not answer /api/health");
    }
    ~TestServer() {
        server->stop();
        thread.join();
        server.reset();
        std::error_code ec;
        fs::remove_all(state, ec);
    }
    httplib::Client bareClient() const {
        httplib::Client c("127.0.0.1", port);
        c.set_read_timeout(120);
        c.set_connection_timeout(5);
        return c;
    }
    httplib::Client client() const {
        httplib::Client c = bareClient();
        if (!token.empty())
            c.set_bearer_token_auth(token.c_str());
        return c;
    }
    httplib::Result post(const std::string& path, const json& body) const {
        return client().Post(path.c_str(), body.dump(), "application/json");
    }
    /// Submit a job and wait until it is finished; returns its final JSON.
    json runJob(const json& body) const {
        auto r = post("/api/jobs", body);
        for (int i = 0; i < 300 && r && r->status == 429; ++i) { // the queue is full: wait
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
            r = post("/api/jobs", body);
        }
        REQUIRE(r);
        INFO(r->body);
        REQUIRE((r->status == 202 || r->status == 200));
        const std::string id = json::parse(r->body)["id"];
        for (int i = 0; i < 6000; ++i) {
            auto g = client().Get(("/api/jobs/" + id).c_str());
            REQUIRE(g);
            const json j = json::parse(g->body);
            const std::string s = j["status"];
            if (s == "done" || s == "failed" || s == "cancelled")
                return j;
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        FAIL("job " << id << " did not finish");
        return {};
    }
};

json small(json extra = json::object()) {
    json j{{"dataset", "scene:demo"},
           {"a", "proj-face-data"},
           {"b", "ray-face-data"},
           {"width", 24},
           {"height", 20}};
    for (auto& [k, v] : extra.items())
        j[k] = v;
    return j;
}

json getJson(const TestServer& s, const std::string& path, int status = 200) {
    auto r = s.client().Get(path.c_str());
    REQUIRE(r);
    INFO(path << " -> " << r->status << " " << r->body.substr(0, 300));
    CHECK(r->status == status);
    return json::parse(r->body);
}

httplib::MultipartFormDataItems uploadItems(const std::string& name, const std::string& bytes,
                                            const std::string& sidecar = "") {
    httplib::MultipartFormDataItems items{{"volume", bytes, name, "application/octet-stream"}};
    if (!sidecar.empty())
        items.push_back({"sidecar", sidecar, "sidecar.json", "application/json"});
    return items;
}

/// An 8×8×8 uint8 raw volume (a ramp in x) and its sidecar.
std::pair<std::string, std::string> tinyRaw(int n = 8) {
    std::string bytes;
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i)
                bytes += char(i * 255 / (n - 1));
    const json sidecar{{"dims", {n, n, n}}, {"dtype", "uint8"}};
    return {bytes, sidecar.dump()};
}

std::vector<std::string> uploadDirs(const TestServer& s) {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(s.state / "uploads"))
        out.push_back(e.path().filename().string());
    return out;
}

} // namespace

TEST_CASE("serve: health, catalogue, datasets and presets", "[serve]") {
    TestServer s;
    const json h = getJson(s, "/api/health");
    CHECK(h["ok"] == true);
    CHECK(h["version"] == dvrxVersion());

    const json algos = getJson(s, "/api/algorithms");
    REQUIRE(algos.size() == 9);
    for (const auto& a : algos) {
        const AlgorithmInfo* info = findAlgorithm(a["name"].get<std::string>());
        REQUIRE(info);
        CHECK(a["reciprocal"] == info->reciprocal);
        CHECK(a["takes_step"] == info->takesStep);
    }

    const json scenes = getJson(s, "/api/scenes");
    bool demo = false;
    for (const auto& d : scenes) {
        CHECK(d["id"].get<std::string>().find('/') == std::string::npos); // an id is never a path
        demo = demo || d["id"] == "scene:demo";
    }
    CHECK(demo);

    const json d = getJson(s, "/api/scenes/scene:demo");
    CHECK(d["dims"] == json({64, 64, 64}));
    int64_t total = 0;
    for (const auto& c : d["histogram"]["counts"])
        total += c.get<int64_t>();
    CHECK(total == 64 * 64 * 64);
    getJson(s, "/api/scenes/scene:nope", 404);
    CHECK(getJson(s, "/api/presets")["presets"].size() == 4);
}

TEST_CASE("serve: the layers of a job are those of crossval::compare, bit for bit, and a repeat is "
          "cached",
          "[serve]") {
    TestServer s;
    const json body = small({{"view", {40, 10, 5}}, {"threshold", 0.2}});
    const json done = s.runJob(body);
    REQUIRE(done["status"] == "done");
    const std::string rid = done["result"];
    const json r = getJson(s, "/api/results/" + rid);
    CHECK(r["a"] == "proj-face-data");
    CHECK(r["width"] == 24);
    CHECK(r["height"] == 20);
    CHECK(r.contains("agreement")); // a reciprocal pair

    // The same comparison through the library.
    SceneOverrides o;
    o.width = 24;
    o.height = 20;
    o.view = OrbitView{40, 10, 5, 1};
    o.threshold = 0.2;
    const Scene scene = loadScene(fs::path(DVRX_SOURCE_DIR) / "scenes" / "demo.json", o);
    crossval::CompareRequest req;
    req.a = "proj-face-data";
    req.b = "ray-face-data";
    req.options = scene.render;
    req.agreementIfReciprocal = true;
    const auto expected = crossval::compare(builtAlgorithms(), scene, req);
    REQUIRE(r["layer_info"].size() == expected.layers.channelNames().size());
    for (const std::string name :
         {"a.R", "a.A", "b.A", "diff.A", "a.ncells", "diff.vdist", "sim.corr"}) {
        auto g = s.client().Get(("/api/results/" + rid + "/layers/" + name).c_str());
        REQUIRE(g);
        REQUIRE(g->status == 200);
        const auto& want = expected.layers.channel(name);
        REQUIRE(g->body.size() == want.size() * sizeof(float));
        CHECK(std::memcmp(g->body.data(), want.data(), g->body.size()) == 0);
    }
    // Every layer's value at one pixel.
    const json px = getJson(s, "/api/results/" + rid + "/pixel?x=12&y=9");
    CHECK(px["values"]["a.A"].get<float>() == expected.layers.at("a.A", 12, 9));
    CHECK(px["values"].size() == expected.layers.channelNames().size());

    // Asked again (other thread count): the cached result at once.
    json again = body;
    again["threads"] = 1;
    auto c = s.post("/api/jobs", again);
    REQUIRE(c);
    CHECK(c->status == 200);
    const json cj = json::parse(c->body);
    CHECK(cj["cached"] == true);
    CHECK(cj["result"] == rid);
    // With crossval: every reciprocal pair's verdict, as crossval::validatePair gives it.
    const json cv = s.runJob(small({{"crossval", true}, {"width", 12}, {"height", 10}}));
    REQUIRE(cv["status"] == "done");
    const json cr = getJson(s, "/api/results/" + cv["result"].get<std::string>());
    REQUIRE(cr["crossval"].size() == reciprocalPairs().size());
    SceneOverrides small12;
    small12.width = 12;
    small12.height = 10;
    const Scene scene12 = loadScene(fs::path(DVRX_SOURCE_DIR) / "scenes" / "demo.json", small12);
    crossval::CompareRequest pr;
    pr.options = scene12.render;
    for (size_t i = 0; i < reciprocalPairs().size(); ++i) {
        const auto& [ray, proj] = reciprocalPairs()[i];
        const auto v = crossval::validatePair(builtAlgorithms(), scene12, ray, proj, pr);
        CHECK(cr["crossval"][i]["a"] == ray);
        CHECK(cr["crossval"][i]["pass"] == v.pass());
        CHECK(cr["crossval"][i]["cells_agree"] == crossval::toJson(v)["cells_agree"]);
    }
    // Another view is another result.
    auto other = s.post("/api/jobs", small({{"view", {41, 10, 5}}, {"threshold", 0.2}}));
    REQUIRE(other);
    CHECK(other->status == 202);
}

TEST_CASE("serve: probes, downloads, events and previews", "[serve]") {
    TestServer s;
    const json done = s.runJob(small({{"a", "proj-gouraud"}}));
    REQUIRE(done["status"] == "done");
    const std::string rid = done["result"];

    const json probe = getJson(s, "/api/results/" + rid + "/probe/pixel?x=12&y=10");
    REQUIRE(probe["algorithms"].size() == 2);
    CHECK(probe["algorithms"][0]["name"] == "proj-gouraud");
    CHECK(!probe["algorithms"][1]["segments"].empty());
    getJson(s, "/api/results/" + rid + "/probe/pixel?x=24&y=0", 400);
    getJson(s, "/api/results/" + rid + "/probe/pixel?x=abc&y=0", 400);
    getJson(s, "/api/results/" + rid + "/probe/pixel?x=1", 400);

    const json seg = probe["algorithms"][1]["segments"][0];
    const json cell =
        getJson(s, "/api/results/" + rid + "/probe/cell?i=" + std::to_string(seg["i"].get<int>()) +
                       "&j=" + std::to_string(seg["j"].get<int>()) +
                       "&k=" + std::to_string(seg["k"].get<int>()));
    CHECK(cell["a"]["png"].get<std::string>().rfind("data:image/png;base64,", 0) == 0);
    getJson(s, "/api/results/" + rid + "/probe/cell?i=63&j=0&k=0", 400);

    for (const std::string f :
         {"result.exr", "report.html", "sculpted.a.wrl", "sculpted.b.glb", "command.txt"}) {
        auto g = s.client().Get(("/api/results/" + rid + "/files/" + f).c_str());
        REQUIRE(g);
        INFO(f << ": " << g->body.substr(0, 200));
        CHECK(g->status == 200);
        CHECK(g->body.size() > 20);
    }
    auto exr = s.client().Get(("/api/results/" + rid + "/files/result.exr").c_str());
    CHECK(exr->body.substr(0, 4) == std::string("\x76\x2f\x31\x01", 4)); // the OpenEXR magic
    auto cmd = s.client().Get(("/api/results/" + rid + "/files/command.txt").c_str());
    CHECK(cmd->body.rfind("dvrx compare ", 0) == 0);
    auto glb = s.client().Get(("/api/results/" + rid + "/surface/b.glb?metric=vdist").c_str());
    REQUIRE(glb);
    CHECK(glb->status == 200);
    CHECK(glb->body.substr(0, 4) == "glTF");
    getJson(s, "/api/results/" + rid + "/surface/b.glb?metric=../x", 400);
    getJson(s, "/api/results/" + rid + "/surface/b.glb?metric=colour", 400);
    getJson(s, "/api/results/" + rid + "/files/passwd", 404);
    getJson(s, "/api/results/" + rid + "/layers/nope", 404);
    getJson(s, "/api/results/rnope", 404);

    // Server-Sent Events of a finished job: one "done" event, then the stream ends.
    auto ev = s.client().Get(("/api/jobs/" + done["id"].get<std::string>() + "/events").c_str());
    REQUIRE(ev);
    CHECK(ev->get_header_value("Content-Type").rfind("text/event-stream", 0) == 0);
    CHECK(ev->body.find("event: done") != std::string::npos);

    auto p = s.post("/api/preview",
                    {{"dataset", "scene:demo"}, {"width", 48}, {"height", 32}, {"view", {10, 20}}});
    REQUIRE(p);
    CHECK(p->status == 200);
    CHECK(p->body.substr(1, 3) == "PNG");
    auto big = s.post("/api/preview", {{"dataset", "scene:demo"}, {"width", 512}});
    CHECK(big->status == 400);
}

TEST_CASE("serve: bad input gets 4xx with the message and field of the CLI", "[serve]") {
    TestServer s;
    auto expect = [&](const std::string& body, int status, const std::string& field) {
        auto r = s.client().Post("/api/jobs", body, "application/json");
        REQUIRE(r);
        INFO(body << " -> " << r->body);
        CHECK(r->status == status);
        const json j = json::parse(r->body);
        CHECK(j["field"] == field);
        CHECK(!j["error"].get<std::string>().empty());
    };
    expect("{not json", 400, "body");
    expect("[1,2]", 400, "");
    expect(small({{"colour", 1}}).dump(), 400, "colour");
    expect(small({{"a", "ray-magic"}}).dump(), 400, "a");
    expect(small({{"dataset", "../../etc/passwd"}}).dump(), 400, "dataset");
    expect(json{{"a", "ray-exact"}}.dump(), 400, "dataset");
    expect(small({{"width", 0}}).dump(), 400, "width");
    expect(small({{"width", "64"}}).dump(), 400, "width");
    expect(small({{"threshold", 0}}).dump(), 400, "threshold");
    expect(small({{"step", -1}}).dump(), 400, "step");
    expect(small({{"view", {1}}}).dump(), 400, "view");
    expect(small({{"projection", "fisheye"}}).dump(), 400, "projection");
    expect(small({{"metrics", "ncells,colour"}}).dump(), 400, "metrics");
    expect(small({{"threads", -2}}).dump(), 400, "threads");
    // A broken TF is the scene parser's error, naming the point.
    expect(small({{"transfer_function", {{"points", {{0, 0, 0, 0, 0}, {-1, 0, 0, 0, 0}}}}}}).dump(),
           400, "transfer_function.points[1]");
    // Too many pixels for the server's cap.
    expect(small({{"width", 60000}, {"height", 60000}}).dump(), 400, "image");
    // A body over 1 MiB.
    expect(std::string(2 << 20, ' '), 413, "body");

    getJson(s, "/api/jobs/j999", 404);
    auto del = s.client().Delete("/api/jobs/j999");
    CHECK(del->status == 404);
    getJson(s, "/api/nothing-here", 404);

    // Paths outside the page's folder are never served.
    for (const std::string path :
         {"/web/../../etc/passwd", "/web/..%2F..%2Fetc%2Fpasswd", "/three/../../../etc/passwd",
          "/web/%2e%2e/%2e%2e/etc/passwd", "/api/results/../../etc/passwd"}) {
        auto r = s.client().Get(path.c_str());
        REQUIRE(r);
        INFO(path);
        CHECK(r->status >= 400);
        CHECK(r->body.find("root:") == std::string::npos);
    }
    // Invalid UTF-8 in a path or a body: a 4xx, and the server keeps answering.
    for (const std::string path :
         {"/api/%ff%fe", "/api/scenes/%ff", "/web/%ff.js", "/api/jobs/%ff"}) {
        auto r = s.client().Get(path.c_str());
        REQUIRE(r);
        CHECK(r->status >= 400);
        CHECK(r->status < 500);
    }
    expect("{\"dataset\": \"scene:\xff\xfe\"}", 400, "body");
    expect(std::string("\xff\xfe\x00{\x80", 5), 400, "body");
    CHECK(getJson(s, "/api/health")["ok"] == true);

    auto page = s.client().Get("/");
    CHECK(page->status == 200);
    CHECK(page->body.find("<html") != std::string::npos);
}

TEST_CASE("serve: uploads are read by the readers of the CLI and kept by content hash only",
          "[serve]") {
    serve::ServeOptions o;
    o.maxUploadBytes = 64 << 10;
    TestServer s(o);
    const auto [bytes, sidecar] = tinyRaw();
    auto r = s.client().Post("/api/uploads", uploadItems("ramp.raw", bytes, sidecar));
    REQUIRE(r);
    INFO(r->body);
    REQUIRE(r->status == 201);
    const json up = json::parse(r->body);
    CHECK(up["dims"] == json({8, 8, 8}));
    const std::string id = up["id"];
    bool listed = false;
    for (const auto& d : getJson(s, "/api/scenes"))
        listed = listed || d["id"] == id;
    CHECK(listed);
    const json done = s.runJob({{"dataset", id}, {"width", 16}, {"height", 16}});
    CHECK(done["status"] == "done");
    REQUIRE(uploadDirs(s).size() == 1);
    const std::string stored = uploadDirs(s)[0];
    CHECK(stored.size() == 64);
    CHECK(stored.find_first_not_of("0123456789abcdef") == std::string::npos);

    // Hostile names: only the extension is looked at; the content decides.
    const std::vector<std::string> names = {"../../etc/passwd.raw", "/abs/path/x.raw",
                                            std::string("a\0b.raw", 7),
                                            std::string(5000, 'n') + ".raw", "C:\\windows\\x.raw"};
    for (const std::string& name : names) {
        auto h = s.client().Post("/api/uploads", uploadItems(name, bytes, sidecar));
        REQUIRE(h);
        CHECK(h->status == 201); // the same bytes: the same dataset
        CHECK(json::parse(h->body)["id"] == id);
    }
    CHECK(uploadDirs(s).size() == 1);

    // Broken files: the reader's one-line error, 400, nothing kept.
    auto broken = [&](const std::string& name, const std::string& data, const std::string& side,
                      const std::string& needle) {
        auto b = s.client().Post("/api/uploads", uploadItems(name, data, side));
        REQUIRE(b);
        INFO(name << " -> " << b->body);
        CHECK(b->status == 400);
        const std::string msg = json::parse(b->body)["error"];
        CHECK(msg.find(needle) != std::string::npos);
        CHECK(msg.find(s.state.string()) == std::string::npos); // never the server's folder
    };
    broken("short.raw", bytes.substr(0, 100), sidecar, "short.raw");
    broken("nosidecar.raw", bytes, "", "sidecar");
    broken("bad.nrrd", "NRRD0004\ngarbage: yes\n\n", "", "bad.nrrd");
    broken("x.exe", bytes, "", "unsupported");
    broken("../../evil.nii", std::string(400, '\0'), "", "evil.nii");
    broken("side.raw", bytes, "{\"dims\": [8, 8], \"dtype\": \"uint8\"}", "dims");
    // A header that names another file would read one of the server's files: refused.
    broken("detached.nrrd",
           "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\ndata file: "
           "/etc/passwd\n\n",
           "", "data file");
    broken("detached.mha",
           "ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\nElementType = "
           "MET_UCHAR\nElementDataFile = "
           "/etc/passwd\n",
           "", "ElementDataFile");
    std::vector<std::string> dirs = uploadDirs(s);
    CHECK(dirs.size() == 1); // no temporary folder is left either

    // Over --max-upload-mb: 413.
    auto huge = s.client().Post("/api/uploads",
                                uploadItems("huge.raw", std::string(2 << 20, 'x'), sidecar));
    REQUIRE(huge);
    CHECK(huge->status == 413);
    CHECK(uploadDirs(s).size() == 1);
    // Not multipart.
    auto plain = s.client().Post("/api/uploads", "hello", "text/plain");
    CHECK(plain->status == 400);
}

TEST_CASE("serve: cancelling a running job, the bounded queue and concurrent submissions",
          "[serve]") {
    serve::ServeOptions o;
    o.maxQueued = 2;
    TestServer s(o);
    // A long job: ray-exact at 1024².
    auto r = s.post(
        "/api/jobs",
        small({{"a", "ray-exact"}, {"b", "proj-gouraud"}, {"width", 1024}, {"height", 1024}}));
    REQUIRE(r);
    REQUIRE(r->status == 202);
    const std::string id = json::parse(r->body)["id"];
    for (int i = 0; i < 500 && getJson(s, "/api/jobs/" + id)["status"] != "running"; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));

    // While it runs: two more wait, the next gets 429 with Retry-After.
    std::vector<int> statuses;
    std::string retryAfter;
    for (int v = 0; v < 4; ++v) {
        auto q = s.post("/api/jobs", small({{"view", {v * 7, 3}}}));
        REQUIRE(q);
        statuses.push_back(q->status);
        if (q->status == 429)
            retryAfter = q->get_header_value("Retry-After");
    }
    CHECK(std::count(statuses.begin(), statuses.end(), 202) == 2);
    CHECK(std::count(statuses.begin(), statuses.end(), 429) == 2);
    CHECK(!retryAfter.empty());

    const auto t0 = std::chrono::steady_clock::now();
    auto d = s.client().Delete(("/api/jobs/" + id).c_str());
    REQUIRE(d);
    CHECK(d->status == 200);
    std::string status;
    for (int i = 0; i < 500; ++i) {
        status = getJson(s, "/api/jobs/" + id)["status"];
        if (status == "cancelled")
            break;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    CHECK(status == "cancelled");
    CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(5));

    // Concurrent submissions from 6 clients: every answer is 202, 200 or 429, and the server
    // answers normally afterwards.
    std::atomic<int> bad{0};
    std::vector<std::thread> clients;
    for (int c = 0; c < 6; ++c)
        clients.emplace_back([&, c] {
            for (int k = 0; k < 3; ++k) {
                auto q = s.post("/api/jobs", small({{"view", {100 + c * 3 + k, 0}}}));
                if (!q || (q->status != 202 && q->status != 200 && q->status != 429))
                    ++bad;
            }
        });
    for (auto& t : clients)
        t.join();
    CHECK(bad == 0);
    CHECK(s.runJob(small({{"view", {200, 1}}}))["status"] == "done");
}

TEST_CASE("serve: the volume files of a data folder are offered with a default scene", "[serve]") {
    const fs::path data = DVRX_SHARED_DATA;
    if (!fs::exists(data / "bucky_32x32x32_uint8.raw")) {
        WARN("skipped: " << data << " is absent");
        return;
    }
    serve::ServeOptions o;
    o.dataDirs = {data};
    TestServer s(o);
    size_t volumes = 0;
    bool bucky = false;
    for (const auto& d : getJson(s, "/api/scenes")) {
        if (d["kind"] != "volume")
            continue;
        ++volumes;
        CHECK(d["id"].get<std::string>().find('/') == std::string::npos);
        bucky = bucky || d["id"] == "volume:bucky_32x32x32_uint8";
    }
    // Every raw file with its sidecar is offered (the sidecars themselves are not).
    size_t raws = 0;
    for (const auto& e : fs::directory_iterator(data)) {
        const std::string n = e.path().filename().string();
        raws += n.ends_with(".raw") || n.ends_with(".raw.gz");
    }
    CHECK(volumes == raws);
    REQUIRE(bucky);
    const json d = getJson(s, "/api/scenes/volume:bucky_32x32x32_uint8");
    CHECK(d["dims"] == json({32, 32, 32}));
    CHECK(d["scene"]["volume"]["file"] == "bucky_32x32x32_uint8.raw"); // the name only, no path
    CHECK(d["scene"]["transfer_function"]["preset"] == "grey-ramp");
    const json done =
        s.runJob({{"dataset", "volume:bucky_32x32x32_uint8"}, {"width", 16}, {"height", 16}});
    CHECK(done["status"] == "done");
    // The jobs list holds it.
    bool listed = false;
    for (const auto& j : getJson(s, "/api/jobs"))
        listed = listed || j["id"] == done["id"];
    CHECK(listed);
}

TEST_CASE("serve: the access decisions, token generation and the start URL, as functions",
          "[serve]") {
    using serve::Access;
    // Loopback: the only hosts that go without a token.
    for (const std::string h : {"127.0.0.1", "127.1.2.3", "localhost", "::1", "::ffff:127.0.0.1"})
        CHECK(serve::isLoopbackHost(h));
    for (const std::string h : {"0.0.0.0", "::", "192.168.1.10", "128.0.0.1", "10.0.0.1", "",
                                "example.org", "localhost.example.org", "::2", "::ffff:10.0.0.1"})
        CHECK_FALSE(serve::isLoopbackHost(h));
    CHECK_FALSE(serve::tokenRequired("127.0.0.1", ""));
    CHECK(serve::tokenRequired("127.0.0.1", "a-token-of-16-chars"));
    CHECK(serve::tokenRequired("0.0.0.0", ""));
    CHECK(serve::tokenRequired("::", ""));
    CHECK(serve::tokenRequired("192.168.1.10", ""));

    // Generated tokens: 32 hex digits (128 bits), never the same twice; every hex digit is
    // drawn at each position with probability 1/16, so over 400 tokens each digit appears
    // 800 times in expectation (sd 27.4): a bound of ±6 sd cannot fail by chance.
    std::set<std::string> seen;
    std::array<int, 16> counts{};
    for (int i = 0; i < 400; ++i) {
        const std::string t = serve::generateToken();
        REQUIRE(t.size() == 32);
        REQUIRE(t.find_first_not_of("0123456789abcdef") == std::string::npos);
        seen.insert(t);
        for (char c : t)
            ++counts[size_t(c <= '9' ? c - '0' : c - 'a' + 10)];
    }
    CHECK(seen.size() == 400);
    for (int n : counts) {
        CHECK(n > 800 - 165);
        CHECK(n < 800 + 165);
    }
    CHECK_NOTHROW(serve::validateToken(serve::generateToken()));
    CHECK_NOTHROW(serve::validateToken("Abc.def_ghi~jkl-0123"));
    CHECK_THROWS_AS(serve::validateToken("short-token"), InputError);
    CHECK_THROWS_AS(serve::validateToken("a token with spaces"), InputError);
    CHECK_THROWS_AS(serve::validateToken("semicolon;in-a-cookie"), InputError);

    // Constant-time equality: right only for the same bytes and the same length.
    const std::string t = "0123456789abcdef0123456789abcdef";
    CHECK(serve::tokensEqual(t, t));
    CHECK_FALSE(serve::tokensEqual("1123456789abcdef0123456789abcdef", t)); // first byte
    CHECK_FALSE(serve::tokensEqual("0123456789abcdef0123456789abcdee", t)); // last byte
    CHECK_FALSE(serve::tokensEqual(t.substr(0, 31), t));                    // a prefix
    CHECK_FALSE(serve::tokensEqual(t + "0", t));                            // longer
    CHECK_FALSE(serve::tokensEqual("", t));
    CHECK_FALSE(serve::tokensEqual(std::string(1000, '0'), t));

    // The start URL's text.
    CHECK(serve::startUrl("0.0.0.0", 8080, t) == "http://0.0.0.0:8080/?token=" + t);
    CHECK(serve::startUrl("::", 9000, t) == "http://[::]:9000/?token=" + t);
    CHECK(serve::startUrl("127.0.0.1", 8080, "") == "http://127.0.0.1:8080/");
    CHECK(serve::tokenCookieHeader(t) == "dvrx_token=" + t + "; Path=/; HttpOnly; SameSite=Strict");

    // Header and cookie parsing.
    CHECK(serve::bearerToken("Bearer " + t) == t);
    CHECK(serve::bearerToken("bearer  " + t + " ") == t);
    CHECK(serve::bearerToken("Basic " + t).empty());
    CHECK(serve::bearerToken("Bearer").empty());
    CHECK(serve::tokenCookies({"a=1; dvrx_token=" + t + "; b=2"}) == std::vector<std::string>{t});
    CHECK(serve::tokenCookies({"x=1", "dvrx_token=\"" + t + "\""}) == std::vector<std::string>{t});
    CHECK(serve::tokenCookies({"my_dvrx_token=" + t, "dvrx_tokens=" + t}).empty());

    // The decision.
    auto decide = [&](const std::string& token, const std::string& method, const std::string& path,
                      const char* query, const std::string& auth,
                      std::vector<std::string> cookies = {}) {
        serve::AccessRequest r;
        r.method = method;
        r.path = path;
        r.hasQueryToken = query != nullptr;
        r.queryToken = query ? query : "";
        r.authorization = auth;
        r.cookieHeaders = std::move(cookies);
        return serve::decideAccess(token, r);
    };
    const std::string other = "0123456789abcdef0123456789abcdeX"; // same length, last byte
    CHECK(decide("", "GET", "/api/health", nullptr, "") == Access::Allowed);
    CHECK(decide("", "GET", "/", "whatever", "") == Access::Allowed);
    CHECK(decide(t, "GET", "/api/health", nullptr, "") == Access::Denied);
    CHECK(decide(t, "GET", "/api/health", nullptr, "Bearer " + t) == Access::Allowed);
    CHECK(decide(t, "GET", "/api/health", nullptr, "Bearer " + other) == Access::Denied);
    CHECK(decide(t, "GET", "/api/health", nullptr, "", {"dvrx_token=" + t}) == Access::Allowed);
    CHECK(decide(t, "GET", "/api/health", nullptr, "", {"dvrx_token=" + other}) == Access::Denied);
    CHECK(decide(t, "GET", "/", t.c_str(), "") == Access::StartUrl);
    CHECK(decide(t, "GET", "/", other.c_str(), "") == Access::Denied);
    CHECK(decide(t, "GET", "/", other.c_str(), "Bearer " + t) == Access::Denied);
    // The query counts on the start URL only.
    CHECK(decide(t, "GET", "/api/health", t.c_str(), "") == Access::Denied);
    CHECK(decide(t, "GET", "/web/main.js", t.c_str(), "") == Access::Denied);
    CHECK(decide(t, "POST", "/", t.c_str(), "") == Access::Denied);

    // A server configured for a non-loopback address (never bound: no traffic leaves this
    // test) generates its token and prints it in the start URL.
    serve::ServeOptions o;
    o.host = "192.0.2.1"; // TEST-NET-1
    o.sceneDir = "";
    o.webDir = fs::path(DVRX_SOURCE_DIR) / "serve" / "web";
    fs::path temporary;
    {
        serve::Server server(o);
        const std::string generated = server.token();
        CHECK(generated.size() == 32);
        CHECK(server.startUrl() == "http://192.0.2.1:0/?token=" + generated);
        CHECK(server.url() == "http://192.0.2.1:0/");
        // No --workdir: a fresh temporary folder of the server's own, removed with it.
        CHECK(server.workDirIsTemporary());
        temporary = server.workDir();
        CHECK(fs::is_directory(temporary / "uploads"));
        CHECK(fs::is_directory(temporary / "results"));
        serve::Server again(o);
        CHECK(again.token() != generated);
        CHECK(again.workDir() != temporary);
    }
    CHECK_FALSE(fs::exists(temporary));
    // Loopback: no token unless one is given; a given one is checked.
    o.host = "127.0.0.1";
    CHECK(serve::Server(o).token().empty());
    o.token = "short";
    CHECK_THROWS_AS(serve::Server(o), InputError);
    o.token = t;
    CHECK(serve::Server(o).token() == t);
    // A given --workdir is kept.
    const fs::path given =
        fs::temp_directory_path() / ("dvrx-serve-given-" + serve::generateToken());
    o.workDir = given;
    {
        serve::Server s(o);
        CHECK_FALSE(s.workDirIsTemporary());
        CHECK(s.workDir() == given);
    }
    CHECK(fs::is_directory(given / "uploads"));
    fs::remove_all(given);
}

TEST_CASE("serve: with a token, every route class answers 401 and nothing else without it",
          "[serve]") {
    serve::ServeOptions o;
    o.token = "s3cret-token-0123456789abcdef";
    TestServer s(o); // waits for /api/health with the Bearer header
    const std::string& t = s.token;
    const std::string sameLength = "s3cret-token-0123456789abcdeF";
    const std::string otherLength = "s3cret-token-0123456789";

    // A job, run with the header, so that results, layers, files and events exist.
    const json done = s.runJob(small());
    REQUIRE(done["status"] == "done");
    const std::string rid = done["result"], jid = done["id"];
    const std::vector<std::string> gets = {"/",
                                           "/web/api.js",
                                           "/three/build/three.module.js",
                                           "/api/health",
                                           "/api/scenes",
                                           "/api/scenes/scene:demo",
                                           "/api/algorithms",
                                           "/api/jobs",
                                           "/api/jobs/" + jid,
                                           "/api/jobs/" + jid + "/events",
                                           "/api/results/" + rid,
                                           "/api/results/" + rid + "/layers/a.A",
                                           "/api/results/" + rid + "/pixel?x=1&y=1",
                                           "/api/results/" + rid + "/files/result.exr",
                                           "/api/no-such-route",
                                           "/api/health?token=" + t, // the query counts on / only
                                           "/web/main.js?token=" + t,
                                           "/?token=" + sameLength,
                                           "/?token=" + otherLength,
                                           "/?token="};
    auto expect401 = [](const httplib::Result& r, const std::string& what) {
        REQUIRE(r);
        INFO(what << " -> " << r->status << " " << r->body.substr(0, 200));
        CHECK(r->status == 401);
        CHECK(r->body.empty());
        CHECK(r->get_header_value("WWW-Authenticate") == "Bearer");
    };
    for (const std::string& path : gets) {
        expect401(s.bareClient().Get(path.c_str()), "GET " + path);
        // A wrong token of the same length, or of another length, in the header or the cookie.
        for (const std::string& wrong : {sameLength, otherLength}) {
            httplib::Client c = s.bareClient();
            c.set_bearer_token_auth(wrong.c_str());
            expect401(c.Get(path.c_str()), "GET " + path + " with Bearer " + wrong);
            expect401(s.bareClient().Get(path.c_str(), {{"Cookie", "dvrx_token=" + wrong}}),
                      "GET " + path + " with the cookie " + wrong);
        }
    }
    // Writes: nothing happens without the token.
    const size_t jobsBefore = getJson(s, "/api/jobs").size();
    expect401(
        s.bareClient().Post("/api/jobs", small({{"view", {77, 7}}}).dump(), "application/json"),
        "POST /api/jobs");
    expect401(s.bareClient().Post("/api/preview", json{{"dataset", "scene:demo"}}.dump(),
                                  "application/json"),
              "POST /api/preview");
    const auto [bytes, sidecar] = tinyRaw();
    expect401(s.bareClient().Post("/api/uploads", uploadItems("ramp.raw", bytes, sidecar)),
              "POST /api/uploads");
    expect401(s.bareClient().Delete(("/api/jobs/" + jid).c_str()), "DELETE /api/jobs/ID");
    CHECK(getJson(s, "/api/jobs").size() == jobsBefore);
    CHECK(uploadDirs(s).empty());
    CHECK(getJson(s, "/api/jobs/" + jid)["status"] == "done");

    // With the header: 200 on every route class.
    for (const std::string& path : std::vector<std::string>{
             "/", "/web/api.js", "/api/health", "/api/jobs/" + jid + "/events",
             "/api/results/" + rid + "/layers/a.A", "/api/results/" + rid + "/files/result.exr"}) {
        auto r = s.client().Get(path.c_str());
        REQUIRE(r);
        INFO(path);
        CHECK(r->status == 200);
        CHECK(!r->body.empty());
    }

    // The start URL: the cookie (HttpOnly, SameSite=Strict) and a redirect to / without the
    // token; the cookie then opens every route class.
    auto start = s.bareClient().Get(("/?token=" + t).c_str());
    REQUIRE(start);
    CHECK(start->status == 303);
    CHECK(start->get_header_value("Location") == "/");
    const std::string cookie = start->get_header_value("Set-Cookie");
    CHECK(cookie == "dvrx_token=" + t + "; Path=/; HttpOnly; SameSite=Strict");
    const httplib::Headers withCookie = {{"Cookie", "theme=dark; dvrx_token=" + t}};
    auto page = s.bareClient().Get("/", withCookie);
    REQUIRE(page);
    CHECK(page->status == 200);
    CHECK(page->body.find("<html") != std::string::npos);
    CHECK(json::parse(s.bareClient().Get("/api/health", withCookie)->body)["ok"] == true);
    auto ev = s.bareClient().Get(("/api/jobs/" + jid + "/events").c_str(), withCookie);
    REQUIRE(ev);
    CHECK(ev->status == 200);
    CHECK(ev->body.find("event: done") != std::string::npos);
    auto layer = s.bareClient().Get(("/api/results/" + rid + "/layers/a.A").c_str(), withCookie);
    REQUIRE(layer);
    CHECK(layer->status == 200);
    CHECK(layer->body.size() == 24 * 20 * sizeof(float));
    auto up =
        s.bareClient().Post("/api/uploads", withCookie, uploadItems("ramp.raw", bytes, sidecar));
    REQUIRE(up);
    CHECK(up->status == 201);
    CHECK(uploadDirs(s).size() == 1);
    // A wrong token in the start URL never sets the cookie.
    auto wrongStart = s.bareClient().Get(("/?token=" + sameLength).c_str());
    REQUIRE(wrongStart);
    CHECK(wrongStart->status == 401);
    CHECK(!wrongStart->has_header("Set-Cookie"));
}
