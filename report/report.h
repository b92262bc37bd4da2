#pragma once
/// \file report.h
/// The report people look at (SPEC §7): one self-contained, offline HTML page (images inlined
/// as data: URIs, no scripts or fonts from outside) with side-by-side images, difference
/// images, every metric map through a colour map with a colour bar, the summary table, probes,
/// timings, the exact command and the scene.

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/layered_image.h"
#include "crossval/comparison.h"
#include "crossval/image_compare.h"

namespace dvrx::report {

/// The summary a report shows, typed (the front ends fill it from crossval's results; the
/// report never reads JSON back to find it).
struct ReportSummary {
    std::vector<crossval::ChannelDiff> layers; ///< the table: one row per compared layer
    std::optional<bool> pass;                  ///< the verdict, when there is one
    /// Facts shown beside the table, in order: tolerances, timings, agreement, notes.
    std::vector<std::pair<std::string, std::string>> facts;
    /// Facts with a link to a file beside the page (e.g. the pixel probe and probe.json), shown
    /// after `facts`.
    struct LinkedFact {
        std::string label, text, href; ///< href: a file name relative to the page
    };
    std::vector<LinkedFact> linkedFacts;
    /// The run's --json output (from crossval::toJson), shown folded under the table; null: none.
    nlohmann::json json;
};

/// What a report shows besides the layers themselves.
struct ReportInput {
    /// The comparison's layers as written to the EXR (SPEC §7 names: a.R…, b.*, diff.*,
    /// a.<metric>, b.<metric>, diff.<metric>, sim.*, agree.*, a.err, b.err), with its dvrx:*
    /// attributes.
    const LayeredImage* layers = nullptr;
    /// The summary table, verdict and facts.
    ReportSummary summary;
    std::string title;    ///< e.g. "proj-gouraud vs ray-face-data on neghip"
    std::string command;  ///< the command line as typed
    nlohmann::json scene; ///< the scene as run
    /// Optional extra pictures (probe SVG plots, data-probe PNGs) with captions, inlined.
    std::vector<std::pair<std::filesystem::path, std::string>> extras;
};

/// The summary of a comparison as the report shows it: the summary rows, the verdict, the
/// tolerances, timings, agreement and notes, and toJson(result) folded under them — numbers
/// only: the pixel probe's segment lists are replaced by their counts (probeSummaryJson) and a
/// linked fact points to probe.json, which writeCompareReport writes (writeProbeJson).
ReportSummary reportSummary(const crossval::CompareResult& result);

/// The pixel probe of crossval::pixelProbeJson without its segment lists: the pixel, per
/// algorithm its name, segment count and final accumulated A and colour, the comparison's verdict
/// (identical, same_cells, max_difference, tolerance; cell_differences with counts for only_a /
/// only_b), and "file": `file`.
nlohmann::json probeSummaryJson(const nlohmann::json& pixelProbe, const std::string& file);

/// The probe data of a comparison as DIR/probe.json (atomic): "pixel_probe" (pixelProbeJson:
/// both segment lists, plotted in probe.pixel.svg) and, with a data probe, "cell_probe" (cell,
/// ijk, per algorithm the sum of w and the pixels with w > 0; the maps are the PNGs). Returns
/// the file, or "" when the comparison has no probe.
std::filesystem::path writeProbeJson(const std::filesystem::path& dir,
                                     const crossval::CompareResult& result);

/// The probe pictures of a comparison, written into `dir`: probe.pixel.svg (both segment lists
/// along the ray) and probe.cell.a.png / probe.cell.b.png (the cell's w over the image), each
/// with its caption, for ReportInput::extras.
std::vector<std::pair<std::filesystem::path, std::string>>
writeProbePictures(const std::filesystem::path& dir, const crossval::CompareResult& result);

/// A comparison's whole report: the sculpted surfaces of both algorithms (sculpted.a.wrl/.glb,
/// sculpted.b.*, SPEC §7, when pdepth, ncells and reached were computed), writeProbePictures,
/// writeProbeJson, then writeReport with the layers, the summary, the layers' dvrx:command and
/// `scene`. Returns every file written (index.html last).
std::vector<std::filesystem::path> writeCompareReport(const std::filesystem::path& dir,
                                                      const crossval::CompareResult& result,
                                                      const nlohmann::json& scene);

/// One crossval pair's page (`dvrx crossval --report`): the layers, the agreement as facts,
/// `json` (the pair's --json object) folded under them, `replay` (the command that replays the
/// worst pixel) when the pair disagrees, and the worst pixel's probe when the verdict has one.
/// Writes DIR/index.html and its pictures; returns the page.
std::filesystem::path writePairReport(const std::filesystem::path& dir,
                                      const crossval::PairVerdict& verdict,
                                      const nlohmann::json& json, const std::string& replay,
                                      const nlohmann::json& scene);

/// Write DIR/index.html (self-contained) and the PNGs it was made from beside it
/// (DIR/<layer>.png) so they can be reused. Creates DIR. Atomic per file; throws InputError
/// (field "--report") when DIR cannot be created.
void writeReport(const std::filesystem::path& dir, const ReportInput& input);

/// Write a file of the report atomically; InputError (field "--report") when it cannot be written.
void writeReportFile(const std::filesystem::path& path, const std::string& bytes);

/// The data probe's picture of one algorithm (PNG bytes): a cell's contribution w to every
/// pixel (row-major, width × height) through viridis, with a colour bar titled `title`.
std::string cellProbePng(const std::vector<float>& w, int width, int height,
                         const std::string& title);

/// Standard base64 (RFC 4648, with padding), for data: URIs.
std::string base64Encode(std::string_view bytes);

} // namespace dvrx::report
