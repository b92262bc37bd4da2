#pragma once
/// \file py_common.h
/// Shared pieces of the Python module `dvrx` (docs/python.md): the scene and result holders the
/// Python classes wrap, numpy views of layered images, JSON ↔ Python conversion, the options
/// every rendering call takes, and the interruptible runner that releases the GIL, polls for
/// Ctrl-C and progress, and cancels the render through its CancelToken.
///
/// The module is a front end like apps/ (docs/architecture.md): it parses Python arguments into
/// the library's types, makes one library call and presents the typed result.

#include <chrono>
#include <condition_variable>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "core/algorithm.h"
#include "core/error.h"
#include "core/layered_image.h"
#include "core/progress.h"
#include "core/render_harness.h"
#include "io/scene.h"

namespace dvrx::python {

namespace py = pybind11;

/// A scene as Python holds it: the library's Scene and how long loading it took (the EXR's
/// dvrx:timeLoadSeconds, as `dvrx render` writes it).
struct PyScene {
    Scene scene;
    double loadSeconds = 0.0;
};

/// The Python-visible CancelToken (dvrx.CancelToken): a token a caller may cancel from any
/// thread; a render given it raises dvrx.Cancelled.
struct PyCancelToken {
    CancelToken token;
};

// --- JSON and Python ------------------------------------------------------------------------

/// A JSON value as Python objects (dict, list, str, int, float, bool, None).
py::object toPython(const nlohmann::json& j);
/// Python objects (dict, list, tuple, str, numbers, bool, None, numpy arrays and scalars) as
/// JSON; anything else throws InputError naming `field`.
nlohmann::json fromPython(const py::handle& obj, const std::string& field);

// --- numpy ----------------------------------------------------------------------------------

/// A read-only height×width float32 view of `data`, kept alive by `owner`.
py::array channelView(const std::vector<float>& data, int width, int height,
                      const py::handle& owner);
/// A height×width×4 float32 array (a copy) of four channels, e.g. R,G,B,A or a.R … a.A.
py::array rgbaArray(const LayeredImage& image, const std::string& prefix);
/// Every channel of `image` as a dict name → read-only view kept alive by `owner`.
py::dict channelViews(const LayeredImage& image, const py::handle& owner);
/// A height×width float32 array that owns `data` (moved, no copy).
py::array ownedChannel(std::vector<float>&& data, int width, int height);

// --- options --------------------------------------------------------------------------------

/// The keyword options every rendering call takes (`dvrx.render`, `dvrx.compare`, ...).
struct RunOptions {
    int threads = 0;
    py::object metrics;   ///< "all", "none", "ncells,vdist" or a list of names
    py::object threshold; ///< None or a number: replaces the scene's
    py::object step;      ///< None or a number: replaces the scene's
    bool earlyExit = true;
    bool emptySpaceSkipping = true;
    bool fullStats = false;
    std::string traversal = "cell-walk";
    std::string order = "front-to-back";
    py::object progress; ///< None/False, True (the CLI's bar) or a callable(done, total)
    py::object cancel;   ///< None or a dvrx.CancelToken
};

/// RenderOptions from the scene (threshold and step) and the keyword options; throws
/// InputError naming the keyword (threshold, step, threads, metrics, traversal, order).
RenderOptions makeRenderOptions(const RunOptions& o, const Scene& scene,
                                const std::string& defaultMetrics);

/// The built algorithm of that name; InputError naming `field` otherwise (the messages of
/// `dvrx render --algo`).
const AlgorithmInfo& requireAlgorithm(const std::string& name, const std::string& field);

/// "dvrx:command" of a result made from Python: the call, as text.
std::string pythonCommand(const std::string& call);

// --- running with the GIL released ----------------------------------------------------------

/// Runs `work(options)` on a worker thread with the GIL released, while the calling thread polls
/// every 20 ms: Python's signal handlers (PyErr_CheckSignals, so Ctrl-C raises
/// KeyboardInterrupt), the progress callback, and the caller's CancelToken. A KeyboardInterrupt
/// (or an exception from the callback) cancels the render through its CancelToken and is
/// re-raised once the worker has stopped; other exceptions of `work` propagate as they are
/// (InputError → dvrx.InputError, Cancelled → dvrx.Cancelled). `total` is the progress total
/// (pixels × renders).
class Interruptible {
public:
    Interruptible(const RunOptions& o, std::string label, int64_t total);
    /// The options to render with: cancel and progress set.
    void attach(RenderOptions& options) const;

    template <class Work> auto run(Work&& work) -> decltype(work()) {
        using Result = decltype(work());
        std::optional<Result> result;
        runErased([&] { result.emplace(work()); });
        return std::move(*result);
    }

private:
    void runErased(const std::function<void()>& work);
    /// The token the render reads: cancelled by Ctrl-C, by the callback raising, or (the poll
    /// forwards it) by the caller's dvrx.CancelToken.
    CancelToken m_token;
    py::object m_userToken = py::none();  ///< the caller's dvrx.CancelToken, or None
    std::unique_ptr<Progress> m_progress; ///< the CLI's bar or a silent counter (or none)
    py::object m_callback;                ///< progress(done, total), or None
    int64_t m_total = 0;
};

void bindScene(py::module_& m);
void bindRender(py::module_& m);
void bindCompare(py::module_& m);
void bindImageMetrics(py::module_& m);
void bindJudge(py::module_& m);

} // namespace dvrx::python
