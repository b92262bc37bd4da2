// VTK's camera and transfer function in dvrx's terms (SPEC §11, scenes/README.md "vtk_camera",
// "vtk_transfer_function"; `dvrx judge --from-vtk`): the converted camera gives the rays of the
// equivalent explicit camera and of SPEC §3's closed forms, the converted TF the hand-computed
// control points, and every bad input names its file, field and value.

#include <catch2/catch.hpp>

#include <cmath>

#include <nlohmann/json.hpp>

#include "core/camera.h"
#include "core/error.h"
#include "io/scene.h"
#include "tests/catch_support.h"
#include "tests/test_support.h"

namespace fs = std::filesystem;
using Catch::Matchers::WithinAbs;
using dvrx::InputError;
using dvrx::Scene;
using dvrx::test::catchInputError;
using nlohmann::json;

namespace {

json baseScene() {
    return json::parse(R"({
      "volume": {"generator": "ramp", "dims": [4, 5, 6], "params": {"slope": 2}},
      "transfer_function": {"points": [[0, 0, 0, 0, 0], [10, 1, 1, 1, 0.5]]},
      "image": {"width": 40, "height": 24}
    })");
}

Scene parse(const json& j, const dvrx::SceneOverrides& o = {}) {
    return dvrx::parseScene(j, "vtk-scene.json", o);
}

/// The error parsing `j` raises; it names the scene.
InputError sceneError(const json& j, const dvrx::SceneOverrides& o = {}) {
    const InputError e = catchInputError([&] { parse(j, o); });
    INFO(e.message());
    CHECK(e.file() == "vtk-scene.json");
    return e;
}

void checkSameRays(const dvrx::Camera& a, const dvrx::Camera& b) {
    REQUIRE(a.imageWidth() == b.imageWidth());
    REQUIRE(a.imageHeight() == b.imageHeight());
    const int w = a.imageWidth(), h = a.imageHeight();
    for (const auto& [x, y] : {std::pair{0, 0}, {w - 1, 0}, {0, h - 1}, {w - 1, h - 1}}) {
        INFO("pixel " << x << "," << y);
        const dvrx::Ray ra = a.pixelRay(x, y), rb = b.pixelRay(x, y);
        for (int k = 0; k < 3; ++k) {
            CHECK_THAT(ra.origin[k], WithinAbs(rb.origin[k], 1e-12));
            CHECK_THAT(ra.dir[k], WithinAbs(rb.dir[k], 1e-12));
        }
    }
}

const glm::dvec3 kPosition{1.0, 2.0, 10.0}, kFocal{1.5, 2.0, 0.0}, kUp{0.0, 1.0, 0.1};

json vtkCamera() {
    return {{"position", {1.0, 2.0, 10.0}},
            {"focal_point", {1.5, 2.0, 0.0}},
            {"view_up", {0.0, 1.0, 0.1}}};
}

} // namespace

TEST_CASE("vtk_camera parallel: the explicit camera of width 2 parallel_scale W/H", "[io][vtk]") {
    json j = baseScene();
    j["vtk_camera"] = vtkCamera();
    j["vtk_camera"]["parallel_projection"] = true;
    j["vtk_camera"]["parallel_scale"] = 3.0;
    j["vtk_camera"]["view_angle"] = 45.0; // carried by every VTK camera; unused here
    const Scene s = parse(j);
    CHECK(s.camera.projection == dvrx::Projection::Orthographic);
    const dvrx::Camera cam = s.makeCamera();

    dvrx::ExplicitView v;
    v.eye = kPosition;
    v.center = kFocal;
    v.up = kUp;
    v.width = 2.0 * 3.0 * 40.0 / 24.0;
    checkSameRays(cam, dvrx::Camera::fromExplicit(dvrx::Projection::Orthographic, v, 40, 24));

    // Closed form: parallel_scale is half the view height. The centres of the top and bottom
    // rows lie (H − 1)/H of the height 2·3 apart along the true up, the outer columns (W − 1)/W
    // of the width 2·3·W/H apart along the right vector.
    const glm::dvec3 top = cam.pixelRay(0, 0).origin, bottom = cam.pixelRay(0, 23).origin;
    const glm::dvec3 right = cam.pixelRay(39, 0).origin;
    CHECK_THAT(glm::dot(top - bottom, cam.up()), WithinAbs(6.0 * 23.0 / 24.0, 1e-12));
    CHECK_THAT(glm::length(top - bottom), WithinAbs(6.0 * 23.0 / 24.0, 1e-12));
    CHECK_THAT(glm::dot(right - top, cam.right()), WithinAbs(10.0 * 39.0 / 40.0, 1e-12));
    // The rays run from the position towards the focal point.
    CHECK_THAT(glm::dot(cam.forward(), glm::normalize(kFocal - kPosition)), WithinAbs(1.0, 1e-15));

    SECTION("--size keeps the parallel scale: the view height stays 2 parallel_scale") {
        dvrx::SceneOverrides o;
        o.width = 10;
        o.height = 30;
        const dvrx::Camera c = parse(j, o).makeCamera();
        CHECK_THAT(c.viewWidth(), WithinAbs(2.0 * 3.0 * 10.0 / 30.0, 1e-12));
        CHECK_THAT(c.viewHeight(), WithinAbs(6.0, 1e-12));
    }
}

TEST_CASE("vtk_camera perspective: fov_y is VTK's vertical view angle", "[io][vtk]") {
    json j = baseScene();
    j["vtk_camera"] = vtkCamera();
    j["vtk_camera"]["parallel_projection"] = false;
    j["vtk_camera"]["view_angle"] = 40.0;
    j["vtk_camera"]["parallel_scale"] = 7.0; // unused here
    const Scene s = parse(j);
    CHECK(s.camera.projection == dvrx::Projection::Perspective);
    const dvrx::Camera cam = s.makeCamera();

    dvrx::ExplicitView v;
    v.eye = kPosition;
    v.center = kFocal;
    v.up = kUp;
    v.fovYDeg = 40.0;
    checkSameRays(cam, dvrx::Camera::fromExplicit(dvrx::Projection::Perspective, v, 40, 24));

    // Closed form of SPEC §3: the top row's ray climbs (1 − 1/H)·tan(φ/2) per unit forward.
    const dvrx::Ray r = cam.pixelRay(20, 0);
    const double t = std::tan(20.0 * M_PI / 180.0);
    CHECK_THAT(glm::dot(r.dir, cam.up()) / glm::dot(r.dir, cam.forward()),
               WithinAbs((1.0 - 1.0 / 24.0) * t, 1e-12));
    CHECK(r.origin == kPosition);
}

TEST_CASE("vtk_camera defaults: VTK's perspective, 30 degrees, view_up +y", "[io][vtk]") {
    auto projectionOf = [](json cam) {
        json j = baseScene();
        j["vtk_camera"] = cam;
        return parse(j);
    };
    json cam = {{"position", {0, 0, 10}}, {"focal_point", {0, 0, 0}}};
    const Scene plain = projectionOf(cam);
    CHECK(plain.camera.projection == dvrx::Projection::Perspective);
    const auto& v = std::get<dvrx::ExplicitView>(plain.camera.view);
    CHECK(v.fovYDeg == 30.0);
    CHECK(v.up == glm::dvec3(0, 1, 0));

    cam["parallel_scale"] = 2.0; // alone: parallel
    const Scene ortho = projectionOf(cam);
    CHECK(ortho.camera.projection == dvrx::Projection::Orthographic);
    CHECK_THAT(std::get<dvrx::ExplicitView>(ortho.camera.view).width,
               WithinAbs(2.0 * 2.0 * 40.0 / 24.0, 1e-12));

    cam["view_angle"] = 50.0; // both, no parallel_projection: VTK's default, perspective
    const Scene both = projectionOf(cam);
    CHECK(both.camera.projection == dvrx::Projection::Perspective);
    CHECK(std::get<dvrx::ExplicitView>(both.camera.view).fovYDeg == 50.0);

    SECTION("--view switches to the orbit form; --projection sets parallel_projection") {
        json j = baseScene();
        j["vtk_camera"] = cam;
        dvrx::SceneOverrides o;
        o.view = dvrx::OrbitView{30, 20, 0, 1};
        const Scene orbit = parse(j, o);
        CHECK(std::holds_alternative<dvrx::OrbitView>(orbit.camera.view));
        CHECK_FALSE(orbit.json.contains("vtk_camera"));
        dvrx::SceneOverrides p;
        p.projection = dvrx::Projection::Orthographic;
        const Scene par = parse(j, p);
        CHECK(par.camera.projection == dvrx::Projection::Orthographic);
        CHECK(par.json["vtk_camera"]["parallel_projection"] == true);
        CHECK_THAT(std::get<dvrx::ExplicitView>(par.camera.view).width,
                   WithinAbs(2.0 * 2.0 * 40.0 / 24.0, 1e-12));
    }
}

TEST_CASE("vtk_transfer_function: union of the nodes, sigma = -ln(1 - alpha)/d per point",
          "[io][vtk]") {
    json j = baseScene();
    j.erase("transfer_function");
    j["vtk_transfer_function"] = {{"color", {{0, 1, 0, 0}, {4, 0, 1, 0}, {8, 0, 0, 1}}},
                                  {"opacity", {{2, 0.0}, {6, 0.75}}},
                                  {"scalar_opacity_unit_distance", 0.5}};
    const Scene s = parse(j);
    // By hand: the node values 0, 2, 4, 6, 8; colour linear between its nodes; α 0 below 2,
    // linear to 0.75 at 6, constant above; σ = −ln(1 − α)/0.5.
    struct Want {
        double v, r, g, b, sigma;
    };
    const Want want[] = {{0, 1, 0, 0, 0},
                         {2, 0.5, 0.5, 0, 0},
                         {4, 0, 1, 0, -2.0 * std::log(1.0 - 0.375)},
                         {6, 0, 0.5, 0.5, -2.0 * std::log(0.25)},
                         {8, 0, 0, 1, -2.0 * std::log(0.25)}};
    const auto& p = s.tf.points();
    REQUIRE(p.size() == 5);
    for (size_t i = 0; i < 5; ++i) {
        INFO("point " << i);
        CHECK(p[i].v == want[i].v);
        CHECK_THAT(p[i].r, WithinAbs(want[i].r, 1e-15));
        CHECK_THAT(p[i].g, WithinAbs(want[i].g, 1e-15));
        CHECK_THAT(p[i].b, WithinAbs(want[i].b, 1e-15));
        CHECK_THAT(p[i].sigma, WithinAbs(want[i].sigma, 1e-14));
    }
    CHECK_THAT(want[2].sigma, WithinAbs(0.9400072584914712, 1e-15)); // −2 ln 0.625
    // Between control points σ (not α) is linear (SPEC §2), and outside it is constant.
    CHECK_THAT(s.tf(5.0).sigma, WithinAbs(0.5 * (want[2].sigma + want[3].sigma), 1e-14));
    CHECK_THAT(s.tf(-3.0).r, WithinAbs(1.0, 1e-15));
    CHECK_THAT(s.tf(100.0).sigma, WithinAbs(want[4].sigma, 1e-14));

    SECTION("alpha = 1 is clamped to 1 - 1e-12, as alpha_points are") {
        j["vtk_transfer_function"]["opacity"] = {{0, 1.0}};
        const Scene one = parse(j);
        CHECK_THAT(one.tf.points()[0].sigma, WithinAbs(-std::log(1e-12) / 0.5, 1e-3));
    }
    SECTION("the default unit distance is VTK's 1") {
        j["vtk_transfer_function"].erase("scalar_opacity_unit_distance");
        CHECK_THAT(parse(j).tf.points()[3].sigma, WithinAbs(-std::log(0.25), 1e-14));
    }
}

TEST_CASE("vtk_camera and vtk_transfer_function: bad input names the field and value",
          "[io][vtk]") {
    struct Case {
        const char* what;
        std::function<void(json&)> edit;
        std::string field;
        std::string value;
    };
    auto withTf = [](json& j) {
        j.erase("transfer_function");
        j["vtk_transfer_function"] = {{"color", {{0, 1, 1, 1}, {1, 1, 1, 1}}},
                                      {"opacity", {{0, 0.0}, {1, 0.5}}}};
    };
    auto withCam = [](json& j) { j["vtk_camera"] = vtkCamera(); };
    const std::vector<Case> cases = {
        {"both cameras",
         [&](json& j) {
             withCam(j);
             j["camera"] = {{"azimuth", 3}};
         },
         "vtk_camera", ""},
        {"both TFs",
         [&](json& j) {
             withTf(j);
             j["transfer_function"] = baseScene()["transfer_function"];
         },
         "vtk_transfer_function", ""},
        {"unknown camera key",
         [&](json& j) {
             withCam(j);
             j["vtk_camera"]["clipping_range"] = {1, 2};
         },
         "vtk_camera.clipping_range", "[1,2]"},
        {"no focal point",
         [&](json& j) {
             withCam(j);
             j["vtk_camera"].erase("focal_point");
         },
         "vtk_camera.focal_point", ""},
        {"parallel scale 0",
         [&](json& j) {
             withCam(j);
             j["vtk_camera"]["parallel_projection"] = true;
             j["vtk_camera"]["parallel_scale"] = 0;
         },
         "vtk_camera.parallel_scale", "0"},
        {"view angle 180",
         [&](json& j) {
             withCam(j);
             j["vtk_camera"]["view_angle"] = 180;
         },
         "vtk_camera.view_angle", "180"},
        {"parallel_projection not a bool",
         [&](json& j) {
             withCam(j);
             j["vtk_camera"]["parallel_projection"] = 1;
         },
         "vtk_camera.parallel_projection", "1"},
        {"view_up along the view",
         [&](json& j) {
             withCam(j);
             j["vtk_camera"]["view_up"] = {0.5, 0, -10};
         },
         "vtk_camera.view_up", ""},
        {"position = focal point",
         [&](json& j) {
             withCam(j);
             j["vtk_camera"]["focal_point"] = {1, 2, 10};
         },
         "vtk_camera.focal_point", ""},
        {"position not 3 numbers",
         [&](json& j) {
             withCam(j);
             j["vtk_camera"]["position"] = {1, 2};
         },
         "vtk_camera.position", "[1,2]"},
        {"opacity values not increasing",
         [&](json& j) {
             withTf(j);
             j["vtk_transfer_function"]["opacity"] = {{0, 0.0}, {0, 1.0}};
         },
         "vtk_transfer_function.opacity[1][0]", "0"},
        {"color values decreasing",
         [&](json& j) {
             withTf(j);
             j["vtk_transfer_function"]["color"] = {{1, 0, 0, 0}, {0, 1, 1, 1}};
         },
         "vtk_transfer_function.color[1][0]", "0"},
        {"alpha above 1",
         [&](json& j) {
             withTf(j);
             j["vtk_transfer_function"]["opacity"][1][1] = 1.25;
         },
         "vtk_transfer_function.opacity[1][1]", "1.25"},
        {"alpha below 0",
         [&](json& j) {
             withTf(j);
             j["vtk_transfer_function"]["opacity"][0][1] = -0.5;
         },
         "vtk_transfer_function.opacity[0][1]", "-0.5"},
        {"negative colour",
         [&](json& j) {
             withTf(j);
             j["vtk_transfer_function"]["color"][0][2] = -1;
         },
         "vtk_transfer_function.color[0][2]", "-1"},
        {"unit distance 0",
         [&](json& j) {
             withTf(j);
             j["vtk_transfer_function"]["scalar_opacity_unit_distance"] = 0;
         },
         "vtk_transfer_function.scalar_opacity_unit_distance", "0"},
        {"a colour node of 5 numbers",
         [&](json& j) {
             withTf(j);
             j["vtk_transfer_function"]["color"][1] = {1, 1, 1, 1, 1};
         },
         "vtk_transfer_function.color[1]", "[1,1,1,1,1]"},
        {"empty opacity",
         [&](json& j) {
             withTf(j);
             j["vtk_transfer_function"]["opacity"] = json::array();
         },
         "vtk_transfer_function.opacity", "[]"},
        {"no color",
         [&](json& j) {
             withTf(j);
             j["vtk_transfer_function"].erase("color");
         },
         "vtk_transfer_function.color", ""},
        {"a string value",
         [&](json& j) {
             withTf(j);
             j["vtk_transfer_function"]["opacity"][0][0] = "0";
         },
         "vtk_transfer_function.opacity[0][0]", "\"0\""},
        {"unknown TF key",
         [&](json& j) {
             withTf(j);
             j["vtk_transfer_function"]["gradient_opacity"] = 1;
         },
         "vtk_transfer_function.gradient_opacity", "1"},
    };
    for (const Case& c : cases) {
        INFO(c.what);
        json j = baseScene();
        c.edit(j);
        const InputError e = sceneError(j);
        CHECK(e.field() == c.field);
        if (!c.value.empty())
            CHECK(e.value() == c.value);
    }
}

TEST_CASE("applyVtkConventions: a --from-vtk file replaces camera, TF and image size",
          "[io][vtk]") {
    const fs::path dir = dvrx::test::scratchDir("vtk");
    const fs::path vtk = dir / "vtk.json";
    json conv = {
        {"camera", vtkCamera()},
        {"transfer_function", {{"color", {{0, 1, 1, 1}}}, {"opacity", {{0, 0.0}, {10, 0.5}}}}},
        {"image", {{"width", 30}, {"height", 20}}}};
    conv["camera"]["parallel_projection"] = true;
    conv["camera"]["parallel_scale"] = 2.5;
    dvrx::test::writeText(vtk, conv.dump());

    json scene = baseScene();
    scene["camera"] = {{"azimuth", 30}};
    const json out = dvrx::applyVtkConventions(scene, vtk);
    CHECK_FALSE(out.contains("camera"));
    CHECK_FALSE(out.contains("transfer_function"));
    CHECK(out["vtk_camera"] == conv["camera"]);
    CHECK(out["vtk_transfer_function"] == conv["transfer_function"]);
    CHECK(out["image"] == json({{"width", 30}, {"height", 20}}));
    CHECK(out["volume"] == scene["volume"]);

    const Scene s = parse(out);
    CHECK(s.width == 30);
    dvrx::ExplicitView v;
    v.eye = kPosition;
    v.center = kFocal;
    v.up = kUp;
    v.width = 2.0 * 2.5 * 30.0 / 20.0;
    checkSameRays(s.makeCamera(),
                  dvrx::Camera::fromExplicit(dvrx::Projection::Orthographic, v, 30, 20));
    CHECK_THAT(s.tf.points()[1].sigma, WithinAbs(std::log(2.0), 1e-15));

    SECTION("each part is optional") {
        dvrx::test::writeText(vtk, R"({"image": {"height": 12}})");
        const json only = dvrx::applyVtkConventions(scene, vtk);
        CHECK(only["camera"] == scene["camera"]);
        CHECK(only["transfer_function"] == scene["transfer_function"]);
        CHECK(only["image"] == json({{"width", 40}, {"height", 12}}));
    }
    SECTION("errors name vtk.json and its field") {
        auto errorOf = [&](const std::string& text) {
            dvrx::test::writeText(vtk, text);
            const InputError e = catchInputError([&] { dvrx::applyVtkConventions(scene, vtk); });
            INFO(e.message());
            CHECK(e.file() == vtk.string());
            return e;
        };
        json bad = conv;
        bad["camera"]["view_up"] = {0.05, 0, -1};
        CHECK(errorOf(bad.dump()).field() == "camera.view_up");
        bad = conv;
        bad["transfer_function"]["opacity"][1][1] = 2;
        CHECK(errorOf(bad.dump()).field() == "transfer_function.opacity[1][1]");
        bad = conv;
        bad["image"]["width"] = 0;
        CHECK(errorOf(bad.dump()).field() == "image.width");
        bad = conv;
        bad["lights"] = json::array();
        CHECK(errorOf(bad.dump()).field() == "lights");
        CHECK(errorOf("[1, 2]").reason().find("JSON object") != std::string::npos);
        CHECK(errorOf("{\"camera\": ").reason().find("malformed JSON") != std::string::npos);
        const InputError missing =
            catchInputError([&] { dvrx::applyVtkConventions(scene, dir / "none.json"); });
        CHECK(missing.reason() == "VTK conventions file not found");
    }
}

TEST_CASE("readSceneJson reads a scene file as loadScene does", "[io][vtk]") {
    const fs::path p = dvrx::test::scratchDir("vtk") / "s.json";
    dvrx::test::writeText(p, baseScene().dump());
    CHECK(dvrx::readSceneJson(p) == baseScene());
    const InputError e = catchInputError([&] { dvrx::readSceneJson(p.parent_path() / "x.json"); });
    CHECK(e.reason() == "scene file not found");
    dvrx::test::writeText(p, "{");
    CHECK(catchInputError([&] { dvrx::readSceneJson(p); }).reason().rfind("malformed JSON", 0) ==
          0);
}
