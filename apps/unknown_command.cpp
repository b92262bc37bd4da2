#include "apps/unknown_command.h"

#include <algorithm>
#include <vector>

namespace dvrx::app {

size_t editDistance(const std::string& a, const std::string& b) {
    std::vector<size_t> row(b.size() + 1);
    for (size_t j = 0; j <= b.size(); ++j)
        row[j] = j;
    for (size_t i = 1; i <= a.size(); ++i) {
        size_t diagonal = row[0];
        row[0] = i;
        for (size_t j = 1; j <= b.size(); ++j) {
            const size_t up = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
            diagonal = up;
        }
    }
    return row[b.size()];
}

std::optional<std::string> unknownCommandMessage(const CLI::App& app, int argc, char** argv) {
    if (argc < 2 || argv[1][0] == '-' || argv[1][0] == '\0')
        return std::nullopt;
    const std::string word = argv[1];
    std::string names, nearest;
    size_t best = 3; // suggest a name at most two edits away
    for (const CLI::App* sub : app.get_subcommands({})) {
        if (sub->check_name(word))
            return std::nullopt;
        names += (names.empty() ? "" : ", ") + sub->get_name();
        const size_t d = editDistance(word, sub->get_name());
        if (d < best) {
            best = d;
            nearest = sub->get_name();
        }
    }
    return "unknown command '" + word + "'" +
           (nearest.empty() ? "" : "; did you mean '" + nearest + "'?") +
           " Commands are: " + names + " (see 'dvrx --help')";
}

} // namespace dvrx::app
