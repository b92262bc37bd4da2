#pragma once
// `dvrx rendr` says which word was not a command and lists the commands (CLI11 alone says "A
// subcommand is required"), with the nearest name when one is close.

#include <optional>
#include <string>

#include <CLI/CLI.hpp>

namespace dvrx::app {

/// The message for a first argument that is neither an option nor one of `app`'s subcommands
/// ("unknown command 'rendr'; did you mean 'render'? commands are: render, compare, ..."), or
/// nothing when the command line starts with an option or a known command.
std::optional<std::string> unknownCommandMessage(const CLI::App& app, int argc, char** argv);

/// Levenshtein distance of two words (for the nearest command name).
size_t editDistance(const std::string& a, const std::string& b);

} // namespace dvrx::app
