#pragma once
// The dvrx subcommands. Each registers its options on the app and returns the callback that
// runs it (exit status: 0 ok, 1 over tolerance / failed check, 2 bad input).

#include <functional>

#include <CLI/CLI.hpp>

namespace dvrx::app {

struct GlobalOptions {
    int argc = 0;
    char** argv = nullptr;
};

using Command = std::function<int()>;

Command addRenderCommand(CLI::App& app, const GlobalOptions& g);
Command addListCommand(CLI::App& app, const GlobalOptions& g);
Command addCompareCommand(CLI::App& app, const GlobalOptions& g);
Command addCrossvalCommand(CLI::App& app, const GlobalOptions& g);
Command addProbeCommand(CLI::App& app, const GlobalOptions& g);
Command addBenchCommand(CLI::App& app, const GlobalOptions& g);
Command addStressCommand(CLI::App& app, const GlobalOptions& g);
Command addServeCommand(CLI::App& app, const GlobalOptions& g);
Command addInfoCommand(CLI::App& app, const GlobalOptions& g);
Command addInspectCommand(CLI::App& app, const GlobalOptions& g);
Command addJudgeCommand(CLI::App& app, const GlobalOptions& g);
Command addTurntableCommand(CLI::App& app, const GlobalOptions& g);
Command addSweepCommand(CLI::App& app, const GlobalOptions& g);

} // namespace dvrx::app
