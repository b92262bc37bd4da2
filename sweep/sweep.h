#pragma once
/// \file sweep.h
/// Sweeps (docs/sweep.md): many comparisons — a list of items and/or the product of axes
/// (scenes, views, stop conditions, steps, image sizes, algorithm pairs) — each run through the
/// same typed compare as `dvrx compare` (crossval::compare), each item's EXR written atomically
/// under OUTDIR/items/<id>/, and one table for the whole sweep (OUTDIR/sweep.csv, sweep.json,
/// and sweep.svg when the sweep has a view axis), rewritten atomically after every item.
///
/// The parts: a SweepPlan (parseSweep: the file, expanded into items with stable ids),
/// runItem (one item: compare, write its folder, return its row), and runSweep, which takes the
/// items in the order an ItemSource hands them out (SequentialItems here; the MPI version hands
/// them out from rank 0) and keeps the table.

#include <array>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/algorithm.h"
#include "core/camera.h"
#include "core/render_harness.h"
#include "io/scene.h"

namespace dvrx::sweep {

/// One comparison of a sweep: a scene and what overrides it; an unset field is the scene's own.
struct SweepItem {
    std::string scene;               ///< as written in the sweep file (relative to it)
    std::filesystem::path scenePath; ///< resolved against the sweep file's folder
    std::string a, b;                ///< "": the scene's compare pair
    std::optional<OrbitView> view;
    std::optional<std::array<int, 2>> size;
    std::optional<StopCondition> stop;
    std::optional<double> step;
    std::string id; ///< itemId(parameters): the name of its folder under OUTDIR/items/
};

/// The item's parameters in one normalized JSON form (keys sorted, unset fields left out, a
/// threshold T written as the stop {"kind": "opacity", "value": T}, a view always with its
/// roll): what its id hashes.
nlohmann::json itemParameters(const SweepItem& item);

/// The first 16 hex digits of SHA-256 of itemParameters(item).dump(): the same parameters give
/// the same id whatever the order of the sweep file, so editing a sweep reruns only new items.
std::string itemId(const SweepItem& item);

struct SweepPlan {
    std::filesystem::path file; ///< the sweep file
    std::string name, description;
    /// The row column the plot draws against the view's angle from the nearest axis
    /// ("plot": {"metric": ...}; default mean_abs_dncells).
    std::string plotMetric = "mean_abs_dncells";
    std::vector<SweepItem> items; ///< each id once (a repeated item is kept once)
};

/// Parse and expand a sweep (docs/sweep.md). Throws InputError naming `file`, the key (e.g.
/// "product.views[2]") and the value: unknown keys, wrong types, bad views / sizes / stops /
/// steps, an empty sweep. Scenes are not loaded here (a scene that fails is its item's error).
SweepPlan parseSweep(const nlohmann::json& json, const std::filesystem::path& file);

/// parseSweep of the file (read like a scene file: at most 16 MiB, malformed JSON named).
SweepPlan loadSweep(const std::filesystem::path& file);

/// The columns of the table, in order (sweep.csv's header; sweep.json's rows have the same keys).
const std::vector<std::string>& tableColumns();

/// One row of the table: the keys of tableColumns() (null where not known: a failed item's
/// metrics, the scene's values when its scene did not load, agreement of a non-reciprocal pair).
using ItemRow = nlohmann::ordered_json;

/// Row status values.
inline constexpr const char* kStatusOk = "ok";
inline constexpr const char* kStatusFailed = "failed";

/// Whether a row counts against the sweep's exit status: its item failed, or it is a reciprocal
/// pair whose comparison failed (image over tolerance or agree.* failing). Non-reciprocal pairs
/// are expected to differ: their `pass` is reported, not judged.
bool rowIsBad(const ItemRow& row);

struct SweepOptions {
    std::filesystem::path outDir;
    int threads = 0;                     ///< RenderOptions::threads of every item
    bool retryFailed = false;            ///< rerun items whose previous row says failed
    const CancelToken* cancel = nullptr; ///< Ctrl-C: the sweep stops with Cancelled
    int rank = 0; ///< the rank running the items (under mpirun), written in each row's rank column
    /// Called after each item (run or skipped), e.g. to print a failure or advance a bar.
    std::function<void(const ItemRow& row, bool skipped)> onItem;
};

/// Hands out the index (into SweepPlan::items) of the item to run next; nullopt when none is
/// left. The scheduler of runSweep: sequential here, dynamic from rank 0 under MPI.
class ItemSource {
public:
    virtual ~ItemSource() = default;
    virtual std::optional<size_t> next() = 0;
};

/// 0, 1, ..., count − 1.
class SequentialItems : public ItemSource {
public:
    explicit SequentialItems(size_t count) : m_count(count) {}
    std::optional<size_t> next() override {
        if (m_next >= m_count)
            return std::nullopt;
        return m_next++;
    }

private:
    size_t m_count, m_next = 0;
};

/// Run one item: load its scene with its overrides, crossval::compare from
/// crossval::defaultCompareRequest (as `dvrx compare` with the same options), write
/// OUTDIR/items/<id>/ (compare.exr and row.json) as one atomic folder, return its row. An error
/// of the item (InputError, a bad scene, an unknown algorithm, a failed render) gives a row with
/// status failed and the message, and a folder with only row.json. Cancelled propagates.
ItemRow runItem(const AlgorithmRegistry& registry, const SweepPlan& plan, size_t index,
                const SweepOptions& options);

/// The row a previous run left in OUTDIR/items/<id>/row.json, if its folder is complete.
std::optional<ItemRow> previousRow(const SweepOptions& options, const SweepItem& item);

/// The previous row of `item` when runSweep skips it: a complete previous folder whose row is ok
/// or, without retryFailed, failed.
std::optional<ItemRow> reusableRow(const SweepOptions& options, const SweepItem& item);

struct SweepResult {
    std::vector<ItemRow> rows; ///< in plan order, the items done (all of them unless cancelled)
    size_t ran = 0, skipped = 0, failed = 0, bad = 0; ///< bad: rowIsBad
};

/// Creates OUTDIR and OUTDIR/items (InputError naming -o when it cannot).
void prepareOutDir(const SweepOptions& options);

/// The table of a sweep as its rows come in, in any order: add() keeps the row at its item's
/// place, rewrites sweep.csv / sweep.json (/ sweep.svg) atomically and calls options.onItem.
class SweepTable {
public:
    SweepTable(const SweepPlan& plan, const SweepOptions& options);
    void add(size_t index, const ItemRow& row, bool skipped);
    SweepResult result() const; ///< the rows in plan order and the counts
private:
    const SweepPlan& m_plan;
    const SweepOptions& m_options;
    std::vector<std::optional<ItemRow>> m_done;
    size_t m_ran = 0, m_skipped = 0;
};

/// Run every item `source` hands out: an item with a complete previous folder is skipped (its row
/// reused; a failed one is rerun with retryFailed), any other is runItem'd. After each item the
/// table (sweep.csv, sweep.json, and sweep.svg when the plan has two views or more) is rewritten
/// atomically, so an interruption keeps every row done. Creates OUTDIR (and items/) first.
SweepResult runSweep(const AlgorithmRegistry& registry, const SweepPlan& plan,
                     const SweepOptions& options, ItemSource& source);

/// The table as CSV text (tableColumns() as header, one line per row).
std::string tableCsv(const std::vector<ItemRow>& rows);

/// The table as JSON: {"sweep": file, "name", "columns", "rows": [...]}.
nlohmann::ordered_json tableJson(const SweepPlan& plan, const std::vector<ItemRow>& rows);

/// Whether the plan's items have two distinct views or more (then runSweep writes sweep.svg).
bool hasViewAxis(const SweepPlan& plan);

/// The plot: plan.plotMetric of the ok rows against axis_angle (degrees between the view
/// direction and the nearest grid axis), one line per pair and stop condition (mean over the
/// rows of the same angle), as SVG text.
std::string sweepPlotSvg(const SweepPlan& plan, const std::vector<ItemRow>& rows);

} // namespace dvrx::sweep
