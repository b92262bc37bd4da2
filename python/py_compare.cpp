// dvrx.compare, dvrx.crossval, dvrx.probe_pixel, dvrx.probe_cell: crossval/'s typed API
// (comparison.h, probe.h) with the requests `dvrx compare`, `dvrx crossval` and `dvrx probe`
// build, and its one serialiser (toJson) for the summaries.

#include <sstream>

#include <pybind11/stl.h>

#include "crossval/comparison.h"
#include "crossval/probe.h"
#include "io/exr.h"
#include "python/py_common.h"
#include "renderers/renderers.h"

namespace dvrx::python {
namespace {

using crossval::CompareRequest;
using crossval::CompareResult;

/// What dvrx.Comparison wraps.
struct PyComparison {
    CompareResult result;
};

/// What dvrx.PairVerdict wraps: the verdict, with its comparison shared as a dvrx.Comparison.
struct PyPairVerdict {
    std::string a, b, pairName;
    bool compareAll = true;
    bool pass = false;
    nlohmann::json json;
    std::shared_ptr<PyComparison> comparison;
};

RunOptions runOptions(int threads, const py::object& metrics, const py::object& threshold,
                      const py::object& step, bool earlyExit, bool emptySpaceSkipping,
                      const py::object& progress, const py::object& cancel) {
    RunOptions o;
    o.threads = threads;
    o.metrics = metrics;
    o.threshold = threshold;
    o.step = step;
    o.earlyExit = earlyExit;
    o.emptySpaceSkipping = emptySpaceSkipping;
    o.progress = progress;
    o.cancel = cancel;
    return o;
}

/// A non-negative tolerance keyword.
double tolerance(double v, const char* field) {
    if (!(v >= 0))
        throw InputError("", field, nlohmann::json(v).dump(), "tolerances must be >= 0");
    return v;
}

/// (x, y) inside the image, or InputError naming `field`.
std::array<int, 2> pixelArg(const py::object& xy, const Scene& scene, const std::string& field) {
    std::vector<long long> v;
    try {
        v = xy.cast<std::vector<long long>>();
    } catch (const py::cast_error&) {
    }
    if (v.size() != 2)
        throw InputError("", field, py::repr(xy).cast<std::string>(), "expected (x, y)");
    if (v[0] < 0 || v[0] >= scene.width || v[1] < 0 || v[1] >= scene.height)
        throw InputError("", field, std::to_string(v[0]) + "," + std::to_string(v[1]),
                         "outside the image (" + std::to_string(scene.width) + "x" +
                             std::to_string(scene.height) + ")");
    return {int(v[0]), int(v[1])};
}

/// The id of cell (i, j, k) (or a cell id), or InputError naming `field` (as --cell).
int64_t cellArg(const py::object& cell, const Grid& grid, const std::string& field) {
    const glm::ivec3 cd = grid.cellDims();
    if (py::isinstance<py::int_>(cell)) {
        const int64_t id = cell.cast<int64_t>();
        if (id < 0 || id >= grid.cellCount())
            throw InputError("", field, std::to_string(id), "not a cell of the grid");
        return id;
    }
    std::vector<long long> v;
    try {
        v = cell.cast<std::vector<long long>>();
    } catch (const py::cast_error&) {
    }
    if (v.size() != 3)
        throw InputError("", field, py::repr(cell).cast<std::string>(),
                         "expected (i, j, k) or a cell id");
    for (int k = 0; k < 3; ++k)
        if (v[size_t(k)] < 0 || v[size_t(k)] >= cd[k])
            throw InputError("", field,
                             std::to_string(v[0]) + "," + std::to_string(v[1]) + "," +
                                 std::to_string(v[2]),
                             "outside the grid's cells (" + std::to_string(cd.x) + "x" +
                                 std::to_string(cd.y) + "x" + std::to_string(cd.z) + ")");
    return grid.cellId(int(v[0]), int(v[1]), int(v[2]));
}

std::string nameOr(const py::object& name, const std::string& fallback) {
    return name.is_none() ? fallback : name.cast<std::string>();
}

std::shared_ptr<PyComparison>
compare(const PyScene& ps, const py::object& aArg, const py::object& bArg,
        const py::object& metrics, int threads, const py::object& threshold, const py::object& step,
        bool earlyExit, bool emptySpaceSkipping, bool similarity, bool agreement, bool reference,
        double fail, double failRelative, double failPercent, double hardFail, int64_t maxSegments,
        const py::object& probePixel, const py::object& probeCell, const py::object& progress,
        const py::object& cancel) {
    const Scene& scene = ps.scene;
    const RunOptions o = runOptions(threads, metrics, threshold, step, earlyExit,
                                    emptySpaceSkipping, progress, cancel);
    CompareRequest req;
    req.a = nameOr(aArg, scene.compareA);
    req.b = nameOr(bArg, scene.compareB);
    requireAlgorithm(req.a, "a");
    requireAlgorithm(req.b, "b");
    req.options = makeRenderOptions(o, scene, "all");
    req.similarity = similarity;
    req.reference = reference;
    req.agreementIfReciprocal = agreement;
    req.tolerances.fail = tolerance(fail, "fail");
    req.tolerances.failRelative = tolerance(failRelative, "fail_relative");
    req.tolerances.failPercent = tolerance(failPercent, "fail_percent");
    req.tolerances.hardFail = tolerance(hardFail, "hardfail");
    if (maxSegments < 1)
        throw InputError("", "max_segments", std::to_string(maxSegments), "must be >= 1");
    req.maxSegments = maxSegments;
    if (!probePixel.is_none()) {
        if (py::isinstance<py::bool_>(probePixel))
            req.probePixel = probePixel.cast<bool>(); // True: the pixel of the largest |ΔA|
        else
            req.probeXY = pixelArg(probePixel, scene, "probe_pixel");
    }
    if (!probeCell.is_none())
        req.probeCell = cellArg(probeCell, scene.grid, "probe_cell");

    Interruptible run(o, "compare " + req.a + " / " + req.b,
                      (req.reference ? 3 : 2) * int64_t(scene.width) * scene.height);
    run.attach(req.options);
    auto out = std::make_shared<PyComparison>();
    out->result = run.run([&] { return crossval::compare(builtAlgorithms(), scene, req); });
    out->result.layers.attributes()["dvrx:command"] =
        pythonCommand("compare(" + py::repr(py::str(scene.path.string())).cast<std::string>() +
                      ", a='" + req.a + "', b='" + req.b + "')");
    return out;
}

std::vector<std::pair<std::string, std::string>>
selectPairs(const py::object& pair, const py::object& a, const py::object& b) {
    if (!a.is_none() || !b.is_none()) {
        if (a.is_none() || b.is_none())
            throw InputError("", a.is_none() ? "a" : "b", "",
                             "a and b name the two algorithms of one pair; give both");
        if (!pair.is_none())
            throw InputError("", "pair", pair.cast<std::string>(), "give either pair or a/b");
        const auto an = a.cast<std::string>(), bn = b.cast<std::string>();
        requireAlgorithm(an, "a");
        requireAlgorithm(bn, "b");
        return {{an, bn}};
    }
    const std::string want = nameOr(pair, "");
    std::vector<std::pair<std::string, std::string>> out;
    std::string names;
    for (const auto& [ra, rb] : reciprocalPairs()) {
        const std::string n = crossval::pairName(ra, rb);
        names += (names.empty() ? "" : ", ") + n;
        if (want.empty() || want == n || want == ra || want == rb)
            out.push_back({ra, rb});
    }
    if (out.empty())
        throw InputError("", "pair", want, "not a reciprocal pair (one of: " + names + ")");
    for (const auto& [ra, rb] : out) {
        requireAlgorithm(ra, "pair");
        requireAlgorithm(rb, "pair");
    }
    return out;
}

std::vector<std::shared_ptr<PyPairVerdict>>
crossvalPairs(const PyScene& ps, const py::object& pair, const py::object& a, const py::object& b,
              const py::object& metrics, int threads, const py::object& threshold,
              const py::object& step, double rgbaTolerance, double depthTolerance, bool emptySkip,
              int64_t maxSegments, bool probeWorst, const py::object& progress,
              const py::object& cancel) {
    const Scene& scene = ps.scene;
    const RunOptions o =
        runOptions(threads, metrics, threshold, step, true, true, progress, cancel);
    const auto pairs = selectPairs(pair, a, b);
    CompareRequest req;
    req.options = makeRenderOptions(o, scene, "none");
    req.agreementSkipping = emptySkip;
    req.agreementTolerances.rgba = tolerance(rgbaTolerance, "rgba_tolerance");
    req.agreementTolerances.depthRelative = tolerance(depthTolerance, "depth_tolerance");
    if (maxSegments < 1)
        throw InputError("", "max_segments", std::to_string(maxSegments), "must be >= 1");
    req.maxSegments = maxSegments;
    req.probePixel = probeWorst;

    std::vector<std::shared_ptr<PyPairVerdict>> out;
    Interruptible run(o, "crossval", 2 * int64_t(pairs.size()) * scene.width * scene.height);
    run.attach(req.options);
    std::vector<crossval::PairVerdict> verdicts = run.run([&] {
        std::vector<crossval::PairVerdict> v;
        for (const auto& [pa, pb] : pairs)
            v.push_back(crossval::validatePair(builtAlgorithms(), scene, pa, pb, req));
        return v;
    });
    for (crossval::PairVerdict& v : verdicts) {
        auto p = std::make_shared<PyPairVerdict>();
        p->a = v.a;
        p->b = v.b;
        p->pairName = v.pairName;
        p->compareAll = v.compareAll;
        p->pass = v.pass();
        p->json = crossval::toJson(v);
        v.result.layers.attributes()["dvrx:crossval"] = p->json.dump();
        v.result.layers.attributes()["dvrx:command"] =
            pythonCommand("crossval(" + py::repr(py::str(scene.path.string())).cast<std::string>() +
                          ", pair='" + v.pairName + "')");
        p->comparison = std::make_shared<PyComparison>();
        p->comparison->result = std::move(v.result);
        out.push_back(std::move(p));
    }
    return out;
}

py::dict probePixelCall(const PyScene& ps, const py::object& aArg, const py::object& bArg, int x,
                        int y, const py::object& metrics, int threads, const py::object& threshold,
                        const py::object& step, bool earlyExit, bool emptySpaceSkipping, double tol,
                        const py::object& progress, const py::object& cancel) {
    const Scene& scene = ps.scene;
    const RunOptions o = runOptions(threads, metrics, threshold, step, earlyExit,
                                    emptySpaceSkipping, progress, cancel);
    const std::string a = nameOr(aArg, scene.compareA), b = nameOr(bArg, scene.compareB);
    requireAlgorithm(a, "a");
    requireAlgorithm(b, "b");
    const auto xy = pixelArg(py::make_tuple(x, y), scene, "pixel");
    RenderOptions ro = makeRenderOptions(o, scene, "none");
    Interruptible run(o, "probe", 2 * int64_t(scene.width) * scene.height);
    run.attach(ro);
    nlohmann::json j = run.run([&] {
        const Camera camera = scene.makeCamera();
        std::vector<crossval::PixelProbe> probes = {
            crossval::probePixel(builtAlgorithms(), a, scene, camera, ro, xy[0], xy[1]),
            crossval::probePixel(builtAlgorithms(), b, scene, camera, ro, xy[0], xy[1])};
        return crossval::pixelProbeJson(probes, tol);
    });
    j["scene"] = scene.path.string();
    j["threshold"] = ro.threshold;
    return toPython(j).cast<py::dict>();
}

py::dict probeCellCall(const PyScene& ps, const py::object& aArg, const py::object& bArg,
                       const py::object& cellArg_, const py::object& metrics, int threads,
                       const py::object& threshold, const py::object& step, bool earlyExit,
                       bool emptySpaceSkipping, const py::object& progress,
                       const py::object& cancel) {
    const Scene& scene = ps.scene;
    const RunOptions o = runOptions(threads, metrics, threshold, step, earlyExit,
                                    emptySpaceSkipping, progress, cancel);
    const std::string a = nameOr(aArg, scene.compareA), b = nameOr(bArg, scene.compareB);
    requireAlgorithm(a, "a");
    requireAlgorithm(b, "b");
    const int64_t cell = cellArg(cellArg_, scene.grid, "cell");
    RenderOptions ro = makeRenderOptions(o, scene, "none");
    Interruptible run(o, "probe", 2 * int64_t(scene.width) * scene.height);
    run.attach(ro);
    auto [wa, wb] = run.run([&] {
        const Camera camera = scene.makeCamera();
        return std::pair{crossval::probeCell(builtAlgorithms(), a, scene, camera, ro, cell),
                         crossval::probeCell(builtAlgorithms(), b, scene, camera, ro, cell)};
    });
    std::vector<float> d(wa.size());
    double sumA = 0, sumB = 0;
    for (size_t i = 0; i < d.size(); ++i) {
        d[i] = wa[i] - wb[i];
        sumA += wa[i];
        sumB += wb[i];
    }
    const glm::ivec3 ijk = scene.grid.cellCoords(cell);
    py::dict layers;
    layers["a.w"] = ownedChannel(std::move(wa), scene.width, scene.height);
    layers["b.w"] = ownedChannel(std::move(wb), scene.width, scene.height);
    layers["diff.w"] = ownedChannel(std::move(d), scene.width, scene.height);
    py::dict out;
    out["cell"] = py::make_tuple(ijk.x, ijk.y, ijk.z);
    out["cell_id"] = cell;
    out["a"] = a;
    out["b"] = b;
    out["layers"] = layers;
    out["sum_w_a"] = sumA;
    out["sum_w_b"] = sumB;
    return out;
}

py::dict summaryDict(const CompareResult& r) {
    py::dict d;
    for (const crossval::ChannelDiff& c : r.summary)
        d[py::str(c.channel)] = toPython(crossval::toJson(c));
    return d;
}

std::string comparisonRepr(const PyComparison& c) {
    const CompareResult& r = c.result;
    std::ostringstream os;
    os << "<dvrx.Comparison " << r.a.name << " vs " << r.b.name << " on '" << r.sceneName << "' "
       << r.layers.width() << "x" << r.layers.height() << ": "
       << (r.verdict == crossval::Verdict::Pass ? "pass" : "fail") << ", "
       << r.layers.channelNames().size() << " layers>";
    return os.str();
}

} // namespace

void bindCompare(py::module_& m) {
    py::class_<PyComparison, std::shared_ptr<PyComparison>>(m, "Comparison", R"doc(
Two algorithms on one scene (the result of dvrx.compare): both images, every layer of
`dvrx compare -o` (a.*, b.*, diff.*, sim.*, agree.*, a.err/b.err), the per-layer summary, the
verdict. Arrays are read-only views of the result.)doc")
        .def_property_readonly(
            "a", [](const PyComparison& c) { return c.result.a.name; }, "First algorithm.")
        .def_property_readonly(
            "b", [](const PyComparison& c) { return c.result.b.name; }, "Second algorithm.")
        .def_property_readonly(
            "width", [](const PyComparison& c) { return c.result.layers.width(); }, "Pixels.")
        .def_property_readonly(
            "height", [](const PyComparison& c) { return c.result.layers.height(); }, "Pixels.")
        .def_property_readonly(
            "image_a", [](const PyComparison& c) { return rgbaArray(c.result.layers, "a."); },
            "a's RGBA, float32 (height, width, 4).")
        .def_property_readonly(
            "image_b", [](const PyComparison& c) { return rgbaArray(c.result.layers, "b."); },
            "b's RGBA, float32 (height, width, 4).")
        .def_property_readonly(
            "layers",
            [](py::object self) {
                return channelViews(self.cast<PyComparison&>().result.layers, self);
            },
            "Every layer by name (a.R, b.ncells, diff.A, sim.jaccard, agree.cells, ...).")
        .def_property_readonly(
            "summary", [](const PyComparison& c) { return summaryDict(c.result); },
            "Per compared layer (diff.R ... diff.<metric>, a.err, b.err): rms, mean_abs, "
            "max_abs, max_pixel, psnr, over_tolerance, pixels, non_finite.")
        .def_property_readonly(
            "verdict",
            [](const PyComparison& c) {
                return c.result.verdict == crossval::Verdict::Pass ? "pass" : "fail";
            },
            "\"pass\" or \"fail\" (the colour layers against the tolerances).")
        .def_property_readonly(
            "passed",
            [](const PyComparison& c) { return c.result.verdict == crossval::Verdict::Pass; },
            "verdict == \"pass\".")
        .def_property_readonly(
            "notes", [](const PyComparison& c) { return c.result.notes; },
            "What was skipped and why.")
        .def_property_readonly(
            "seconds",
            [](const PyComparison& c) {
                py::dict d;
                d["a"] = c.result.a.result.seconds;
                d["b"] = c.result.b.result.seconds;
                if (c.result.reference)
                    d["reference"] = c.result.reference->seconds;
                return d;
            },
            "Render seconds of a, b (and the reference).")
        .def_property_readonly(
            "json", [](const PyComparison& c) { return toPython(crossval::toJson(c.result)); },
            "The JSON of `dvrx compare --json` (crossval::toJson) as a dict.")
        .def_property_readonly(
            "attributes", [](const PyComparison& c) { return c.result.layers.attributes(); },
            "The EXR header attributes.")
        .def_property_readonly(
            "pixel_probe",
            [](const PyComparison& c) -> py::object {
                if (!c.result.pixelProbe)
                    return py::none();
                return toPython(crossval::pixelProbeJson(c.result.pixelProbe->probes, 1e-9));
            },
            "With probe_pixel=: both segment lists at that pixel (dvrx.probe_pixel's form).")
        .def_property_readonly(
            "cell_probe",
            [](const PyComparison& c) -> py::object {
                if (!c.result.cellProbe)
                    return py::none();
                const auto& p = *c.result.cellProbe;
                const int w = c.result.layers.width(), h = c.result.layers.height();
                py::dict d;
                d["cell"] = py::make_tuple(p.ijk.x, p.ijk.y, p.ijk.z);
                d["cell_id"] = p.cell;
                d["a.w"] = ownedChannel(std::vector<float>(p.a), w, h);
                d["b.w"] = ownedChannel(std::vector<float>(p.b), w, h);
                return d;
            },
            "With probe_cell=: that cell's w to every pixel, per algorithm.")
        .def(
            "save",
            [](const PyComparison& c, const std::string& path) {
                const std::filesystem::path p = path;
                if (p.extension() != ".exr")
                    throw InputError("", "path", path, "expected a file name ending in .exr");
                py::gil_scoped_release release;
                try {
                    writeExr(c.result.layers, p);
                } catch (const InputError& e) {
                    throw InputError(e.file(), e.field() == "-o" ? "path" : e.field(), e.value(),
                                     e.reason());
                }
            },
            py::arg("path"), "Write the EXR `dvrx compare -o PATH` writes.")
        .def("__repr__", &comparisonRepr);

    py::class_<PyPairVerdict, std::shared_ptr<PyPairVerdict>>(m, "PairVerdict", R"doc(
One pair cross-validated (an item of dvrx.crossval's list): the segment-by-segment agreement
(agree.*) and the footprints, as `dvrx crossval` judges them.)doc")
        .def_property_readonly(
            "a", [](const PyPairVerdict& p) { return p.a; }, "The ray-order member.")
        .def_property_readonly(
            "b", [](const PyPairVerdict& p) { return p.b; }, "The projection member.")
        .def_property_readonly(
            "pair", [](const PyPairVerdict& p) { return p.pairName; },
            "The pair's name (face-data, face-color, regular-color, or A_vs_B).")
        .def_property_readonly(
            "passed", [](const PyPairVerdict& p) { return p.pass; },
            "True when every pixel agrees within tolerance.")
        .def_property_readonly(
            "compare_all", [](const PyPairVerdict& p) { return p.compareAll; },
            "Every segment compared (False with empty_skip=True: only those with alpha > 0).")
        .def_property_readonly(
            "json", [](const PyPairVerdict& p) { return toPython(p.json); },
            "The pair's JSON of `dvrx crossval --json` (crossval::toJson).")
        .def_property_readonly(
            "comparison", [](const PyPairVerdict& p) { return p.comparison; },
            "The pair's dvrx.Comparison (layers a.*, b.*, diff.*, agree.*; save()).")
        .def("__repr__", [](const PyPairVerdict& p) {
            return "<dvrx.PairVerdict " + p.pairName + " (" + p.a + " <-> " + p.b +
                   "): " + (p.pass ? "agree" : "DISAGREE") + ">";
        });

    m.def("compare", &compare, py::arg("scene"), py::arg("a") = py::none(),
          py::arg("b") = py::none(), py::kw_only(), py::arg("metrics") = "all",
          py::arg("threads") = 0, py::arg("threshold") = py::none(), py::arg("step") = py::none(),
          py::arg("early_exit") = true, py::arg("empty_space_skipping") = true,
          py::arg("similarity") = true, py::arg("agreement") = true, py::arg("reference") = false,
          py::arg("fail") = 1e-6, py::arg("fail_relative") = 0.0, py::arg("fail_percent") = 0.0,
          py::arg("hardfail") = 0.0, py::arg("max_segments") = int64_t(1) << 24,
          py::arg("probe_pixel") = py::none(), py::arg("probe_cell") = py::none(),
          py::arg("progress") = py::none(), py::arg("cancel") = py::none(), R"doc(
Compare two algorithms on a scene, as `dvrx compare SCENE --a A --b B` does (a, b default to
the scene's pair). similarity: sim.* layers; agreement: agree.* for a reciprocal pair (--no-agree
turns it off); reference: a.err/b.err against ray-exact; fail, fail_relative, fail_percent,
hardfail: the idiff-style tolerances of the verdict; probe_pixel=(x, y) or True (the pixel of
the largest |dA|), probe_cell=(i, j, k): the probes. The other keywords as dvrx.render.)doc");

    m.def("_crossval", &crossvalPairs, py::arg("scene"), py::arg("pair") = py::none(),
          py::kw_only(), py::arg("a") = py::none(), py::arg("b") = py::none(),
          py::arg("metrics") = "none", py::arg("threads") = 0, py::arg("threshold") = py::none(),
          py::arg("step") = py::none(), py::arg("rgba_tolerance") = 1e-5,
          py::arg("depth_tolerance") = 1e-6, py::arg("empty_skip") = false,
          py::arg("max_segments") = int64_t(1) << 24, py::arg("probe_worst") = false,
          py::arg("progress") = py::none(), py::arg("cancel") = py::none());

    m.def("_probe_pixel", &probePixelCall, py::arg("scene"), py::arg("a"), py::arg("b"),
          py::arg("x"), py::arg("y"), py::kw_only(), py::arg("metrics") = "none",
          py::arg("threads") = 0, py::arg("threshold") = py::none(), py::arg("step") = py::none(),
          py::arg("early_exit") = true, py::arg("empty_space_skipping") = true,
          py::arg("tolerance") = 1e-9, py::arg("progress") = py::none(),
          py::arg("cancel") = py::none());

    m.def("_probe_cell", &probeCellCall, py::arg("scene"), py::arg("a"), py::arg("b"),
          py::arg("cell"), py::kw_only(), py::arg("metrics") = "none", py::arg("threads") = 0,
          py::arg("threshold") = py::none(), py::arg("step") = py::none(),
          py::arg("early_exit") = true, py::arg("empty_space_skipping") = true,
          py::arg("progress") = py::none(), py::arg("cancel") = py::none());
}

} // namespace dvrx::python
