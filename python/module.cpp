// The compiled part of the Python package `dvrx` (python/dvrx/__init__.py re-exports it;
// docs/python.md). Errors: dvrx::InputError becomes dvrx.InputError (a ValueError) with the
// CLI's one-line message and its file, field, value and reason; dvrx::Cancelled becomes
// dvrx.Cancelled. Importing it sets the allocator as the command does (core/allocator.h).

#include "core/allocator.h"
#include "io/reproduction.h"
#include "python/py_common.h"

namespace dvrx::python {
namespace {

/// The exception types, made once at import (module-lifetime objects).
PyObject* g_inputError = nullptr;
PyObject* g_cancelled = nullptr;

void translate(std::exception_ptr p) {
    try {
        if (p)
            std::rethrow_exception(p);
    } catch (const InputError& e) {
        py::object err = py::reinterpret_borrow<py::object>(g_inputError)(e.message());
        err.attr("file") = e.file();
        err.attr("field") = e.field();
        err.attr("value") = e.value();
        err.attr("reason") = e.reason();
        PyErr_SetObject(g_inputError, err.ptr());
    } catch (const Cancelled& e) {
        PyErr_SetString(g_cancelled, e.what());
    }
}

} // namespace
} // namespace dvrx::python

PYBIND11_MODULE(_dvrx, m) {
    using namespace dvrx::python;
    m.doc() = "dvrx: data-level comparison of direct volume rendering algorithms (compiled part; "
              "use the package `dvrx`).";
    m.attr("version") = dvrx::dvrxVersion();
    // As the command's main() does: renders repeated in one process reuse their image buffers
    // instead of page-faulting fresh mmaps (core/allocator.h; about 13 % of a 512² render).
    dvrx::configureAllocator();

    static py::exception<dvrx::InputError> inputError(m, "InputError", PyExc_ValueError);
    static py::exception<dvrx::Cancelled> cancelled(m, "Cancelled", PyExc_RuntimeError);
    g_inputError = inputError.ptr();
    g_cancelled = cancelled.ptr();
    inputError.attr("__doc__") =
        "Bad input (SPEC §10): str(e) is the CLI's one-line message 'file: field "
        "= value: reason'; e.file, e.field, e.value, e.reason hold its parts.";
    cancelled.attr("__doc__") = "A render stopped by its dvrx.CancelToken.";
    py::register_exception_translator(&translate);

    bindScene(m);
    bindRender(m);
    bindCompare(m);
    bindImageMetrics(m);
    bindJudge(m);
}
