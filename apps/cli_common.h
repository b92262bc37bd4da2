#pragma once
// Shared pieces of the dvrx command: option parsing helpers, the algorithm registry, output
// path checks. apps/ only parses arguments and calls the libraries (STYLE point 1).

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/algorithm.h"
#include "io/scene.h"
#include "mpi/distributed.h"

namespace dvrx::app {

/// Options every command that renders shares (SPEC §8).
struct CommonOptions {
    std::string scenePath;
    std::string size; ///< "WxH"
    std::string view; ///< "AZ,EL[,ROLL]"
    std::optional<double> threshold;
    std::string stop; ///< --stop KIND:T ("" when not given)
    int spp = 1;      ///< --spp N: N×N sub-pixel rays per pixel (core/supersample.h)
    std::optional<double> step;
    std::string projection; ///< "orthographic" | "perspective" | ""
    std::optional<double> nanAs;
    int64_t maxVoxels = int64_t(1) << 30;
    int64_t maxPixels = int64_t(1) << 26;
    int threads = 0;
    std::string metrics = "all";
    bool json = false;
    bool quiet = false;
    bool noEarlyExit = false;
    bool noSkip = false;                 ///< --no-empty-skip
    bool noRayPackets = false;           ///< --no-ray-packets
    bool stats = false;                  ///< --stats: print the renderer's counters
    std::string traversal;               ///< --traversal
    std::string order = "front-to-back"; ///< --order (cell projection)
};

/// Register the shared options on a subcommand.
void addCommonOptions(CLI::App& cmd, CommonOptions& o);

/// Turn the shared options into scene overrides; throws InputError naming the option.
SceneOverrides makeOverrides(const CommonOptions& o);

/// Render options from the shared options and the loaded scene.
RenderOptions makeRenderOptions(const CommonOptions& o, const Scene& scene);

/// Every algorithm of SPEC §4, with the built ones attached.
const AlgorithmRegistry& registry();

/// The algorithm of that name, built; throws InputError(field = option) otherwise.
const AlgorithmInfo& requireAlgorithm(const std::string& name, const std::string& option);

/// Check before any work that an output file can be written: the folder exists and is
/// writable, the name has the expected extension. Throws InputError(field = option).
void checkOutputPath(const std::filesystem::path& p, const std::string& option,
                     const std::string& extension);

/// Progress bars only on a TTY and not in --json / --quiet.
bool progressWanted(const CommonOptions& o);

/// Per rank of a distributed run (mpi::gatherMemory): [{"rank", "peak_rss_bytes",
/// "stored_bytes"}], for `--json` (docs/distributed.md).
nlohmann::json ranksJson(const std::vector<mpi::RankMemory>& memory);

/// loadScene(o.scenePath, overrides), with a "loading volume of SCENE ... done (2.1 s)" line on
/// stderr when it takes more than slowNoticeDelay() (only on a TTY and not in --json / --quiet).
Scene loadSceneNoticed(const CommonOptions& o, const SceneOverrides& overrides);

/// How long a step may take before its SlowStepNotice appears: 0.5 s, or the environment's
/// DVRX_NOTICE_DELAY in seconds (the tests set 0).
double slowNoticeDelay();

/// The options of `o` that change what is rendered (--size, --view, --projection, --threshold,
/// --stop, --spp, --step, --nan-as, --traversal, --order, --no-early-exit, --no-empty-skip), as
/// command-line text with a leading space, for the replay lines that crossval prints (STYLE point
/// 8).
std::string renderOptionsText(const CommonOptions& o);

/// `--background R,G,B` as CLI11 splits it at the commas: nullopt when not given (empty), else
/// three linear components in [0, 1] (InputError naming --background otherwise). render,
/// compare and judge read it with this.
std::optional<std::array<double, 3>> backgroundOption(const std::vector<double>& values);

/// `count` comma-separated integers ("3,4" for --pixel x,y); anything else is bad input naming
/// `option` and `what` was expected.
std::vector<long long> parseInts(const std::string& text, size_t count, const std::string& option,
                                 const std::string& what);

/// The id of the cell "i,j,k" given with --cell; bad input when it is not three integers or lies
/// outside the grid's cells.
int64_t cellIdOption(const std::string& text, const Grid& grid);

/// Create the folder given with `option` (e.g. --report) before any work; bad input when it
/// cannot be created.
void prepareOutputFolder(const std::string& dir, const std::string& option);
/// Before any work: an output folder that exists must be a folder (InputError naming `option`).
/// The folder itself is created by prepareOutputFolder only once the inputs have loaded, so
/// that bad input leaves no empty folder behind (SPEC §10).
void checkOutputFolder(const std::string& dir, const std::string& option);

} // namespace dvrx::app
