#include "python/py_common.h"

#include <cmath>
#include <cstring>

#include "renderers/renderers.h"

namespace dvrx::python {

// --- JSON and Python ------------------------------------------------------------------------

py::object toPython(const nlohmann::json& j) {
    switch (j.type()) {
    case nlohmann::json::value_t::null:
        return py::none();
    case nlohmann::json::value_t::boolean:
        return py::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer:
        return py::int_(j.get<int64_t>());
    case nlohmann::json::value_t::number_unsigned:
        return py::int_(j.get<uint64_t>());
    case nlohmann::json::value_t::number_float:
        return py::float_(j.get<double>());
    case nlohmann::json::value_t::string:
        return py::str(j.get_ref<const std::string&>());
    case nlohmann::json::value_t::array: {
        py::list l;
        for (const auto& v : j)
            l.append(toPython(v));
        return l;
    }
    case nlohmann::json::value_t::object: {
        py::dict d;
        for (const auto& item : j.items())
            d[py::str(item.key())] = toPython(item.value());
        return d;
    }
    default:
        return py::none();
    }
}

nlohmann::json fromPython(const py::handle& obj, const std::string& field) {
    if (obj.is_none())
        return nullptr;
    if (py::isinstance<py::bool_>(obj))
        return obj.cast<bool>();
    if (py::isinstance<py::int_>(obj))
        return obj.cast<int64_t>();
    if (py::isinstance<py::float_>(obj))
        return obj.cast<double>();
    if (py::isinstance<py::str>(obj))
        return obj.cast<std::string>();
    if (py::isinstance<py::dict>(obj)) {
        nlohmann::json j = nlohmann::json::object();
        for (const auto& [k, v] : obj.cast<py::dict>()) {
            if (!py::isinstance<py::str>(k))
                throw InputError("", field, py::repr(k).cast<std::string>(),
                                 "keys must be strings");
            const std::string key = k.cast<std::string>();
            j[key] = fromPython(v, field.empty() ? key : field + "." + key);
        }
        return j;
    }
    if (py::isinstance<py::list>(obj) || py::isinstance<py::tuple>(obj)) {
        nlohmann::json j = nlohmann::json::array();
        size_t i = 0;
        for (const auto& v : obj)
            j.push_back(fromPython(v, field + "[" + std::to_string(i++) + "]"));
        return j;
    }
    // numpy arrays and scalars: through their Python values.
    if (py::hasattr(obj, "tolist"))
        return fromPython(obj.attr("tolist")(), field);
    throw InputError("", field, py::repr(obj).cast<std::string>(),
                     "expected a dict, list, string, number, bool or None");
}

// --- numpy ----------------------------------------------------------------------------------

py::array channelView(const std::vector<float>& data, int width, int height,
                      const py::handle& owner) {
    py::array a(py::dtype::of<float>(), {py::ssize_t(height), py::ssize_t(width)},
                {py::ssize_t(sizeof(float)) * width, py::ssize_t(sizeof(float))}, data.data(),
                owner);
    // Views of the result the Python object owns: read-only, so save() writes what was rendered.
    py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
    return a;
}

py::array rgbaArray(const LayeredImage& image, const std::string& prefix) {
    const int w = image.width(), h = image.height();
    py::array_t<float> out({py::ssize_t(h), py::ssize_t(w), py::ssize_t(4)});
    float* dst = out.mutable_data();
    const char* names[4] = {"R", "G", "B", "A"};
    for (int c = 0; c < 4; ++c) {
        const std::vector<float>* ch = image.find(prefix + names[c]);
        const size_t n = image.pixelCount();
        for (size_t i = 0; i < n; ++i)
            dst[4 * i + size_t(c)] = ch ? (*ch)[i] : 0.0f;
    }
    return out;
}

py::dict channelViews(const LayeredImage& image, const py::handle& owner) {
    py::dict d;
    for (const std::string& name : image.channelNames())
        d[py::str(name)] = channelView(image.channel(name), image.width(), image.height(), owner);
    return d;
}

py::array ownedChannel(std::vector<float>&& data, int width, int height) {
    auto* v = new std::vector<float>(std::move(data));
    py::capsule owner(v, [](void* p) { delete static_cast<std::vector<float>*>(p); });
    return py::array_t<float>({py::ssize_t(height), py::ssize_t(width)},
                              {py::ssize_t(sizeof(float)) * width, py::ssize_t(sizeof(float))},
                              v->data(), owner);
}

// --- options --------------------------------------------------------------------------------

namespace {

std::string metricsText(const py::object& metrics, const std::string& fallback) {
    if (metrics.is_none())
        return fallback;
    if (py::isinstance<py::str>(metrics))
        return metrics.cast<std::string>();
    std::string list;
    for (const auto& m : metrics) {
        if (!py::isinstance<py::str>(m))
            throw InputError("", "metrics", py::repr(metrics).cast<std::string>(),
                             "expected \"all\", \"none\", or metric names");
        list += (list.empty() ? "" : ",") + m.cast<std::string>();
    }
    return list.empty() ? "none" : list;
}

double numberOption(const py::object& v, const std::string& field) {
    try {
        return v.cast<double>();
    } catch (const py::cast_error&) {
        throw InputError("", field, py::repr(v).cast<std::string>(), "expected a number");
    }
}

} // namespace

RenderOptions makeRenderOptions(const RunOptions& o, const Scene& scene,
                                const std::string& defaultMetrics) {
    RenderOptions r = scene.render; // the scene's threshold and step
    if (!o.threshold.is_none()) {
        r.threshold = numberOption(o.threshold, "threshold");
        validateThreshold(r.threshold, "", "threshold");
    }
    if (!o.step.is_none()) {
        r.step = numberOption(o.step, "step");
        if (!(r.step > 0 && std::isfinite(r.step)))
            throw InputError("", "step", py::repr(o.step).cast<std::string>(),
                             "must be a finite number > 0");
    }
    if (o.threads < 0)
        throw InputError("", "threads", std::to_string(o.threads), "must be >= 0");
    r.threads = o.threads;
    try {
        r.metrics = MetricSet::parse(metricsText(o.metrics, defaultMetrics));
    } catch (const InputError& e) {
        throw InputError(e.file(), "metrics", e.value(), e.reason());
    }
    const auto traversal = parseRayTraversal(o.traversal);
    if (!traversal)
        throw InputError("", "traversal", o.traversal, "expected cell-walk or embree-faces");
    r.traversal = *traversal;
    if (o.order != "front-to-back" && o.order != "back-to-front")
        throw InputError("", "order", o.order, "expected front-to-back or back-to-front");
    r.backToFront = o.order == "back-to-front";
    r.earlyExit = o.earlyExit;
    r.emptySpaceSkipping = o.emptySpaceSkipping;
    r.fullStats = o.fullStats;
    return r;
}

const AlgorithmInfo& requireAlgorithm(const std::string& name, const std::string& field) {
    return builtAlgorithms().require(name, field);
}

std::string pythonCommand(const std::string& call) {
    return "python: dvrx." + call;
}

// --- running with the GIL released ----------------------------------------------------------

Interruptible::Interruptible(const RunOptions& o, std::string label, int64_t total)
    : m_total(total) {
    if (!o.cancel.is_none()) {
        if (!py::isinstance<PyCancelToken>(o.cancel))
            throw InputError("", "cancel", py::repr(o.cancel).cast<std::string>(),
                             "expected a dvrx.CancelToken");
        m_userToken = o.cancel;
        if (o.cancel.cast<PyCancelToken&>().token.cancelled())
            m_token.cancel(); // already cancelled: the render stops before its first tile
    }
    const py::object& p = o.progress;
    if (p.is_none() || (py::isinstance<py::bool_>(p) && !p.cast<bool>()))
        return;
    if (py::isinstance<py::bool_>(p)) {
        m_progress = std::make_unique<Progress>(std::move(label), total, true);
    } else if (PyCallable_Check(p.ptr())) {
        m_progress = std::make_unique<Progress>(std::move(label), total, false);
        m_callback = p;
    } else {
        throw InputError("", "progress", py::repr(p).cast<std::string>(),
                         "expected True, False or a callable(done, total)");
    }
}

void Interruptible::attach(RenderOptions& options) const {
    options.cancel = &m_token;
    options.progress = m_progress.get();
}

void Interruptible::runErased(const std::function<void()>& work) {
    std::exception_ptr failure;
    std::optional<py::error_already_set> pythonError; // KeyboardInterrupt or the callback's
    const CancelToken* user =
        m_userToken.is_none() ? nullptr : &m_userToken.cast<PyCancelToken&>().token;
    int64_t reported = -1;
    auto poll = [&] { // with the GIL held
        if (pythonError)
            return;
        try {
            if (PyErr_CheckSignals() != 0)
                throw py::error_already_set();
            if (m_callback && m_progress && m_progress->count() != reported) {
                reported = m_progress->count();
                m_callback(reported, m_total);
            }
        } catch (py::error_already_set& e) {
            pythonError.emplace(std::move(e));
            m_token.cancel();
        }
        if (user && user->cancelled())
            m_token.cancel();
    };
    {
        std::mutex mutex;
        std::condition_variable finishedCv;
        bool finished = false;
        py::gil_scoped_release release;
        std::thread worker([&] {
            try {
                work();
            } catch (...) {
                failure = std::current_exception();
            }
            std::lock_guard<std::mutex> lock(mutex);
            finished = true;
            finishedCv.notify_all();
        });
        for (;;) {
            std::unique_lock<std::mutex> lock(mutex);
            if (finishedCv.wait_for(lock, std::chrono::milliseconds(20), [&] { return finished; }))
                break;
            lock.unlock();
            py::gil_scoped_acquire acquire;
            poll();
        }
        worker.join();
    }
    if (pythonError)
        throw std::move(*pythonError); // KeyboardInterrupt wins over the render's Cancelled
    if (failure)
        std::rethrow_exception(failure);
    if (m_progress)
        m_progress->done();
    if (m_callback) {
        const int64_t done = m_progress->count();
        if (done != reported)
            m_callback(done, m_total);
    }
}

} // namespace dvrx::python
