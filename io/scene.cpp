#include "io/scene.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <regex>
#include <sstream>

#include "core/algorithm.h"
#include "core/error.h"
#include "io/data_path.h"
#include "io/generators.h"
#include "io/json_text.h"

namespace dvrx {
namespace {

using nlohmann::json;

/// Scene files larger than this are not scenes (volumes belong in their own files).
constexpr std::uintmax_t kMaxSceneBytes = std::uintmax_t(16) << 20;

using text::num;
using text::shortDump;

std::string join(const std::string& prefix, const std::string& key) {
    return prefix.empty() ? key : prefix + "." + key;
}

std::string indexed(const std::string& field, size_t i) {
    return field + "[" + std::to_string(i) + "]";
}

const char* kOrbitKeys[] = {"azimuth", "elevation", "roll", "zoom"};
const char* kExplicitKeys[] = {"eye", "center", "up", "width", "fov_y"};

/// Reads typed values out of one scene's JSON. Every failure names the scene file, the field's
/// full dotted path and the value.
class Reader {
public:
    explicit Reader(std::string file) : m_file(std::move(file)) {}

    [[noreturn]] void fail(const std::string& field, const std::string& value,
                           const std::string& reason) const {
        throw InputError(m_file, field, value, reason);
    }

    /// Throw for the first key of `obj` that is not in `known`, naming it as prefix.key.
    void rejectUnknown(const json& obj, const std::string& prefix,
                       std::initializer_list<const char*> known) const {
        for (const auto& item : obj.items()) {
            // Not a structured binding: clang 14 (the fuzz build) cannot capture one.
            const std::string& key = item.key();
            const bool ok =
                std::any_of(known.begin(), known.end(), [&](const char* k) { return key == k; });
            if (ok)
                continue;
            std::string list;
            for (const char* k : known)
                list += (list.empty() ? "" : ", ") + std::string(k);
            fail(join(prefix, key), shortDump(item.value()),
                 "unknown key (known here: " + list + "; see scenes/README.md)");
        }
    }

    void requireObject(const json& v, const std::string& field) const {
        if (!v.is_object())
            fail(field, shortDump(v), "must be a JSON object");
    }

    double number(const json& v, const std::string& field) const {
        if (!v.is_number())
            fail(field, shortDump(v), "must be a number");
        const double x = v.get<double>();
        if (!std::isfinite(x))
            fail(field, shortDump(v), "must be a finite number");
        return x;
    }

    /// An integer in the range of int; 256.0 and "256" are refused (types are not guessed).
    int integer(const json& v, const std::string& field) const {
        if (!v.is_number_integer())
            fail(field, shortDump(v), "must be an integer");
        if (v.is_number_unsigned()) {
            if (v.get<uint64_t>() > uint64_t(INT_MAX))
                fail(field, shortDump(v), "is too large");
            return int(v.get<uint64_t>());
        }
        const int64_t x = v.get<int64_t>();
        if (x > INT_MAX || x < INT_MIN)
            fail(field, shortDump(v), "is out of range");
        return int(x);
    }

    std::string text(const json& v, const std::string& field) const {
        if (!v.is_string())
            fail(field, shortDump(v), "must be a string");
        return v.get<std::string>();
    }

    /// Exactly three elements, each checked by `one`.
    template <class T, class F> T triple(const json& v, const std::string& field, F one) const {
        if (!v.is_array() || v.size() != 3)
            fail(field, shortDump(v), "must be an array of 3 numbers");
        T out;
        for (size_t a = 0; a < 3; ++a)
            out[int(a)] = one(v[a], indexed(field, a));
        return out;
    }
    glm::dvec3 vec3(const json& v, const std::string& field) const {
        return triple<glm::dvec3>(
            v, field, [this](const json& e, const std::string& f) { return number(e, f); });
    }
    glm::ivec3 ivec3(const json& v, const std::string& field) const {
        return triple<glm::ivec3>(
            v, field, [this](const json& e, const std::string& f) { return integer(e, f); });
    }

    const std::string& file() const { return m_file; }

private:
    std::string m_file;
};

/// Vertex counts per axis: at least 2, and not more samples than the limit allows.
glm::ivec3 readDims(const Reader& r, const json& v, const std::string& field,
                    const ResourceLimits& limits) {
    const glm::ivec3 d = r.ivec3(v, field);
    for (int a = 0; a < 3; ++a)
        if (d[a] < 2)
            r.fail(indexed(field, size_t(a)), std::to_string(d[a]),
                   "every dimension must be >= 2 (a grid needs at least one cell)");
    int64_t n = 1;
    for (int a = 0; a < 3; ++a) {
        if (n > limits.maxVoxels / d[a])
            r.fail(field, shortDump(v),
                   "more than " + std::to_string(limits.maxVoxels) +
                       " samples, the limit (raise it with --max-voxels N; see docs/inputs.md)");
        n *= d[a];
    }
    return d;
}

glm::dvec3 readSpacing(const Reader& r, const json& v, const std::string& field) {
    const glm::dvec3 s = r.vec3(v, field);
    for (int a = 0; a < 3; ++a)
        if (!(s[a] > 0))
            r.fail(indexed(field, size_t(a)), num(s[a]), "spacing must be > 0");
    return s;
}

Projection readProjection(const Reader& r, const json& v, const std::string& field) {
    const std::string p = r.text(v, field);
    if (p == "orthographic")
        return Projection::Orthographic;
    if (p == "perspective")
        return Projection::Perspective;
    r.fail(field, p, "projection must be \"orthographic\" or \"perspective\"");
}

bool hasAny(const json& obj, const char* const* begin, const char* const* end) {
    return std::any_of(begin, end, [&](const char* k) { return obj.contains(k); });
}
bool hasExplicitKey(const json& cam) {
    return hasAny(cam, std::begin(kExplicitKeys), std::end(kExplicitKeys));
}

/// Write the command-line overrides into the scene's JSON, so that Scene::json is the scene as
/// run and parsing it again reproduces the run. Values were checked by the caller; members of
/// the wrong type are left alone for the parser to report.
json applyOverrides(json j, const SceneOverrides& o) {
    auto section = [&j](const char* key) -> json* {
        if (!j.contains(key))
            j[key] = json::object();
        json& s = j[key];
        return s.is_object() ? &s : nullptr;
    };
    if (o.width || o.height) {
        if (json* img = section("image")) {
            if (o.width)
                (*img)["width"] = *o.width;
            if (o.height)
                (*img)["height"] = *o.height;
        }
    }
    // --threshold T is --stop opacity:T: either replaces the scene's condition, in either form.
    if (o.threshold) {
        j.erase("stop");
        j["threshold"] = *o.threshold;
    }
    if (o.stop) {
        j.erase("threshold");
        j["stop"] = stopJson(*o.stop);
    }
    if (o.step)
        j["step"] = *o.step;
    if (o.view) {
        if (json* cam = section("camera")) {
            const bool wasOrbit = !hasExplicitKey(*cam);
            for (const char* k : kExplicitKeys)
                cam->erase(k);
            if (!wasOrbit)
                cam->erase("zoom");
            (*cam)["azimuth"] = o.view->azimuth;
            (*cam)["elevation"] = o.view->elevation;
            (*cam)["roll"] = o.view->roll;
        }
    }
    if (o.projection) {
        if (json* cam = section("camera")) {
            const bool persp = *o.projection == Projection::Perspective;
            (*cam)["projection"] = persp ? "perspective" : "orthographic";
            // The explicit form's width belongs to orthographic, fov_y to perspective.
            cam->erase(persp ? "width" : "fov_y");
        }
    }
    if (o.nanAs && j.contains("volume") && j["volume"].is_object() && j["volume"].contains("file"))
        j["volume"]["nan_as"] = *o.nanAs;
    return j;
}

void checkOverrides(const SceneOverrides& o) {
    auto part = [](const std::optional<int>& n) { return n ? std::to_string(*n) : "?"; };
    if ((o.width && *o.width < 1) || (o.height && *o.height < 1))
        throw InputError("", "--size", part(o.width) + "x" + part(o.height),
                         "image width and height must be >= 1");
    if (o.threshold)
        validateThreshold(*o.threshold, "", "--threshold");
    if (o.stop) {
        const std::string text = std::string(stopKindName(o.stop->kind)) + ":" + num(o.stop->value);
        if (o.threshold)
            throw InputError("", "--stop", text,
                             "give either --stop or --threshold (its short form), not both");
        validateStop(*o.stop, "", "--stop", text);
    }
    if (o.step && !(*o.step > 0 && std::isfinite(*o.step)))
        throw InputError("", "--step", num(*o.step), "must be a finite number > 0");
    if (o.nanAs && !std::isfinite(*o.nanAs))
        throw InputError("", "--nan-as", num(*o.nanAs), "the replacement value must be finite");
}

/// What the scene's "transfer_function" says, before the volume's range is known.
struct TfRequest {
    TransferFunction tf; ///< for points / alpha_points
    std::optional<std::string> preset;
    std::optional<std::pair<double, double>> range;
    std::optional<double> sigmaMax;
};

std::vector<TfPoint> readPoints(const Reader& r, const json& v, const std::string& field) {
    if (!v.is_array())
        r.fail(field, shortDump(v), "must be an array of [v, r, g, b, sigma-or-alpha] points");
    std::vector<TfPoint> pts;
    for (size_t i = 0; i < v.size(); ++i) {
        const std::string f = indexed(field, i);
        if (!v[i].is_array() || v[i].size() != 5)
            r.fail(f, shortDump(v[i]), "a control point is an array of 5 numbers [v, r, g, b, s]");
        double x[5];
        for (size_t c = 0; c < 5; ++c)
            x[c] = r.number(v[i][c], indexed(f, c));
        pts.push_back({x[0], x[1], x[2], x[3], x[4]});
    }
    return pts;
}

TfRequest readTransferFunction(const Reader& r, const json& j) {
    const std::string prefix = "transfer_function";
    if (!j.contains(prefix))
        r.fail(prefix, "", "missing: a scene needs a transfer function");
    const json& t = j[prefix];
    r.requireObject(t, prefix);
    r.rejectUnknown(t, prefix,
                    {"points", "alpha_points", "unit_distance", "preset", "range", "sigma_max"});
    const int forms =
        int(t.contains("points")) + int(t.contains("alpha_points")) + int(t.contains("preset"));
    if (forms != 1)
        r.fail(prefix, shortDump(t), "give exactly one of points, alpha_points or preset");
    auto only = [&](const char* key, const char* with) {
        if (t.contains(key) && !t.contains(with))
            r.fail(join(prefix, key), shortDump(t[key]),
                   std::string("only applies together with ") + with);
    };
    only("unit_distance", "alpha_points");
    only("range", "preset");
    only("sigma_max", "preset");

    TfRequest req;
    try {
        if (t.contains("points")) {
            req.tf = TransferFunction::fromSigma(readPoints(r, t["points"], prefix + ".points"));
        } else if (t.contains("alpha_points")) {
            const double d = t.contains("unit_distance")
                                 ? r.number(t["unit_distance"], prefix + ".unit_distance")
                                 : 1.0;
            req.tf = TransferFunction::fromAlpha(
                readPoints(r, t["alpha_points"], prefix + ".alpha_points"), d);
        } else {
            req.preset = r.text(t["preset"], prefix + ".preset");
            const auto names = TransferFunction::presetNames();
            if (std::find(names.begin(), names.end(), *req.preset) == names.end())
                (void)TransferFunction::preset(*req.preset, 0, 1, 1); // throws, naming them
            if (t.contains("range")) {
                const json& g = t["range"];
                if (!g.is_array() || g.size() != 2)
                    r.fail(prefix + ".range", shortDump(g), "must be [low, high]");
                const double lo = r.number(g[0], prefix + ".range[0]");
                const double hi = r.number(g[1], prefix + ".range[1]");
                if (!(hi > lo))
                    r.fail(prefix + ".range", shortDump(g), "high must be greater than low");
                req.range = {lo, hi};
            }
            if (t.contains("sigma_max")) {
                req.sigmaMax = r.number(t["sigma_max"], prefix + ".sigma_max");
                if (*req.sigmaMax < 0)
                    r.fail(prefix + ".sigma_max", num(*req.sigmaMax), "must be >= 0");
            }
        }
    } catch (const InputError& e) {
        // TransferFunction names fields relative to itself ("points[2]").
        if (e.file().empty())
            throw e.withFieldPrefix(prefix).withFile(r.file());
        throw;
    }
    return req;
}

/// The camera as written; the explicit form's default width needs the grid and is filled later.
struct CameraRequest {
    CameraSpec spec;
    bool needsDefaultWidth = false;
};

CameraRequest readCamera(const Reader& r, const json& j) {
    CameraRequest req;
    if (!j.contains("camera"))
        return req;
    const std::string prefix = "camera";
    const json& c = j[prefix];
    r.requireObject(c, prefix);
    r.rejectUnknown(c, prefix,
                    {"projection", "azimuth", "elevation", "roll", "zoom", "eye", "center", "up",
                     "width", "fov_y"});
    if (c.contains("projection"))
        req.spec.projection = readProjection(r, c["projection"], "camera.projection");
    const bool persp = req.spec.projection == Projection::Perspective;

    // One form or the other, never both.
    const char* orbitKey = nullptr;
    const char* explicitKey = nullptr;
    for (const char* k : kOrbitKeys)
        if (!orbitKey && c.contains(k))
            orbitKey = k;
    for (const char* k : kExplicitKeys)
        if (!explicitKey && c.contains(k))
            explicitKey = k;
    if (orbitKey && explicitKey) {
        std::string why = "mixes the orbit form (camera." + std::string(orbitKey) +
                          ") with the explicit form (camera." + explicitKey + "); use one";
        if (std::string(explicitKey) == "fov_y")
            why += " (the orbit form fixes fov_y at 30 degrees, SPEC §3)";
        r.fail(join(prefix, explicitKey), shortDump(c[explicitKey]), why);
    }

    if (!explicitKey) {
        OrbitView v;
        auto angle = [&](const char* key, double& out) {
            if (c.contains(key))
                out = r.number(c[key], join(prefix, key));
        };
        angle("azimuth", v.azimuth);
        angle("elevation", v.elevation);
        angle("roll", v.roll);
        angle("zoom", v.zoom);
        if (!(v.zoom > 0))
            r.fail("camera.zoom", num(v.zoom), "zoom must be > 0");
        req.spec.view = v;
        return req;
    }

    ExplicitView v;
    for (const char* k : {"eye", "center"})
        if (!c.contains(k))
            r.fail(join(prefix, k), "",
                   "missing: the explicit camera form needs eye and center (up defaults to "
                   "[0, 1, 0])");
    v.eye = r.vec3(c["eye"], "camera.eye");
    v.center = r.vec3(c["center"], "camera.center");
    if (c.contains("up"))
        v.up = r.vec3(c["up"], "camera.up");
    if (persp) {
        if (c.contains("width"))
            r.fail("camera.width", shortDump(c["width"]),
                   "width is the orthographic view width; a perspective camera takes fov_y");
        if (c.contains("fov_y"))
            v.fovYDeg = r.number(c["fov_y"], "camera.fov_y");
    } else {
        if (c.contains("fov_y"))
            r.fail("camera.fov_y", shortDump(c["fov_y"]),
                   "fov_y applies to perspective projection; an orthographic camera takes width");
        if (c.contains("width"))
            v.width = r.number(c["width"], "camera.width");
        else
            req.needsDefaultWidth = true;
    }
    req.spec.view = v;
    return req;
}

// ---------------------------------------------------------------------------------------------
// VTK's camera and transfer function (SPEC §11): the same view and TF in VTK's terms, converted
// to dvrx's explicit camera and alpha_points. `prefix` is "vtk_camera" / "vtk_transfer_function"
// in a scene and "camera" / "transfer_function" in a `--from-vtk` file.

/// vtkCamera: position, focal_point, view_up; parallel_scale (half the view height) or
/// view_angle (vertical, degrees). VTK's clipping range is not modelled: rays start at the eye.
CameraSpec readVtkCamera(const Reader& r, const json& c, const std::string& prefix, int width,
                         int height) {
    r.requireObject(c, prefix);
    r.rejectUnknown(c, prefix,
                    {"position", "focal_point", "view_up", "parallel_projection", "parallel_scale",
                     "view_angle"});
    for (const char* k : {"position", "focal_point"})
        if (!c.contains(k))
            r.fail(join(prefix, k), "",
                   "missing: a VTK camera needs position and focal_point (view_up defaults to "
                   "[0, 1, 0], as in VTK)");
    ExplicitView v;
    v.eye = r.vec3(c["position"], join(prefix, "position"));
    v.center = r.vec3(c["focal_point"], join(prefix, "focal_point"));
    if (c.contains("view_up"))
        v.up = r.vec3(c["view_up"], join(prefix, "view_up"));

    // VTK's defaults: perspective, parallel scale 1, view angle 30. A camera dumped from VTK
    // carries both parallel_scale and view_angle; the one its projection does not use is ignored.
    bool parallel = c.contains("parallel_scale") && !c.contains("view_angle");
    if (c.contains("parallel_projection")) {
        const json& p = c["parallel_projection"];
        if (!p.is_boolean())
            r.fail(join(prefix, "parallel_projection"), shortDump(p), "must be true or false");
        parallel = p.get<bool>();
    }
    double scale = 1.0, angle = 30.0;
    if (c.contains("parallel_scale")) {
        scale = r.number(c["parallel_scale"], join(prefix, "parallel_scale"));
        if (!(scale > 0))
            r.fail(join(prefix, "parallel_scale"), num(scale),
                   "must be > 0 (VTK's parallel scale is half the view height in world units)");
    }
    if (c.contains("view_angle")) {
        angle = r.number(c["view_angle"], join(prefix, "view_angle"));
        if (!(angle > 0 && angle < 180))
            r.fail(join(prefix, "view_angle"), num(angle),
                   "must lie in (0, 180) degrees (VTK's vertical view angle)");
    }

    CameraSpec spec;
    spec.projection = parallel ? Projection::Orthographic : Projection::Perspective;
    if (parallel)
        v.width = 2.0 * scale * double(width) / double(height); // view height 2·scale
    else
        v.fovYDeg = angle;
    spec.view = v;

    // A degenerate camera, named in VTK's terms.
    try {
        (void)Camera::fromExplicit(spec.projection, v, width, height);
    } catch (const InputError& e) {
        std::string field = e.field();
        static const std::pair<const char*, const char*> kNames[] = {
            {"camera.up", "view_up"},
            {"camera.center", "focal_point"},
            {"camera.width", "parallel_scale"},
            {"camera.fov_y", "view_angle"}};
        for (const auto& [ours, theirs] : kNames)
            if (field == ours)
                field = join(prefix, theirs);
        if (field == "camera")
            field = prefix;
        throw InputError(r.file(), field, e.value(), e.reason());
    }
    return spec;
}

/// One VTK piecewise-linear function's nodes: [v, y...] with `width` numbers each, values
/// strictly increasing (VTK keeps one node per value).
std::vector<std::vector<double>> readVtkNodes(const Reader& r, const json& t,
                                              const std::string& prefix, const char* key,
                                              size_t width, const char* shape) {
    const std::string field = join(prefix, key);
    if (!t.contains(key))
        r.fail(field, "",
               "missing: a VTK transfer function needs color ([[v, r, g, b], ...], "
               "vtkColorTransferFunction) and opacity ([[v, alpha], ...], vtkPiecewiseFunction)");
    const json& a = t[key];
    if (!a.is_array() || a.empty())
        r.fail(field, shortDump(a),
               std::string("must be a non-empty array of ") + shape + " nodes");
    std::vector<std::vector<double>> nodes;
    for (size_t i = 0; i < a.size(); ++i) {
        const std::string f = indexed(field, i);
        if (!a[i].is_array() || a[i].size() != width)
            r.fail(f, shortDump(a[i]), std::string("a node is an array ") + shape);
        std::vector<double> node;
        for (size_t k = 0; k < width; ++k)
            node.push_back(r.number(a[i][k], indexed(f, k)));
        const double v = node[0];
        if (std::fabs(v) > double(std::numeric_limits<float>::max()))
            r.fail(indexed(f, 0), num(v),
                   "node value outside the float32 range of the samples (|v| <= 3.4e38)");
        if (i > 0 && !(v > nodes.back()[0]))
            r.fail(indexed(f, 0), num(v),
                   "node values must increase strictly (previous is " + num(nodes.back()[0]) + ")");
        nodes.push_back(std::move(node));
    }
    return nodes;
}

/// A VTK piecewise-linear function at v: linear between nodes, constant outside their range.
double vtkPiecewise(const std::vector<std::vector<double>>& nodes, size_t k, double v) {
    if (v <= nodes.front()[0])
        return nodes.front()[k];
    for (size_t i = 0; i + 1 < nodes.size(); ++i) {
        const auto& a = nodes[i];
        const auto& b = nodes[i + 1];
        if (v < b[0])
            return a[k] + (v - a[0]) / (b[0] - a[0]) * (b[k] - a[k]);
    }
    return nodes.back()[k];
}

/// vtkColorTransferFunction + vtkPiecewiseFunction + scalar opacity unit distance d: at the
/// union of both functions' node values, colour and α each interpolated linearly, then
/// σ = −ln(1 − α)/d per control point (SPEC §2, §11; α = 1 clamped as for alpha_points).
TransferFunction readVtkTransferFunction(const Reader& r, const json& t,
                                         const std::string& prefix) {
    r.requireObject(t, prefix);
    r.rejectUnknown(t, prefix, {"color", "opacity", "scalar_opacity_unit_distance"});
    const auto color = readVtkNodes(r, t, prefix, "color", 4, "[v, r, g, b]");
    const auto opacity = readVtkNodes(r, t, prefix, "opacity", 2, "[v, alpha]");
    for (size_t i = 0; i < color.size(); ++i)
        for (size_t k = 1; k < 4; ++k)
            if (color[i][k] < 0)
                r.fail(indexed(indexed(join(prefix, "color"), i), k), num(color[i][k]),
                       "colour must be >= 0");
    for (size_t i = 0; i < opacity.size(); ++i)
        if (!(opacity[i][1] >= 0 && opacity[i][1] <= 1))
            r.fail(indexed(indexed(join(prefix, "opacity"), i), 1), num(opacity[i][1]),
                   "opacity must lie in [0, 1]");
    double d = 1.0; // VTK's default
    const std::string dField = join(prefix, "scalar_opacity_unit_distance");
    if (t.contains("scalar_opacity_unit_distance")) {
        d = r.number(t["scalar_opacity_unit_distance"], dField);
        if (!(d > 0))
            r.fail(dField, num(d), "must be > 0 (world units)");
    }

    std::vector<double> values;
    for (const auto& n : color)
        values.push_back(n[0]);
    for (const auto& n : opacity)
        values.push_back(n[0]);
    std::sort(values.begin(), values.end());
    values.erase(std::unique(values.begin(), values.end()), values.end());
    std::vector<TfPoint> points;
    for (double v : values)
        points.push_back({v, vtkPiecewise(color, 1, v), vtkPiecewise(color, 2, v),
                          vtkPiecewise(color, 3, v), vtkPiecewise(opacity, 1, v)});
    try {
        return TransferFunction::fromAlpha(std::move(points), d);
    } catch (const InputError& e) {
        throw e.withFieldPrefix(prefix).withFile(r.file()); // checked above; kept for safety
    }
}

/// The scene's TF: "transfer_function" or "vtk_transfer_function", not both.
TfRequest readAnyTransferFunction(const Reader& r, const json& j) {
    if (!j.contains("vtk_transfer_function"))
        return readTransferFunction(r, j);
    if (j.contains("transfer_function"))
        r.fail("vtk_transfer_function", shortDump(j["vtk_transfer_function"]),
               "a scene gives either transfer_function or vtk_transfer_function, not both "
               "(transfer_function is given too)");
    TfRequest req;
    req.tf = readVtkTransferFunction(r, j["vtk_transfer_function"], "vtk_transfer_function");
    return req;
}

/// The scene's camera: "camera" or "vtk_camera", not both. The image size is known by now.
CameraRequest readAnyCamera(const Reader& r, const json& j, int width, int height) {
    if (!j.contains("vtk_camera"))
        return readCamera(r, j);
    if (j.contains("camera"))
        r.fail("vtk_camera", shortDump(j["vtk_camera"]),
               "a scene gives either camera or vtk_camera, not both (camera is given too)");
    CameraRequest req;
    req.spec = readVtkCamera(r, j["vtk_camera"], "vtk_camera", width, height);
    return req;
}

/// The command line's camera overrides on a vtk_camera, after applyOverrides (which wrote
/// them into "camera"): --view switches to the orbit form (vtk_camera is dropped), --projection
/// alone sets parallel_projection (the "camera" it made is dropped). A scene that had both
/// camera keys is left for parseScene to refuse.
json applyVtkOverrides(json j, const json& input, const SceneOverrides& o) {
    if (!input.contains("vtk_camera") || input.contains("camera") || !(o.view || o.projection))
        return j;
    if (o.view) {
        j.erase("vtk_camera");
        return j;
    }
    j.erase("camera");
    if (j["vtk_camera"].is_object())
        j["vtk_camera"]["parallel_projection"] = *o.projection == Projection::Orthographic;
    return j;
}

std::optional<SubVolume> readSubVolume(const Reader& r, const json& v) {
    if (!v.contains("subvolume"))
        return std::nullopt;
    const std::string prefix = "volume.subvolume";
    const json& s = v["subvolume"];
    r.requireObject(s, prefix);
    r.rejectUnknown(s, prefix, {"offset", "dims"});
    SubVolume sub;
    if (!s.contains("dims"))
        r.fail(prefix + ".dims", "", "missing: a sub-volume needs dims");
    sub.dims = r.ivec3(s["dims"], prefix + ".dims");
    for (int a = 0; a < 3; ++a)
        if (sub.dims[a] < 2)
            r.fail(indexed(prefix + ".dims", size_t(a)), std::to_string(sub.dims[a]),
                   "every dimension must be >= 2");
    if (s.contains("offset")) {
        sub.offset = r.ivec3(s["offset"], prefix + ".offset");
        for (int a = 0; a < 3; ++a)
            if (sub.offset[a] < 0)
                r.fail(indexed(prefix + ".offset", size_t(a)), std::to_string(sub.offset[a]),
                       "offsets must be >= 0");
    }
    return sub;
}

/// A region grid read by `read`, with the whole volume's value range from every reader
/// (VolumeRegion::combine, which every reader calls once, failed or not, so that none waits).
Grid readRegionGrid(const VolumeRegion& region, const std::function<Grid()>& read) {
    Grid g;
    std::exception_ptr error;
    try {
        g = read();
    } catch (...) {
        error = std::current_exception();
    }
    const auto range =
        region.combine(error, error ? std::pair<float, float>{0.0f, 0.0f} : g.storedValueRange());
    if (error)
        std::rethrow_exception(error);
    g.setValueRange(range);
    return g;
}

Grid readVolume(const Reader& r, const json& j, const std::filesystem::path& scenePath,
                const ResourceLimits& limits, const VolumeRegion* region) {
    const std::string prefix = "volume";
    if (!j.contains(prefix))
        r.fail(prefix, "", "missing: a scene needs a volume (file or generator)");
    const json& v = j[prefix];
    r.requireObject(v, prefix);
    r.rejectUnknown(v, prefix,
                    {"file", "generator", "dims", "dtype", "spacing", "origin", "params",
                     "subvolume", "nan_as", "endianness"});
    const bool hasFile = v.contains("file"), hasGenerator = v.contains("generator");
    if (hasFile && hasGenerator)
        r.fail("volume.generator", shortDump(v["generator"]),
               "a volume is either a file or a generator, not both (volume.file is given too)");
    if (!hasFile && !hasGenerator)
        r.fail(prefix, shortDump(v), "needs either \"file\" or \"generator\"");

    std::optional<glm::ivec3> dims;
    std::optional<glm::dvec3> spacing, origin;
    if (v.contains("dims"))
        dims = readDims(r, v["dims"], "volume.dims", limits);
    if (v.contains("spacing"))
        spacing = readSpacing(r, v["spacing"], "volume.spacing");
    if (v.contains("origin"))
        origin = r.vec3(v["origin"], "volume.origin");
    const std::optional<SubVolume> sub = readSubVolume(r, v);

    if (hasGenerator) {
        for (const char* k : {"dtype", "nan_as", "endianness"})
            if (v.contains(k))
                r.fail(join(prefix, k), shortDump(v[k]), "applies to volume files only");
        const std::string name = r.text(v["generator"], "volume.generator");
        const json params = v.contains("params") ? v["params"] : json();
        try {
            Grid g = generateVolume(name, dims, params, spacing, origin, prefix, limits);
            if (sub)
                g = extractSubVolume(g, *sub, prefix);
            if (region) // generated whole, then cut
                return cutRegion(g, region->box(g.dims()));
            return g;
        } catch (const InputError& e) {
            throw e.withFile(r.file());
        }
    }

    if (v.contains("params"))
        r.fail("volume.params", shortDump(v["params"]), "applies to generators only");
    VolumeFileRequest req;
    const std::string file = r.text(v["file"], "volume.file");
    if (file.empty())
        r.fail("volume.file", "\"\"", "must name a file");
    // A relative path is looked up next to the scene, in DVRX_DATA, then in the project's data
    // folder (SPEC §9, io/data_path.h).
    req.file = resolveDataFile(file, scenePath, r.file(), "volume.file");
    req.dims = dims;
    if (v.contains("dtype"))
        req.dtype = r.text(v["dtype"], "volume.dtype");
    if (v.contains("endianness")) {
        const std::string e = r.text(v["endianness"], "volume.endianness");
        if (e != "little")
            r.fail("volume.endianness", e,
                   "only little-endian raw data is supported (SPEC §9); convert the file");
    }
    req.spacing = spacing;
    req.origin = origin;
    req.subvolume = sub;
    if (v.contains("nan_as"))
        req.nanAs = r.number(v["nan_as"], "volume.nan_as");
    req.fieldPrefix = prefix;
    req.limits = limits;
    req.region = region;
    try {
        return loadVolumeFile(req);
    } catch (const InputError& e) {
        throw e.withFile(r.file()); // keeps the volume file's name when the reader gave one
    }
}

/// The preset form of a TF, spread over the range (default: the volume's value range) with a
/// default σ_max that makes the box diagonal about 4 optical depths at the top of the TF.
TransferFunction buildPreset(const Reader& r, const TfRequest& req, const Grid& grid) {
    auto [lo, hi] = grid.valueRange();
    double low = lo, high = hi;
    if (req.range) {
        low = req.range->first;
        high = req.range->second;
    }
    if (!(high > low))
        high = low + 1.0; // a constant volume: any non-empty range will do
    const double diagonal = glm::length(grid.boundsUpper() - grid.boundsLower());
    const double sigmaMax = req.sigmaMax.value_or(4.0 / diagonal);
    try {
        return TransferFunction::preset(*req.preset, low, high, sigmaMax);
    } catch (const InputError& e) {
        throw e.withFieldPrefix("transfer_function").withFile(r.file());
    }
}

} // namespace

void validateThreshold(double t, const std::string& file, const std::string& field) {
    if (!(t > 0.0 && t <= 1.0))
        throw InputError(file, field, num(t), "threshold must lie in (0, 1]");
}

void validateStop(const StopCondition& stop, const std::string& file, const std::string& field,
                  const std::string& text) {
    const double t = stop.value;
    if (stop.kind == StopKind::Opacity && !(t > 0.0 && t <= 1.0))
        throw InputError(file, field, text, "an opacity threshold must lie in (0, 1]");
    if (stop.kind == StopKind::Intensity && !(t > 0.0 && std::isfinite(t)))
        throw InputError(file, field, text,
                         "an intensity threshold must be a finite number > 0 (the luminance "
                         "0.2126 R + 0.7152 G + 0.0722 B of the accumulated colour)");
}

StopCondition parseStopText(const std::string& text, const std::string& field) {
    const size_t colon = text.find(':');
    const std::optional<StopKind> kind =
        colon == std::string::npos ? std::nullopt : parseStopKind(text.substr(0, colon));
    if (!kind)
        throw InputError("", field, text,
                         "expected KIND:T with KIND opacity or intensity, e.g. intensity:0.3");
    const std::string value = text.substr(colon + 1);
    StopCondition stop;
    stop.kind = *kind;
    try {
        size_t used = 0;
        stop.value = std::stod(value, &used);
        if (used != value.size() || value.empty())
            throw std::invalid_argument(value);
    } catch (const std::exception&) {
        throw InputError("", field, text, "the threshold T after KIND: must be a number");
    }
    validateStop(stop, "", field, text);
    return stop;
}

OrbitView parseViewText(const std::string& text, const std::string& field) {
    std::vector<double> v;
    std::stringstream ss(text);
    std::string part;
    while (std::getline(ss, part, ',')) {
        try {
            size_t used = 0;
            const double d = std::stod(part, &used);
            if (used != part.size() || !std::isfinite(d))
                throw std::invalid_argument(part);
            v.push_back(d);
        } catch (const std::exception&) {
            throw InputError("", field, text, "expected AZ,EL[,ROLL] in degrees");
        }
    }
    if (v.size() < 2 || v.size() > 3)
        throw InputError("", field, text, "expected AZ,EL[,ROLL] in degrees");
    OrbitView view;
    view.azimuth = v[0];
    view.elevation = v[1];
    view.roll = v.size() > 2 ? v[2] : 0.0;
    return view;
}

std::array<int, 2> parseSizeText(const std::string& text, const std::string& field) {
    static const std::regex re(R"(^\s*(\d{1,9})\s*[xX]\s*(\d{1,9})\s*$)");
    std::smatch m;
    if (!std::regex_match(text, m, re))
        throw InputError("", field, text, "expected WxH, e.g. 512x512");
    const int w = std::stoi(m[1]), h = std::stoi(m[2]);
    if (w < 1 || h < 1)
        throw InputError("", field, text, "image size must be at least 1x1");
    return {w, h};
}

nlohmann::json stopJson(const StopCondition& stop) {
    return {{"kind", std::string(stopKindName(stop.kind))}, {"value", stop.value}};
}

Camera Scene::makeCamera() const {
    if (const auto* orbit = std::get_if<OrbitView>(&camera.view))
        return Camera::fromOrbit(camera.projection, *orbit, grid.boundsLower(), grid.boundsUpper(),
                                 width, height);
    return Camera::fromExplicit(camera.projection, std::get<ExplicitView>(camera.view), width,
                                height);
}

Scene parseScene(const nlohmann::json& input, const std::filesystem::path& path,
                 const SceneOverrides& overrides) {
    return parseScene(input, path, overrides, VolumeReader());
}

Scene parseScene(const nlohmann::json& input, const std::filesystem::path& path,
                 const SceneOverrides& overrides, const VolumeReader& reader) {
    const Reader r(path.string());
    checkOverrides(overrides);
    if (!input.is_object())
        r.fail("", shortDump(input), "a scene must be a JSON object");
    const json j = applyVtkOverrides(applyOverrides(input, overrides), input, overrides);
    r.rejectUnknown(j, "",
                    {"name", "description", "volume", "transfer_function", "camera", "image",
                     "threshold", "stop", "compare", "step", "vtk_camera",
                     "vtk_transfer_function"});

    Scene s;
    s.path = path;
    s.json = j;

    // Names and scalars first: cheap checks before the volume is read.
    if (j.contains("name"))
        s.name = r.text(j["name"], "name");
    else
        s.name = path.empty() ? std::string("scene") : path.stem().string();
    if (j.contains("description"))
        (void)r.text(j["description"], "description");
    if (j.contains("threshold") && j.contains("stop"))
        r.fail("stop", shortDump(j["stop"]),
               "give either \"stop\" or \"threshold\" (its short form), not both");
    if (j.contains("threshold")) {
        s.render.threshold = r.number(j["threshold"], "threshold");
        validateThreshold(s.render.threshold, r.file(), "threshold");
    }
    if (j.contains("stop")) {
        // {"kind": "opacity"|"intensity", "value": T} (SPEC §6); "threshold" is its short form.
        const json& st = j["stop"];
        r.requireObject(st, "stop");
        r.rejectUnknown(st, "stop", {"kind", "value"});
        for (const char* key : {"kind", "value"})
            if (!st.contains(key))
                r.fail(std::string("stop.") + key, shortDump(st),
                       "missing (\"stop\": {\"kind\": \"opacity\"|\"intensity\", \"value\": T})");
        const std::string kind = r.text(st["kind"], "stop.kind");
        const std::optional<StopKind> k = parseStopKind(kind);
        if (!k)
            r.fail("stop.kind", shortDump(st["kind"]), "must be \"opacity\" or \"intensity\"");
        const StopCondition stop{*k, r.number(st["value"], "stop.value")};
        validateStop(stop, r.file(), "stop.value", num(stop.value));
        s.render.stop = stop.kind;
        s.render.threshold = stop.value;
    }
    if (j.contains("step")) {
        const double h = r.number(j["step"], "step");
        if (!(h > 0))
            r.fail("step", num(h), "the sampling step must be > 0 (world units)");
        s.render.step = h;
    }

    // Image size.
    if (j.contains("image")) {
        const json& img = j["image"];
        r.requireObject(img, "image");
        r.rejectUnknown(img, "image", {"width", "height"});
        if (img.contains("width"))
            s.width = r.integer(img["width"], "image.width");
        if (img.contains("height"))
            s.height = r.integer(img["height"], "image.height");
        if (s.width < 1)
            r.fail("image.width", std::to_string(s.width), "image size must be >= 1");
        if (s.height < 1)
            r.fail("image.height", std::to_string(s.height), "image size must be >= 1");
    }
    // Also for the default size, which a small --max-pixels may forbid.
    if (int64_t(s.width) * s.height > overrides.limits.maxPixels)
        r.fail("image", std::to_string(s.width) + "x" + std::to_string(s.height),
               "more than " + std::to_string(overrides.limits.maxPixels) +
                   " pixels, the limit (raise it with --max-pixels N; see docs/inputs.md)");

    // The default pair to compare: two names of SPEC §4.
    if (j.contains("compare")) {
        const json& c = j["compare"];
        r.requireObject(c, "compare");
        r.rejectUnknown(c, "compare", {"a", "b"});
        const auto catalog = algorithmCatalog();
        auto algo = [&](const char* key, std::string& out) {
            if (!c.contains(key))
                return;
            const std::string field = std::string("compare.") + key;
            const std::string name = r.text(c[key], field);
            const bool known = std::any_of(catalog.begin(), catalog.end(),
                                           [&](const AlgorithmInfo& a) { return a.name == name; });
            if (!known) {
                std::string list;
                for (const auto& a : catalog)
                    list += (list.empty() ? "" : ", ") + a.name;
                r.fail(field, name, "unknown algorithm (known: " + list + ")");
            }
            out = name;
        };
        algo("a", s.compareA);
        algo("b", s.compareB);
    }

    // TF and camera as written, then the volume, then what needs the volume.
    const TfRequest tf = readAnyTransferFunction(r, j);
    CameraRequest cam = readAnyCamera(r, j, s.width, s.height);
    auto read = [&] {
        if (!overrides.region)
            return readVolume(r, j, path, overrides.limits, nullptr);
        return readRegionGrid(*overrides.region, [&] {
            return readVolume(r, j, path, overrides.limits, overrides.region);
        });
    };
    s.grid = reader && j.contains("volume") ? reader(j["volume"], read) : read();
    s.tf = tf.preset ? buildPreset(r, tf, s.grid) : tf.tf;
    if (cam.needsDefaultWidth)
        std::get<ExplicitView>(cam.spec.view).width =
            glm::length(s.grid.boundsUpper() - s.grid.boundsLower());
    s.camera = cam.spec;

    // Build the camera once so a degenerate one fails here, naming the scene file.
    try {
        (void)s.makeCamera();
    } catch (const InputError& e) {
        throw e.withFile(r.file());
    }
    return s;
}

namespace {

/// A JSON file read whole, with the scene file's limits: at most kMaxSceneBytes, one message
/// per failure naming the file; `what` names the kind of file in them ("scene file").
json readJsonFile(const std::filesystem::path& path, const std::string& what) {
    const std::string file = path.string();
    std::error_code ec;
    const auto status = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::exists(status))
        throw InputError(file, "", "", what + " not found");
    if (std::filesystem::is_directory(status))
        throw InputError(file, "", "", "is a directory, not a " + what);
    const auto bytes = std::filesystem::file_size(path, ec);
    if (ec)
        throw InputError(file, "", "", "cannot read " + what + ": " + ec.message());
    if (bytes > kMaxSceneBytes)
        throw InputError(file, "", std::to_string(bytes) + " bytes",
                         "too large for a " + what +
                             (what == "scene file" ? " (volumes belong in their own files)" : ""));
    std::ifstream in(path, std::ios::binary);
    if (!in.is_open())
        throw InputError(file, "", "", "cannot open " + what + " (permissions?)");
    std::stringstream text;
    text << in.rdbuf();
    if (in.bad())
        throw InputError(file, "", "", "cannot read " + what);

    try {
        return json::parse(text.str());
    } catch (const json::parse_error& e) {
        // nlohmann's message starts with "[json.exception.parse_error.101] "; keep the rest,
        // which gives the line and column.
        std::string reason = e.what();
        const auto close = reason.find("] ");
        if (reason.rfind("[json.exception.", 0) == 0 && close != std::string::npos)
            reason = reason.substr(close + 2);
        throw InputError(file, "", "", "malformed JSON: " + reason);
    }
}

} // namespace

json readSceneJson(const std::filesystem::path& path) {
    return readJsonFile(path, "scene file");
}

Scene loadScene(const std::filesystem::path& path, const SceneOverrides& overrides) {
    return parseScene(readSceneJson(path), path, overrides);
}

json applyVtkConventions(json scene, const std::filesystem::path& vtkJson) {
    const Reader r(vtkJson.string());
    const json v = readJsonFile(vtkJson, "VTK conventions file");
    if (!v.is_object())
        r.fail("", shortDump(v),
               "must be a JSON object {\"camera\", \"transfer_function\", \"image\"}");
    r.rejectUnknown(v, "", {"camera", "transfer_function", "image"});

    // The image size: the file's, else the scene's, else the default (it sets the orthographic
    // width of the camera check below; parseScene converts again with the final size).
    std::optional<int> width, height;
    if (v.contains("image")) {
        const json& img = v["image"];
        r.requireObject(img, "image");
        r.rejectUnknown(img, "image", {"width", "height"});
        for (const auto& [key, out] : {std::pair{"width", &width}, std::pair{"height", &height}})
            if (img.contains(key)) {
                *out = r.integer(img[key], join("image", key));
                if (**out < 1)
                    r.fail(join("image", key), std::to_string(**out), "image size must be >= 1");
            }
    }
    auto sceneSize = [&](const char* key, int fallback) {
        if (!scene.is_object() || !scene.contains("image") || !scene["image"].is_object() ||
            !scene["image"].contains(key))
            return fallback;
        const json& n = scene["image"][key];
        const bool ok = n.is_number_unsigned() && n.get<uint64_t>() >= 1 &&
                        n.get<uint64_t>() <= uint64_t(INT_MAX);
        return ok ? int(n.get<uint64_t>()) : fallback; // a bad size is parseScene's to report
    };
    const int w = width.value_or(sceneSize("width", 256));
    const int h = height.value_or(sceneSize("height", 256));

    // Each part checked here, so that its errors name this file; parseScene reads it again.
    if (v.contains("camera"))
        (void)readVtkCamera(r, v["camera"], "camera", w, h);
    if (v.contains("transfer_function"))
        (void)readVtkTransferFunction(r, v["transfer_function"], "transfer_function");
    if (!scene.is_object())
        return scene; // parseScene names the scene file

    if (v.contains("camera")) {
        scene.erase("camera");
        scene["vtk_camera"] = v["camera"];
    }
    if (v.contains("transfer_function")) {
        scene.erase("transfer_function");
        scene["vtk_transfer_function"] = v["transfer_function"];
    }
    if (width || height) {
        if (!scene.contains("image") || !scene["image"].is_object())
            scene["image"] = json::object();
        if (width)
            scene["image"]["width"] = *width;
        if (height)
            scene["image"]["height"] = *height;
    }
    return scene;
}

} // namespace dvrx
