// `dvrx stress [--quick] [--case SUBSTRING] [--list] [-o FILE.json] [--json]`: the numerical
// stress suite (crossval/stress.h, docs/testing.md "Numerical stress suite"). Prints one table
// row per check of every case and the counts per verdict; exit 0 when every check passes (ties
// included), 1 when one fails, 2 on bad input.

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "apps/cli_common.h"
#include "apps/commands.h"
#include "apps/interrupt.h"
#include "core/error.h"
#include "core/layered_image.h"
#include "core/progress.h"
#include "crossval/stress.h"
#include "io/exr.h"
#include "io/reproduction.h"

namespace dvrx::app {
namespace {

struct StressArgs {
    bool quick = false;
    bool list = false;
    bool json = false;
    bool quiet = false;
    int threads = 0;
    std::string caseFilter; ///< --case: run the cases whose name contains it
    std::string output;     ///< -o FILE.json
};

std::string stressNumber(double v) {
    if (v < 0)
        return "-";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g", v);
    return buf;
}

void writeStressJson(const std::filesystem::path& path, const nlohmann::json& j) {
    writeFileAtomically(path, [&](const std::filesystem::path& tmp) {
        std::ofstream f(tmp, std::ios::binary);
        f << j.dump(2) << "\n";
        if (!f)
            throw InputError("", "-o", path.string(), "could not write the file");
    });
}

/// One line per check: case, pair, max |ΔRGBA|, worst pixel, NaN/Inf count, bound, verdict.
void printStressTable(const std::vector<crossval::StressRow>& rows) {
    std::printf("%-36s %-22s %10s %11s %7s %10s  %s\n", "case", "pair", "max|dRGBA|", "worst pixel",
                "NaN/Inf", "bound", "verdict");
    for (const auto& row : rows) {
        const std::string pixel =
            row.worstX < 0 ? "-" : std::to_string(row.worstX) + "," + std::to_string(row.worstY);
        std::string verdict = crossval::stressVerdictName(row.verdict);
        if (row.verdict == crossval::StressVerdict::Tie)
            verdict += " (" + std::to_string(row.ties) + " px)";
        if (row.verdict == crossval::StressVerdict::Fail)
            verdict += ": " + row.detail;
        std::printf("%-36s %-22s %10s %11s %7lld %10s  %s\n", row.caseName.c_str(),
                    row.check.c_str(), stressNumber(row.maxAbs).c_str(), pixel.c_str(),
                    (long long)row.nonFinite, stressNumber(row.bound).c_str(), verdict.c_str());
    }
}

int runStress(const StressArgs& args) {
    // Validate everything before any work.
    if (args.threads < 0)
        throw InputError("", "--threads", std::to_string(args.threads), "must be >= 0");
    const std::filesystem::path out = args.output;
    if (!out.empty())
        checkOutputPath(out, "-o", ".json");
    std::vector<crossval::StressCase> cases = crossval::stressCases(args.quick);
    if (!args.caseFilter.empty()) {
        std::erase_if(cases, [&](const crossval::StressCase& c) {
            return c.name.find(args.caseFilter) == std::string::npos;
        });
        if (cases.empty())
            throw InputError("", "--case", args.caseFilter,
                             "no stress case name contains it (see `dvrx stress --list`)");
    }

    if (args.list) {
        nlohmann::json j = nlohmann::json::array();
        for (const auto& c : cases) {
            j.push_back({{"case", c.name},
                         {"family", c.family},
                         {"what", c.what},
                         {"quick", c.quick},
                         {"size", {c.camera.imageWidth(), c.camera.imageHeight()}}});
            if (!args.json && !args.quiet)
                std::printf("%-40s %5dx%-5d %s%s\n", c.name.c_str(), c.camera.imageWidth(),
                            c.camera.imageHeight(), c.what.c_str(), c.quick ? " (quick)" : "");
        }
        if (args.json)
            std::cout << j.dump(2) << "\n";
        return 0;
    }

    const bool wantProgress = !args.json && !args.quiet && ::isatty(STDERR_FILENO) == 1;
    Progress progress(std::string("stress") + (args.quick ? " --quick" : ""),
                      int64_t(cases.size()) * crossval::stressRendersPerCase(), wantProgress);
    crossval::StressOptions options;
    options.threads = args.threads;
    options.progress = &progress;
    options.cancel = &interruptToken(); // Ctrl-C stops the suite (apps/interrupt.h)
    crossval::StressSummary summary = crossval::runStressSuite(registry(), cases, options);
    summary.quick = args.quick;
    progress.done();
    const nlohmann::json report = crossval::toJson(summary);
    const auto& rows = summary.rows;
    const bool pass = summary.pass();
    const double seconds = summary.seconds;
    auto& counts = summary.counts;
    if (!out.empty())
        writeStressJson(out, report);

    if (args.json)
        std::cout << report.dump(2) << "\n";
    else if (!args.quiet) {
        printStressTable(rows);
        std::printf("stress%s: %zu cases, %zu checks: %lld pass, %lld tie, %lld fail (%.1f s)\n",
                    args.quick ? " --quick" : "", cases.size(), rows.size(),
                    (long long)counts["pass"], (long long)counts["tie"], (long long)counts["fail"],
                    seconds);
        if (!out.empty())
            std::printf("Wrote %s\n", out.string().c_str());
    }
    return pass ? 0 : 1;
}

} // namespace

Command addStressCommand(CLI::App& app, const GlobalOptions&) {
    auto* cmd = app.add_subcommand(
        "stress", "Numerical stress suite: hard cases through every reciprocal pair and ray-exact");
    auto args = std::make_shared<StressArgs>();
    cmd->add_flag("--quick", args->quick, "The short form (what `make test` runs)");
    cmd->add_flag("--list", args->list, "List the cases and exit");
    cmd->add_option("--case", args->caseFilter, "Run only the cases whose name contains this");
    cmd->add_option("-o,--output", args->output, "Write the table as JSON (FILE.json)");
    cmd->add_option("--threads", args->threads, "Worker threads (0 = all cores)");
    cmd->add_flag("--json", args->json, "Machine-readable summary on stdout");
    cmd->add_flag("--quiet", args->quiet, "No text");
    return [args]() { return runStress(*args); };
}

} // namespace dvrx::app
