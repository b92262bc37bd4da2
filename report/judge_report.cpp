#include "report/judge_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "io/colormap.h"
#include "io/png_preview.h"
#include "report/report.h"

namespace dvrx::report {
namespace {

namespace fs = std::filesystem;

std::string esc(std::string_view s) {
    std::string out;
    for (char c : s) {
        switch (c) {
        case '<':
            out += "&lt;";
            break;
        case '>':
            out += "&gt;";
            break;
        case '&':
            out += "&amp;";
            break;
        case '"':
            out += "&quot;";
            break;
        default:
            out += c;
        }
    }
    return out;
}

std::string num(double v) {
    if (!std::isfinite(v))
        return "inf";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4g", v);
    return buf;
}

/// An inlined PNG with a caption.
std::string figure(const std::string& png, const std::string& caption, int width) {
    return "<figure><img style=\"width:" + std::to_string(width) +
           "px;image-rendering:pixelated\" src=\"data:image/png;base64," + base64Encode(png) +
           "\"><figcaption>" + caption + "</figcaption></figure>\n";
}

/// Error share against pixel share per bin, as horizontal bars (SVG).
std::string barChart(const crossval::Explanation& e) {
    const int rowH = 18, labelW = 150, barW = 260;
    const int h = rowH * int(e.bins.size()) + 24;
    std::string s = "<svg width=\"" + std::to_string(labelW + barW + 60) + "\" height=\"" +
                    std::to_string(h) + "\" font-size=\"11\" font-family=\"sans-serif\">";
    s += "<text x=\"0\" y=\"11\">" + esc(e.layer) + "</text><rect x=\"" + std::to_string(labelW) +
         "\" y=\"3\" width=\"10\" height=\"8\" fill=\"#d62728\"/><text x=\"" +
         std::to_string(labelW + 14) + "\" y=\"11\">squared residual</text><rect x=\"" +
         std::to_string(labelW + 120) + "\" y=\"3\" width=\"10\" height=\"8\" fill=\"#999\"/>" +
         "<text x=\"" + std::to_string(labelW + 134) + "\" y=\"11\">pixels</text>";
    for (size_t i = 0; i < e.bins.size(); ++i) {
        const auto& b = e.bins[i];
        const int y = 20 + rowH * int(i);
        s += "<text x=\"0\" y=\"" + std::to_string(y + 11) + "\">" + esc(b.label) + "</text>";
        s += "<rect x=\"" + std::to_string(labelW) + "\" y=\"" + std::to_string(y) + "\" width=\"" +
             std::to_string(int(std::lround(barW * b.errorShare))) +
             "\" height=\"7\" fill=\"#d62728\"/>";
        s += "<rect x=\"" + std::to_string(labelW) + "\" y=\"" + std::to_string(y + 7) +
             "\" width=\"" + std::to_string(int(std::lround(barW * b.pixelShare))) +
             "\" height=\"7\" fill=\"#999\"/>";
        s += "<text x=\"" + std::to_string(labelW + barW + 4) + "\" y=\"" + std::to_string(y + 11) +
             "\">" + num(100 * b.errorShare) + "%</text>";
    }
    return s + "</svg>\n";
}

std::string imageSection(const crossval::JudgeResult& r) {
    const LayeredImage& L = r.layers;
    const int zoom = std::clamp(256 / std::max(1, std::max(r.width, r.height)), 1, 4);
    const int w = r.width * zoom;
    std::string s = "<h3>Images</h3><div class=\"row\">\n";
    s += figure(encodeImagePng(L, {0, 0, 0}, "ref."), "<b>reference</b> " + esc(r.reference), w);
    s += figure(encodeImagePng(L, {0, 0, 0}, "test."), "<b>test</b> " + esc(r.image), w);
    s += figure(encodeImagePng(L, {0, 0, 0}, "fit."), "<b>fitted model</b>", w);
    s += "</div><div class=\"row\">\n";
    auto metric = [&](const std::string& ch, ColorMapKind map, const std::string& caption) {
        if (!L.find(ch))
            return std::string();
        MetricPngOptions o;
        o.map = map;
        o.title = ch;
        return figure(encodeMetricPng(L, ch, o), caption, metricPngLayout(L, ch, o).width * zoom);
    };
    const std::string a = L.find("diff.A") ? "A" : "G";
    s += metric("diff." + a, ColorMapKind::Diverging, "<b>diff." + a + "</b> test − reference");
    s += metric("resid." + a, ColorMapKind::Diverging, "<b>resid." + a + "</b> after the fit");
    s += metric("flip.error", ColorMapKind::Viridis, "<b>FLIP</b> error map");
    s += metric("ssim.G", ColorMapKind::Grey, "<b>SSIM</b> (G)");
    s += "</div><div class=\"row\">\n";
    s += metric("ref.chord", ColorMapKind::Viridis, "<b>ref.chord</b> chord length");
    s += metric("ref.tfsteep", ColorMapKind::Viridis, "<b>ref.tfsteep</b> TF steepness");
    s += metric("ref.silhouette", ColorMapKind::Grey,
                "<b>ref.silhouette</b> 0 miss, 1 interior, 2 silhouette");
    s += metric("ref.grazing", ColorMapKind::Grey, "<b>ref.grazing</b> 1: grazing ray");
    return s + "</div>\n";
}

std::string resultSection(const crossval::JudgeResult& r) {
    std::string s = "<section><h2>" + esc(r.image) + " <span class=\"" +
                    (r.pass ? "pass\">PASS" : "fail\">FAIL") + "</span></h2>\n";
    s += "<p class=\"verdict\">" + esc(r.summary) + "</p>\n";
    for (const auto& f : r.failures)
        s += "<p class=\"fail\">over tolerance: " + esc(f) + "</p>\n";
    s += "<table><tr><th>reference</th><th>RMS</th><th>max |Δ|</th><th>PSNR (dB)</th>"
         "<th>SSIM</th><th>FLIP</th><th>RMS after the fit</th></tr><tr><td>" +
         esc(r.reference) + "</td><td>" + num(r.rms) + "</td><td>" + num(r.maxAbs) + "</td><td>" +
         num(r.psnr) + "</td><td>" + num(r.ssim) + "</td><td>" + num(r.flip) + "</td><td>" +
         num(r.residualRms) + "</td></tr></table>\n";
    if (!r.fit.empty()) {
        s += "<h3>Conventions fitted</h3><table><tr><th>convention</th><th>fitted</th>"
             "<th>RMS before</th><th>after</th><th>kept</th><th>renders</th></tr>\n";
        for (const auto& f : r.fit)
            s += "<tr><td>" + esc(f.convention) + "</td><td>" + esc(f.value) + "</td><td>" +
                 num(f.rmsBefore) + "</td><td>" + num(f.rmsAfter) + "</td><td>" +
                 (f.accepted ? "yes" : "") + "</td><td>" + std::to_string(f.renders) +
                 "</td></tr>\n";
        s += "</table>\n";
    }
    s += imageSection(r);
    s += "<h3>The residual by the reference's data</h3>\n";
    if (!r.concentration.empty())
        s += "<p>" + esc(r.concentration) + ".</p>\n";
    s += "<div class=\"row\">\n";
    for (const auto& e : r.explanation) {
        s += "<div class=\"ex\"><p><b>" + esc(e.layer) + "</b> <small>" + esc(e.description) +
             "</small></p>" + barChart(e) +
             "<table><tr><th>bin</th><th>pixels</th><th>RMS</th><th>error %</th>"
             "<th>pixels %</th></tr>";
        for (const auto& b : e.bins)
            s += "<tr><td>" + esc(b.label) + "</td><td>" + std::to_string(b.pixels) + "</td><td>" +
                 num(b.rms) + "</td><td>" + num(100 * b.errorShare) + "</td><td>" +
                 num(100 * b.pixelShare) + "</td></tr>";
        s += "</table></div>\n";
    }
    s += "</div>\n";
    if (!r.worst.empty()) {
        s += "<h3>Worst pixels after the fit</h3><table><tr><th>pixel</th><th>residual</th>"
             "<th>before</th><th>test A</th><th>model A</th><th>chord</th><th>ncells</th>"
             "<th>tfsteep</th><th></th><th>probe</th></tr>\n";
        for (const auto& p : r.worst)
            s += "<tr><td>(" + std::to_string(p.x) + "," + std::to_string(p.y) + ")</td><td>" +
                 num(p.error) + "</td><td>" + num(p.errorBefore) + "</td><td>" + num(p.test[3]) +
                 "</td><td>" + num(p.ref[3]) + "</td><td>" + num(p.chord) + "</td><td>" +
                 num(p.ncells) + "</td><td>" + num(p.tfSteep) + "</td><td>" +
                 (p.silhouette ? "silhouette " : "") + (p.grazing ? "grazing" : "") +
                 "</td><td><code>" + esc(p.probeCommand) + "</code></td></tr>\n";
        s += "</table>\n";
    }
    return s + "</section>\n";
}

} // namespace

std::vector<fs::path> writeJudgeReport(const fs::path& dir,
                                       const std::vector<crossval::JudgeResult>& results,
                                       const nlohmann::json& scene) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    std::vector<fs::path> files;
    nlohmann::json all = nlohmann::json::array();
    for (const auto& r : results)
        all.push_back(crossval::toJson(r));
    const fs::path json = dir / "judge.json";
    writeReportFile(json, nlohmann::json{{"results", all}, {"scene", scene}}.dump(2));
    files.push_back(json);
    std::string html =
        "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>dvrx judge</title><style>"
        "body{font-family:sans-serif;margin:1.5em;max-width:1400px}"
        "table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;"
        "padding:2px 6px;font-size:13px;text-align:left}.row{display:flex;flex-wrap:wrap;"
        "gap:12px;align-items:flex-start}figure{margin:0}figcaption{font-size:12px}"
        ".pass{color:#1a7f37}.fail{color:#c62828}.verdict{font-size:16px}.ex{max-width:480px}"
        "code{font-size:11px}</style></head><body>\n<h1>dvrx judge</h1>\n"
        "<p>Each image judged against dvrx's reference on the same scene (SPEC §11): the "
        "error before any fit, the conventions fitted with the RMS after each, and the "
        "residual binned by the reference's data-level layers. docs/judge.md defines them.</p>\n";
    for (const auto& r : results)
        html += resultSection(r);
    html += "<h2>Scene</h2><pre>" + esc(scene.dump(2)) + "</pre>\n</body></html>\n";
    const fs::path index = dir / "index.html";
    writeReportFile(index, html);
    files.push_back(index);
    return files;
}

} // namespace dvrx::report
