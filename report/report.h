#pragma once
/// \file report.h
/// The report people look at (SPEC §7): one self-contained, offline HTML page (images inlined
/// as data: URIs, no scripts or fonts from outside) with side-by-side images, difference
/// images, every metric map through a colour map with a colour bar, the summary table, probes,
/// timings, the exact command and the scene.

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/layered_image.h"

namespace dvrx::report {

/// What a report shows besides the layers themselves.
struct ReportInput {
    /// The comparison's layers as written to the EXR (SPEC §7 names: a.R…, b.*, diff.*,
    /// a.<metric>, b.<metric>, diff.<metric>, sim.*, agree.*, a.err, b.err), with its dvrx:*
    /// attributes.
    const LayeredImage* layers = nullptr;
    /// The summary table: the JSON that `dvrx compare --json` prints (per layer RMS, mean |Δ|,
    /// max |Δ| with pixel, PSNR, pixels over tolerance; verdict; timings).
    nlohmann::json summary;
    std::string title;    ///< e.g. "proj-gouraud vs ray-face-data on neghip"
    std::string command;  ///< the command line as typed
    nlohmann::json scene; ///< the scene as run
    /// Optional extra pictures (probe SVG plots, data-probe PNGs) with captions, inlined.
    std::vector<std::pair<std::filesystem::path, std::string>> extras;
};

/// Write DIR/index.html (self-contained) and the PNGs it was made from beside it
/// (DIR/<layer>.png) so they can be reused. Creates DIR. Atomic per file; throws InputError
/// (field "--report") when DIR cannot be created.
void writeReport(const std::filesystem::path& dir, const ReportInput& input);

} // namespace dvrx::report
