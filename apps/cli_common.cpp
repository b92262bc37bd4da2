#include "apps/cli_common.h"

#include <cmath>
#include <cstdlib>
#include <regex>
#include <sstream>
#include <unistd.h>

#include "apps/interrupt.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/supersample.h"
#include "io/reproduction.h"
#include "renderers/renderers.h"

namespace dvrx::app {

void addCommonOptions(CLI::App& cmd, CommonOptions& o) {
    cmd.add_option("scene", o.scenePath, "Scene file (JSON, see scenes/README.md)")->required();
    cmd.add_option("--size", o.size, "Image size WxH (overrides the scene)");
    cmd.add_option("--view", o.view, "Orbit view AZ,EL[,ROLL] in degrees (overrides the scene)");
    cmd.add_option("--threshold", o.threshold,
                   "Stopping condition A >= T for the metrics, T in (0,1] (= --stop opacity:T)");
    cmd.add_option("--stop", o.stop,
                   "Stopping condition KIND:T for the metrics: opacity:T (A >= T, T in (0,1]) or "
                   "intensity:T (luminance of the accumulated colour >= T, T > 0)");
    cmd.add_option("--spp", o.spp,
                   "Supersampling: N x N stratified sub-pixel rays per pixel, box-filtered; "
                   "metrics stay those of the centre ray (default 1)");
    cmd.add_option("--step", o.step,
                   "Regular sampling step in world units (ray-regular*, proj-texture)");
    cmd.add_option("--projection", o.projection,
                   "orthographic or perspective (overrides the scene)");
    cmd.add_option("--nan-as", o.nanAs, "Map NaN/Inf samples in the data to this value");
    cmd.add_option("--max-voxels", o.maxVoxels, "Largest volume a run may allocate (samples)");
    cmd.add_option("--max-pixels", o.maxPixels, "Largest image a run may allocate (pixels)");
    cmd.add_option("--threads", o.threads, "Worker threads (0: all cores)");
    cmd.add_option("--metrics", o.metrics,
                   "Metric layers: all, none, or a list like ncells,vdist,pdepth");
    cmd.add_flag("--json", o.json, "Machine-readable summary on stdout");
    cmd.add_flag("--quiet", o.quiet, "No progress or summary text");
    cmd.add_flag("--no-early-exit", o.noEarlyExit, "Integrate every ray to the volume exit");
    cmd.add_flag("--no-empty-skip", o.noSkip,
                 "Do not skip bricks that are transparent under the TF");
    cmd.add_flag("--no-ray-packets", o.noRayPackets,
                 "ray-regular, ray-face-data: trace one ray at a time, not several in vector "
                 "lanes (same image)");
    cmd.add_flag("--stats", o.stats, "Print the renderer's counters (cells visited, skipped, ...)");
    cmd.add_option("--order", o.order,
                   "Cell projection compositing order: front-to-back (default) or back-to-front");
    cmd.add_option(
        "--traversal", o.traversal,
        "Ray traversal: cell-walk (default) or embree-faces (validation, small volumes)");
}

SceneOverrides makeOverrides(const CommonOptions& o) {
    SceneOverrides ov;
    if (!o.size.empty()) {
        const auto [w, h] = parseSizeText(o.size, "--size");
        ov.width = w;
        ov.height = h;
    }
    if (!o.view.empty())
        ov.view = parseViewText(o.view, "--view");
    if (o.threshold)
        validateThreshold(*o.threshold, "", "--threshold");
    ov.threshold = o.threshold;
    if (!o.stop.empty()) {
        if (o.threshold)
            throw InputError("", "--stop", o.stop,
                             "give either --stop or --threshold (its short form), not both");
        ov.stop = parseStopText(o.stop, "--stop");
    }
    ov.step = o.step;
    if (!o.projection.empty()) {
        if (o.projection == "orthographic")
            ov.projection = Projection::Orthographic;
        else if (o.projection == "perspective")
            ov.projection = Projection::Perspective;
        else
            throw InputError("", "--projection", o.projection,
                             "expected orthographic or perspective");
    }
    if (o.nanAs && !std::isfinite(*o.nanAs))
        throw InputError("", "--nan-as", std::to_string(*o.nanAs), "must be a finite number");
    ov.nanAs = o.nanAs;
    if (o.maxVoxels < 8)
        throw InputError("", "--max-voxels", std::to_string(o.maxVoxels), "must be >= 8");
    if (o.maxPixels < 1)
        throw InputError("", "--max-pixels", std::to_string(o.maxPixels), "must be >= 1");
    ov.limits.maxVoxels = o.maxVoxels;
    ov.limits.maxPixels = o.maxPixels;
    if (o.threads < 0)
        throw InputError("", "--threads", std::to_string(o.threads), "must be >= 0");
    if (o.spp < 1 || o.spp > kMaxSpp)
        throw InputError("", "--spp", std::to_string(o.spp),
                         "must be an integer from 1 to " + std::to_string(kMaxSpp) +
                             " (N x N rays per pixel)");
    if (o.step && !(*o.step > 0 && std::isfinite(*o.step)))
        throw InputError("", "--step", std::to_string(*o.step), "must be a finite number > 0");
    if (!o.traversal.empty() && !parseRayTraversal(o.traversal))
        throw InputError("", "--traversal", o.traversal, "expected cell-walk or embree-faces");
    if (o.order != "front-to-back" && o.order != "back-to-front")
        throw InputError("", "--order", o.order, "expected front-to-back or back-to-front");
    MetricSet::parse(o.metrics); // validate early
    return ov;
}

RenderOptions makeRenderOptions(const CommonOptions& o, const Scene& scene) {
    RenderOptions r = scene.render; // threshold and step: the scene's, after --threshold/--step
    r.cancel = &interruptToken();   // Ctrl-C stops the render (apps/interrupt.h)
    r.threads = o.threads;
    r.spp = o.spp;
    r.metrics = MetricSet::parse(o.metrics);
    r.earlyExit = !o.noEarlyExit;
    r.emptySpaceSkipping = !o.noSkip;
    r.rayPackets = !o.noRayPackets;
    r.fullStats = o.stats;
    r.traversal = parseRayTraversal(o.traversal).value_or(RayTraversal::CellWalk);
    r.backToFront = o.order == "back-to-front";
    return r;
}

const AlgorithmRegistry& registry() {
    return builtAlgorithms();
}

const AlgorithmInfo& requireAlgorithm(const std::string& name, const std::string& option) {
    return registry().require(name, option);
}

void checkOutputPath(const std::filesystem::path& p, const std::string& option,
                     const std::string& extension) {
    if (p.empty())
        throw InputError("", option, "", "an output file is required");
    if (p.extension() != extension)
        throw InputError("", option, p.string(), "expected a file name ending in " + extension);
    const auto dir = p.parent_path().empty() ? std::filesystem::path(".") : p.parent_path();
    std::error_code ec;
    if (!std::filesystem::is_directory(dir, ec))
        throw InputError("", option, p.string(), "the folder " + dir.string() + " does not exist");
    if (std::filesystem::is_directory(p, ec))
        throw InputError("", option, p.string(), "is a directory");
    if (::access(dir.c_str(), W_OK) != 0)
        throw InputError("", option, p.string(), "the folder " + dir.string() + " is not writable");
}

bool progressWanted(const CommonOptions& o) {
    return !o.json && !o.quiet && ::isatty(STDERR_FILENO) == 1;
}

double slowNoticeDelay() {
    // DVRX_NOTICE_DELAY (seconds) lets the tests see the line without a slow volume.
    if (const char* e = std::getenv("DVRX_NOTICE_DELAY")) {
        char* end = nullptr;
        const double v = std::strtod(e, &end);
        if (end != e && std::isfinite(v) && v >= 0)
            return v;
    }
    return 0.5;
}

nlohmann::json ranksJson(const std::vector<mpi::RankMemory>& memory) {
    nlohmann::json ranks = nlohmann::json::array();
    for (size_t r = 0; r < memory.size(); ++r)
        ranks.push_back({{"rank", r},
                         {"peak_rss_bytes", memory[r].peakRssBytes},
                         {"stored_bytes", memory[r].storedBytes}});
    return ranks;
}

Scene loadSceneNoticed(const CommonOptions& o, const SceneOverrides& overrides) {
    SlowStepNotice notice("dvrx: loading volume of " + o.scenePath, !o.json && !o.quiet,
                          slowNoticeDelay());
    return loadScene(o.scenePath, overrides);
}

std::string renderOptionsText(const CommonOptions& o) {
    std::ostringstream os;
    os.precision(17);
    if (!o.size.empty())
        os << " --size " << shellQuote(o.size);
    if (!o.view.empty())
        os << " --view " << shellQuote(o.view);
    if (!o.projection.empty())
        os << " --projection " << o.projection;
    if (o.threshold)
        os << " --threshold " << *o.threshold;
    if (!o.stop.empty())
        os << " --stop " << shellQuote(o.stop);
    if (o.spp != 1)
        os << " --spp " << o.spp;
    if (o.step)
        os << " --step " << *o.step;
    if (o.nanAs)
        os << " --nan-as " << *o.nanAs;
    if (!o.traversal.empty())
        os << " --traversal " << o.traversal;
    if (o.order != "front-to-back")
        os << " --order " << o.order;
    if (o.noEarlyExit)
        os << " --no-early-exit";
    if (o.noSkip)
        os << " --no-empty-skip";
    if (o.noRayPackets)
        os << " --no-ray-packets";
    return os.str();
}

std::optional<std::array<double, 3>> backgroundOption(const std::vector<double>& values) {
    if (values.empty())
        return std::nullopt;
    if (values.size() != 3)
        throw InputError("", "--background", std::to_string(values.size()) + " values",
                         "expected R,G,B");
    for (double v : values)
        if (!(v >= 0.0 && v <= 1.0))
            throw InputError("", "--background", nlohmann::json(values).dump(),
                             "each of R,G,B must lie in [0, 1] (linear colour)");
    return std::array<double, 3>{values[0], values[1], values[2]};
}

std::vector<long long> parseInts(const std::string& text, size_t count, const std::string& option,
                                 const std::string& what) {
    static const std::regex re(R"(^\s*-?\d{1,12}\s*(,\s*-?\d{1,12}\s*)*$)");
    if (!std::regex_match(text, re))
        throw InputError("", option, text, "expected " + what);
    std::vector<long long> v;
    std::stringstream ss(text);
    std::string part;
    while (std::getline(ss, part, ','))
        v.push_back(std::stoll(part));
    if (v.size() != count)
        throw InputError("", option, text, "expected " + what);
    return v;
}

int64_t cellIdOption(const std::string& text, const Grid& grid) {
    const auto ijk = parseInts(text, 3, "--cell", "i,j,k");
    const glm::ivec3 cd = grid.cellDims();
    for (int k = 0; k < 3; ++k)
        if (ijk[size_t(k)] < 0 || ijk[size_t(k)] >= cd[k])
            throw InputError("", "--cell", text,
                             "outside the grid's cells (" + std::to_string(cd.x) + "x" +
                                 std::to_string(cd.y) + "x" + std::to_string(cd.z) + ")");
    return grid.cellId(int(ijk[0]), int(ijk[1]), int(ijk[2]));
}

void checkOutputFolder(const std::string& dir, const std::string& option) {
    // The nearest part of the path that exists must be a folder (it, or one of its parents).
    std::error_code ec;
    std::filesystem::path p = std::filesystem::absolute(dir, ec);
    while (!p.empty() && !std::filesystem::exists(p, ec) && p.has_parent_path() &&
           p.parent_path() != p)
        p = p.parent_path();
    if (std::filesystem::exists(p, ec) && !std::filesystem::is_directory(p, ec))
        throw InputError("", option, dir,
                         p == std::filesystem::absolute(dir, ec)
                             ? "exists and is not a folder"
                             : "cannot create this folder: " + p.string() + " is not a folder");
}

void prepareOutputFolder(const std::string& dir, const std::string& option) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (!std::filesystem::is_directory(dir))
        throw InputError("", option, dir, "cannot create this folder");
}

} // namespace dvrx::app
