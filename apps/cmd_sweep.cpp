// `dvrx sweep SWEEP.json [-o OUTDIR]`: many comparisons from one sweep file (docs/sweep.md). The
// sweep library (sweep/sweep.h) expands the file, runs every item through crossval::compare and
// keeps the table; this front end parses the options, shows progress and failures, prints the
// summary (or the table as --json) and turns the outcome into the exit status: 0 every item ok,
// 1 an item failed or a reciprocal pair disagreed, 2 a bad sweep file, 130 on Ctrl-C. Under
// mpirun the items are spread over the ranks (mpi/sweep_items.h); rank 0 alone prints.

#include <cstdio>
#include <iostream>
#include <optional>
#include <unistd.h>

#include "apps/cli_common.h"
#include "apps/commands.h"
#include "apps/interrupt.h"
#include "core/error.h"
#include "core/progress.h"
#include "crossval/image_compare.h"
#include "mpi/distributed.h"
#include "mpi/sweep_items.h"
#include "sweep/sweep.h"

namespace dvrx::app {
namespace {

struct SweepArgs {
    std::string file;
    std::string outDir; ///< default: sweep-<name> in the current folder
    int threads = 0;
    bool json = false;
    bool quiet = false;
    bool retryFailed = false;
};

std::string rowText(const sweep::ItemRow& row) {
    std::string s = row["id"].get<std::string>() + " (" + row["scene"].get<std::string>();
    for (const char* k : {"a", "b"})
        if (row[k].is_string())
            s += std::string(" ") + k + "=" + row[k].get<std::string>();
    if (row["view_az"].is_number())
        s += " view=" + crossval::formatShort(row["view_az"].get<double>()) + "," +
             crossval::formatShort(row["view_el"].get<double>());
    if (row["stop_kind"].is_string())
        s += " stop=" + row["stop_kind"].get<std::string>() + ":" +
             crossval::formatShort(row["stop_value"].get<double>());
    return s + ")";
}

int runSweepCommand(const SweepArgs& args) {
    if (args.threads < 0)
        throw InputError("", "--threads", std::to_string(args.threads), "must be >= 0");
    // A bad file: exit 2, nothing made (under mpirun every rank, the message printed once).
    std::optional<sweep::SweepPlan> loaded;
    sweep::SweepOptions options;
    mpi::agree([&] {
        loaded.emplace(sweep::loadSweep(args.file));
        options.outDir = args.outDir.empty() ? "sweep-" + loaded->name : args.outDir;
        checkOutputFolder(options.outDir.string(), "-o");
    });
    const sweep::SweepPlan& plan = *loaded;
    options.threads = args.threads;
    options.retryFailed = args.retryFailed;
    options.cancel = &interruptToken();

    const bool root = mpi::rank() == 0;
    const bool chatty = !args.json && !args.quiet && root;
    Progress progress("sweep " + plan.name, int64_t(plan.items.size()),
                      chatty && ::isatty(STDERR_FILENO) == 1);
    options.onItem = [&](const sweep::ItemRow& row, bool skipped) {
        if (row["status"] != sweep::kStatusOk)
            std::cerr << (progress.active() ? "\n" : "") << "dvrx: sweep item " << rowText(row)
                      << (skipped ? " failed before (--retry-failed reruns it): " : " failed: ")
                      << row["error"].get<std::string>() << "\n";
        progress.add(1);
    };
    // The plain registry: each item is one single-process comparison, also under mpirun.
    const sweep::SweepResult r = mpi::runSweepOverRanks(registry(), plan, options);
    progress.done();
    const int status = r.bad == 0 ? 0 : 1; // rank 0's counts, on every rank
    if (!root)
        return status;

    size_t disagree = r.bad - r.failed;
    if (args.json) {
        auto j = sweep::tableJson(plan, r.rows);
        j["out"] = options.outDir.string();
        j["ran"] = r.ran;
        j["skipped"] = r.skipped;
        j["failed"] = r.failed;
        j["reciprocal_disagreeing"] = disagree;
        std::cout << j.dump(2) << "\n";
    } else if (!args.quiet) {
        std::printf("sweep %s: %zu items, %zu run, %zu skipped (done before), %zu failed, %zu "
                    "reciprocal pairs disagreeing\n",
                    plan.name.c_str(), plan.items.size(), r.ran, r.skipped, r.failed, disagree);
        for (const auto& row : r.rows)
            if (sweep::rowIsBad(row) && row["status"] == sweep::kStatusOk)
                std::printf("  disagree: %s\n", rowText(row).c_str());
        const auto out = options.outDir;
        std::printf("Wrote:\n  %s\n  %s\n", (out / "sweep.csv").c_str(),
                    (out / "sweep.json").c_str());
        if (sweep::hasViewAxis(plan))
            std::printf("  %s\n", (out / "sweep.svg").c_str());
        std::printf("  %s/<id>/compare.exr, row.json\n", (out / "items").c_str());
    }
    return status;
}

} // namespace

Command addSweepCommand(CLI::App& app, const GlobalOptions&) {
    auto* cmd = app.add_subcommand(
        "sweep", "Run many comparisons from a sweep file: one table (CSV, JSON) and plot");
    auto args = std::make_shared<SweepArgs>();
    cmd->add_option("sweep", args->file, "Sweep file (JSON, see docs/sweep.md)")->required();
    cmd->add_option("-o,--output", args->outDir,
                    "Output folder (default: sweep-NAME); a rerun into it skips items done");
    cmd->add_option("--threads", args->threads, "Worker threads per item (0: all cores)");
    cmd->add_flag("--json", args->json, "The table and the counts as JSON on stdout");
    cmd->add_flag("--quiet", args->quiet, "No progress or summary text");
    cmd->add_flag("--retry-failed", args->retryFailed, "Rerun the items that failed before");
    return [args]() { return runSweepCommand(*args); };
}

} // namespace dvrx::app
