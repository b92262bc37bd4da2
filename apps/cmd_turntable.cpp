// `dvrx turntable SCENE --algo X [--b Y --layer diff.A] --frames N [--elevation E] -o spin.gif`:
// an orbit of views (azimuth 360·i/N) as one animated GIF with one palette, metric and
// difference layers through the SPEC §7 colour maps with one range and colour bar for every
// frame (report/turntable.h does the work; io/gif.h encodes).

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "apps/cli_common.h"
#include "apps/commands.h"
#include "apps/interrupt.h"
#include "core/error.h"
#include "core/progress.h"
#include "io/colormap.h"
#include "io/gif.h"
#include "io/output_set.h"
#include "report/turntable.h"

namespace dvrx::app {
namespace {

struct TurntableArgs {
    CommonOptions common;
    std::string algo;
    std::string b;
    std::string layer;
    int frames = 36;
    std::optional<double> elevation;
    std::string colormap; ///< "" → by layer (diverging for diff.*)
    std::vector<double> background = {0.0, 0.0, 0.0};
    double fps = 10.0;
    std::string schedule = "parallel";
    std::string output;
};

/// The request from the arguments, checked before the scene is loaded (bad input: nothing
/// written, exit 2).
report::TurntableRequest makeTurntableRequest(const TurntableArgs& args) {
    checkOutputPath(args.output, "-o", ".gif");
    if (args.background.size() != 3)
        throw InputError("", "--background", std::to_string(args.background.size()) + " values",
                         "expected R,G,B");
    for (double v : args.background)
        if (!(v >= 0.0 && v <= 1.0))
            throw InputError("", "--background", nlohmann::json(args.background).dump(),
                             "every component must lie in [0, 1] (linear colour)");
    if (!(std::isfinite(args.fps) && args.fps > 0.0 && args.fps <= 100.0))
        throw InputError("", "--fps", std::to_string(args.fps),
                         "expected frames per second in (0, 100] (GIF delays are 1/100 s)");
    report::TurntableRequest r;
    r.a = args.algo;
    r.b = args.b;
    r.layer = args.layer;
    r.frames = args.frames;
    r.elevation = args.elevation;
    if (!args.colormap.empty())
        r.colorMap = parseColorMap(args.colormap);
    r.background = {args.background[0], args.background[1], args.background[2]};
    r.delayCentiseconds = std::max(1, int(std::lround(100.0 / args.fps)));
    const auto schedule = report::parseFrameSchedule(args.schedule);
    if (!schedule)
        throw InputError("", "--schedule", args.schedule, "expected parallel or sequential");
    r.schedule = *schedule;
    report::validateTurntableRequest(registry(), r);
    return r;
}

double encodeSecondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

int runTurntable(const TurntableArgs& args) {
    const auto& c = args.common;
    const SceneOverrides overrides = makeOverrides(c);
    report::TurntableRequest req = makeTurntableRequest(args);
    const Scene scene = loadSceneNoticed(c, overrides);
    req.options = makeRenderOptions(c, scene); // cancel: Ctrl-C (apps/interrupt.h)

    const bool pair = !req.b.empty();
    Progress progress("turntable " + req.a + (pair ? " / " + req.b : ""),
                      int64_t(req.frames) * scene.width * scene.height * (pair ? 2 : 1),
                      progressWanted(c));
    req.options.progress = &progress;
    const report::TurntableResult t = report::renderTurntable(registry(), scene, req);
    progress.done();

    // The GIF under a temporary name, renamed at the end: an error or a Ctrl-C leaves nothing.
    const auto t0 = std::chrono::steady_clock::now();
    OutputSet outputs(&interruptToken());
    writeGif(t.animation, outputs.file(args.output));
    outputs.commit();
    const double encodeSeconds = encodeSecondsSince(t0);
    const auto bytes = std::filesystem::file_size(args.output);

    nlohmann::json j = {{"algorithm", req.a},
                        {"scene", scene.path.string()},
                        {"layer", t.layer.name},
                        {"frames", req.frames},
                        {"width", t.imageWidth},
                        {"height", t.imageHeight},
                        {"gif_width", t.animation.width},
                        {"gif_height", t.animation.height},
                        {"elevation", t.views.front().elevation},
                        {"delay_centiseconds", t.animation.delayCentiseconds},
                        {"palette_colors", t.palette.colors.size()},
                        {"palette_exact", t.palette.exact},
                        {"distinct_colors", t.palette.distinctColors},
                        {"schedule", report::frameScheduleName(t.schedule)},
                        {"threads", t.threads},
                        {"render_seconds", t.renderSeconds},
                        {"quantize_seconds", t.quantizeSeconds},
                        {"encode_seconds", encodeSeconds},
                        {"bytes", bytes},
                        {"outputs", {args.output}}};
    if (pair)
        j["b"] = req.b;
    if (t.range) {
        j["range"] = {(*t.range)[0], (*t.range)[1]};
        j["colormap"] = colorMapName(*t.colorMap);
    }
    if (c.json) {
        std::cout << j.dump(2) << "\n";
    } else if (!c.quiet) {
        std::printf("turntable of %s on %s: %d frames of %dx%d, layer %s, elevation %.6g\n",
                    (req.a + (pair ? " vs " + req.b : "")).c_str(), scene.name.c_str(), req.frames,
                    t.imageWidth, t.imageHeight, t.layer.name.c_str(), t.views.front().elevation);
        if (t.range)
            std::printf("  %s colour map, one range for every frame: %.6g ... %.6g\n",
                        colorMapName(*t.colorMap).c_str(), (*t.range)[0], (*t.range)[1]);
        std::printf("  palette: %zu colours (%s of %lld distinct), one for the whole animation\n",
                    t.palette.colors.size(), t.palette.exact ? "all" : "median cut",
                    (long long)t.palette.distinctColors);
        std::printf("  rendered in %.3f s (frames %s, %d threads), quantised in %.3f s, encoded "
                    "in %.3f s\n",
                    t.renderSeconds,
                    t.schedule == report::FrameSchedule::Parallel ? "in parallel" : "in sequence",
                    t.threads, t.quantizeSeconds, encodeSeconds);
        std::printf("Wrote:\n  %s (%dx%d, %lld bytes)\n", args.output.c_str(), t.animation.width,
                    t.animation.height, (long long)bytes);
    }
    return 0;
}

} // namespace

Command addTurntableCommand(CLI::App& app, const GlobalOptions&) {
    auto* cmd = app.add_subcommand(
        "turntable", "An orbit of views (azimuth 0..360) as one animated GIF, one palette");
    auto args = std::make_shared<TurntableArgs>();
    addCommonOptions(*cmd, args->common);
    cmd->add_option("--algo", args->algo, "Algorithm (see `dvrx list`)")->required();
    cmd->add_option("--b", args->b,
                    "Second algorithm: the frames show a layer of the pair (a.*, b.*, diff.*)");
    cmd->add_option("--layer", args->layer,
                    "What each frame shows: image (default), R, G, B, A or metrics.<metric>; "
                    "with --b a.F, b.F or diff.F (default diff.A)");
    cmd->add_option("--frames", args->frames, "Frames in the orbit, azimuth 360*i/N");
    cmd->add_option("--elevation", args->elevation,
                    "Elevation of the orbit in degrees (default: the scene's)");
    cmd->add_option("--colormap", args->colormap,
                    "Metric layers: rainbow, grey, viridis or diverging (default: diverging for "
                    "diff.*, grey for reached, else rainbow)");
    cmd->add_option("--background", args->background, "Image background R,G,B in [0,1]")
        ->delimiter(',')
        ->expected(3);
    cmd->add_option("--fps", args->fps, "Frames per second (GIF delays are 1/100 s)");
    cmd->add_option("--schedule", args->schedule,
                    "parallel: one frame per thread, each render single-threaded; sequential: "
                    "one frame at a time on every thread");
    cmd->add_option("-o,--output", args->output, "Output GIF file")->required();
    return [args]() { return runTurntable(*args); };
}

} // namespace dvrx::app
