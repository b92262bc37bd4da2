// Scene files (SPEC §9, §10): the schema, every class of bad input with its file/field/value,
// command-line overrides, relative paths, and every scene shipped in scenes/.

#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "io/data_path.h"
#include "io/scene.h"
#include "tests/catch_support.h"
#include "tests/test_support.h"

namespace fs = std::filesystem;
using dvrx::InputError;
using dvrx::Scene;
using nlohmann::json;

namespace {

/// A small valid scene on a built-in generator; tests change one thing at a time.
json baseScene() {
    return json::parse(R"({
      "volume": {"generator": "ramp", "dims": [4, 5, 6], "params": {"slope": 2}},
      "transfer_function": {"points": [[0, 0, 0, 0, 0], [10, 1, 1, 1, 0.5]]},
      "camera": {"projection": "orthographic", "azimuth": 30, "elevation": 20, "roll": 0,
                 "zoom": 1},
      "image": {"width": 32, "height": 24},
      "threshold": 0.06,
      "compare": {"a": "proj-gouraud", "b": "ray-face-data"}
    })");
}

/// Write `text` as a scene file in a fresh folder and return its path.
fs::path writeScene(const std::string& text, const std::string& name = "scene.json") {
    const fs::path dir = dvrx::test::scratchDir("scene");
    const fs::path p = dir / name;
    dvrx::test::writeText(p, text);
    return p;
}

using dvrx::test::catchInputError;

/// Load `scene` from a file and return the error it must raise; the error must name the file.
InputError sceneError(const json& scene, const dvrx::SceneOverrides& o = {}) {
    const fs::path p = writeScene(scene.dump(2));
    const InputError e = catchInputError([&] { dvrx::loadScene(p, o); });
    INFO(e.message());
    CHECK(e.file() == p.string());
    return e;
}

/// Fraction of the rays that meet the box whose opacity, marched through the grid, exceeds
/// `alpha`: a quick check that a TF shows something and is not a solid block.
struct Coverage {
    double visible = 0; ///< A > 0.05
    double solid = 0;   ///< A > 0.99
};
Coverage coverage(const Scene& s, int n) {
    Scene small = s;
    small.width = small.height = n;
    const dvrx::Camera cam = small.makeCamera();
    const glm::dvec3 lo = s.grid.boundsLower(), hi = s.grid.boundsUpper();
    const double dt = 0.5 * std::min({s.grid.spacing().x, s.grid.spacing().y, s.grid.spacing().z});
    int hits = 0, visible = 0, solid = 0;
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            const dvrx::Ray ray = cam.pixelRay(x, y);
            double t0 = 0, t1 = 1e300;
            for (int a = 0; a < 3; ++a) {
                if (ray.dir[a] == 0) {
                    if (ray.origin[a] < lo[a] || ray.origin[a] > hi[a])
                        t1 = -1;
                    continue;
                }
                double ta = (lo[a] - ray.origin[a]) / ray.dir[a];
                double tb = (hi[a] - ray.origin[a]) / ray.dir[a];
                if (ta > tb)
                    std::swap(ta, tb);
                t0 = std::max(t0, ta);
                t1 = std::min(t1, tb);
            }
            if (t1 <= t0)
                continue;
            ++hits;
            double tau = 0;
            for (double t = t0 + 0.5 * dt; t < t1; t += dt)
                tau += s.tf(s.grid.sampleWorld(ray.origin + t * ray.dir)).sigma * dt;
            const double a = 1 - std::exp(-tau);
            visible += a > 0.05;
            solid += a > 0.99;
        }
    if (hits == 0)
        return {};
    return {double(visible) / hits, double(solid) / hits};
}

} // namespace

TEST_CASE("a scene parses with the schema's values and defaults", "[io][scene]") {
    const fs::path p = writeScene(baseScene().dump(), "ramp-demo.json");
    const Scene s = dvrx::loadScene(p);
    CHECK(s.name == "ramp-demo");
    CHECK(s.path == p);
    CHECK(s.grid.dims() == glm::ivec3(4, 5, 6));
    CHECK(s.grid.value(3, 0, 0) == 6.0f);
    CHECK(s.width == 32);
    CHECK(s.height == 24);
    CHECK(s.render.threshold == 0.06);
    CHECK(s.compareA == "proj-gouraud");
    CHECK(s.compareB == "ray-face-data");
    CHECK(s.render.step == 0.0);
    REQUIRE(std::holds_alternative<dvrx::OrbitView>(s.camera.view));
    CHECK(std::get<dvrx::OrbitView>(s.camera.view).azimuth == 30);
    CHECK(s.tf.points().size() == 2);
    CHECK(s.json == baseScene());

    // Everything optional left out: 256², threshold 0.06, orbit 0/0/0/1, orthographic.
    json minimal = {{"volume", {{"generator", "constant"}}},
                    {"transfer_function", {{"points", {{0, 1, 1, 1, 1}}}}},
                    {"name", "tiny"},
                    {"description", "one constant"},
                    {"step", 0.25}};
    const Scene m = dvrx::parseScene(minimal, "");
    CHECK(m.name == "tiny");
    CHECK(m.width == 256);
    CHECK(m.height == 256);
    CHECK(m.render.threshold == 0.06);
    CHECK(m.camera.projection == dvrx::Projection::Orthographic);
    CHECK(m.render.step == 0.25);
    const dvrx::Camera cam = m.makeCamera();
    // Azimuth 0, elevation 0 looks along −z.
    CHECK(cam.forward().z == Approx(-1.0));
}

TEST_CASE("unknown keys are rejected with their full dotted name", "[io][scene]") {
    struct Case {
        json::json_pointer where;
        const char* key;
        const char* field;
    };
    const Case cases[] = {
        {json::json_pointer(""), "colour", "colour"},
        {json::json_pointer("/volume"), "spacings", "volume.spacings"},
        {json::json_pointer("/volume/params"), "slop", "volume.params.slop"},
        {json::json_pointer("/camera"), "fov", "camera.fov"},
        {json::json_pointer("/image"), "depth", "image.depth"},
        {json::json_pointer("/transfer_function"), "gamma", "transfer_function.gamma"},
        {json::json_pointer("/compare"), "c", "compare.c"},
    };
    for (const auto& c : cases) {
        INFO(c.field);
        json s = baseScene();
        s[c.where][c.key] = 1;
        const InputError e = sceneError(s);
        CHECK(e.field() == c.field);
        CHECK(e.value() == "1");
    }
    json sub = baseScene();
    sub["volume"]["subvolume"] = {{"dims", {2, 2, 2}}, {"size", 3}};
    CHECK(sceneError(sub).field() == "volume.subvolume.size");
}

TEST_CASE("malformed JSON names the file and the line", "[io][scene]") {
    const fs::path p = writeScene("{\n  \"volume\": {\"generator\": \"constant\"},\n  oops\n}");
    const InputError e = catchInputError([&] { dvrx::loadScene(p); });
    CHECK(e.file() == p.string());
    CHECK(e.field().empty());
    CHECK(e.value().empty());
    CHECK_THAT(e.reason(), Catch::Contains("malformed JSON"));
    CHECK_THAT(e.reason(), Catch::Contains("line 3"));

    const fs::path notObject = writeScene("[1, 2]");
    const InputError e2 = catchInputError([&] { dvrx::loadScene(notObject); });
    CHECK(e2.file() == notObject.string());
    CHECK(e2.value() == "[1,2]");
}

TEST_CASE("wrong types name the field and the value", "[io][scene]") {
    json a = baseScene();
    a["image"]["width"] = "256";
    InputError e = sceneError(a);
    CHECK(e.field() == "image.width");
    CHECK(e.value() == "\"256\"");

    json b = baseScene();
    b["volume"]["dims"] = {4, "a", 4};
    e = sceneError(b);
    CHECK(e.field() == "volume.dims[1]");
    CHECK(e.value() == "\"a\"");

    json c = baseScene();
    c["threshold"] = true;
    e = sceneError(c);
    CHECK(e.field() == "threshold");
    CHECK(e.value() == "true");

    json d = baseScene();
    d["camera"] = "front";
    CHECK(sceneError(d).field() == "camera");

    json f = baseScene();
    f["transfer_function"]["points"][1] = {10, 1, 1, 1};
    CHECK(sceneError(f).field() == "transfer_function.points[1]");

    json g = baseScene();
    g["image"]["height"] = 24.5;
    CHECK(sceneError(g).field() == "image.height");

    json h = baseScene();
    h["volume"]["params"]["slope"] = "steep";
    e = sceneError(h);
    CHECK(e.field() == "volume.params.slope");
    CHECK(e.value() == "\"steep\"");

    json k = baseScene();
    k["volume"]["dims"] = {4, 1, 4};
    e = sceneError(k);
    CHECK(e.field() == "volume.dims[1]");
    CHECK(e.value() == "1");
}

TEST_CASE("zero or too large image sizes are rejected", "[io][scene]") {
    json a = baseScene();
    a["image"]["width"] = 0;
    InputError e = sceneError(a);
    CHECK(e.field() == "image.width");
    CHECK(e.value() == "0");

    json b = baseScene();
    b["image"]["height"] = -3;
    CHECK(sceneError(b).field() == "image.height");

    dvrx::SceneOverrides o;
    o.limits.maxPixels = 100;
    e = sceneError(baseScene(), o);
    CHECK(e.field() == "image");
    CHECK(e.value() == "32x24");
}

TEST_CASE("threshold must lie in the interval from 0 (open) to 1 (closed)", "[io][scene]") {
    for (double t : {0.0, 1.5, -0.1}) {
        json s = baseScene();
        s["threshold"] = t;
        const InputError e = sceneError(s);
        CHECK(e.field() == "threshold");
        CHECK(e.value() == (t == 0.0 ? "0" : t == 1.5 ? "1.5" : "-0.10000000000000001"));
    }
    json one = baseScene();
    one["threshold"] = 1.0;
    CHECK(dvrx::parseScene(one, "").render.threshold == 1.0);

    CHECK_NOTHROW(dvrx::validateThreshold(1e-9, "f", "threshold"));
    const InputError e = catchInputError([] { dvrx::validateThreshold(NAN, "f", "x"); });
    CHECK(e.file() == "f");
    CHECK(e.field() == "x");
}

TEST_CASE("bad transfer functions name the control point", "[io][scene]") {
    json unsorted = baseScene();
    unsorted["transfer_function"]["points"] = {{5, 0, 0, 0, 0}, {1, 1, 1, 1, 1}};
    InputError e = sceneError(unsorted);
    CHECK(e.field() == "transfer_function.points[1]");
    CHECK(e.value() == "1");

    json negative = baseScene();
    negative["transfer_function"]["points"] = {{0, 0, 0, 0, -1}, {1, 1, 1, 1, 1}};
    e = sceneError(negative);
    CHECK(e.field() == "transfer_function.points[0]");
    CHECK(e.value() == "-1");

    json empty = baseScene();
    empty["transfer_function"]["points"] = json::array();
    CHECK(sceneError(empty).field() == "transfer_function.points");

    json both = baseScene();
    both["transfer_function"]["alpha_points"] = {{0, 0, 0, 0, 0}};
    CHECK(sceneError(both).field() == "transfer_function");

    json stray = baseScene();
    stray["transfer_function"]["unit_distance"] = 2;
    CHECK(sceneError(stray).field() == "transfer_function.unit_distance");

    json missing = baseScene();
    missing.erase("transfer_function");
    CHECK(sceneError(missing).field() == "transfer_function");

    json badDistance = baseScene();
    badDistance["transfer_function"] = {{"alpha_points", {{0, 0, 0, 0, 0.5}}},
                                        {"unit_distance", 0}};
    CHECK(sceneError(badDistance).field() == "transfer_function.unit_distance");

    json badAlpha = baseScene();
    badAlpha["transfer_function"] = {{"alpha_points", {{0, 0, 0, 0, 1.5}}}};
    CHECK(sceneError(badAlpha).field() == "transfer_function.alpha_points[0]");
}

TEST_CASE("alpha points and presets build the documented sigma", "[io][scene]") {
    json s = baseScene();
    s["transfer_function"] = {{"alpha_points", {{0, 1, 0, 0, 0.0}, {10, 0, 1, 0, 0.5}}},
                              {"unit_distance", 2.0}};
    const Scene a = dvrx::parseScene(s, "");
    REQUIRE(a.tf.points().size() == 2);
    CHECK(a.tf.points()[1].sigma == Approx(-std::log(0.5) / 2.0));
    CHECK(a.tf(5.0).sigma == Approx(-std::log(0.5) / 4.0));

    s["transfer_function"] = {{"preset", "grey-ramp"}};
    const Scene p = dvrx::parseScene(s, "");
    const auto [lo, hi] = p.grid.valueRange();
    CHECK(p.tf.points().front().v == lo);
    CHECK(p.tf.points().back().v == hi);
    const double diagonal = glm::length(p.grid.boundsUpper() - p.grid.boundsLower());
    CHECK(p.tf.maxSigma(lo, hi) == Approx(4.0 / diagonal));

    s["transfer_function"] = {{"preset", "hot"}, {"range", {2, 4}}, {"sigma_max", 3}};
    const Scene q = dvrx::parseScene(s, "");
    CHECK(q.tf.points().back().v == 4.0);
    CHECK(q.tf.maxSigma(0, 10) == 3.0);

    s["transfer_function"] = {{"preset", "plasma"}};
    const InputError e = catchInputError([&] { dvrx::parseScene(s, "x.json"); });
    CHECK(e.field() == "transfer_function.preset");
    CHECK(e.file() == "x.json");
}

TEST_CASE("camera: degenerate, mixed forms, explicit defaults", "[io][scene]") {
    json degenerate = baseScene();
    degenerate["camera"] = {{"eye", {0, 0, 5}}, {"center", {0, 0, 0}}, {"up", {0, 0, 1}}};
    InputError e = sceneError(degenerate);
    CHECK(e.field() == "camera.up");
    CHECK(e.value() == "[0, 0, 1]");

    json same = baseScene();
    same["camera"] = {{"eye", {1, 1, 1}}, {"center", {1, 1, 1}}};
    CHECK(sceneError(same).field() == "camera.center");

    json mixed = baseScene();
    mixed["camera"]["eye"] = {0, 0, 5};
    e = sceneError(mixed);
    CHECK(e.field() == "camera.eye");
    CHECK(e.value() == "[0,0,5]");

    json orbitFov = baseScene();
    orbitFov["camera"]["fov_y"] = 45;
    CHECK(sceneError(orbitFov).field() == "camera.fov_y");

    json noCenter = baseScene();
    noCenter["camera"] = {{"eye", {0, 0, 5}}};
    CHECK(sceneError(noCenter).field() == "camera.center");

    json orthoFov = baseScene();
    orthoFov["camera"] = {{"eye", {0, 0, 5}}, {"center", {0, 0, 0}}, {"fov_y", 40}};
    CHECK(sceneError(orthoFov).field() == "camera.fov_y");

    json perspWidth = baseScene();
    perspWidth["camera"] = {
        {"projection", "perspective"}, {"eye", {0, 0, 5}}, {"center", {0, 0, 0}}, {"width", 3}};
    CHECK(sceneError(perspWidth).field() == "camera.width");

    json badProjection = baseScene();
    badProjection["camera"]["projection"] = "fisheye";
    e = sceneError(badProjection);
    CHECK(e.field() == "camera.projection");
    CHECK(e.value() == "fisheye");

    json zoom = baseScene();
    zoom["camera"]["zoom"] = 0;
    CHECK(sceneError(zoom).field() == "camera.zoom");

    // Explicit orthographic without width: the box diagonal, like the orbit form at zoom 1.
    json ex = baseScene();
    ex["camera"] = {{"eye", {1.5, 2, 20}}, {"center", {1.5, 2, 2.5}}};
    const Scene s = dvrx::parseScene(ex, "");
    const dvrx::Camera cam = s.makeCamera();
    CHECK(cam.viewWidth() == Approx(glm::length(glm::dvec3(3, 4, 5))));
    CHECK(cam.up().y == Approx(1.0));

    json persp = baseScene();
    persp["camera"] = {{"projection", "perspective"},
                       {"eye", {1.5, 2, 20}},
                       {"center", {1.5, 2, 2.5}},
                       {"fov_y", 40}};
    CHECK(dvrx::parseScene(persp, "").makeCamera().fovYDeg() == 40.0);
}

TEST_CASE("volume: file and generator, compare names", "[io][scene]") {
    json both = baseScene();
    both["volume"]["file"] = "data.raw";
    InputError e = sceneError(both);
    CHECK(e.field() == "volume.generator");

    json neither = baseScene();
    neither["volume"] = {{"dims", {4, 4, 4}}};
    CHECK(sceneError(neither).field() == "volume");

    json unknownGenerator = baseScene();
    unknownGenerator["volume"]["generator"] = "torus";
    e = sceneError(unknownGenerator);
    CHECK(e.field() == "volume.generator");
    CHECK(e.value() == "torus");

    json dtypeOnGenerator = baseScene();
    dtypeOnGenerator["volume"]["dtype"] = "uint8";
    CHECK(sceneError(dtypeOnGenerator).field() == "volume.dtype");

    json algo = baseScene();
    algo["compare"]["b"] = "ray-magic";
    e = sceneError(algo);
    CHECK(e.field() == "compare.b");
    CHECK(e.value() == "ray-magic");

    json step = baseScene();
    step["step"] = 0;
    CHECK(sceneError(step).field() == "step");

    dvrx::SceneOverrides o;
    o.limits.maxVoxels = 100;
    e = sceneError(baseScene(), o);
    CHECK(e.field() == "volume.dims");
}

TEST_CASE("scene paths that are directories or missing", "[io][scene]") {
    const fs::path dir = dvrx::test::scratchDir("scene-dir");
    InputError e = catchInputError([&] { dvrx::loadScene(dir); });
    CHECK(e.file() == dir.string());
    CHECK_THAT(e.reason(), Catch::Contains("directory"));

    const fs::path missing = dir / "nope.json";
    e = catchInputError([&] { dvrx::loadScene(missing); });
    CHECK(e.file() == missing.string());
    CHECK_THAT(e.reason(), Catch::Contains("not found"));
}

TEST_CASE("relative volume paths are resolved against the scene folder", "[io][scene]") {
    const fs::path root = dvrx::test::scratchDir("scene-rel");
    fs::create_directories(root / "scenes");
    fs::create_directories(root / "data");
    std::vector<uint8_t> bytes(4 * 3 * 2);
    for (size_t n = 0; n < bytes.size(); ++n)
        bytes[n] = uint8_t(10 * n);
    {
        std::ofstream f(root / "data" / "v.raw", std::ios::binary);
        f.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    }
    json s = baseScene();
    s["volume"] = {{"file", "../data/v.raw"},
                   {"dims", {4, 3, 2}},
                   {"dtype", "uint8"},
                   {"spacing", {1, 2, 3}},
                   {"origin", {5, 6, 7}}};
    const fs::path scenePath = root / "scenes" / "rel.json";
    dvrx::test::writeText(scenePath, s.dump());
    // The working directory is elsewhere; only the scene's folder makes the path resolve.
    const Scene scene = dvrx::loadScene(scenePath);
    REQUIRE(scene.grid.dims() == glm::ivec3(4, 3, 2));
    CHECK(scene.grid.value(3, 2, 1) == 230.0f);
    CHECK(scene.grid.spacing() == glm::dvec3(1, 2, 3));
    CHECK(scene.grid.origin() == glm::dvec3(5, 6, 7));

    // --nan-as is recorded for a file volume.
    dvrx::SceneOverrides on;
    on.nanAs = -1.0;
    CHECK(dvrx::loadScene(scenePath, on).json["volume"]["nan_as"] == -1.0);

    // A missing volume file: the scene's volume.file names it, with the folders searched
    // (SPEC §9; tests/io_data_path_test.cpp).
    s["volume"]["file"] = "../data/absent.raw";
    dvrx::test::writeText(scenePath, s.dump());
    const InputError e = catchInputError([&] { dvrx::loadScene(scenePath); });
    CHECK(e.file() == scenePath.string());
    CHECK(e.field() == "volume.file");
    CHECK(e.value() == "../data/absent.raw");
    CHECK_THAT(e.reason(), Catch::Contains((root / "scenes").string()));
}

TEST_CASE("overrides apply after parsing and show in Scene::json", "[io][scene]") {
    const fs::path p = writeScene(baseScene().dump());
    dvrx::SceneOverrides o;
    o.width = 64;
    o.height = 48;
    o.threshold = 0.5;
    o.view = dvrx::OrbitView{90, -10, 5, 7};
    o.projection = dvrx::Projection::Perspective;
    o.nanAs = 0.0; // a generator has no NaNs: not recorded
    const Scene s = dvrx::loadScene(p, o);
    CHECK(s.width == 64);
    CHECK(s.height == 48);
    CHECK(s.render.threshold == 0.5);
    CHECK(s.camera.projection == dvrx::Projection::Perspective);
    REQUIRE(std::holds_alternative<dvrx::OrbitView>(s.camera.view));
    const auto v = std::get<dvrx::OrbitView>(s.camera.view);
    CHECK(v.azimuth == 90);
    CHECK(v.elevation == -10);
    CHECK(v.roll == 5);
    CHECK(v.zoom == 1); // --view keeps the scene's zoom

    CHECK(s.json["image"]["width"] == 64);
    CHECK(s.json["image"]["height"] == 48);
    CHECK(s.json["threshold"] == 0.5);
    CHECK(s.json["camera"]["azimuth"] == 90);
    CHECK(s.json["camera"]["projection"] == "perspective");
    CHECK(!s.json["volume"].contains("nan_as"));

    // The recorded scene reproduces the run.
    const Scene again = dvrx::parseScene(s.json, p);
    CHECK(again.width == 64);
    CHECK(again.render.threshold == 0.5);
    CHECK(again.makeCamera().eye() == s.makeCamera().eye());

    // --view on an explicit camera switches to the orbit form.
    json ex = baseScene();
    ex["camera"] = {{"eye", {1.5, 2, 20}}, {"center", {1.5, 2, 2.5}}, {"width", 3}};
    dvrx::SceneOverrides ov;
    ov.view = dvrx::OrbitView{0, 90, 0, 1};
    const Scene sv = dvrx::parseScene(ex, "", ov);
    CHECK(std::holds_alternative<dvrx::OrbitView>(sv.camera.view));
    CHECK(!sv.json["camera"].contains("eye"));
    CHECK(!sv.json["camera"].contains("width"));

    // A projection override on an explicit orthographic camera drops its width.
    dvrx::SceneOverrides op;
    op.projection = dvrx::Projection::Perspective;
    const Scene sp = dvrx::parseScene(ex, "", op);
    CHECK(!sp.json["camera"].contains("width"));
    CHECK(sp.makeCamera().fovYDeg() == 30.0);

    // Bad override values name the option.
    dvrx::SceneOverrides bad;
    bad.threshold = 2.0;
    InputError e = catchInputError([&] { dvrx::loadScene(p, bad); });
    CHECK(e.field() == "--threshold");
    CHECK(e.value() == "2");
    dvrx::SceneOverrides zero;
    zero.width = 0;
    e = catchInputError([&] { dvrx::loadScene(p, zero); });
    CHECK(e.field() == "--size");
}

TEST_CASE("every scene in scenes/ parses and shows something", "[io][scene]") {
    const fs::path dir = dvrx::test::sourceDir() / "scenes";
    REQUIRE(fs::is_directory(dir));
    int parsed = 0, skipped = 0;
    for (const auto& entry : fs::directory_iterator(dir)) {
        if (entry.path().extension() != ".json")
            continue;
        INFO(entry.path().string());
        const json j = json::parse(dvrx::test::readText(entry.path()));
        if (j["volume"].contains("file")) {
            const std::string file = j["volume"]["file"].get<std::string>();
            if (!dvrx::findDataFile(file, entry.path())) {
                WARN("skipped " << entry.path().filename().string() << ": " << file
                                << " is in no data folder");
                ++skipped;
                continue;
            }
        }
        const Scene s = dvrx::loadScene(entry.path());
        ++parsed;
        CHECK(s.grid.dims().x >= 2);
        CHECK(s.grid.dims().y >= 2);
        CHECK(s.grid.dims().z >= 2);
        CHECK(s.grid.vertexCount() <= int64_t(1) << 25);
        CHECK(s.width * s.height <= 1024 * 1024);
        const auto [lo, hi] = s.grid.valueRange();
        CHECK(s.tf.maxSigma(lo, hi) > 0);
        CHECK_NOTHROW(s.makeCamera());
        // Neither empty nor a solid block: some rays through the box show something, and not
        // every ray is opaque.
        const Coverage c = coverage(s, 24);
        INFO("visible " << c.visible << ", solid " << c.solid);
        CHECK(c.visible > 0.05);
        CHECK(c.solid < 0.95);
    }
    CHECK(parsed + skipped >= 22);
    CHECK(parsed >= 4); // the generator scenes never need ../shared/data
}

TEST_CASE("the paper's figure scenes say what the paper says", "[io][scene]") {
    const fs::path dir = dvrx::test::sourceDir() / "scenes";
    const json f1 = json::parse(dvrx::test::readText(dir / "paper-fig6-1.json"));
    CHECK(f1["volume"]["generator"] == "corners3");
    CHECK(f1["threshold"] == 0.06);
    CHECK(f1["compare"]["a"] == "proj-gouraud");
    CHECK(f1["compare"]["b"] == "ray-face-data");
    const Scene s1 = dvrx::loadScene(dir / "paper-fig6-1.json");
    CHECK(s1.tf(0.0).sigma >= 1.0); // value 0: opaque white
    CHECK(s1.tf(0.0).r == 1.0);
    CHECK(s1.tf(1.0).sigma == 0.0); // value 1: transparent

    const json f2 = json::parse(dvrx::test::readText(dir / "paper-fig6-2.json"));
    CHECK(f2["threshold"] == 0.11);
    CHECK(f2["compare"]["a"] == "ray-face-data");
    CHECK(f2["compare"]["b"] == "ray-face-color");

    const json f3 = json::parse(dvrx::test::readText(dir / "paper-fig6-3.json"));
    CHECK(f3["threshold"] == 0.2);
    CHECK(f3["volume"]["subvolume"]["dims"] == json::array({64, 128, 56}));
    if (!dvrx::test::haveSharedData()) {
        WARN("../shared/data absent: figure 6.2 and 6.3 scenes not loaded");
        return;
    }
    const Scene s2 = dvrx::loadScene(dir / "paper-fig6-2.json");
    CHECK(s2.grid.dims() == glm::ivec3(64));
    const Scene s3 = dvrx::loadScene(dir / "paper-fig6-3.json");
    CHECK(s3.grid.dims() == glm::ivec3(64, 128, 56));
    // The data contains air mapped to totally transparent cells.
    CHECK(s3.tf(0.0).sigma == 0.0);
}

TEST_CASE("the example in scenes/README.md parses", "[io][scene]") {
    const fs::path readme = dvrx::test::sourceDir() / "scenes" / "README.md";
    const std::string text = dvrx::test::readText(readme);
    const auto heading = text.find("## Example");
    REQUIRE(heading != std::string::npos);
    const auto begin = text.find("```json\n", heading);
    const auto end = text.find("```", begin + 8);
    REQUIRE(end != std::string::npos);
    const json example = json::parse(text.substr(begin + 8, end - begin - 8));
    if (!dvrx::test::haveSharedData()) {
        WARN("../shared/data absent: README example not loaded");
        return;
    }
    // Paths in it are relative to the scenes folder, like those of a scene file there.
    const Scene s = dvrx::parseScene(example, readme);
    CHECK(s.grid.dims() == glm::ivec3(32, 64, 64));
    CHECK(s.camera.projection == dvrx::Projection::Perspective);
    CHECK(s.makeCamera().fovYDeg() == 25.0);
    CHECK(s.render.step == 0.5);
}
