#include "report/probe_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "io/exr.h"

namespace dvrx::report {

namespace fs = std::filesystem;

namespace {

std::string fmtShort(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4g", v);
    return buf;
}

std::string escapeXml(const std::string& s) {
    std::string o;
    for (char c : s) {
        switch (c) {
        case '<':
            o += "&lt;";
            break;
        case '>':
            o += "&gt;";
            break;
        case '&':
            o += "&amp;";
            break;
        case '"':
            o += "&quot;";
            break;
        default:
            o += c;
        }
    }
    return o;
}

} // namespace

void writePixelProbeSvg(const std::vector<PixelProbe>& probes, const std::string& title,
                        const fs::path& path) {
    // Plot area and the data ranges: t over every segment, value over every s.
    const double W = 820, H = 460, left = 70, right = 90, top = 50, bottom = 60;
    const double pw = W - left - right, ph = H - top - bottom;
    double t0 = 1e300, t1 = -1e300, v0 = 1e300, v1 = -1e300;
    for (const auto& p : probes)
        for (const auto& r : p.rows) {
            t0 = std::min(t0, r.segment.tIn);
            t1 = std::max(t1, r.segment.tOut);
            v0 = std::min({v0, r.segment.sIn, r.segment.sOut});
            v1 = std::max({v1, r.segment.sIn, r.segment.sOut});
        }
    if (!(t1 > t0)) {
        t0 = 0;
        t1 = 1;
    }
    if (!(v1 > v0)) {
        v0 = (v0 < 1e300 ? v0 : 0.0) - 0.5;
        v1 = v0 + 1.0;
    }
    auto X = [&](double t) { return left + (t - t0) / (t1 - t0) * pw; };
    auto YA = [&](double a) { return top + (1.0 - a) * ph; };
    auto YV = [&](double v) { return top + (1.0 - (v - v0) / (v1 - v0)) * ph; };

    std::ostringstream o;
    o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H
      << "\" viewBox=\"0 0 " << W << " " << H << "\" font-family=\"sans-serif\" font-size=\"12\">\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
      << "<text x=\"" << W / 2 << "\" y=\"22\" text-anchor=\"middle\" font-size=\"15\">"
      << escapeXml(title) << "</text>\n";
    // Axes, ticks and labels.
    o << "<g stroke=\"black\" fill=\"none\"><rect x=\"" << left << "\" y=\"" << top << "\" width=\""
      << pw << "\" height=\"" << ph << "\"/></g>\n";
    for (int k = 0; k <= 5; ++k) {
        const double f = k / 5.0;
        const double tx = X(t0 + f * (t1 - t0));
        o << "<line x1=\"" << tx << "\" y1=\"" << top + ph << "\" x2=\"" << tx << "\" y2=\""
          << top + ph + 5 << "\" stroke=\"black\"/>"
          << "<text x=\"" << tx << "\" y=\"" << top + ph + 18 << "\" text-anchor=\"middle\">"
          << fmtShort(t0 + f * (t1 - t0)) << "</text>\n";
        o << "<line x1=\"" << left - 5 << "\" y1=\"" << YA(f) << "\" x2=\"" << left << "\" y2=\""
          << YA(f) << "\" stroke=\"black\"/>"
          << "<text x=\"" << left - 8 << "\" y=\"" << YA(f) + 4 << "\" text-anchor=\"end\">"
          << fmtShort(f) << "</text>\n";
        const double v = v0 + f * (v1 - v0);
        o << "<line x1=\"" << left + pw << "\" y1=\"" << YV(v) << "\" x2=\"" << left + pw + 5
          << "\" y2=\"" << YV(v) << "\" stroke=\"black\"/>"
          << "<text x=\"" << left + pw + 8 << "\" y=\"" << YV(v) + 4 << "\">" << fmtShort(v)
          << "</text>\n";
    }
    o << "<text x=\"" << left + pw / 2 << "\" y=\"" << H - 18
      << "\" text-anchor=\"middle\">depth t (world units along the ray)</text>\n"
      << "<text transform=\"translate(18," << top + ph / 2
      << ") rotate(-90)\" text-anchor=\"middle\">opacity: segment alpha_k, accumulated A</text>\n"
      << "<text transform=\"translate(" << W - 16 << "," << top + ph / 2
      << ") rotate(90)\" text-anchor=\"middle\">data value s</text>\n";

    // One colour per algorithm; value solid, α_k dashed steps, A thick.
    const char* colors[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd"};
    for (size_t n = 0; n < probes.size(); ++n) {
        const char* col = colors[n % 4];
        const auto& rows = probes[n].rows;
        std::ostringstream value, alpha, acc;
        double aPrev = 0;
        for (const auto& r : rows) {
            const Segment& s = r.segment;
            value << "<line x1=\"" << X(s.tIn) << "\" y1=\"" << YV(s.sIn) << "\" x2=\"" << X(s.tOut)
                  << "\" y2=\"" << YV(s.sOut) << "\"/>";
            alpha << X(s.tIn) << "," << YA(s.alpha) << " " << X(s.tOut) << "," << YA(s.alpha)
                  << " ";
            acc << X(s.tIn) << "," << YA(aPrev) << " " << X(s.tOut) << "," << YA(r.alphaAfter)
                << " ";
            aPrev = r.alphaAfter;
        }
        const double dash = n == 0 ? 0 : 3; // offset b's dashes so equal curves stay visible
        o << "<g stroke=\"" << col << "\" stroke-width=\"1.5\" fill=\"none\">" << value.str()
          << "</g>\n";
        if (!rows.empty()) {
            o << "<polyline points=\"" << alpha.str() << "\" stroke=\"" << col
              << "\" stroke-dasharray=\"6,4\" stroke-dashoffset=\"" << dash
              << "\" fill=\"none\"/>\n";
            o << "<polyline points=\"" << acc.str() << "\" stroke=\"" << col
              << "\" stroke-width=\"3\" stroke-opacity=\"0.6\" fill=\"none\"/>\n";
        }
        // Legend entry.
        const double ly = top + 14 + 46 * double(n), lx = left + 10;
        o << "<text x=\"" << lx << "\" y=\"" << ly << "\" fill=\"" << col << "\">"
          << escapeXml(probes[n].algorithm) << " (" << rows.size() << " segments)</text>\n"
          << "<line x1=\"" << lx << "\" y1=\"" << ly + 10 << "\" x2=\"" << lx + 24 << "\" y2=\""
          << ly + 10 << "\" stroke=\"" << col << "\" stroke-width=\"1.5\"/><text x=\"" << lx + 28
          << "\" y=\"" << ly + 14 << "\">value s</text>"
          << "<line x1=\"" << lx + 90 << "\" y1=\"" << ly + 10 << "\" x2=\"" << lx + 114
          << "\" y2=\"" << ly + 10 << "\" stroke=\"" << col
          << "\" stroke-dasharray=\"6,4\"/><text x=\"" << lx + 118 << "\" y=\"" << ly + 14
          << "\">alpha_k</text>"
          << "<line x1=\"" << lx + 180 << "\" y1=\"" << ly + 10 << "\" x2=\"" << lx + 204
          << "\" y2=\"" << ly + 10 << "\" stroke=\"" << col
          << "\" stroke-width=\"3\" stroke-opacity=\"0.6\"/><text x=\"" << lx + 208 << "\" y=\""
          << ly + 14 << "\">accumulated A</text>\n";
    }
    o << "</svg>\n";
    const std::string text = o.str();
    writeFileAtomically(path, [&](const fs::path& tmp) {
        std::ofstream f(tmp, std::ios::binary);
        f << text;
        if (!f)
            throw InputError("", "--svg", path.string(), "write failed");
    });
}

} // namespace dvrx::report
