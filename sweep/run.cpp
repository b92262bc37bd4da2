// Running a sweep (docs/sweep.md): one item = crossval::compare as `dvrx compare` makes it, its
// folder written atomically; the table rewritten atomically after every item.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/metrics.h"
#include "crossval/comparison.h"
#include "io/exr.h"
#include "io/output_set.h"
#include "report/svg_plot.h"
#include "sweep/sweep.h"

namespace dvrx::sweep {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr const char* kRowFile = "row.json";
constexpr const char* kExrFile = "compare.exr";

fs::path itemDir(const SweepOptions& o, const SweepItem& item) {
    return o.outDir / "items" / item.id;
}

/// A row with the item's parameters as given (null where the scene decides).
ItemRow givenRow(const SweepItem& item) {
    ItemRow row;
    for (const std::string& c : tableColumns())
        row[c] = nullptr;
    row["id"] = item.id;
    row["scene"] = item.scene;
    if (!item.a.empty())
        row["a"] = item.a;
    if (!item.b.empty())
        row["b"] = item.b;
    if (item.view) {
        row["view_az"] = item.view->azimuth;
        row["view_el"] = item.view->elevation;
        row["view_roll"] = item.view->roll;
    }
    if (item.size) {
        row["width"] = (*item.size)[0];
        row["height"] = (*item.size)[1];
    }
    if (item.stop) {
        row["stop_kind"] = std::string(stopKindName(item.stop->kind));
        row["stop_value"] = item.stop->value;
    }
    if (item.step)
        row["step"] = *item.step;
    return row;
}

/// Degrees between the view direction and the nearest grid axis (0: axis-aligned).
double axisAngleDegrees(const Camera& camera) {
    const glm::dvec3 f = glm::normalize(camera.forward());
    const double c = std::min(1.0, std::max({std::abs(f.x), std::abs(f.y), std::abs(f.z)}));
    return std::acos(c) * 180.0 / 3.14159265358979323846;
}

/// The resolved parameters and the headline numbers of a comparison.
void fillFromResult(ItemRow& row, const Scene& scene, const crossval::CompareRequest& req,
                    const crossval::CompareResult& r) {
    row["a"] = r.a.name;
    row["b"] = r.b.name;
    row["width"] = scene.width;
    row["height"] = scene.height;
    if (const auto* orbit = std::get_if<OrbitView>(&scene.camera.view)) {
        row["view_az"] = orbit->azimuth;
        row["view_el"] = orbit->elevation;
        row["view_roll"] = orbit->roll;
    }
    row["axis_angle"] = axisAngleDegrees(scene.makeCamera());
    row["stop_kind"] = std::string(stopKindName(req.options.stop));
    row["stop_value"] = req.options.threshold;
    if (req.options.step > 0)
        row["step"] = req.options.step;
    const bool reciprocal = isReciprocal(r.a.name, r.b.name);
    row["reciprocal"] = reciprocal;
    row["pass"] = r.verdict == crossval::Verdict::Pass;
    double rms = 0, maxAbs = 0;
    for (const crossval::ChannelDiff& d : r.summary) {
        if (d.channel.rfind("diff.", 0) != 0)
            continue;
        const std::string what = d.channel.substr(5);
        if (what == "R" || what == "G" || what == "B" || what == "A") {
            rms = std::max(rms, d.rms);
            maxAbs = std::max(maxAbs, d.maxAbs);
        } else if (row.contains("mean_abs_d" + what)) {
            row["mean_abs_d" + what] = d.meanAbs;
            row["max_abs_d" + what] = d.maxAbs;
        }
    }
    row["rms_rgba"] = rms;
    row["max_rgba"] = maxAbs;
    if (r.agreement) {
        row["agreement"] = r.agreement->pixels
                               ? double(r.agreement->cellsAgree) / double(r.agreement->pixels)
                               : 1.0;
        row["agree_pass"] = r.agreement->pass();
    }
    row["seconds_a"] = r.a.result.seconds;
    row["seconds_b"] = r.b.result.seconds;
}

void writeText(const fs::path& path, const std::string& text) {
    std::ofstream os(path, std::ios::binary);
    os << text;
    os.close();
    if (!os)
        throw InputError("", "-o", path.string(), "cannot write this file");
}

/// OUTDIR/items/<id>/ as one atomic folder: row.json and, for a comparison that ran, the EXR and
/// compare.json (crossval::toJson, what `dvrx compare --json` prints).
void writeItemFolder(const SweepOptions& o, const SweepItem& item, const ItemRow& row,
                     const crossval::CompareResult* result) {
    OutputSet outputs(o.cancel);
    const fs::path dir = outputs.folder(itemDir(o, item), "-o");
    if (result) {
        writeExr(result->layers, dir / kExrFile);
        writeText(dir / "compare.json", crossval::toJson(*result).dump(2) + "\n");
    }
    writeText(dir / kRowFile, row.dump(2) + "\n");
    outputs.commit();
}

std::string csvField(const ItemRow& v) {
    if (v.is_null())
        return "";
    if (v.is_boolean())
        return v.get<bool>() ? "true" : "false";
    if (v.is_number()) // the shortest text that reads back as the same double
        return v.dump();
    std::string s = v.is_string() ? v.get<std::string>() : v.dump();
    if (s.find_first_of(",\"\n\r") == std::string::npos)
        return s;
    std::string q = "\"";
    for (char c : s)
        q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
}

/// sweep.csv, sweep.json (and sweep.svg) renamed into place; no cancel token: a table that was
/// begun is finished.
void writeTable(const SweepPlan& plan, const SweepOptions& o, const std::vector<ItemRow>& rows) {
    OutputSet outputs(nullptr);
    writeText(outputs.file(o.outDir / "sweep.csv"), tableCsv(rows));
    writeText(outputs.file(o.outDir / "sweep.json"), tableJson(plan, rows).dump(2) + "\n");
    if (hasViewAxis(plan))
        writeText(outputs.file(o.outDir / "sweep.svg"), sweepPlotSvg(plan, rows));
    outputs.commit();
}

} // namespace

const std::vector<std::string>& tableColumns() {
    static const std::vector<std::string> cols = [] {
        std::vector<std::string> c = {
            "id",        "scene",      "a",        "b",          "view_az",   "view_el",
            "view_roll", "axis_angle", "width",    "height",     "stop_kind", "stop_value",
            "step",      "status",     "error",    "reciprocal", "pass",      "agree_pass",
            "rms_rgba",  "max_rgba",   "agreement"};
        for (Metric m : kAllMetrics) {
            c.push_back("mean_abs_d" + std::string(metricName(m)));
            c.push_back("max_abs_d" + std::string(metricName(m)));
        }
        for (const char* t : {"seconds_a", "seconds_b", "seconds", "rank"})
            c.push_back(t);
        return c;
    }();
    return cols;
}

bool rowIsBad(const ItemRow& row) {
    if (row.value("status", "") != kStatusOk)
        return true;
    if (!row.value("reciprocal", false))
        return false;
    const auto agree = row.find("agree_pass");
    return !row.value("pass", false) ||
           (agree != row.end() && agree->is_boolean() && !agree->get<bool>());
}

ItemRow runItem(const AlgorithmRegistry& registry, const SweepPlan& plan, size_t index,
                const SweepOptions& options) {
    const SweepItem& item = plan.items.at(index);
    const auto t0 = std::chrono::steady_clock::now();
    ItemRow row = givenRow(item);
    std::optional<crossval::CompareResult> result;
    try {
        SceneOverrides ov;
        if (item.size) {
            ov.width = (*item.size)[0];
            ov.height = (*item.size)[1];
        }
        ov.view = item.view;
        ov.stop = item.stop;
        ov.step = item.step;
        const Scene scene = loadScene(item.scenePath, ov);
        crossval::CompareRequest req = crossval::defaultCompareRequest(scene);
        if (!item.a.empty())
            req.a = item.a;
        if (!item.b.empty())
            req.b = item.b;
        registry.require(req.a, "a");
        registry.require(req.b, "b");
        req.options.threads = options.threads;
        req.options.cancel = options.cancel;
        result = crossval::compare(registry, scene, req);
        fillFromResult(row, scene, req, *result);
        row["status"] = kStatusOk;
    } catch (const Cancelled&) {
        throw;
    } catch (const InputError& e) {
        result.reset();
        row["status"] = kStatusFailed;
        row["error"] = e.message();
    } catch (const std::exception& e) {
        result.reset();
        row["status"] = kStatusFailed;
        row["error"] = std::string(e.what());
    }
    row["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    row["rank"] = options.rank;
    writeItemFolder(options, item, row, result ? &*result : nullptr);
    return row;
}

std::optional<ItemRow> previousRow(const SweepOptions& options, const SweepItem& item) {
    const fs::path dir = itemDir(options, item);
    std::ifstream is(dir / kRowFile, std::ios::binary);
    if (!is)
        return std::nullopt;
    ItemRow row = ItemRow::parse(is, nullptr, false);
    if (row.is_discarded() || !row.is_object() || row.value("id", "") != item.id)
        return std::nullopt;
    std::error_code ec;
    if (row.value("status", "") == kStatusOk && !fs::is_regular_file(dir / kExrFile, ec))
        return std::nullopt;
    return row;
}

std::optional<ItemRow> reusableRow(const SweepOptions& options, const SweepItem& item) {
    std::optional<ItemRow> row = previousRow(options, item);
    if (row && row->value("status", "") != kStatusOk && options.retryFailed)
        row.reset();
    return row;
}

void prepareOutDir(const SweepOptions& options) {
    std::error_code ec;
    fs::create_directories(options.outDir / "items", ec);
    if (!fs::is_directory(options.outDir / "items"))
        throw InputError("", "-o", options.outDir.string(), "cannot create this folder");
}

SweepTable::SweepTable(const SweepPlan& plan, const SweepOptions& options)
    : m_plan(plan), m_options(options), m_done(plan.items.size()) {}

void SweepTable::add(size_t index, const ItemRow& row, bool skipped) {
    (skipped ? m_skipped : m_ran)++;
    m_done.at(index) = row;
    std::vector<ItemRow> rows;
    for (const auto& r : m_done)
        if (r)
            rows.push_back(*r);
    writeTable(m_plan, m_options, rows);
    if (m_options.onItem)
        m_options.onItem(row, skipped);
}

SweepResult SweepTable::result() const {
    SweepResult out;
    out.ran = m_ran;
    out.skipped = m_skipped;
    for (const auto& r : m_done)
        if (r) {
            out.rows.push_back(*r);
            out.failed += r->value("status", "") != kStatusOk;
            out.bad += rowIsBad(*r);
        }
    return out;
}

SweepResult runSweep(const AlgorithmRegistry& registry, const SweepPlan& plan,
                     const SweepOptions& options, ItemSource& source) {
    prepareOutDir(options);
    SweepTable table(plan, options);
    while (const std::optional<size_t> index = source.next()) {
        std::optional<ItemRow> row = reusableRow(options, plan.items.at(*index));
        const bool skip = row.has_value();
        if (!skip)
            row = runItem(registry, plan, *index, options);
        table.add(*index, *row, skip);
        if (options.cancel && options.cancel->cancelled())
            throw Cancelled();
    }
    return table.result();
}

std::string tableCsv(const std::vector<ItemRow>& rows) {
    std::string s;
    const auto& cols = tableColumns();
    for (size_t i = 0; i < cols.size(); ++i)
        s.append(i ? "," : "").append(cols[i]);
    s += "\n";
    for (const ItemRow& row : rows) {
        for (size_t i = 0; i < cols.size(); ++i)
            s.append(i ? "," : "")
                .append(csvField(row.contains(cols[i]) ? row[cols[i]] : ItemRow(nullptr)));
        s += "\n";
    }
    return s;
}

nlohmann::ordered_json tableJson(const SweepPlan& plan, const std::vector<ItemRow>& rows) {
    nlohmann::ordered_json j;
    j["sweep"] = plan.file.string();
    j["name"] = plan.name;
    j["items"] = plan.items.size();
    j["columns"] = tableColumns();
    j["rows"] = rows;
    return j;
}

bool hasViewAxis(const SweepPlan& plan) {
    std::set<std::array<double, 3>> views;
    for (const SweepItem& it : plan.items)
        if (it.view)
            views.insert({it.view->azimuth, it.view->elevation, it.view->roll});
    return views.size() >= 2;
}

std::string sweepPlotSvg(const SweepPlan& plan, const std::vector<ItemRow>& rows) {
    // One line per (pair, stop): the metric's mean over the rows at the same angle.
    std::map<std::string, std::map<double, std::pair<double, int>>> lines;
    for (const ItemRow& row : rows) {
        if (row.value("status", "") != kStatusOk || !row["axis_angle"].is_number() ||
            !row.contains(plan.plotMetric) || !row[plan.plotMetric].is_number())
            continue;
        // "face-data A>=0.02" (a reciprocal pair by its pair name), "proj-gouraud/ray-face-data
        // I>=0.3".
        std::ostringstream name;
        const std::string a = row["a"], b = row["b"];
        name << (isReciprocal(a, b) ? crossval::pairName(a, b) : a + "/" + b) << " "
             << (row["stop_kind"] == "intensity" ? "I" : "A")
             << ">=" << row["stop_value"].get<double>();
        const double x = std::round(row["axis_angle"].get<double>() * 1e6) / 1e6;
        auto& cell = lines[name.str()][x];
        cell.first += row[plan.plotMetric].get<double>();
        cell.second += 1;
    }
    report::PlotSpec spec;
    spec.title = plan.name + ": " + plan.plotMetric + " against the view's angle from the axis";
    spec.xLabel = "angle between view direction and nearest grid axis (degrees)";
    spec.yLabel = plan.plotMetric;
    spec.width = 980;
    for (const auto& [name, points] : lines) {
        report::PlotSeries s;
        s.name = name;
        s.connect = true;
        for (const auto& [x, sum] : points)
            s.points.push_back({x, sum.first / sum.second, name});
        spec.series.push_back(std::move(s));
    }
    return report::renderSvgPlot(spec);
}

} // namespace dvrx::sweep
