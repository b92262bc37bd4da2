// The sweep file (docs/sweep.md): parsed, checked and expanded into items with stable ids.

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <set>
#include <type_traits>

#include "core/error.h"
#include "io/sha256.h"
#include "sweep/sweep.h"

namespace dvrx::sweep {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

std::string planValueText(const json& v) {
    std::string s = v.dump();
    if (s.size() > 80)
        s = s.substr(0, 77) + "...";
    return s;
}

std::string planIndexed(const std::string& field, size_t i) {
    return field + "[" + std::to_string(i) + "]";
}

std::string planJoin(const std::string& prefix, const std::string& key) {
    return prefix.empty() ? key : prefix + "." + key;
}

/// Reads typed values out of one sweep file; every failure names the file, the key and the value.
class PlanReader {
public:
    explicit PlanReader(fs::path file) : m_file(std::move(file)) {}

    [[noreturn]] void fail(const std::string& field, const json& v,
                           const std::string& reason) const {
        throw InputError(m_file.string(), field, planValueText(v), reason);
    }

    void requireObject(const json& v, const std::string& field) const {
        if (!v.is_object())
            fail(field, v, "must be a JSON object");
    }

    const json& requireArray(const json& v, const std::string& field) const {
        if (!v.is_array())
            fail(field, v, "must be a JSON list");
        if (v.empty())
            fail(field, v, "must not be empty");
        return v;
    }

    void rejectUnknown(const json& obj, const std::string& prefix,
                       std::initializer_list<const char*> known) const {
        for (const auto& item : obj.items()) {
            const std::string& key = item.key();
            if (std::any_of(known.begin(), known.end(), [&](const char* k) { return key == k; }))
                continue;
            std::string list;
            for (const char* k : known)
                list += (list.empty() ? "" : ", ") + std::string(k);
            fail(planJoin(prefix, key), item.value(),
                 "unknown key (known here: " + list + "; see docs/sweep.md)");
        }
    }

    std::string text(const json& v, const std::string& field) const {
        if (!v.is_string() || v.get<std::string>().empty())
            fail(field, v, "must be a non-empty string");
        return v.get<std::string>();
    }

    double number(const json& v, const std::string& field) const {
        if (!v.is_number() || !std::isfinite(v.get<double>()))
            fail(field, v, "must be a finite number");
        return v.get<double>();
    }

    /// "AZ,EL[,ROLL]" or [AZ, EL] / [AZ, EL, ROLL].
    OrbitView view(const json& v, const std::string& field) const {
        if (v.is_string())
            return fromLower([&] { return parseViewText(v.get<std::string>(), field); });
        if (!v.is_array() || v.size() < 2 || v.size() > 3)
            fail(field, v, "expected \"AZ,EL[,ROLL]\" or [AZ, EL(, ROLL)] in degrees");
        OrbitView o;
        o.azimuth = number(v[0], planIndexed(field, 0));
        o.elevation = number(v[1], planIndexed(field, 1));
        o.roll = v.size() > 2 ? number(v[2], planIndexed(field, 2)) : 0.0;
        return o;
    }

    /// "WxH" or [W, H].
    std::array<int, 2> size(const json& v, const std::string& field) const {
        if (v.is_string())
            return fromLower([&] { return parseSizeText(v.get<std::string>(), field); });
        if (!v.is_array() || v.size() != 2 || !v[0].is_number_integer() ||
            !v[1].is_number_integer())
            fail(field, v, "expected \"WxH\" or [W, H] (integers)");
        const auto w = v[0].get<int64_t>(), h = v[1].get<int64_t>();
        if (w < 1 || h < 1 || w > 999999999 || h > 999999999)
            fail(field, v, "image size must be at least 1x1");
        return {int(w), int(h)};
    }

    /// A threshold T (opacity) given as a number.
    StopCondition threshold(const json& v, const std::string& field) const {
        StopCondition s;
        s.value = number(v, field);
        fromLower([&] {
            validateThreshold(s.value, "", field);
            return 0;
        });
        return s;
    }

    /// "KIND:T" (as --stop), or a number (an opacity threshold, as --threshold).
    StopCondition stop(const json& v, const std::string& field) const {
        if (v.is_number())
            return threshold(v, field);
        if (!v.is_string())
            fail(field, v, "expected \"KIND:T\" (opacity or intensity) or a threshold number");
        return fromLower([&] { return parseStopText(v.get<std::string>(), field); });
    }

    double step(const json& v, const std::string& field) const {
        const double h = number(v, field);
        if (!(h > 0))
            fail(field, v, "must be a finite number > 0");
        return h;
    }

private:
    /// Run a lower layer's parser, naming this file in its InputError.
    template <typename F> std::invoke_result_t<F> fromLower(F&& f) const {
        try {
            return f();
        } catch (const InputError& e) {
            throw e.withFile(m_file.string());
        }
    }
    fs::path m_file;
};

/// The keys an item (and "defaults") may have.
#define DVRX_SWEEP_ITEM_KEYS "scene", "view", "size", "threshold", "stop", "step", "a", "b"

/// Set the fields of `item` that `obj` gives (an item of "items" or "defaults").
void readItemFields(const PlanReader& r, const json& obj, const std::string& prefix,
                    SweepItem& item) {
    r.requireObject(obj, prefix);
    r.rejectUnknown(obj, prefix, {DVRX_SWEEP_ITEM_KEYS});
    if (obj.contains("threshold") && obj.contains("stop"))
        r.fail(planJoin(prefix, "stop"), obj["stop"],
               "give either stop or threshold (its short form), not both");
    if (obj.contains("scene"))
        item.scene = r.text(obj["scene"], planJoin(prefix, "scene"));
    if (obj.contains("view"))
        item.view = r.view(obj["view"], planJoin(prefix, "view"));
    if (obj.contains("size"))
        item.size = r.size(obj["size"], planJoin(prefix, "size"));
    if (obj.contains("threshold"))
        item.stop = r.threshold(obj["threshold"], planJoin(prefix, "threshold"));
    if (obj.contains("stop"))
        item.stop = r.stop(obj["stop"], planJoin(prefix, "stop"));
    if (obj.contains("step"))
        item.step = r.step(obj["step"], planJoin(prefix, "step"));
    if (obj.contains("a"))
        item.a = r.text(obj["a"], planJoin(prefix, "a"));
    if (obj.contains("b"))
        item.b = r.text(obj["b"], planJoin(prefix, "b"));
}

/// The product of the axes of "product" over `base` (the defaults).
std::vector<SweepItem> expandProduct(const PlanReader& r, const json& p, const SweepItem& base) {
    const std::string pre = "product";
    r.requireObject(p, pre);
    r.rejectUnknown(p, pre, {"scenes", "views", "thresholds", "stops", "steps", "sizes", "pairs"});
    std::vector<SweepItem> items = {base};
    // One axis: every item so far times every value of the axis.
    auto axis = [&](const char* key,
                    const std::function<void(const json&, const std::string&, SweepItem&)>& set) {
        if (!p.contains(key))
            return;
        const std::string field = planJoin(pre, key);
        const json& values = r.requireArray(p[key], field);
        std::vector<SweepItem> next;
        for (const SweepItem& it : items)
            for (size_t i = 0; i < values.size(); ++i) {
                next.push_back(it);
                set(values[i], planIndexed(field, i), next.back());
            }
        items = std::move(next);
    };
    // The axes, outermost first: scenes, pairs, sizes, steps, stops, views (the CSV's order).
    axis("scenes",
         [&](const json& v, const std::string& f, SweepItem& it) { it.scene = r.text(v, f); });
    axis("pairs", [&](const json& v, const std::string& f, SweepItem& it) {
        std::string a, b;
        if (v.is_array() && v.size() == 2) {
            a = r.text(v[0], planIndexed(f, 0));
            b = r.text(v[1], planIndexed(f, 1));
        } else if (v.is_object()) {
            r.rejectUnknown(v, f, {"a", "b"});
            if (!v.contains("a") || !v.contains("b"))
                r.fail(f, v, "a pair needs both a and b");
            a = r.text(v["a"], planJoin(f, "a"));
            b = r.text(v["b"], planJoin(f, "b"));
        } else {
            r.fail(f, v, "expected [A, B] or {\"a\": A, \"b\": B}");
        }
        it.a = a;
        it.b = b;
    });
    axis("sizes",
         [&](const json& v, const std::string& f, SweepItem& it) { it.size = r.size(v, f); });
    axis("steps",
         [&](const json& v, const std::string& f, SweepItem& it) { it.step = r.step(v, f); });
    if (p.contains("thresholds") && p.contains("stops"))
        r.fail("product.stops", p["stops"],
               "give either stops or thresholds (their short form), not both");
    axis("thresholds",
         [&](const json& v, const std::string& f, SweepItem& it) { it.stop = r.threshold(v, f); });
    axis("stops",
         [&](const json& v, const std::string& f, SweepItem& it) { it.stop = r.stop(v, f); });
    axis("views",
         [&](const json& v, const std::string& f, SweepItem& it) { it.view = r.view(v, f); });
    return items;
}

} // namespace

nlohmann::json itemParameters(const SweepItem& item) {
    json j = json::object();
    j["scene"] = fs::path(item.scene).lexically_normal().generic_string();
    if (!item.a.empty())
        j["a"] = item.a;
    if (!item.b.empty())
        j["b"] = item.b;
    if (item.view)
        j["view"] = {item.view->azimuth, item.view->elevation, item.view->roll};
    if (item.size)
        j["size"] = {(*item.size)[0], (*item.size)[1]};
    if (item.stop)
        j["stop"] = stopJson(*item.stop);
    if (item.step)
        j["step"] = *item.step;
    return j;
}

std::string itemId(const SweepItem& item) {
    const std::string text = itemParameters(item).dump();
    return sha256Hex(text.data(), text.size()).substr(0, 16);
}

SweepPlan parseSweep(const nlohmann::json& j, const std::filesystem::path& file) {
    const PlanReader r(file);
    r.requireObject(j, "");
    r.rejectUnknown(j, "", {"name", "description", "defaults", "product", "items", "plot"});
    SweepPlan plan;
    plan.file = file;
    plan.name = j.contains("name") ? r.text(j["name"], "name") : file.stem().string();
    if (j.contains("description"))
        plan.description = r.text(j["description"], "description");
    if (j.contains("plot")) {
        r.requireObject(j["plot"], "plot");
        r.rejectUnknown(j["plot"], "plot", {"metric"});
        if (j["plot"].contains("metric")) {
            plan.plotMetric = r.text(j["plot"]["metric"], "plot.metric");
            const auto& cols = tableColumns();
            if (std::find(cols.begin(), cols.end(), plan.plotMetric) == cols.end() ||
                (plan.plotMetric.rfind("mean_abs_d", 0) != 0 &&
                 plan.plotMetric.rfind("max_abs_d", 0) != 0 && plan.plotMetric != "rms_rgba" &&
                 plan.plotMetric != "max_rgba" && plan.plotMetric != "agreement"))
                r.fail("plot.metric", j["plot"]["metric"],
                       "not a metric column (rms_rgba, max_rgba, agreement, mean_abs_d<metric>, "
                       "max_abs_d<metric>)");
        }
    }
    SweepItem base;
    if (j.contains("defaults"))
        readItemFields(r, j["defaults"], "defaults", base);
    std::vector<SweepItem> items;
    if (j.contains("product"))
        items = expandProduct(r, j["product"], base);
    if (j.contains("items")) {
        const json& list = r.requireArray(j["items"], "items");
        for (size_t i = 0; i < list.size(); ++i) {
            SweepItem it = base;
            readItemFields(r, list[i], planIndexed("items", i), it);
            items.push_back(std::move(it));
        }
    }
    if (!j.contains("product") && !j.contains("items"))
        r.fail("", j, "a sweep needs \"product\" or \"items\" (docs/sweep.md)");
    std::set<std::string> seen;
    for (size_t i = 0; i < items.size(); ++i) {
        SweepItem& it = items[i];
        if (it.scene.empty())
            r.fail(j.contains("items") && i >= items.size() - j["items"].size()
                       ? planJoin(planIndexed("items", i - (items.size() - j["items"].size())),
                                  "scene")
                       : "product.scenes",
                   json(nullptr),
                   "every item needs a scene (give it here, in product.scenes or "
                   "in defaults.scene)");
        const fs::path sp(it.scene);
        it.scenePath = sp.is_absolute() ? sp : (file.parent_path() / sp).lexically_normal();
        it.id = itemId(it);
        if (seen.insert(it.id).second)
            plan.items.push_back(it);
    }
    return plan;
}

SweepPlan loadSweep(const std::filesystem::path& file) {
    return parseSweep(readSceneJson(file), file);
}

} // namespace dvrx::sweep
