// dvrx.Scene: a scene file (dvrx.Scene.load, the CLI's loadScene with its overrides), a scene as
// a dict (Scene.from_dict, parseScene), or a volume straight from a numpy array
// (dvrx.Scene(volume=...)), plus dvrx.read_exr and dvrx.algorithms.

#include <chrono>
#include <cmath>
#include <cstring>
#include <sstream>

#include <pybind11/stl.h>

#include "core/algorithm.h"
#include "io/exr.h"
#include "io/reproduction.h"
#include "io/sha256.h"
#include "io/volume_io.h"
#include "python/py_common.h"
#include "renderers/renderers.h"

namespace dvrx::python {
namespace {

/// The overrides of `dvrx render --size/--view/...` from Python keywords (None: not given).
SceneOverrides makeOverrides(const py::object& size, const py::object& view,
                             const py::object& threshold, const py::object& step,
                             const py::object& projection, const py::object& nanAs,
                             const py::object& maxVoxels, const py::object& maxPixels) {
    SceneOverrides ov;
    if (!size.is_none()) {
        const std::string text = py::repr(size).cast<std::string>();
        std::vector<int> wh;
        try {
            wh = size.cast<std::vector<int>>();
        } catch (const py::cast_error&) {
        }
        if (wh.size() != 2)
            throw InputError("", "size", text, "expected (width, height)");
        if (wh[0] < 1 || wh[1] < 1)
            throw InputError("", "size", text, "image size must be at least 1x1");
        ov.width = wh[0];
        ov.height = wh[1];
    }
    if (!view.is_none()) {
        std::vector<double> v;
        try {
            v = view.cast<std::vector<double>>();
        } catch (const py::cast_error&) {
        }
        if (v.size() < 2 || v.size() > 3 || !std::isfinite(v[0]) || !std::isfinite(v[1]) ||
            (v.size() == 3 && !std::isfinite(v[2])))
            throw InputError("", "view", py::repr(view).cast<std::string>(),
                             "expected (azimuth, elevation[, roll]) in degrees");
        OrbitView o;
        o.azimuth = v[0];
        o.elevation = v[1];
        o.roll = v.size() > 2 ? v[2] : 0.0;
        ov.view = o;
    }
    if (!threshold.is_none()) {
        ov.threshold = threshold.cast<double>();
        validateThreshold(*ov.threshold, "", "threshold");
    }
    if (!step.is_none()) {
        ov.step = step.cast<double>();
        if (!(*ov.step > 0 && std::isfinite(*ov.step)))
            throw InputError("", "step", py::repr(step).cast<std::string>(),
                             "must be a finite number > 0");
    }
    if (!projection.is_none()) {
        const std::string p = projection.cast<std::string>();
        if (p == "orthographic")
            ov.projection = Projection::Orthographic;
        else if (p == "perspective")
            ov.projection = Projection::Perspective;
        else
            throw InputError("", "projection", p, "expected orthographic or perspective");
    }
    if (!nanAs.is_none()) {
        ov.nanAs = nanAs.cast<double>();
        if (!std::isfinite(*ov.nanAs))
            throw InputError("", "nan_as", py::repr(nanAs).cast<std::string>(),
                             "must be a finite number");
    }
    if (!maxVoxels.is_none()) {
        ov.limits.maxVoxels = maxVoxels.cast<int64_t>();
        if (ov.limits.maxVoxels < 8)
            throw InputError("", "max_voxels", std::to_string(ov.limits.maxVoxels), "must be >= 8");
    }
    if (!maxPixels.is_none()) {
        ov.limits.maxPixels = maxPixels.cast<int64_t>();
        if (ov.limits.maxPixels < 1)
            throw InputError("", "max_pixels", std::to_string(ov.limits.maxPixels), "must be >= 1");
    }
    return ov;
}

/// Samples of a numpy array (any strides, one of the SPEC §1 dtypes) into float32, x fastest,
/// with the SHA-256 of its bytes in C order. One pass, no intermediate copy.
template <class T> void convertArray(const py::array& a, std::vector<float>& out, Sha256& sha) {
    const auto* base = static_cast<const char*>(a.data());
    const py::ssize_t nz = a.shape(0), ny = a.shape(1), nx = a.shape(2);
    const py::ssize_t sz = a.strides(0), sy = a.strides(1), sx = a.strides(2);
    float* dst = out.data();
    const bool rowsContiguous = sx == py::ssize_t(sizeof(T));
    std::vector<T> row(rowsContiguous ? 0 : size_t(nx));
    for (py::ssize_t k = 0; k < nz; ++k)
        for (py::ssize_t j = 0; j < ny; ++j) {
            const char* p = base + k * sz + j * sy;
            const T* src = reinterpret_cast<const T*>(p);
            if (!rowsContiguous) {
                for (py::ssize_t i = 0; i < nx; ++i)
                    std::memcpy(&row[size_t(i)], p + i * sx, sizeof(T));
                src = row.data();
            }
            sha.update(src, sizeof(T) * size_t(nx));
            for (py::ssize_t i = 0; i < nx; ++i)
                *dst++ = float(src[i]);
        }
}

const char* dtypeName(const py::dtype& dt) {
    const char kind = dt.kind();
    const auto size = dt.itemsize();
    if (kind == 'u' && size == 1)
        return "uint8";
    if (kind == 'u' && size == 2)
        return "uint16";
    if (kind == 'i' && size == 2)
        return "int16";
    if (kind == 'f' && size == 4)
        return "float32";
    if (kind == 'f' && size == 8)
        return "float64";
    return nullptr;
}

glm::dvec3 vec3Option(const py::object& v, const std::string& field, glm::dvec3 fallback) {
    if (v.is_none())
        return fallback;
    std::vector<double> x;
    try {
        if (py::isinstance<py::float_>(v) || py::isinstance<py::int_>(v))
            x = {v.cast<double>(), v.cast<double>(), v.cast<double>()};
        else
            x = fromPython(v, field).get<std::vector<double>>();
    } catch (const std::exception&) {
    }
    if (x.size() != 3)
        throw InputError("", field, py::repr(v).cast<std::string>(),
                         "expected three numbers (x, y, z) or one for all axes");
    for (int a = 0; a < 3; ++a)
        if (!std::isfinite(x[size_t(a)]))
            throw InputError("", field + "[" + std::to_string(a) + "]",
                             py::repr(v).cast<std::string>(), "must be a finite number");
    return {x[0], x[1], x[2]};
}

/// dvrx.Scene(volume=..., ...): the volume straight from a numpy array [z][y][x].
std::shared_ptr<PyScene> sceneFromArray(py::array volume, const py::object& spacingArg,
                                        const py::object& originArg, const py::object& tf,
                                        const py::object& camera, const py::object& size,
                                        const py::object& threshold, const py::object& step,
                                        const py::object& compare, const py::object& name,
                                        const py::object& nanAs, const py::object& maxVoxels) {
    const auto t0 = std::chrono::steady_clock::now();
    // The array: 3-D, a SPEC §1 dtype, every axis >= 2.
    std::ostringstream shapeText;
    shapeText << "shape (";
    for (py::ssize_t d = 0; d < volume.ndim(); ++d)
        shapeText << (d ? ", " : "") << volume.shape(d);
    shapeText << (volume.ndim() == 1 ? ",)" : ")");
    if (volume.ndim() != 3)
        throw InputError("", "volume", shapeText.str(),
                         "expected a 3-D array indexed [z][y][x] (C order, x fastest)");
    // Big-endian (or other non-native) data: to native byte order first (numpy's astype).
    if (!volume.dtype().attr("isnative").cast<bool>())
        volume = volume.attr("astype")(volume.dtype().attr("newbyteorder")("="));
    const char* dtype = dtypeName(volume.dtype());
    if (!dtype)
        throw InputError("", "volume.dtype", py::str(volume.dtype()).cast<std::string>(),
                         "unsupported dtype (one of: uint8, uint16, int16, float32, float64; "
                         "convert with .astype())");
    const glm::ivec3 dims(int(volume.shape(2)), int(volume.shape(1)), int(volume.shape(0)));
    for (int a = 0; a < 3; ++a)
        if (dims[a] < 2)
            throw InputError("", "volume", shapeText.str(), "every dimension must be >= 2");
    ResourceLimits limits;
    if (!maxVoxels.is_none())
        limits.maxVoxels = maxVoxels.cast<int64_t>();
    const int64_t voxels = int64_t(dims.x) * dims.y * dims.z;
    if (voxels > limits.maxVoxels)
        throw InputError("", "volume", shapeText.str(),
                         "more than " + std::to_string(limits.maxVoxels) +
                             " samples, the limit (max_voxels=; see docs/inputs.md)");
    const glm::dvec3 spacing = vec3Option(spacingArg, "spacing", glm::dvec3(1.0));
    for (int a = 0; a < 3; ++a)
        if (!(spacing[a] > 0))
            throw InputError("", "spacing[" + std::to_string(a) + "]",
                             nlohmann::json(spacing[a]).dump(), "spacing must be > 0");
    const glm::dvec3 origin = vec3Option(originArg, "origin", glm::dvec3(0.0));
    std::optional<double> nan;
    if (!nanAs.is_none())
        nan = nanAs.cast<double>();

    // The samples: one pass into the grid's float32 buffer, with the GIL released.
    std::vector<float> values(static_cast<size_t>(voxels));
    std::string sha;
    {
        py::gil_scoped_release release;
        Sha256 h;
        const std::string d = dtype;
        if (d == "uint8")
            convertArray<uint8_t>(volume, values, h);
        else if (d == "uint16")
            convertArray<uint16_t>(volume, values, h);
        else if (d == "int16")
            convertArray<int16_t>(volume, values, h);
        else if (d == "float32")
            convertArray<float>(volume, values, h);
        else
            convertArray<double>(volume, values, h);
        sha = h.hexDigest();
        checkFinite(values, dims, nan, "volume");
    }
    std::pair<float, float> range{0.0f, 0.0f};
    if (!values.empty()) {
        const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
        range = {*lo, *hi};
    }

    // Everything but the volume goes through the scene parser, so a TF, camera, size or
    // threshold is checked and named exactly as in a scene file. The parser reads a 2×2×2
    // constant volume with the array's bounding box (same camera, same default TF scale);
    // the array's grid then replaces it.
    nlohmann::json j = nlohmann::json::object();
    if (!name.is_none())
        j["name"] = name.cast<std::string>();
    const glm::dvec3 extent = glm::dvec3(dims - 1) * spacing;
    j["volume"] = {{"generator", "constant"},
                   {"dims", {2, 2, 2}},
                   {"spacing", {extent.x, extent.y, extent.z}},
                   {"origin", {origin.x, origin.y, origin.z}},
                   {"params", {{"value", 0.0}}}};
    nlohmann::json tfJson;
    if (tf.is_none())
        tfJson = {{"preset", TransferFunction::presetNames().front()}};
    else if (py::isinstance<py::str>(tf))
        tfJson = {{"preset", tf.cast<std::string>()}};
    else if (py::isinstance<py::dict>(tf))
        tfJson = fromPython(tf, "transfer_function");
    else
        tfJson = {{"points", fromPython(tf, "transfer_function.points")}};
    if (tfJson.is_object() && tfJson.contains("preset") && !tfJson.contains("range"))
        tfJson["range"] = {double(range.first), range.second > range.first
                                                    ? double(range.second)
                                                    : double(range.first) + 1.0};
    j["transfer_function"] = tfJson;
    if (!camera.is_none())
        j["camera"] = fromPython(camera, "camera");
    if (!size.is_none()) {
        std::vector<int> wh;
        try {
            wh = size.cast<std::vector<int>>();
        } catch (const py::cast_error&) {
        }
        if (wh.size() != 2)
            throw InputError("", "size", py::repr(size).cast<std::string>(),
                             "expected (width, height)");
        j["image"] = {{"width", wh[0]}, {"height", wh[1]}};
    }
    if (!threshold.is_none())
        j["threshold"] = fromPython(threshold, "threshold");
    if (!step.is_none())
        j["step"] = fromPython(step, "step");
    if (!compare.is_none()) {
        const auto ab = compare.cast<std::vector<std::string>>();
        if (ab.size() != 2)
            throw InputError("", "compare", py::repr(compare).cast<std::string>(),
                             "expected (a, b)");
        j["compare"] = {{"a", ab[0]}, {"b", ab[1]}};
    }
    SceneOverrides ov;
    ov.limits = limits;
    auto out = std::make_shared<PyScene>();
    out->scene = parseScene(j, "", ov);
    Scene& s = out->scene;
    if (name.is_none())
        s.name = "array";
    s.grid = Grid(dims, spacing, origin, std::move(values), GridProvenance{"numpy", sha, dtype});
    // What the EXR's dvrx:scene records: the array by its dims, dtype and SHA-256.
    s.json["volume"] = {{"source", "numpy"},
                        {"dims", {dims.x, dims.y, dims.z}},
                        {"dtype", dtype},
                        {"sha256", sha},
                        {"spacing", {spacing.x, spacing.y, spacing.z}},
                        {"origin", {origin.x, origin.y, origin.z}}};
    out->loadSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
}

py::array volumeView(const py::object& self) {
    const Grid& g = self.cast<PyScene&>().scene.grid;
    const glm::ivec3 d = g.dims();
    const py::ssize_t f = sizeof(float);
    py::array a(py::dtype::of<float>(), {py::ssize_t(d.z), py::ssize_t(d.y), py::ssize_t(d.x)},
                {f * d.x * d.y, f * d.x, f}, g.values().data(), self);
    py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
    return a;
}

std::string sceneRepr(const PyScene& p) {
    const Scene& s = p.scene;
    const glm::ivec3 d = s.grid.dims();
    std::ostringstream os;
    os << "<dvrx.Scene '" << s.name << "': volume " << d.x << "x" << d.y << "x" << d.z << " "
       << s.grid.provenance().dtype << " from " << s.grid.provenance().source << ", image "
       << s.width << "x" << s.height
       << (s.render.stop == StopKind::Intensity ? ", stop intensity:" : ", threshold ")
       << s.render.threshold << ">";
    return os.str();
}

py::tuple vec3Tuple(glm::dvec3 v) {
    return py::make_tuple(v.x, v.y, v.z);
}

py::list algorithmList() {
    py::list out;
    for (const AlgorithmInfo& a : builtAlgorithms().all()) {
        py::dict d;
        d["name"] = a.name;
        d["basis"] = basisName(a.basis);
        d["interpolation"] = interpolationName(a.interpolation);
        d["sampling"] = samplingName(a.sampling);
        d["reciprocal"] = a.reciprocal.empty() ? py::object(py::none()) : py::str(a.reciprocal);
        d["pair"] = a.pairName.empty() ? py::object(py::none()) : py::str(a.pairName);
        d["takes_step"] = a.takesStep;
        d["reference"] = a.isReference();
        d["built"] = a.built();
        d["description"] = a.description;
        out.append(d);
    }
    return out;
}

py::tuple readExrFile(const std::string& path) {
    LayeredImage img = [&] {
        py::gil_scoped_release release;
        return readExr(path);
    }();
    py::dict layers;
    for (const std::string& n : img.channelNames())
        layers[py::str(n)] = ownedChannel(std::move(*img.find(n)), img.width(), img.height());
    py::dict attributes;
    for (const auto& [k, v] : img.attributes())
        attributes[py::str(k)] = py::str(v);
    return py::make_tuple(img.width(), img.height(), layers, attributes);
}

} // namespace

void bindScene(py::module_& m) {
    py::class_<PyCancelToken, std::shared_ptr<PyCancelToken>>(
        m, "CancelToken",
        "Asks running renders to stop: pass it as cancel= to render/compare/crossval/probe_*, "
        "call cancel() from any thread; the call then raises dvrx.Cancelled.")
        .def(py::init<>())
        .def(
            "cancel", [](PyCancelToken& t) { t.token.cancel(); }, "Cancel (thread-safe).")
        .def(
            "reset", [](PyCancelToken& t) { t.token.reset(); }, "Make the token usable again.")
        .def_property_readonly(
            "cancelled", [](const PyCancelToken& t) { return t.token.cancelled(); },
            "True once cancel() was called.")
        .def("__repr__", [](const PyCancelToken& t) {
            return std::string("<dvrx.CancelToken ") +
                   (t.token.cancelled() ? "cancelled" : "not cancelled") + ">";
        });

    py::class_<PyScene, std::shared_ptr<PyScene>>(m, "Scene", R"doc(
A scene (SPEC §9): volume, transfer function, camera, image size, threshold, default pair.

dvrx.Scene.load(path, ...) reads a scene file as `dvrx render` does; dvrx.Scene.from_dict(d)
parses a scene given as a dict; dvrx.Scene(volume=array, ...) takes the volume straight from a
numpy array indexed [z][y][x] (C order, x fastest) of dtype uint8, uint16, int16, float32 or
float64 (any strides; converted to the grid's float32 in one pass).)doc")
        .def(py::init(&sceneFromArray), py::kw_only(), py::arg("volume"),
             py::arg("spacing") = py::none(), py::arg("origin") = py::none(),
             py::arg("tf") = py::none(), py::arg("camera") = py::none(),
             py::arg("size") = py::none(), py::arg("threshold") = py::none(),
             py::arg("step") = py::none(), py::arg("compare") = py::none(),
             py::arg("name") = py::none(), py::arg("nan_as") = py::none(),
             py::arg("max_voxels") = py::none(), R"doc(
A scene around a numpy volume.

volume: 3-D array [z][y][x] (uint8, uint16, int16, float32, float64; NaN/Inf need nan_as).
spacing, origin: (x, y, z) or one number (default 1 and 0).
tf: a dict in the scene form ({"points": [[v, r, g, b, sigma], ...]}, {"alpha_points": ...,
    "unit_distance": d} or {"preset": name}), a list of [v, r, g, b, sigma] points, or a preset
    name (default: the first preset over the array's value range).
camera: a dict in the scene form (orbit: azimuth, elevation, roll, zoom, projection; or
    explicit: eye, center, up, width / fov_y).
size: (width, height), default (256, 256). threshold, step: as the scene keys.
compare: the default pair (a, b).)doc")
        .def_static(
            "load",
            [](const std::string& path, const py::object& size, const py::object& view,
               const py::object& threshold, const py::object& step, const py::object& projection,
               const py::object& nanAs, const py::object& maxVoxels, const py::object& maxPixels,
               const py::object& stop) {
                SceneOverrides ov = makeOverrides(size, view, threshold, step, projection, nanAs,
                                                  maxVoxels, maxPixels);
                if (!stop.is_none()) {
                    const std::string text = py::str(stop).cast<std::string>();
                    if (!py::isinstance<py::str>(stop))
                        throw InputError("", "stop", text, "expected a string KIND:T");
                    if (ov.threshold)
                        throw InputError(
                            "", "stop", text,
                            "give either stop or threshold (its short form), not both");
                    ov.stop = parseStopText(text, "stop");
                }
                auto out = std::make_shared<PyScene>();
                const auto t0 = std::chrono::steady_clock::now();
                {
                    py::gil_scoped_release release;
                    out->scene = loadScene(path, ov);
                }
                out->loadSeconds =
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
                return out;
            },
            py::arg("path"), py::kw_only(), py::arg("size") = py::none(),
            py::arg("view") = py::none(), py::arg("threshold") = py::none(),
            py::arg("step") = py::none(), py::arg("projection") = py::none(),
            py::arg("nan_as") = py::none(), py::arg("max_voxels") = py::none(),
            py::arg("max_pixels") = py::none(), py::arg("stop") = py::none(), R"doc(
Load a scene file, as `dvrx render SCENE` does. The keywords are the command line's overrides:
size=(W, H) (--size), view=(az, el[, roll]) (--view), threshold (--threshold), step (--step),
projection ("orthographic"/"perspective"), nan_as, max_voxels, max_pixels, stop="KIND:T"
(--stop: "opacity:T" or "intensity:T").
Raises dvrx.InputError naming the file, field and value.)doc")
        .def_static(
            "from_dict",
            [](const py::object& scene, const std::string& path, const py::object& size,
               const py::object& view, const py::object& threshold, const py::object& step,
               const py::object& projection) {
                const nlohmann::json j = fromPython(scene, "");
                const SceneOverrides ov = makeOverrides(size, view, threshold, step, projection,
                                                        py::none(), py::none(), py::none());
                auto out = std::make_shared<PyScene>();
                const auto t0 = std::chrono::steady_clock::now();
                {
                    py::gil_scoped_release release;
                    out->scene = parseScene(j, path, ov);
                }
                out->loadSeconds =
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
                return out;
            },
            py::arg("scene"), py::arg("path") = "", py::kw_only(), py::arg("size") = py::none(),
            py::arg("view") = py::none(), py::arg("threshold") = py::none(),
            py::arg("step") = py::none(), py::arg("projection") = py::none(), R"doc(
A scene given as a dict in the scene file's form (scenes/README.md). `path` names it in error
messages and anchors relative volume paths (as if the dict were that file).)doc")
        .def_property_readonly(
            "path", [](const PyScene& s) { return s.scene.path.string(); },
            "The scene file (\"\" for a scene made in Python).")
        .def_property_readonly(
            "name", [](const PyScene& s) { return s.scene.name; }, "The scene's name.")
        .def_property_readonly(
            "width", [](const PyScene& s) { return s.scene.width; }, "Image width (pixels).")
        .def_property_readonly(
            "height", [](const PyScene& s) { return s.scene.height; }, "Image height (pixels).")
        .def_property_readonly(
            "size", [](const PyScene& s) { return py::make_tuple(s.scene.width, s.scene.height); },
            "(width, height).")
        .def_property_readonly(
            "dims",
            [](const PyScene& s) {
                const glm::ivec3 d = s.scene.grid.dims();
                return py::make_tuple(d.x, d.y, d.z);
            },
            "Grid vertices (nx, ny, nz).")
        .def_property_readonly(
            "spacing", [](const PyScene& s) { return vec3Tuple(s.scene.grid.spacing()); },
            "Vertex spacing (x, y, z), world units.")
        .def_property_readonly(
            "origin", [](const PyScene& s) { return vec3Tuple(s.scene.grid.origin()); },
            "World position of vertex (0, 0, 0).")
        .def_property_readonly(
            "dtype", [](const PyScene& s) { return s.scene.grid.provenance().dtype; },
            "The volume's stored type on input.")
        .def_property_readonly(
            "source", [](const PyScene& s) { return s.scene.grid.provenance().source; },
            "Where the volume came from (file, generator:<name> or numpy).")
        .def_property_readonly(
            "sha256", [](const PyScene& s) { return s.scene.grid.provenance().sha256; },
            "SHA-256 of the volume's payload as read.")
        .def_property_readonly(
            "threshold", [](const PyScene& s) { return s.scene.render.threshold; },
            "The stopping condition A >= T (SPEC §6).")
        .def_property_readonly(
            "step", [](const PyScene& s) { return s.scene.render.step; },
            "Regular sampling step (world units; 0: the default).")
        .def_property_readonly(
            "compare",
            [](const PyScene& s) { return py::make_tuple(s.scene.compareA, s.scene.compareB); },
            "The default pair (a, b).")
        .def_property_readonly(
            "value_range",
            [](const PyScene& s) {
                const auto [lo, hi] = s.scene.grid.valueRange();
                return py::make_tuple(lo, hi);
            },
            "(smallest, largest) sample.")
        .def_property_readonly(
            "volume", &volumeView,
            "The grid's float32 samples as a read-only array [z][y][x] (a view, no copy).")
        .def_property_readonly(
            "json", [](const PyScene& s) { return toPython(s.scene.json); },
            "The scene as written, after overrides (what the EXR's dvrx:scene records).")
        .def_property_readonly(
            "load_seconds", [](const PyScene& s) { return s.loadSeconds; },
            "Seconds it took to load or build the scene.")
        .def("__repr__", &sceneRepr);

    m.def("_read_exr", &readExrFile, py::arg("path"));
    m.def("algorithms", &algorithmList, R"doc(
Every algorithm of SPEC §4 as a dict: name, basis, interpolation, sampling, reciprocal, pair,
takes_step, reference, built, description (what `dvrx list` shows).)doc");
}

} // namespace dvrx::python
