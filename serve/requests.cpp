#include "serve/requests.h"

#include <cmath>
#include <set>

#include "core/error.h"
#include "io/data_path.h"
#include "io/sha256.h"
#include "renderers/renderers.h"

namespace dvrx::serve {
using nlohmann::json;

namespace {

[[noreturn]] void bad(const std::string& field, const json& value, const std::string& reason) {
    std::string v = value.dump(-1, ' ', false, json::error_handler_t::replace);
    if (v.size() > 80)
        v = v.substr(0, 77) + "...";
    throw InputError("", field, v, reason);
}

double number(const json& body, const char* key) {
    const json& v = body[key];
    if (!v.is_number() || !std::isfinite(v.get<double>()))
        bad(key, v, "must be a finite number");
    return v.get<double>();
}

int integer(const json& body, const char* key, int lo, int hi) {
    const json& v = body[key];
    if (!v.is_number_integer() || v.get<int64_t>() < lo || v.get<int64_t>() > hi)
        bad(key, v,
            "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return int(v.get<int64_t>());
}

std::string text(const json& body, const char* key) {
    const json& v = body[key];
    if (!v.is_string())
        bad(key, v, "must be a string");
    return v.get<std::string>();
}

void rejectUnknown(const json& body, const std::set<std::string>& known) {
    if (!body.is_object())
        bad("", body, "the body must be a JSON object");
    for (const auto& [k, v] : body.items())
        if (!known.count(k)) {
            std::string list;
            for (const auto& n : known)
                list += (list.empty() ? "" : ", ") + n;
            bad(k, v, "unknown key (known: " + list + ")");
        }
}

const AlgorithmInfo& algorithm(const json& body, const char* key, const std::string& fallback) {
    return builtAlgorithms().require(body.contains(key) ? text(body, key) : fallback, key);
}

/// The dataset, the scene patch (TF, zoom) and the CLI's overrides of a body, loaded.
struct LoadedScene {
    Dataset dataset;
    std::shared_ptr<const Scene> scene;
};

LoadedScene loadScene(const json& body, Datasets& datasets) {
    if (!body.contains("dataset"))
        throw InputError("", "dataset", "", "missing: which dataset to render (GET /api/scenes)");
    const std::string id = text(body, "dataset");
    const auto d = datasets.find(id);
    if (!d)
        throw InputError("", "dataset", id, "unknown dataset (GET /api/scenes lists them)");

    SceneOverrides o;
    if (body.contains("width"))
        o.width = integer(body, "width", 1, 1 << 16);
    if (body.contains("height"))
        o.height = integer(body, "height", 1, 1 << 16);
    if (body.contains("view")) {
        const json& v = body["view"];
        if (!v.is_array() || v.size() < 2 || v.size() > 3)
            bad("view", v, "must be [azimuth, elevation] or [azimuth, elevation, roll] in degrees");
        OrbitView view;
        double* out[] = {&view.azimuth, &view.elevation, &view.roll};
        for (size_t i = 0; i < v.size(); ++i) {
            if (!v[i].is_number() || !std::isfinite(v[i].get<double>()))
                bad("view", v, "must hold finite numbers (degrees)");
            *out[i] = v[i].get<double>();
        }
        o.view = view;
    }
    if (body.contains("projection")) {
        const std::string p = text(body, "projection");
        if (p != "orthographic" && p != "perspective")
            bad("projection", body["projection"], "must be \"orthographic\" or \"perspective\"");
        o.projection = p == "perspective" ? Projection::Perspective : Projection::Orthographic;
    }
    if (body.contains("threshold")) {
        o.threshold = number(body, "threshold");
        validateThreshold(*o.threshold, "", "threshold");
    }
    if (body.contains("stop")) {
        // As the scene key: {"kind": "opacity"|"intensity", "value": T} (SPEC §6).
        const json& st = body["stop"];
        const char* form = "must be {\"kind\": \"opacity\"|\"intensity\", \"value\": T}";
        if (!st.is_object() || st.size() != 2 || !st.contains("kind") || !st.contains("value") ||
            !st["kind"].is_string() || !st["value"].is_number())
            bad("stop", st, form);
        const std::optional<StopKind> kind = parseStopKind(st["kind"].get<std::string>());
        if (!kind)
            bad("stop", st, form);
        if (o.threshold)
            bad("stop", st, "give either stop or threshold (its short form), not both");
        o.stop = StopCondition{*kind, st["value"].get<double>()};
        validateStop(*o.stop, "", "stop", st.dump());
    }
    if (body.contains("step")) {
        o.step = number(body, "step");
        if (!(*o.step > 0))
            bad("step", body["step"], "the sampling step must be > 0 (world units)");
    }

    json patch = json::object();
    if (body.contains("transfer_function"))
        patch["transfer_function"] = body["transfer_function"];
    if (body.contains("zoom")) {
        const double z = number(body, "zoom");
        if (!(z > 0))
            bad("zoom", body["zoom"], "must be > 0");
        json cam = d->scene.contains("camera") ? d->scene["camera"] : json::object();
        cam["zoom"] = z;
        patch["camera"] = cam;
    }
    auto scene = std::make_shared<Scene>(datasets.load(*d, patch, o));
    return {*d, scene};
}

RenderOptions renderOptions(const json& body, const Scene& scene) {
    RenderOptions r = scene.render;
    if (body.contains("threads"))
        r.threads = integer(body, "threads", 0, 1024);
    if (body.contains("metrics")) {
        const std::string m = text(body, "metrics");
        try {
            r.metrics = MetricSet::parse(m);
        } catch (const InputError& e) {
            throw InputError("", "metrics", m, e.reason());
        }
    }
    return r;
}

} // namespace

JobSpec parseJob(const json& body, Datasets& datasets) {
    rejectUnknown(body, {"dataset", "a", "b", "width", "height", "view", "zoom", "projection",
                         "threshold", "stop", "step", "threads", "metrics", "transfer_function",
                         "reference", "crossval"});
    LoadedScene loaded = loadScene(body, datasets);
    const Scene& scene = *loaded.scene;
    JobSpec spec;
    spec.dataset = loaded.dataset;
    spec.scene = loaded.scene;
    crossval::CompareRequest& req = spec.compare;
    req.a = algorithm(body, "a", scene.compareA).name;
    req.b = algorithm(body, "b", scene.compareB).name;
    req.options = renderOptions(body, scene);
    req.similarity = true;
    req.agreementIfReciprocal = true;
    if (body.contains("reference")) {
        if (!body["reference"].is_boolean())
            bad("reference", body["reference"], "must be true or false");
        req.reference = body["reference"].get<bool>();
    }
    if (body.contains("crossval")) {
        if (!body["crossval"].is_boolean())
            bad("crossval", body["crossval"], "must be true or false");
        spec.crossval = body["crossval"].get<bool>();
    }
    // Threads change how long it takes, not what comes out: not part of the key.
    const json keyed{{"scene", scene.json},
                     {"version", spec.dataset.version},
                     {"a", req.a},
                     {"b", req.b},
                     {"metrics", req.options.metrics.toString()},
                     {"reference", req.reference},
                     {"crossval", spec.crossval}};
    const std::string k = keyed.dump(-1, ' ', false, json::error_handler_t::replace);
    spec.key = sha256Hex(k.data(), k.size());
    return spec;
}

PreviewSpec parsePreview(const json& body, Datasets& datasets) {
    rejectUnknown(body, {"dataset", "algo", "width", "height", "view", "zoom", "projection",
                         "threshold", "stop", "step", "threads", "transfer_function"});
    for (const char* k : {"width", "height"})
        if (body.contains(k) && (!body[k].is_number_integer() || body[k].get<int64_t>() > 128))
            bad(k, body[k],
                "a preview is at most 128 x 128 pixels (POST /api/jobs renders larger)");
    LoadedScene loaded = loadScene(body, datasets);
    PreviewSpec spec;
    spec.dataset = loaded.dataset;
    spec.scene = loaded.scene;
    if (spec.scene->width > 128 || spec.scene->height > 128) {
        // The scene's own size: shrink to 128 on the longer side, keeping the aspect.
        auto s = std::make_shared<Scene>(*spec.scene);
        const double f = 128.0 / std::max(s->width, s->height);
        s->width = std::max(1, int(std::lround(s->width * f)));
        s->height = std::max(1, int(std::lround(s->height * f)));
        spec.scene = s;
    }
    spec.algo = algorithm(body, "algo", "ray-face-color").name;
    spec.options = renderOptions(body, *spec.scene);
    spec.options.metrics = MetricSet::none();
    return spec;
}

json sceneWithVolumePath(const Scene& scene, bool absolute) {
    json j = scene.json;
    if (j.contains("volume") && j["volume"].is_object() && j["volume"].contains("file") &&
        j["volume"]["file"].is_string()) {
        std::filesystem::path f = j["volume"]["file"].get<std::string>();
        if (absolute && f.is_relative() && !scene.path.empty())
            if (const auto found =
                    findDataFile(f, scene.path)) // where the scene's volume came from
                f = std::filesystem::absolute(*found).lexically_normal();
        j["volume"]["file"] = absolute ? f.string() : f.filename().string();
    }
    return j;
}

} // namespace dvrx::serve
