// dvrx: tells why two direct volume renderings differ. This file only dispatches to the
// subcommands, turns bad input into one message and exit status 2 (SPEC §10), and a Ctrl-C or
// SIGTERM into "dvrx: interrupted" and exit status 130 or 143 (apps/interrupt.h).

#include <csignal>
#include <cstdio>
#include <iostream>
#include <map>

#include <CLI/CLI.hpp>

#include "apps/commands.h"
#include "apps/interrupt.h"
#include "apps/unknown_command.h"
#include "core/allocator.h"
#include "core/error.h"
#include "core/render_harness.h"
#include "io/reproduction.h"
#include "mpi/distributed.h"

int main(int argc, char** argv) {
    using namespace dvrx::app;
    dvrx::configureAllocator(); // repeated renders reuse their buffers (core/allocator.h)
    // Under mpirun: MPI for the run (docs/distributed.md); a plain run initialises nothing. The
    // ranks meet the same errors (mpi::agree), and rank 0 alone prints them.
    const dvrx::mpi::Session mpiSession(argc, argv);
    const bool printErrors = dvrx::mpi::rank() == 0;
    CLI::App app{"dvrx — data-level comparison of direct volume rendering algorithms", "dvrx"};
    app.set_version_flag("--version", std::string("dvrx ") + dvrx::dvrxVersion());
    app.require_subcommand(1);
    app.option_defaults()->always_capture_default(); // --help shows every option's default
    GlobalOptions g{argc, argv};
    std::map<CLI::App*, Command> commands;
    auto add = [&](Command (*fn)(CLI::App&, const GlobalOptions&)) {
        const size_t before = app.get_subcommands({}).size();
        Command c = fn(app, g);
        auto subs = app.get_subcommands({});
        if (subs.size() > before)
            commands[subs.back()] = std::move(c);
    };
    add(addRenderCommand);
    add(addCompareCommand);
    add(addCrossvalCommand);
    add(addProbeCommand);
    add(addListCommand);
    add(addBenchCommand);
    add(addStressCommand);
    add(addServeCommand);
    add(addInfoCommand);
    add(addInspectCommand);
    add(addJudgeCommand);
    add(addTurntableCommand);
    add(addSweepCommand);

    if (const auto unknown = unknownCommandMessage(app, argc, argv)) {
        std::cerr << "dvrx: error: " << *unknown << "\n";
        return 2;
    }
    try {
        app.parse(argc, argv);
    } catch (const CLI::Success& e) {
        return app.exit(e); // --help, --version
    } catch (const CLI::ParseError& e) {
        std::cerr << "dvrx: error: " << e.what() << " (see 'dvrx --help')\n";
        return 2;
    }
    installInterruptHandler();
    try {
        for (auto& [sub, cmd] : commands)
            if (sub->parsed())
                return cmd();
    } catch (const dvrx::Cancelled&) {
        // Ctrl-C or SIGTERM: the run stopped, its staged outputs are removed, the previous ones
        // are untouched; the progress bar has ended its line (apps/interrupt.h).
        if (printErrors)
            std::cerr << "dvrx: interrupted\n";
        return 128 + (interruptSignal() ? interruptSignal() : SIGINT);
    } catch (const dvrx::InputError& e) {
        if (printErrors)
            std::cerr << "dvrx: error: " << e.message() << "\n";
        return 2;
    } catch (const std::bad_alloc&) {
        if (printErrors)
            std::cerr
                << "dvrx: error: out of memory (lower --max-voxels/--max-pixels or the size)\n";
        return 2;
    }
    return 2;
}
