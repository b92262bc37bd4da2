#include "io/scene.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <sstream>

#include "core/algorithm.h"
#include "core/error.h"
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
    if (o.threshold)
        j["threshold"] = *o.threshold;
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

Grid readVolume(const Reader& r, const json& j, const std::filesystem::path& scenePath,
                const ResourceLimits& limits) {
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
    // Relative paths are relative to the scene file's folder (SPEC §9).
    const std::filesystem::path p(file);
    req.file = p.is_absolute() || scenePath.empty() ? p : scenePath.parent_path() / p;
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
    const json j = applyOverrides(input, overrides);
    r.rejectUnknown(j, "",
                    {"name", "description", "volume", "transfer_function", "camera", "image",
                     "threshold", "compare", "step"});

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
    if (j.contains("threshold")) {
        s.render.threshold = r.number(j["threshold"], "threshold");
        validateThreshold(s.render.threshold, r.file(), "threshold");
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
    const TfRequest tf = readTransferFunction(r, j);
    CameraRequest cam = readCamera(r, j);
    auto read = [&] { return readVolume(r, j, path, overrides.limits); };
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

Scene loadScene(const std::filesystem::path& path, const SceneOverrides& overrides) {
    const std::string file = path.string();
    std::error_code ec;
    const auto status = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::exists(status))
        throw InputError(file, "", "", "scene file not found");
    if (std::filesystem::is_directory(status))
        throw InputError(file, "", "", "is a directory, not a scene file");
    const auto bytes = std::filesystem::file_size(path, ec);
    if (ec)
        throw InputError(file, "", "", "cannot read scene file: " + ec.message());
    if (bytes > kMaxSceneBytes)
        throw InputError(file, "", std::to_string(bytes) + " bytes",
                         "too large for a scene file (volumes belong in their own files)");
    std::ifstream in(path, std::ios::binary);
    if (!in.is_open())
        throw InputError(file, "", "", "cannot open scene file (permissions?)");
    std::stringstream text;
    text << in.rdbuf();
    if (in.bad())
        throw InputError(file, "", "", "cannot read scene file");

    json j;
    try {
        j = json::parse(text.str());
    } catch (const json::parse_error& e) {
        // nlohmann's message starts with "[json.exception.parse_error.101] "; keep the rest,
        // which gives the line and column.
        std::string what = e.what();
        const auto close = what.find("] ");
        if (what.rfind("[json.exception.", 0) == 0 && close != std::string::npos)
            what = what.substr(close + 2);
        throw InputError(file, "", "", "malformed JSON: " + what);
    }
    return parseScene(j, path, overrides);
}

} // namespace dvrx
