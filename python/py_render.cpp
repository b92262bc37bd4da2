// dvrx.render and dvrx.Render: one algorithm on a scene, as `dvrx render` runs it — the same
// RenderOptions, the same reproduction attributes, the same EXR (Render.save).

#include <sstream>

#include <pybind11/stl.h>

#include "core/parallel.h"
#include "io/exr.h"
#include "io/png_preview.h"
#include "io/reproduction.h"
#include "python/py_common.h"

namespace dvrx::python {
namespace {

/// What dvrx.Render wraps: the library's result with its attributes filled in.
struct PyRender {
    std::string algorithm;
    RenderResult result;
    py::object rgba; ///< H×W×4, made on first use
};

/// Write `image` as `dvrx render -o` does (and, with preview, the PNG beside it); InputError
/// naming "path" for a bad name or folder.
void saveExr(const LayeredImage& image, const std::string& path, bool preview) {
    const std::filesystem::path p = path;
    if (p.extension() != ".exr")
        throw InputError("", "path", path, "expected a file name ending in .exr");
    py::gil_scoped_release release;
    try {
        writeExr(image, p);
        if (preview)
            writeImagePng(image, (p.parent_path() / p.stem()).string() + ".png");
    } catch (const InputError& e) {
        throw InputError(e.file(), e.field() == "-o" ? "path" : e.field(), e.value(), e.reason());
    }
}

std::shared_ptr<PyRender> render(const PyScene& ps, const std::string& algoName,
                                 const py::object& metrics, int threads,
                                 const py::object& threshold, const py::object& step,
                                 bool earlyExit, bool emptySpaceSkipping, bool fullStats,
                                 const std::string& traversal, const std::string& order,
                                 const py::object& progress, const py::object& cancel) {
    const Scene& scene = ps.scene;
    RunOptions o;
    o.threads = threads;
    o.metrics = metrics;
    o.threshold = threshold;
    o.step = step;
    o.earlyExit = earlyExit;
    o.emptySpaceSkipping = emptySpaceSkipping;
    o.fullStats = fullStats;
    o.traversal = traversal;
    o.order = order;
    o.progress = progress;
    o.cancel = cancel;
    const AlgorithmInfo& algo = requireAlgorithm(algoName, "algo");
    RenderOptions ro = makeRenderOptions(o, scene, "all");
    Interruptible run(o, algo.name, int64_t(scene.width) * scene.height);
    run.attach(ro);

    auto out = std::make_shared<PyRender>();
    out->algorithm = algo.name;
    out->result = run.run([&] {
        const Camera camera = scene.makeCamera();
        RenderResult r = algo.render(scene.volume(), camera, ro);
        // The attributes of `dvrx render -o` (io/reproduction.h).
        LayeredImage& img = r.image;
        addSceneAttributes(img, scene, camera);
        addRunAttributes(img, "", algo.name, ro, r);
        return r;
    });
    LayeredImage& img = out->result.image;
    img.attributes()["dvrx:command"] =
        pythonCommand("render(" + py::repr(py::str(scene.path.string())).cast<std::string>() +
                      ", algo='" + algo.name + "')");
    img.attributes()["dvrx:timeLoadSeconds"] = nlohmann::json(ps.loadSeconds).dump();
    return out;
}

std::string renderRepr(const PyRender& r) {
    std::ostringstream os;
    os.precision(4);
    os << "<dvrx.Render " << r.algorithm << " " << r.result.image.width() << "x"
       << r.result.image.height() << " in " << r.result.seconds << " s, "
       << r.result.image.channelNames().size() << " layers>";
    return os.str();
}

} // namespace

void bindRender(py::module_& m) {
    py::class_<PyRender, std::shared_ptr<PyRender>>(m, "Render", R"doc(
One algorithm's render of a scene (the result of dvrx.render): the image, the metric layers,
the renderer's counters and its time. Arrays are read-only views of the result (no copy).)doc")
        .def_property_readonly(
            "algorithm", [](const PyRender& r) { return r.algorithm; }, "The algorithm's name.")
        .def_property_readonly(
            "width", [](const PyRender& r) { return r.result.image.width(); }, "Pixels.")
        .def_property_readonly(
            "height", [](const PyRender& r) { return r.result.image.height(); }, "Pixels.")
        .def_property_readonly(
            "seconds", [](const PyRender& r) { return r.result.seconds; },
            "Wall time of the render itself (RenderResult::seconds, the CLI's `seconds`).")
        .def_property_readonly(
            "stats", [](const PyRender& r) { return r.result.stats; },
            "The renderer's counters: segments, rays_hit, ...")
        .def_property_readonly(
            "rgba",
            [](py::object self) {
                PyRender& r = self.cast<PyRender&>();
                if (!r.rgba) {
                    r.rgba = rgbaArray(r.result.image, "");
                    py::detail::array_proxy(r.rgba.ptr())->flags &=
                        ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
                }
                return r.rgba;
            },
            "Premultiplied linear RGBA, float32, shape (height, width, 4); row 0 is the top.")
        .def_property_readonly(
            "layers",
            [](py::object self) { return channelViews(self.cast<PyRender&>().result.image, self); },
            "Every channel of the EXR by name (R, G, B, A, metrics.ncells, ...): read-only "
            "float32 arrays (height, width), views of the result.")
        .def_property_readonly(
            "channels", [](const PyRender& r) { return r.result.image.channelNames(); },
            "Channel names in the order they were made.")
        .def_property_readonly(
            "attributes", [](const PyRender& r) { return r.result.image.attributes(); },
            "The EXR header attributes (dvrx:version, dvrx:camera, ...).")
        .def(
            "save",
            [](const PyRender& r, const std::string& path, bool preview) {
                saveExr(r.result.image, path, preview);
            },
            py::arg("path"), py::kw_only(), py::arg("preview") = false,
            "Write the EXR `dvrx render -o PATH` writes (same channels, same attributes); with "
            "preview=True also the PNG preview beside it.")
        .def("__repr__", &renderRepr);

    m.def("render", &render, py::arg("scene"), py::arg("algo") = "ray-exact",
          py::arg("metrics") = "all", py::arg("threads") = 0, py::kw_only(),
          py::arg("threshold") = py::none(), py::arg("step") = py::none(),
          py::arg("early_exit") = true, py::arg("empty_space_skipping") = true,
          py::arg("full_stats") = false, py::arg("traversal") = "cell-walk",
          py::arg("order") = "front-to-back", py::arg("progress") = py::none(),
          py::arg("cancel") = py::none(), R"doc(
Render `scene` with one algorithm, as `dvrx render SCENE --algo ALGO` does.

metrics: "all" (default), "none", "ncells,vdist" or a list of names (SPEC §6).
threads: worker threads (0: all cores). threshold, step: replace the scene's for this render.
early_exit, empty_space_skipping, full_stats, traversal ("cell-walk"/"embree-faces"),
order ("front-to-back"/"back-to-front"): as --no-early-exit, --no-empty-skip, --stats,
--traversal, --order. progress: True shows the CLI's bar on a terminal; a callable gets
(done_pixels, total_pixels) about every 20 ms. cancel: a dvrx.CancelToken.
The GIL is released while rendering; Ctrl-C cancels the render and raises KeyboardInterrupt.
Raises dvrx.InputError for bad input, dvrx.Cancelled when the token was cancelled.)doc");
}

} // namespace dvrx::python
