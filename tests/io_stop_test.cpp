// The scene's stopping condition (SPEC §6, §9): "stop": {"kind", "value"} with "threshold" its
// short form, the --stop / --threshold overrides, every bad value naming its field, and the
// reproduction attribute.

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "io/reproduction.h"
#include "io/scene.h"
#include "tests/catch_support.h"

using dvrx::InputError;
using dvrx::StopCondition;
using dvrx::StopKind;
using nlohmann::json;

namespace {

json stopBaseScene() {
    return json::parse(R"({
      "volume": {"generator": "ramp", "dims": [4, 5, 6], "params": {"slope": 2}},
      "transfer_function": {"points": [[0, 0, 0, 0, 0], [10, 1, 1, 1, 0.5]]},
      "image": {"width": 8, "height": 6}
    })");
}

InputError stopSceneError(const json& scene, const dvrx::SceneOverrides& o = {}) {
    const InputError e = dvrx::test::catchInputError([&] { dvrx::parseScene(scene, "s.json", o); });
    INFO(e.message());
    CHECK(e.file() == "s.json");
    return e;
}

} // namespace

TEST_CASE("scene stop: the long form, its short form and the default", "[io][scene][stop]") {
    json s = stopBaseScene();
    const dvrx::Scene d = dvrx::parseScene(s, "");
    CHECK(d.render.stop == StopKind::Opacity);
    CHECK(d.render.threshold == 0.06);

    s["stop"] = {{"kind", "intensity"}, {"value", 0.25}};
    const dvrx::Scene i = dvrx::parseScene(s, "");
    CHECK(i.render.stop == StopKind::Intensity);
    CHECK(i.render.threshold == 0.25);
    // An intensity T has no upper bound (colours are not limited to 1).
    s["stop"]["value"] = 7.5;
    CHECK(dvrx::parseScene(s, "").render.threshold == 7.5);

    s["stop"] = {{"kind", "opacity"}, {"value", 0.5}};
    const dvrx::Scene o = dvrx::parseScene(s, "");
    CHECK(o.render.stop == StopKind::Opacity);
    CHECK(o.render.threshold == 0.5);

    json t = stopBaseScene();
    t["threshold"] = 0.2;
    const dvrx::Scene th = dvrx::parseScene(t, "");
    CHECK(th.render.stop == StopKind::Opacity);
    CHECK(th.render.threshold == 0.2);
}

TEST_CASE("scene stop: bad input names the field and the value", "[io][scene][stop]") {
    struct Bad {
        json stop;
        const char* field;
        const char* value;
    };
    const Bad bad[] = {
        {json{{"kind", "colour"}, {"value", 0.2}}, "stop.kind", "\"colour\""},
        {json{{"kind", 3}, {"value", 0.2}}, "stop.kind", "3"},
        {json{{"kind", "intensity"}, {"value", 0}}, "stop.value", "0"},
        {json{{"kind", "intensity"}, {"value", -1}}, "stop.value", "-1"},
        {json{{"kind", "intensity"}, {"value", "0.3"}}, "stop.value", "\"0.3\""},
        {json{{"kind", "opacity"}, {"value", 1.5}}, "stop.value", "1.5"},
        {json{{"kind", "opacity"}}, "stop.value", nullptr},
        {json{{"value", 0.5}}, "stop.kind", nullptr},
        {json{{"kind", "opacity"}, {"value", 0.5}, {"when", 1}}, "stop.when", "1"},
        {json(0.3), "stop", "0.3"},
    };
    for (const Bad& b : bad) {
        INFO(b.stop.dump());
        json s = stopBaseScene();
        s["stop"] = b.stop;
        const InputError e = stopSceneError(s);
        CHECK(e.field() == b.field);
        if (b.value)
            CHECK(e.value() == b.value);
    }
    // Both forms at once.
    json both = stopBaseScene();
    both["threshold"] = 0.1;
    both["stop"] = {{"kind", "intensity"}, {"value", 0.2}};
    const InputError e = stopSceneError(both);
    CHECK(e.field() == "stop");
    CHECK(e.reason().find("threshold") != std::string::npos);
}

TEST_CASE("scene stop: --stop and --threshold replace either form in the scene",
          "[io][scene][stop]") {
    json s = stopBaseScene();
    s["threshold"] = 0.1;
    dvrx::SceneOverrides o;
    o.stop = StopCondition{StopKind::Intensity, 0.4};
    const dvrx::Scene a = dvrx::parseScene(s, "", o);
    CHECK(a.render.stop == StopKind::Intensity);
    CHECK(a.render.threshold == 0.4);
    CHECK_FALSE(a.json.contains("threshold"));
    CHECK(a.json["stop"] == json({{"kind", "intensity"}, {"value", 0.4}}));
    // The recorded scene reproduces the run.
    const dvrx::Scene again = dvrx::parseScene(a.json, "");
    CHECK(again.render.stop == StopKind::Intensity);
    CHECK(again.render.threshold == 0.4);

    json t = stopBaseScene();
    t["stop"] = {{"kind", "intensity"}, {"value", 0.2}};
    dvrx::SceneOverrides th;
    th.threshold = 0.3;
    const dvrx::Scene b = dvrx::parseScene(t, "", th);
    CHECK(b.render.stop == StopKind::Opacity);
    CHECK(b.render.threshold == 0.3);
    CHECK_FALSE(b.json.contains("stop"));

    dvrx::SceneOverrides both;
    both.threshold = 0.3;
    both.stop = StopCondition{StopKind::Intensity, 0.4};
    const InputError e = dvrx::test::catchInputError([&] { dvrx::parseScene(t, "", both); });
    CHECK(e.field() == "--stop");
    dvrx::SceneOverrides neg;
    neg.stop = StopCondition{StopKind::Intensity, -2};
    CHECK(dvrx::test::catchInputError([&] { dvrx::parseScene(t, "", neg); }).field() == "--stop");
}

TEST_CASE("scene stop: KIND:T text and the reproduction attribute", "[io][scene][stop]") {
    const StopCondition a = dvrx::parseStopText("intensity:0.3", "--stop");
    CHECK(a.kind == StopKind::Intensity);
    CHECK(a.value == 0.3);
    const StopCondition b = dvrx::parseStopText("opacity:1", "--stop");
    CHECK(b.kind == StopKind::Opacity);
    CHECK(b.value == 1.0);
    for (const char* bad :
         {"intensity", "intensity:", "colour:0.3", "intensity:x", "opacity:2", "intensity:0",
          "intensity:-0.1", "intensity:inf", "intensity:0.3x", ":0.3", "intensity:nan"}) {
        INFO(bad);
        const InputError e =
            dvrx::test::catchInputError([&] { dvrx::parseStopText(bad, "--stop"); });
        CHECK(e.field() == "--stop");
        CHECK(e.value() == bad);
    }
    dvrx::LayeredImage img(1, 1);
    dvrx::RenderOptions ro;
    ro.stop = StopKind::Intensity;
    ro.threshold = 0.25;
    dvrx::addRunAttributes(img, "", "ray-exact", ro, dvrx::RenderResult{});
    CHECK(json::parse(img.attributes().at("dvrx:stop")) ==
          json({{"kind", "intensity"}, {"value", 0.25}}));
    CHECK(img.attributes().at("dvrx:threshold") == "0.25");
}
