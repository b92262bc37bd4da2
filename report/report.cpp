#include "report/report.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <string_view>
#include <tuple>

#include "core/error.h"
#include "io/exr.h"
#include "io/png_preview.h"
#include "io/signed_difference.h"
#include "report/probe_plot.h"
#include "report/surface.h"

namespace dvrx::report {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// ---------------------------------------------------------------------------------------------
// Text helpers

std::string escapeHtml(std::string_view text) {
    std::string out;
    out.reserve(text.size() + text.size() / 8);
    for (char c : text) {
        switch (c) {
        case '&':
            out += "&amp;";
            break;
        case '<':
            out += "&lt;";
            break;
        case '>':
            out += "&gt;";
            break;
        case '"':
            out += "&quot;";
            break;
        case '\'':
            out += "&#39;";
            break;
        default:
            out += c;
        }
    }
    return out;
}

} // namespace

std::string base64Encode(std::string_view bytes) {
    static constexpr char kAlphabet[] =
        "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((bytes.size() + 2) / 3 * 4);
    size_t i = 0;
    for (; i + 2 < bytes.size(); i += 3) {
        const unsigned v = (unsigned(static_cast<unsigned char>(bytes[i])) << 16) |
                           (unsigned(static_cast<unsigned char>(bytes[i + 1])) << 8) |
                           unsigned(static_cast<unsigned char>(bytes[i + 2]));
        out += kAlphabet[(v >> 18) & 63];
        out += kAlphabet[(v >> 12) & 63];
        out += kAlphabet[(v >> 6) & 63];
        out += kAlphabet[v & 63];
    }
    if (i < bytes.size()) {
        const bool two = i + 1 < bytes.size();
        const unsigned v = (unsigned(static_cast<unsigned char>(bytes[i])) << 16) |
                           (two ? unsigned(static_cast<unsigned char>(bytes[i + 1])) << 8 : 0u);
        out += kAlphabet[(v >> 18) & 63];
        out += kAlphabet[(v >> 12) & 63];
        out += two ? kAlphabet[(v >> 6) & 63] : '=';
        out += '=';
    }
    return out;
}

namespace {

std::string readBytes(const fs::path& path) {
    std::ifstream is(path, std::ios::binary);
    if (!is)
        throw InputError(path.string(), "--report", path.string(),
                         "cannot read a file the report inlines");
    return std::string(std::istreambuf_iterator<char>(is), std::istreambuf_iterator<char>());
}

/// The MIME type of a picture the page can show inline, or "" for any other file.
std::string imageMime(const fs::path& path) {
    std::string ext = path.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    if (ext == ".png")
        return "image/png";
    if (ext == ".jpg" || ext == ".jpeg")
        return "image/jpeg";
    if (ext == ".gif")
        return "image/gif";
    if (ext == ".webp")
        return "image/webp";
    if (ext == ".svg")
        return "image/svg+xml";
    return "";
}

bool isTextFile(const fs::path& path) {
    const std::string ext = path.extension().string();
    return ext == ".json" || ext == ".txt" || ext == ".csv" || ext == ".log" || ext == ".md";
}

/// A channel name as a file name: letters, digits, '.', '-' and '_' kept, the rest '_'.
std::string safeFileStem(const std::string& name) {
    std::string out = name.empty() ? std::string("_") : name;
    for (char& c : out)
        if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_'))
            c = '_';
    if (out[0] == '.')
        out[0] = '_';
    return out;
}

/// Numbers as people read them: integers exactly, the rest with 6 significant digits.
std::string formatNumber(double v) {
    if (std::isnan(v))
        return "NaN";
    if (std::isinf(v))
        return v > 0 ? "∞" : "−∞";
    if (v == std::floor(v) && std::abs(v) < 1e15)
        return std::to_string((long long)v);
    char buffer[32];
    std::snprintf(buffer, sizeof(buffer), "%.6g", v);
    return buffer;
}

/// Key comparison that ignores case and punctuation: "meanAbs", "mean_abs", "Mean |Δ|"-free.
std::string normalizedKey(std::string_view key) {
    std::string out;
    for (char c : key)
        if (std::isalnum(static_cast<unsigned char>(c)))
            out += char(std::tolower(static_cast<unsigned char>(c)));
    return out;
}

// What the metric layers mean (SPEC §6), for captions.
struct LayerInfo {
    std::string_view name, meaning;
};
constexpr LayerInfo kMetricInfo[] = {
    {"ncells", "cells traversed until the condition holds (paper metric 1)"},
    {"vdist", "distance from volume entry to the middle of the final cell (paper metric 2)"},
    {"pdepth", "distance from volume entry to where the opacity reaches the threshold"},
    {"nsamples", "sample points used until the condition holds"},
    {"reached", "1 where the condition held on the ray"},
    {"vmax", "largest data value met until the condition"},
    {"vmin", "smallest data value met until the condition"},
    {"first", "distance from entry to the first contributing segment (−1: none)"},
};
constexpr LayerInfo kPairInfo[] = {
    {"sim.jaccard", "Jaccard similarity of the two contributing cell sets (1: the same cells)"},
    {"sim.corr", "correlation of per-cell contributions w over the union of cells"},
    {"sim.std", "standard deviation of the difference of per-cell contributions"},
    {"agree.cells", "1 where the two cell sequences match"},
    {"agree.tie", "tie-rule agreement"},
    {"agree.depth", "largest |Δt| over matched segments"},
    {"agree.rgba", "largest |ΔRGBA|"},
    {"a.err", "error of a against ray-exact"},
    {"b.err", "error of b against ray-exact"},
};

std::string meaningOf(std::string_view name) {
    // A single render's metrics sit in the layer "metrics" (SPEC §7).
    if (name.substr(0, kMetricsLayer.size() + 1) == std::string(kMetricsLayer) + ".")
        name.remove_prefix(kMetricsLayer.size() + 1);
    for (const LayerInfo& info : kMetricInfo)
        if (info.name == name)
            return std::string(info.meaning);
    for (const LayerInfo& info : kPairInfo)
        if (info.name == name)
            return std::string(info.meaning);
    return "";
}

bool startsWith(std::string_view s, std::string_view prefix) {
    return s.substr(0, prefix.size()) == prefix;
}

constexpr std::string_view kCss = R"css(
body{font:14px/1.45 system-ui,"DejaVu Sans",sans-serif;margin:0;background:#f3f3f1;color:#1d1d1f}
header{background:#24272c;color:#f0f0f0;padding:14px 24px}
header h1{margin:0 0 6px 0;font-size:22px;font-weight:600}
header .facts{color:#c8c8c8}
nav{padding:8px 24px;background:#e4e4e0;font-size:13px}
nav a{color:#1d3d6e;margin-right:14px;text-decoration:none}
main{padding:4px 24px 48px 24px;max-width:1500px}
h2{font-size:18px;border-bottom:1px solid #c4c4c0;padding-bottom:3px;margin:26px 0 10px 0}
h3{font-size:15px;margin:16px 0 6px 0}
h3 small,figcaption small{color:#555;font-weight:normal}
p.note{color:#555;margin:4px 0 8px 0;max-width:1000px}
.row{display:flex;flex-wrap:wrap;gap:12px;align-items:flex-start}
.row.fit{flex-wrap:nowrap}
figure{margin:0;background:#fff;border:1px solid #d6d6d2;border-radius:4px;padding:6px;
display:flex;flex-direction:column;flex:0 1 auto;min-width:0}
figure img{display:block;max-width:100%;height:auto}
figcaption{font-size:12.5px;margin-top:4px;width:0;min-width:100%}
table{border-collapse:collapse;background:#fff;margin:6px 0}
th,td{border:1px solid #d6d6d2;padding:3px 8px;text-align:right;font-variant-numeric:tabular-nums;
vertical-align:top}
th{background:#ebebe7}
th.l,td.l{text-align:left}
td.v{text-align:left;max-width:900px;word-break:break-all}
pre{background:#fff;border:1px solid #d6d6d2;padding:8px;overflow:auto;white-space:pre-wrap;
word-break:break-all;max-height:600px;margin:4px 0}
code,pre{font-family:"DejaVu Sans Mono",monospace;font-size:12.5px}
details{margin:6px 0}
details>summary{cursor:pointer;color:#1d3d6e}
.badge{display:inline-block;padding:1px 10px;border-radius:10px;font-weight:600;
background:#666;color:#fff}
.badge.pass,td.pass{background:#2e7d32;color:#fff}
.badge.fail,td.fail{background:#c62828;color:#fff}
)css";

/// A picture written beside index.html and shown inline.
struct Picture {
    std::string file;    ///< file name inside the report folder
    std::string caption; ///< HTML
    int displayWidth = 0;
    bool enlarged = false; ///< shown larger than its pixels
};

/// Builds the page: writes each PNG beside index.html, then inlines it.
class ReportPage {
public:
    ReportPage(const fs::path& dir, const LayeredImage& layers) : m_dir(dir), m_layers(layers) {
        // Small images are shown enlarged (pixelated), up to 8×, so a 32×32 test scene is
        // readable; 256-pixel renders are shown 1:1.
        const int largest = std::max(1, std::max(layers.width(), layers.height()));
        m_zoom = std::clamp(256 / largest, 1, 8);
    }

    bool has(const std::string& channel) const { return m_layers.find(channel) != nullptr; }
    bool hasImage(const std::string& prefix) const {
        return has(prefix + "R") && has(prefix + "G") && has(prefix + "B") && has(prefix + "A");
    }
    void markShown(const std::string& channel) { m_shown.insert(channel); }
    bool shown(const std::string& channel) const { return m_shown.count(channel) > 0; }

    /// Premultiplied `prefix`R,G,B,A over a background.
    Picture image(const std::string& prefix, const std::array<double, 3>& background,
                  const std::string& file, const std::string& caption) {
        writeImagePng(m_layers, m_dir / file, background, prefix);
        for (const char* c : {"R", "G", "B", "A"})
            markShown(prefix + c);
        return {file, caption, m_layers.width() * m_zoom, m_zoom > 1};
    }

    /// One channel through a colour map with its colour bar; lo == hi: range from the data.
    Picture metric(const std::string& channel, ColorMapKind map, double lo, double hi,
                   const std::string& file, const std::string& caption) {
        MetricPngOptions options;
        options.map = map;
        options.lo = lo;
        options.hi = hi;
        options.title = channel;
        writeMetricPng(m_layers, channel, m_dir / file, options);
        markShown(channel);
        // The PNG is at least as tall as its 128-pixel colour bar: enlarge it less than the
        // plain images so a small image's bar does not fill the screen.
        const MetricPngLayout layout = metricPngLayout(m_layers, channel, options);
        const int zoom = std::clamp(320 / std::max(1, layout.height), 1, m_zoom);
        return {file, caption, layout.width * zoom, zoom > 1};
    }

    /// The paper's signed, hue-coded RGB difference of `prefix`R, G, B with its legend
    /// (io/signed_difference.h), enlarged like a metric map.
    Picture signedDifference(const std::string& prefix, const std::string& file,
                             const std::string& caption) {
        SignedDifferenceOptions options;
        options.prefix = prefix;
        const SignedDifferenceLayout layout =
            writeSignedDifferencePng(m_layers, m_dir / file, options);
        const int zoom = std::clamp(320 / std::max(1, layout.height), 1, m_zoom);
        return {file, caption, layout.width * zoom, zoom > 1};
    }

    /// A <figure> with the PNG inlined as a data: URI.
    std::string figure(const Picture& p) const {
        const std::string data = base64Encode(readBytes(m_dir / p.file));
        // Enlarged pictures keep their pixels sharp; pictures shrunk to fit a row are smoothed.
        return "<figure><img alt=\"" + escapeHtml(p.file) +
               "\" style=\"width:" + std::to_string(p.displayWidth) + "px" +
               (p.enlarged ? ";image-rendering:pixelated" : "") +
               "\" src=\"data:image/png;base64," + data + "\"><figcaption>" + p.caption +
               "</figcaption></figure>\n";
    }

    /// Pictures side by side; `fit` shrinks them to one line (a, b and a − b stay together).
    std::string row(const std::vector<Picture>& pictures, bool fit = true) const {
        std::string out = fit ? "<div class=\"row fit\">\n" : "<div class=\"row\">\n";
        for (const Picture& p : pictures)
            out += figure(p);
        return out + "</div>\n";
    }

private:
    fs::path m_dir;
    const LayeredImage& m_layers;
    int m_zoom = 1;
    std::set<std::string> m_shown;
};

/// The finite range of two channels together (so a and b share one colour scale), or
/// lo == hi == 0 (let the PNG writer choose) when they hold no finite value or are constant.
std::pair<double, double> sharedRange(const LayeredImage& layers,
                                      std::initializer_list<std::string> channels) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const std::string& name : channels)
        if (const std::vector<float>* values = layers.find(name))
            for (float v : *values)
                if (std::isfinite(v)) {
                    lo = std::min(lo, double(v));
                    hi = std::max(hi, double(v));
                }
    if (!(lo < hi))
        return {0.0, 0.0};
    return {lo, hi};
}

std::string captionFor(const std::string& channel, const std::string& what) {
    std::string out = "<b>" + escapeHtml(channel) + "</b>";
    if (!what.empty())
        out += " <small>" + escapeHtml(what) + "</small>";
    return out;
}

// ---------------------------------------------------------------------------------------------
// Sections

/// The paper's difference image (§2, Figure 2.1), beside the per-channel maps: one RGB picture,
/// diff.rgb.png, whose every bank is 128 + 127·Δ/s (io/signed_difference.h).
std::string signedDifferenceSection(ReportPage& page) {
    if (!page.has("diff.R") || !page.has("diff.G") || !page.has("diff.B"))
        return "";
    const Picture p = page.signedDifference("diff.", "diff.rgb.png",
                                            "<b>diff.R, diff.G, diff.B</b> <small>signed, "
                                            "hue-coded (the paper's Figure 2.1)</small>");
    return "<h3 id=\"signed-difference\">Signed colour difference a − b</h3>\n"
           "<p class=\"note\">The paper's difference image: each colour bank of the picture is "
           "that bank's signed difference, 128 + 127·Δ/s (s = the largest |Δ| of R, G, B). Grey: "
           "no difference; towards red, green or blue: a larger in that bank; towards cyan, "
           "magenta or yellow: b larger; white: a brighter in every bank, black: b brighter. The "
           "legend in the picture shows each bank at ±s.</p>\n" +
           page.row({p}, false);
}

std::string imagesSection(ReportPage& page, const LayeredImage& layers) {
    std::string out;
    const std::string aName = layers.attributes().count("dvrx:a.algorithm")
                                  ? layers.attributes().at("dvrx:a.algorithm")
                                  : std::string();
    const std::string bName = layers.attributes().count("dvrx:b.algorithm")
                                  ? layers.attributes().at("dvrx:b.algorithm")
                                  : std::string();
    std::vector<Picture> overBlack, overWhite;
    if (page.hasImage("")) {
        overBlack.push_back(page.image("", {0, 0, 0}, "image.png", "<b>image</b> over black"));
        overWhite.push_back(
            page.image("", {1, 1, 1}, "image.over-white.png", "<b>image</b> over white"));
    }
    const std::array<std::pair<std::string, std::string>, 2> sides = {
        std::pair{std::string("a"), aName}, std::pair{std::string("b"), bName}};
    for (const auto& [prefix, algo] : sides) {
        if (!page.hasImage(prefix + "."))
            continue;
        const std::string label =
            "<b>" + prefix + "</b>" + (algo.empty() ? "" : " " + escapeHtml(algo));
        overBlack.push_back(page.image(prefix + ".", {0, 0, 0}, prefix + ".png",
                                       label + " <small>over black</small>"));
        overWhite.push_back(page.image(prefix + ".", {1, 1, 1}, prefix + ".over-white.png",
                                       label + " <small>over white</small>"));
    }
    if (overBlack.empty())
        return "";
    out += "<section id=\"images\"><h2>Images</h2>\n";
    out +=
        "<p class=\"note\">Premultiplied colour composited over a background, sRGB-encoded.</p>\n";
    out += page.row(overBlack);
    out +=
        "<details><summary>the same over white</summary>\n" + page.row(overWhite) + "</details>\n";

    std::vector<Picture> diffs;
    for (const char* c : {"R", "G", "B", "A"}) {
        const std::string channel = std::string("diff.") + c;
        if (page.has(channel))
            diffs.push_back(page.metric(channel, ColorMapKind::Diverging, 0, 0, channel + ".png",
                                        captionFor(channel, "a − b")));
    }
    if (!diffs.empty()) {
        out += "<h3 id=\"differences\">Difference a − b</h3>\n";
        out += "<p class=\"note\">Per channel, diverging map centred on 0: blue where b is "
               "larger, red where a is larger, white where they agree.</p>\n";
        out += page.row(diffs);
    }
    out += signedDifferenceSection(page);
    return out + "</section>\n";
}

/// Metric names with an `a.`, `b.` or `diff.` channel (SPEC §7: a.ncells, diff.ncells), SPEC
/// §6's first, then in channel order. Colour (R, G, B, A), err and w are not metrics.
std::vector<std::string> pairedMetrics(const LayeredImage& layers) {
    std::vector<std::string> found;
    for (const std::string& name : layers.channelNames()) {
        const size_t dot = name.find('.');
        if (dot == std::string::npos || dot == 0)
            continue;
        const std::string role = name.substr(0, dot), base = name.substr(dot + 1);
        if (role != "a" && role != "b" && role != "diff")
            continue;
        if (base == "R" || base == "G" || base == "B" || base == "A" || base == "err" ||
            base == "w")
            continue;
        if (std::find(found.begin(), found.end(), base) == found.end())
            found.push_back(base);
    }
    std::vector<std::string> ordered;
    for (const LayerInfo& info : kMetricInfo)
        if (std::find(found.begin(), found.end(), info.name) != found.end())
            ordered.emplace_back(info.name);
    for (const std::string& m : found)
        if (std::find(ordered.begin(), ordered.end(), m) == ordered.end())
            ordered.push_back(m);
    return ordered;
}

std::string metricsSection(ReportPage& page, const LayeredImage& layers) {
    const std::vector<std::string> metrics = pairedMetrics(layers);
    if (metrics.empty())
        return "";
    std::string out = "<section id=\"metrics\"><h2>Metric maps</h2>\n";
    out += "<p class=\"note\">a and b share one colour scale per metric (the paper's rainbow; "
           "grey scale under each row); the difference a − b uses the diverging map centred on "
           "0.</p>\n";
    for (const std::string& m : metrics) {
        const std::string ca = roleChannel("a", m), cb = roleChannel("b", m),
                          cd = roleChannel("diff", m);
        const auto [lo, hi] = sharedRange(layers, {ca, cb});
        std::vector<Picture> colour, grey;
        for (const std::string& c : {ca, cb})
            if (page.has(c)) {
                colour.push_back(page.metric(c, ColorMapKind::Rainbow, lo, hi, c + ".png",
                                             captionFor(c, "rainbow")));
                grey.push_back(page.metric(c, ColorMapKind::Grey, lo, hi, c + ".grey.png",
                                           captionFor(c, "grey scale")));
            }
        if (page.has(cd))
            colour.push_back(page.metric(cd, ColorMapKind::Diverging, 0, 0, cd + ".png",
                                         captionFor(cd, "a − b")));
        const std::string meaning = meaningOf(m);
        out += "<h3 id=\"metric-" + escapeHtml(safeFileStem(m)) + "\">" + escapeHtml(m) +
               (meaning.empty() ? "" : " <small>" + escapeHtml(meaning) + "</small>") + "</h3>\n";
        out += page.row(colour);
        if (!grey.empty())
            out += "<details><summary>grey scale</summary>\n" + page.row(grey) + "</details>\n";
    }
    return out + "</section>\n";
}

std::string pairSection(ReportPage& page, const LayeredImage& layers) {
    std::vector<Picture> pictures;
    for (const std::string& c : layers.channelNames())
        if (startsWith(c, "sim.") || startsWith(c, "agree.") || c == "a.err" || c == "b.err" ||
            c == "err")
            pictures.push_back(page.metric(c, ColorMapKind::Viridis, 0, 0, safeFileStem(c) + ".png",
                                           captionFor(c, meaningOf(c))));
    if (pictures.empty())
        return "";
    return "<section id=\"similarity\"><h2>Similarity, agreement and error</h2>\n"
           "<p class=\"note\">Viridis over each layer's own range.</p>\n" +
           page.row(pictures, false) + "</section>\n";
}

/// The paper's surface visualization (Figure 6.2): per algorithm, the depth where the
/// condition was reached as a relief coloured by the number of cells, seen obliquely.
std::string sculptedSection(ReportPage& page, const fs::path& dir, const LayeredImage& layers) {
    std::vector<Picture> pictures;
    for (const std::string role : {"a", "b"}) {
        if (!page.has(role + ".pdepth") || !page.has(role + ".ncells"))
            continue;
        SurfaceOptions options;
        options.depthChannel = role + ".pdepth";
        options.colorChannel = role + ".ncells";
        options.maskChannel = page.has(role + ".reached") ? role + ".reached" : "";
        const std::string file = "sculpted." + role + ".png";
        writeSculptedPreviewPng(layers, options, SurfacePreviewOptions(), dir / file);
        const std::string algoKey = "dvrx:" + role + ".algorithm";
        std::string caption = "<b>" + role + "</b>";
        if (layers.attributes().count(algoKey))
            caption += " " + escapeHtml(layers.attributes().at(algoKey));
        caption += " <small>height −" + escapeHtml(options.depthChannel) + ", colour " +
                   escapeHtml(options.colorChannel) + " (rainbow)";
        for (const char* ext : {".wrl", ".glb"}) {
            const std::string mesh = "sculpted." + role + ext;
            if (fs::exists(dir / mesh))
                caption += " · <a href=\"" + escapeHtml(mesh) + "\">" + escapeHtml(mesh) + "</a>";
        }
        caption += "</small>";
        pictures.push_back({file, caption, SurfacePreviewOptions().width, false});
    }
    if (pictures.empty())
        return "";
    return "<section id=\"sculpted\"><h2>Sculpted surface</h2>\n"
           "<p class=\"note\">The depth where each pixel reached the threshold (pdepth) as a "
           "height field, near parts raised, coloured by the number of cells; only pixels that "
           "reached it. A schematic view (relief not to scale); the VRML97 and glTF files beside "
           "this page are to scale and can be turned in any viewer.</p>\n" +
           page.row(pictures) + "</section>\n";
}

/// The other files in the report folder (EXR, meshes, volumes), linked relatively.
std::string filesSection(const fs::path& dir) {
    std::vector<std::pair<std::string, std::uintmax_t>> files;
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
        const std::string name = entry.path().filename().string();
        const std::string ext = entry.path().extension().string();
        if (!entry.is_regular_file(ec) || ext == ".png" || ext == ".html" ||
            name.find(".tmp-") != std::string::npos)
            continue;
        files.emplace_back(name, entry.file_size(ec));
    }
    if (files.empty())
        return "";
    std::sort(files.begin(), files.end());
    std::string out = "<h3 id=\"files\">Files beside this page</h3>\n<table>\n";
    for (const auto& [name, size] : files)
        out += "<tr><td class=\"l\"><a href=\"" + escapeHtml(name) + "\">" + escapeHtml(name) +
               "</a></td><td>" + std::to_string(size) + " bytes</td></tr>\n";
    return out + "</table>\n";
}

/// Channels no other section showed: SPEC metrics of a single render in the rainbow, anything
/// else in viridis.
std::string otherSection(ReportPage& page, const LayeredImage& layers) {
    std::vector<Picture> pictures;
    for (const std::string& c : layers.channelNames()) {
        if (page.shown(c))
            continue;
        const bool metric = !meaningOf(c).empty();
        pictures.push_back(page.metric(c, metric ? ColorMapKind::Rainbow : ColorMapKind::Viridis, 0,
                                       0, safeFileStem(c) + ".png", captionFor(c, meaningOf(c))));
    }
    if (pictures.empty())
        return "";
    return "<section id=\"other\"><h2>Other layers</h2>\n" + page.row(pictures, false) +
           "</section>\n";
}

/// Whether a summary row is a colour layer (R, G, B, A of any layer, a.err, b.err), the only
/// ones PSNR (peak 1) means something for, as in `dvrx compare`.
bool isColourLayer(const std::string& layer) {
    const size_t dot = layer.find('.');
    const std::string channel = dot == std::string::npos ? layer : layer.substr(dot + 1);
    return channel == "R" || channel == "G" || channel == "B" || channel == "A" || channel == "err";
}

std::string numberCell(double v) {
    return std::isfinite(v) ? escapeHtml(formatNumber(v)) : (v > 0 ? "∞" : "—");
}

std::string summarySection(const ReportSummary& summary) {
    std::string out = "<section id=\"summary\"><h2>Summary</h2>\n";
    if (summary.layers.empty() && summary.facts.empty() && !summary.pass)
        return out + "<p class=\"note\">No summary was given.</p></section>\n";
    // One row per compared layer (crossval::ChannelDiff), the columns of `dvrx compare`.
    if (!summary.layers.empty()) {
        out += "<table class=\"layers\"><tr><th class=\"l\">layer</th><th>RMS</th>"
               "<th>mean |Δ|</th><th>max |Δ|</th><th>@ pixel</th><th>PSNR (dB)</th>"
               "<th>over tolerance</th><th>pixels</th></tr>\n";
        for (const crossval::ChannelDiff& d : summary.layers) {
            const std::string at =
                d.maxX >= 0 ? "(" + std::to_string(d.maxX) + ", " + std::to_string(d.maxY) + ")"
                            : "—";
            const std::string psnr = !isColourLayer(d.channel) ? "—"
                                     : d.rms == 0.0            ? "∞"
                                                               : numberCell(d.psnr);
            out += "<tr><td class=\"l\">" + escapeHtml(d.channel) + "</td><td>" +
                   numberCell(d.rms) + "</td><td>" + numberCell(d.meanAbs) + "</td><td>" +
                   numberCell(d.maxAbs) + "</td><td>" + at + "</td><td>" + psnr + "</td><td>" +
                   std::to_string(d.overTolerance) + "</td><td>" + std::to_string(d.pixels) +
                   "</td></tr>\n";
        }
        out += "</table>\n";
    }
    // The verdict and the facts (tolerances, timings, agreement, notes).
    std::string facts;
    if (summary.pass)
        facts += std::string("<tr><th class=\"l\">verdict</th><td class=\"v ") +
                 (*summary.pass ? "pass\">pass" : "fail\">fail") + "</td></tr>\n";
    for (const auto& [label, value] : summary.facts)
        facts += "<tr><th class=\"l\">" + escapeHtml(label) + "</th><td class=\"v\">" +
                 escapeHtml(value) + "</td></tr>\n";
    for (const ReportSummary::LinkedFact& f : summary.linkedFacts)
        facts += "<tr><th class=\"l\">" + escapeHtml(f.label) + "</th><td class=\"v\">" +
                 escapeHtml(f.text) + " <a href=\"" + escapeHtml(f.href) + "\">" +
                 escapeHtml(f.href) + "</a></td></tr>\n";
    if (!facts.empty())
        out += "<table class=\"facts\">\n" + facts + "</table>\n";
    if (!summary.json.is_null())
        out += std::string("<details><summary>summary as JSON (") +
               (summary.linkedFacts.empty() ? "the same as --json"
                                            : "as --json, with long lists in the linked files") +
               ")</summary><pre>" + escapeHtml(summary.json.dump(2)) + "</pre></details>\n";
    return out + "</section>\n";
}

std::string extrasSection(const fs::path& dir,
                          const std::vector<std::pair<fs::path, std::string>>& extras) {
    if (extras.empty())
        return "";
    std::string out = "<section id=\"probes\"><h2>Probes and extras</h2>\n<div class=\"row\">\n";
    for (const auto& [path, caption] : extras) {
        const std::string label = "<b>" + escapeHtml(caption) + "</b> <small>" +
                                  escapeHtml(path.filename().string()) + "</small>";
        std::error_code ec;
        if (!fs::is_regular_file(path, ec)) {
            out += "<figure><figcaption>" + label + " — missing</figcaption></figure>\n";
            continue;
        }
        const std::string mime = imageMime(path);
        if (!mime.empty()) {
            out += "<figure><img alt=\"" + escapeHtml(caption) + "\" src=\"data:" + mime +
                   ";base64," + base64Encode(readBytes(path)) + "\"><figcaption>" + label +
                   "</figcaption></figure>\n";
        } else if (isTextFile(path)) {
            std::string text = readBytes(path);
            constexpr size_t kMaxText = 256 * 1024;
            if (text.size() > kMaxText)
                text = text.substr(0, kMaxText) + "\n… (cut at 256 KiB)";
            out += "<figure><pre>" + escapeHtml(text) + "</pre><figcaption>" + label +
                   "</figcaption></figure>\n";
        } else {
            // Not inlinable (a .wrl, .glb, .nrrd): name it, with a link when it lies in the
            // report folder (a relative link works offline).
            const fs::path relative = fs::relative(path, dir, ec);
            std::string text = label + " — " + std::to_string(fs::file_size(path, ec)) + " bytes";
            if (!ec && !relative.empty() && !startsWith(relative.string(), ".."))
                text += ", <a href=\"" + escapeHtml(relative.generic_string()) + "\">" +
                        escapeHtml(relative.generic_string()) + "</a>";
            out += "<figure><figcaption>" + text + "</figcaption></figure>\n";
        }
    }
    return out + "</div></section>\n";
}

/// An attribute value: JSON objects and arrays pretty-printed (collapsed when long).
std::string attributeCell(const std::string& value) {
    const json parsed = json::parse(value, nullptr, false);
    if (!parsed.is_discarded() && parsed.is_structured()) {
        const std::string pretty = parsed.dump(2);
        if (pretty.size() > 160)
            return "<details><summary><code>" + escapeHtml(value.substr(0, 80)) +
                   (value.size() > 80 ? "…" : "") + "</code></summary><pre>" + escapeHtml(pretty) +
                   "</pre></details>";
        return "<code>" + escapeHtml(parsed.dump()) + "</code>";
    }
    return "<code>" + escapeHtml(value) + "</code>";
}

std::string timingsSection(const LayeredImage& layers) {
    std::string rows;
    for (const auto& [name, value] : layers.attributes()) {
        const std::string key = normalizedKey(name);
        if (key.find("time") != std::string::npos || key.find("seconds") != std::string::npos)
            rows += "<tr><th class=\"l\">" + escapeHtml(name) + "</th><td>" + escapeHtml(value) +
                    "</td></tr>\n";
    }
    if (rows.empty())
        return "";
    return "<h3 id=\"timings\">Timings <small>(seconds)</small></h3>\n<table>\n" + rows +
           "</table>\n";
}

std::string reproductionSection(const fs::path& dir, const LayeredImage& layers) {
    std::string out = "<section id=\"reproduction\"><h2>Reproduction</h2>\n";
    out += timingsSection(layers);
    out += filesSection(dir);
    out += "<h3>EXR header attributes</h3>\n";
    if (layers.attributes().empty())
        return out + "<p class=\"note\">The layers carry no attributes.</p></section>\n";
    out += "<table class=\"attributes\">\n";
    // dvrx:* first (what reproduces the run), then anything else.
    for (const bool dvrxFirst : {true, false})
        for (const auto& [name, value] : layers.attributes())
            if (startsWith(name, "dvrx:") == dvrxFirst)
                out += "<tr><th class=\"l\">" + escapeHtml(name) + "</th><td class=\"v\">" +
                       attributeCell(value) + "</td></tr>\n";
    return out + "</table>\n</section>\n";
}

std::string headerFacts(const ReportInput& input) {
    const LayeredImage& layers = *input.layers;
    std::string facts = std::to_string(layers.width()) + " × " + std::to_string(layers.height()) +
                        " pixels, " + std::to_string(layers.channelNames().size()) + " layers";
    const auto& attrs = layers.attributes();
    if (attrs.count("dvrx:threshold"))
        facts += " · threshold " + escapeHtml(attrs.at("dvrx:threshold"));
    if (attrs.count("dvrx:version"))
        facts += " · dvrx " + escapeHtml(attrs.at("dvrx:version"));
    if (input.summary.pass) {
        const char* cls = *input.summary.pass ? "pass" : "fail";
        facts += std::string(" · <span class=\"badge ") + cls + "\">" + cls + "</span>";
    }
    return facts;
}

} // namespace

void writeReport(const fs::path& dir, const ReportInput& input) {
    DVRX_CHECK(input.layers != nullptr);
    const LayeredImage& layers = *input.layers;

    // The folder first: the one failure the caller's input can cause before anything is written.
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec || !fs::is_directory(dir))
        throw InputError(
            "", "--report", dir.string(),
            "cannot create the report folder" +
                (ec ? ": " + ec.message() : std::string(": a file of that name exists")));
    if (layers.width() <= 0 || layers.height() <= 0 || layers.empty())
        throw InputError("", "--report", dir.string(), "there are no layers to report");

    // Each section writes its PNGs beside index.html and inlines them.
    ReportPage page(dir, layers);
    const std::string title = input.title.empty() ? "dvrx comparison" : input.title;
    std::string body;
    body += "<header><h1>" + escapeHtml(title) + "</h1><div class=\"facts\">" + headerFacts(input) +
            "</div></header>\n";
    std::string sections;
    sections += "<section id=\"run\"><h2>Run</h2>\n";
    std::string command = input.command;
    if (command.empty() && layers.attributes().count("dvrx:command"))
        command = layers.attributes().at("dvrx:command");
    sections += "<pre class=\"command\">" +
                escapeHtml(command.empty() ? "(not recorded)" : command) + "</pre>\n";
    if (!input.scene.is_null())
        sections += "<details><summary>scene as run (JSON)</summary><pre class=\"scene\">" +
                    escapeHtml(input.scene.dump(2)) + "</pre></details>\n";
    sections += "</section>\n";
    sections += imagesSection(page, layers);
    sections += metricsSection(page, layers);
    sections += sculptedSection(page, dir, layers);
    sections += pairSection(page, layers);
    sections += otherSection(page, layers);
    sections += summarySection(input.summary);
    sections += extrasSection(dir, input.extras);
    sections += reproductionSection(dir, layers);

    // Links to the sections this page has.
    body += "<nav>";
    for (const auto& [id, label] : {std::pair<const char*, const char*>{"run", "run"},
                                    {"images", "images"},
                                    {"differences", "differences"},
                                    {"metrics", "metrics"},
                                    {"sculpted", "sculpted surface"},
                                    {"similarity", "similarity"},
                                    {"other", "other layers"},
                                    {"summary", "summary"},
                                    {"probes", "probes"},
                                    {"reproduction", "reproduction"}})
        if (sections.find(std::string("id=\"") + id + "\"") != std::string::npos)
            body += std::string("<a href=\"#") + id + "\">" + label + "</a>";
    body += "</nav>\n<main>\n" + sections + "</main>\n";

    const std::string html =
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
        "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
        "<title>" +
        escapeHtml(title) + "</title>\n<style>" + std::string(kCss) +
        "</style>\n</head>\n<body>\n" + body + "</body>\n</html>\n";
    writeReportFile(dir / "index.html", html);
}

void writeReportFile(const fs::path& path, const std::string& bytes) {
    writeFileAtomically(path, [&](const fs::path& tmp) {
        std::ofstream os(tmp, std::ios::binary);
        os.write(bytes.data(), std::streamsize(bytes.size()));
        os.close();
        if (!os)
            throw InputError("", "--report", path.string(), "cannot write the report file");
    });
}

std::string cellProbePng(const std::vector<float>& w, int width, int height,
                         const std::string& title) {
    LayeredImage img(width, height);
    img.addChannel("w") = w;
    MetricPngOptions mo;
    mo.map = ColorMapKind::Viridis;
    mo.title = title;
    return encodeMetricPng(img, "w", mo);
}

} // namespace dvrx::report

namespace dvrx::report {

using crossval::formatShort;

namespace {

/// The linked fact of a pixel probe, from its summary (probeSummaryJson): one line of numbers.
ReportSummary::LinkedFact probeFact(const json& summary) {
    std::string text;
    if (summary.contains("pixel") && summary["pixel"].is_array() && summary["pixel"].size() == 2)
        text = "(" + summary["pixel"][0].dump() + ", " + summary["pixel"][1].dump() + "):";
    for (const json& a : summary.value("algorithms", json::array())) {
        text += " " + a.value("name", std::string("?")) + " " +
                std::to_string(a.value("segments", 0)) + " segments";
        if (a.contains("A") && a["A"].is_number())
            text += ", A " + formatShort(a["A"].get<double>());
        text += ";";
    }
    if (summary.contains("same_cells"))
        text += std::string(" same cells: ") + (summary.value("same_cells", false) ? "yes" : "no");
    if (summary.contains("max_difference") && summary["max_difference"].is_number())
        text += ", max |Δ| " + formatShort(summary["max_difference"].get<double>());
    if (summary.contains("cell_differences")) {
        const json& d = summary["cell_differences"];
        text += " (" + std::to_string(d.value("only_a", 0)) + " only in a, " +
                std::to_string(d.value("only_b", 0)) + " only in b" +
                (d.value("any_alpha", false) ? ", some with α > 0" : ", all with α = 0") + ")";
    }
    return {"pixel probe", text + ". Both segment lists:", summary.value("file", "probe.json")};
}

} // namespace

json probeSummaryJson(const json& probe, const std::string& file) {
    json out = json::object();
    for (const auto& [key, value] : probe.items()) {
        if (key == "algorithms") {
            json algorithms = json::array();
            for (const json& a : value) {
                const json segments = a.value("segments", json::array());
                json s = {{"name", a.value("name", std::string())}, {"segments", segments.size()}};
                if (!segments.empty()) {
                    s["A"] = segments.back().value("A", json());
                    s["C"] = segments.back().value("C", json());
                }
                algorithms.push_back(s);
            }
            out["algorithms"] = algorithms;
        } else if (key == "cell_differences" && value.is_object()) {
            json d = value;
            for (const char* side : {"only_a", "only_b"})
                if (d.contains(side) && d[side].is_array())
                    d[side] = d[side].size();
            out[key] = d;
        } else {
            out[key] = value;
        }
    }
    out["file"] = file;
    return out;
}

fs::path writeProbeJson(const fs::path& dir, const crossval::CompareResult& r) {
    if (!r.pixelProbe && !r.cellProbe)
        return {};
    json j = json::object();
    if (r.pixelProbe) {
        j["pixel_probe"] = crossval::pixelProbeJson(r.pixelProbe->probes, 1e-9);
        j["pixel_probe"]["at_largest_difference"] = r.pixelProbe->atLargestDiff;
    }
    if (const auto& c = r.cellProbe) {
        json cell = {{"cell", c->cell}, {"ijk", {c->ijk.x, c->ijk.y, c->ijk.z}}};
        for (const auto& [role, w, name] :
             {std::tuple{"a", &c->a, r.a.name}, std::tuple{"b", &c->b, r.b.name}}) {
            double sum = 0;
            int64_t reached = 0;
            for (float v : *w) {
                sum += v;
                reached += v > 0 ? 1 : 0;
            }
            cell[role] = {{"algorithm", name},
                          {"sum_w", sum},
                          {"pixels_with_w", reached},
                          {"map", std::string("probe.cell.") + role + ".png"}};
        }
        j["cell_probe"] = cell;
    }
    const fs::path path = dir / "probe.json";
    writeReportFile(path, j.dump(1) + "\n");
    return path;
}

ReportSummary reportSummary(const crossval::CompareResult& r) {
    ReportSummary s;
    s.layers = r.summary;
    s.pass = r.verdict == crossval::Verdict::Pass;
    const crossval::Tolerances& t = r.tolerances;
    s.facts.emplace_back("algorithms", r.a.name + " (a) vs " + r.b.name + " (b)");
    s.facts.emplace_back("tolerances", "fail " + formatShort(t.fail) + ", fail relative " +
                                           formatShort(t.failRelative) + ", fail percent " +
                                           formatShort(t.failPercent) + ", hard fail " +
                                           formatShort(t.hardFail));
    std::string seconds =
        "a " + formatShort(r.a.result.seconds) + ", b " + formatShort(r.b.result.seconds);
    if (r.reference)
        seconds += ", ray-exact " + formatShort(r.reference->seconds);
    s.facts.emplace_back("render seconds", seconds);
    if (r.agreement)
        s.facts.emplace_back(
            "agreement",
            std::to_string(r.agreement->cellsAgree) + " of " + std::to_string(r.agreement->pixels) +
                " pixels with the same cells (" + std::to_string(r.agreement->ties) +
                " ties), max |ΔRGBA| " + formatShort(r.agreement->maxRgba) + ", max |Δt| " +
                formatShort(r.agreement->maxDepth) + (r.agreement->pass() ? ": pass" : ": FAIL"));
    for (const std::string& n : r.notes)
        s.facts.emplace_back("note", n);
    s.json = crossval::toJson(r);
    // Numbers only: the segment lists go to probe.json (writeProbeJson), linked from here.
    if (s.json.contains("probe_pixel")) {
        s.json["probe_pixel"] = probeSummaryJson(s.json["probe_pixel"], "probe.json");
        s.linkedFacts.push_back(probeFact(s.json["probe_pixel"]));
    }
    return s;
}

std::vector<std::pair<fs::path, std::string>> writeProbePictures(const fs::path& dir,
                                                                 const crossval::CompareResult& r) {
    std::vector<std::pair<fs::path, std::string>> out;
    if (r.pixelProbe) {
        const crossval::PixelProbePair& p = *r.pixelProbe;
        const std::string where = "(" + std::to_string(p.x) + "," + std::to_string(p.y) + ")";
        const fs::path svg = dir / "probe.pixel.svg";
        writePixelProbeSvg(p.probes, r.a.name + " vs " + r.b.name + " at pixel " + where, svg);
        out.emplace_back(svg, "Pixel probe " + where + (p.atLargestDiff ? " (largest |ΔA|)" : "") +
                                  ": data value, α_k and accumulated A along the ray");
    }
    if (r.cellProbe) {
        const crossval::CellProbePair& c = *r.cellProbe;
        const std::string ijk =
            std::to_string(c.ijk.x) + "," + std::to_string(c.ijk.y) + "," + std::to_string(c.ijk.z);
        for (const char* role : {"a", "b"}) {
            const bool isA = role == std::string("a");
            const fs::path png = dir / ("probe.cell." + std::string(role) + ".png");
            writeReportFile(png, cellProbePng(isA ? c.a : c.b, r.layers.width(), r.layers.height(),
                                              (isA ? r.a.name : r.b.name) + " w of cell " + ijk));
            out.emplace_back(png, "Data probe: the contribution w of cell " + ijk +
                                      " to every pixel, " + role);
        }
    }
    return out;
}

std::vector<fs::path> writeCompareReport(const fs::path& dir, const crossval::CompareResult& r,
                                         const nlohmann::json& scene) {
    std::vector<fs::path> written;
    const LayeredImage& img = r.layers;
    if (img.find("a.pdepth") && img.find("a.ncells") && img.find("a.reached"))
        for (const char* role : {"a", "b"}) {
            SurfaceOptions so;
            so.depthChannel = std::string(role) + ".pdepth";
            so.colorChannel = std::string(role) + ".ncells";
            so.maskChannel = std::string(role) + ".reached";
            const std::string stem = (dir / (std::string("sculpted.") + role)).string();
            writeSculptedVrml(img, so, stem + ".wrl");
            written.push_back(stem + ".wrl");
            writeSculptedGlb(img, so, stem + ".glb");
            written.push_back(stem + ".glb");
        }
    ReportInput in;
    in.extras = writeProbePictures(dir, r);
    for (const auto& [file, caption] : in.extras)
        written.push_back(file);
    if (const fs::path probe = writeProbeJson(dir, r); !probe.empty())
        written.push_back(probe);
    const auto command = img.attributes().find("dvrx:command");
    in.layers = &r.layers;
    in.summary = reportSummary(r);
    in.title = r.a.name + " vs " + r.b.name + " on " + r.sceneName;
    in.command = command == img.attributes().end() ? "" : command->second;
    in.scene = scene;
    writeReport(dir, in);
    written.push_back(dir / "index.html");
    return written;
}

fs::path writePairReport(const fs::path& dir, const crossval::PairVerdict& v,
                         const nlohmann::json& json, const std::string& replay,
                         const nlohmann::json& scene) {
    const crossval::AgreementSummary& s = *v.result.agreement;
    fs::create_directories(dir);
    ReportInput in;
    in.layers = &v.result.layers;
    in.summary.layers = crossval::summarize(v.result.layers, v.result.a.options.metrics, {});
    in.summary.pass = s.pass();
    in.summary.facts = {
        {"pair", v.a + " / " + v.b + (isReciprocal(v.a, v.b) ? " (reciprocal)" : "")},
        {"compared", v.compareAll ? "every segment" : "segments with alpha > 0"},
        {"cell sequences agree", std::to_string(s.cellsAgree) + " of " + std::to_string(s.pixels) +
                                     " pixels (" + std::to_string(s.ties) + " ties)"},
        {"max |ΔRGBA|", formatShort(s.maxRgba)},
        {"max |Δt|",
         formatShort(s.maxDepth) + " (tolerance " + formatShort(s.depthTolerance) + ")"}};
    if (!s.pass())
        in.summary.facts.emplace_back("replay", replay);
    in.summary.json = json;
    in.title = v.a + " vs " + v.b + " on " + v.result.sceneName + (s.pass() ? "" : " (DISAGREE)");
    const auto command = v.result.layers.attributes().find("dvrx:command");
    in.command = command == v.result.layers.attributes().end() ? "" : command->second;
    in.scene = scene;
    // Why it disagrees: both segment lists of the worst pixel.
    if (const auto& p = v.result.pixelProbe) {
        const std::string where = "(" + std::to_string(p->x) + "," + std::to_string(p->y) + ")";
        const fs::path svg = dir / "probe.pixel.svg";
        writePixelProbeSvg(p->probes, v.a + " vs " + v.b + " at pixel " + where, svg);
        in.extras.emplace_back(svg, "Pixel probe " + where +
                                        ", the worst disagreement: data value, α_k and A "
                                        "along the ray");
        // Numbers in the page; both segment lists in probe.json, linked.
        const nlohmann::json full = crossval::pixelProbeJson(p->probes, 1e-9);
        writeReportFile(dir / "probe.json", nlohmann::json{{"pixel_probe", full}}.dump(1) + "\n");
        in.summary.json["probe_pixel"] = probeSummaryJson(full, "probe.json");
        in.summary.linkedFacts.push_back(probeFact(in.summary.json["probe_pixel"]));
    }
    writeReport(dir, in);
    return dir / "index.html";
}

} // namespace dvrx::report
