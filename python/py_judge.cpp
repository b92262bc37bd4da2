// dvrx.judge: crossval/judge.h's typed API (SPEC §11) — an outside renderer's image (a file, as
// `dvrx judge` reads it, or a numpy array) against dvrx's reference, with the fitted conventions,
// the residual, its explanation by the reference's data and the gate; one serialiser (toJson).

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "crossval/judge.h"
#include "io/outside_image.h"
#include "python/py_common.h"
#include "renderers/renderers.h"

namespace dvrx::python {
namespace {

struct PyJudgement {
    crossval::JudgeResult result;
    nlohmann::json json;
};

std::optional<double> optionalBound(const py::object& v, const char* field) {
    if (v.is_none())
        return std::nullopt;
    const double d = v.cast<double>();
    if (!(d >= 0 && std::isfinite(d)))
        throw InputError("", field, nlohmann::json(d).dump(), "tolerances must be finite and >= 0");
    return d;
}

std::optional<std::array<double, 3>> backgroundArg(const py::object& bg) {
    if (bg.is_none())
        return std::nullopt;
    std::vector<double> v;
    try {
        v = bg.cast<std::vector<double>>();
    } catch (const py::cast_error&) {
    }
    if (v.size() != 3 ||
        !std::all_of(v.begin(), v.end(), [](double x) { return x >= 0 && x <= 1; }))
        throw InputError("", "background", py::repr(bg).cast<std::string>(),
                         "expected (r, g, b) with each component in [0, 1]");
    return std::array<double, 3>{v[0], v[1], v[2]};
}

/// A (H, W, 4) RGBA or (H, W, 3) RGB array, decoded as a file's values are (io/outside_image.h).
crossval::JudgedImage fromArray(const py::array& arr, const OutsideImageOptions& options) {
    const auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(arr);
    if (!a || a.ndim() != 3)
        throw InputError("array", "image",
                         "shape " + py::repr(arr.attr("shape")).cast<std::string>(),
                         "expected a (height, width, 4) RGBA or (height, width, 3) RGB array");
    if (a.shape(2) == 3 && !options.background) // io's message names --background
        throw InputError("array", "image", "3 channels",
                         "an RGB image without alpha needs background=(r, g, b): it is compared "
                         "as colour composited over it");
    return crossval::judgedImage(outsideImageFromArray("array", int(a.shape(1)), int(a.shape(0)),
                                                       int(a.shape(2)), a.data(), options),
                                 "array");
}

std::shared_ptr<PyJudgement>
judge(const PyScene& ps, const py::object& image, const std::string& reference, bool fit,
      bool linear, bool srgb, bool straightAlpha, const py::object& background,
      const std::string& layer, double ppd, const py::object& failRms, const py::object& failFlip,
      const py::object& failMax, const py::object& failResidual, const py::object& failPercent,
      double fail, int worst, const py::object& metrics, int threads, const py::object& threshold,
      const py::object& step, const py::object& progress, const py::object& cancel) {
    const Scene& scene = ps.scene;
    RunOptions o;
    o.threads = threads;
    o.metrics = metrics;
    o.threshold = threshold;
    o.step = step;
    o.progress = progress;
    o.cancel = cancel;
    requireAlgorithm(reference, "reference");
    const auto bg = backgroundArg(background);
    OutsideImageOptions io;
    io.layer = layer;
    io.linear = linear;
    io.srgb = srgb;
    io.straightAlpha = straightAlpha;
    io.background = bg;
    crossval::JudgedImage test;
    if (py::isinstance<py::str>(image) || py::hasattr(image, "__fspath__")) {
        const std::string path = py::str(image).cast<std::string>();
        test = crossval::judgedImage(readOutsideImage(path, io), path);
    } else {
        if (!layer.empty())
            throw InputError("array", "layer", layer, "a layer names channels of an EXR file");
        test = fromArray(image.cast<py::array>(), io);
    }
    if (!(ppd > 0))
        throw InputError("", "ppd", std::to_string(ppd), "pixels per degree must be > 0");
    if (worst < 0)
        throw InputError("", "worst", std::to_string(worst), "must be >= 0");
    crossval::JudgeRequest req;
    req.reference = reference;
    req.options = makeRenderOptions(o, scene, "all");
    req.fit = fit;
    if (bg)
        req.background = *bg;
    req.pixelsPerDegree = ppd;
    req.failRms = optionalBound(failRms, "fail_rms");
    req.failFlip = optionalBound(failFlip, "fail_flip");
    req.failMaxAbs = optionalBound(failMax, "fail_max");
    req.failResidualRms = optionalBound(failResidual, "fail_residual");
    req.failPercent = optionalBound(failPercent, "fail_percent");
    if (!(fail >= 0))
        throw InputError("", "fail", std::to_string(fail), "must be >= 0");
    req.failPixel = fail;
    req.worstPixels = worst;
    req.probeArgs = scene.path.string();
    Interruptible run(o, "judge " + test.name, int64_t(scene.width) * scene.height);
    run.attach(req.options);
    auto out = std::make_shared<PyJudgement>();
    out->result = run.run([&] { return crossval::judge(builtAlgorithms(), scene, test, req); });
    out->result.layers.attributes()["dvrx:command"] = pythonCommand("judge(...)");
    out->json = crossval::toJson(out->result);
    return out;
}

} // namespace

void bindJudge(py::module_& m) {
    py::class_<PyJudgement, std::shared_ptr<PyJudgement>>(m, "Judgement", R"doc(
An outside image judged against dvrx's reference (the result of dvrx.judge, SPEC §11,
docs/judge.md): the errors before any fit, the fitted conventions, the residual after them, its
explanation by the reference's data-level layers, the gate's verdict and every layer of
`dvrx judge -o`.)doc")
        .def_property_readonly(
            "verdict", [](const PyJudgement& j) { return j.result.pass ? "pass" : "fail"; },
            "\"pass\" or \"fail\" (the gate's bounds).")
        .def_property_readonly(
            "passed", [](const PyJudgement& j) { return j.result.pass; }, "verdict == \"pass\".")
        .def_property_readonly(
            "summary", [](const PyJudgement& j) { return j.result.summary; },
            "The verdict sentence.")
        .def_property_readonly(
            "rms", [](const PyJudgement& j) { return j.result.rms; }, "RMS before any fit.")
        .def_property_readonly(
            "ssim", [](const PyJudgement& j) { return j.result.ssim; }, "Mean SSIM.")
        .def_property_readonly(
            "flip", [](const PyJudgement& j) { return j.result.flip; }, "Mean FLIP.")
        .def_property_readonly(
            "residual_rms", [](const PyJudgement& j) { return j.result.residualRms; },
            "RMS after the fitted conventions.")
        .def_property_readonly(
            "conventions", [](const PyJudgement& j) { return toPython(j.json["conventions"]); },
            "shift_px, flip_y, straight_alpha, gamma, encoding, unit_distance_factor, "
            "sample_step.")
        .def_property_readonly(
            "json", [](const PyJudgement& j) { return toPython(j.json); },
            "Everything, as `dvrx judge --json` prints it.")
        .def_property_readonly(
            "layers",
            [](py::object self) {
                return channelViews(self.cast<PyJudgement&>().result.layers, self);
            },
            "Every layer by name (ref.R, ref.chord, test.A, diff.A, ssim.R, flip.error, "
            "fit.A, resid.A, ...).")
        .def("__repr__", [](const PyJudgement& j) {
            return "<dvrx.Judgement " + std::string(j.result.pass ? "pass" : "fail") + ": " +
                   j.result.summary + ">";
        });

    m.def(
        "riemann_sum",
        [](const PyScene& ps, double step, int threads) {
            const Scene& scene = ps.scene;
            if (!(step > 0) || !std::isfinite(step))
                throw InputError("", "step", std::to_string(step), "must be a finite number > 0");
            std::array<std::vector<float>, 4> planes;
            {
                py::gil_scoped_release release;
                planes = crossval::riemannSum(scene.volume(), scene.makeCamera(), step, threads);
            }
            LayeredImage img(scene.width, scene.height);
            const char* names[4] = {"R", "G", "B", "A"};
            for (int c = 0; c < 4; ++c)
                img.addChannel(names[c]) = std::move(planes[size_t(c)]);
            return rgbaArray(img, "");
        },
        py::arg("scene"), py::arg("step"), py::kw_only(), py::arg("threads") = 0, R"doc(
The left Riemann sum of the emission-absorption integral at `step` (world units) along every
pixel's ray: dvrx.judge's model of a plain sampling ray caster (docs/judge.md), as a (height,
width, 4) premultiplied RGBA array.)doc");

    m.def("judge", &judge, py::arg("scene"), py::arg("image"), py::arg("reference") = "ray-exact",
          py::kw_only(), py::arg("fit") = true, py::arg("linear") = false, py::arg("srgb") = false,
          py::arg("straight_alpha") = false, py::arg("background") = py::none(),
          py::arg("layer") = "", py::arg("ppd") = 67.0, py::arg("fail_rms") = py::none(),
          py::arg("fail_flip") = py::none(), py::arg("fail_max") = py::none(),
          py::arg("fail_residual") = py::none(), py::arg("fail_percent") = py::none(),
          py::arg("fail") = 1e-6, py::arg("worst") = 10, py::arg("metrics") = "all",
          py::arg("threads") = 0, py::arg("threshold") = py::none(), py::arg("step") = py::none(),
          py::arg("progress") = py::none(), py::arg("cancel") = py::none(), R"doc(
Judge an outside renderer's image against dvrx's reference, as `dvrx judge SCENE IMAGE` does
(SPEC §11). image: a file (.exr, .png, .pfm, .npy; linear, srgb, straight_alpha, background and
layer as the command's options) or a numpy array (height, width, 4) of premultiplied linear RGBA
(or (height, width, 3) with background=). fit=False measures only. fail_rms, fail_flip, fail_max,
fail_residual, fail_percent (with fail): the gate. The other keywords as dvrx.render.)doc");
}

} // namespace dvrx::python
