#include "report/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

namespace dvrx::report {
namespace {

const char* kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b",
                          "#e377c2", "#17becf", "#bcbd22", "#7f7f7f", "#393b79", "#637939"};

std::string escape(const std::string& s) {
    std::string o;
    for (char c : s) {
        if (c == '&')
            o += "&amp;";
        else if (c == '<')
            o += "&lt;";
        else if (c == '>')
            o += "&gt;";
        else if (c == '"')
            o += "&quot;";
        else
            o += c;
    }
    return o;
}

std::string fmtTenths(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.1f", v);
    return b;
}

/// Tick label: 1e-3 style on log axes, short decimals on linear ones.
std::string tickLabel(double v, bool log) {
    char b[32];
    if (log) {
        const int e = int(std::lround(std::log10(v)));
        if (e >= -2 && e <= 3)
            std::snprintf(b, sizeof b, "%g", std::pow(10.0, e));
        else
            std::snprintf(b, sizeof b, "1e%d", e);
    } else {
        std::snprintf(b, sizeof b, "%g", v);
    }
    return b;
}

struct Axis {
    bool log = false;
    double lo = 0, hi = 1; // in data units (log axes: powers of ten)
    double pixLo = 0, pixHi = 1;
    double map(double v) const {
        const double a = log ? std::log10(v) : v, l = log ? std::log10(lo) : lo,
                     h = log ? std::log10(hi) : hi;
        return pixLo + (a - l) / (h - l) * (pixHi - pixLo);
    }
    std::vector<double> ticks() const {
        std::vector<double> t;
        if (log) {
            for (int e = int(std::floor(std::log10(lo) + 1e-9));
                 e <= int(std::ceil(std::log10(hi) - 1e-9)); ++e)
                t.push_back(std::pow(10.0, e));
        } else {
            const double span = hi - lo;
            const double raw = span / 6.0;
            const double mag = std::pow(10.0, std::floor(std::log10(raw)));
            double step = mag;
            for (double m : {1.0, 2.0, 5.0, 10.0})
                if (raw <= m * mag) {
                    step = m * mag;
                    break;
                }
            for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * span; v += step)
                t.push_back(std::abs(v) < 1e-12 * span ? 0.0 : v);
        }
        return t;
    }
};

void fitAxis(Axis& a, double mn, double mx) {
    if (!(mn <= mx)) {
        mn = a.log ? 1e-3 : 0;
        mx = a.log ? 1 : 1;
    }
    if (a.log) {
        a.lo = std::pow(10.0, std::floor(std::log10(mn)));
        a.hi = std::pow(10.0, std::ceil(std::log10(mx)));
        if (a.hi <= a.lo)
            a.hi = a.lo * 10;
    } else {
        const double pad = (mx - mn) > 0 ? 0.06 * (mx - mn) : std::max(1.0, std::abs(mx) * 0.1);
        a.lo = mn - pad;
        a.hi = mx + pad;
        if (mn >= 0 && a.lo < 0)
            a.lo = 0;
    }
}

bool usable(const PlotPoint& p, bool logX, bool logY) {
    return std::isfinite(p.x) && std::isfinite(p.y) && (!logX || p.x > 0) && (!logY || p.y > 0);
}

} // namespace

std::string renderSvgPlot(const PlotSpec& spec) {
    const double left = 80, right = 300, top = 44, bottom = 62;
    Axis ax, ay;
    ax.log = spec.logX;
    ay.log = spec.logY;
    double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
    for (const auto& s : spec.series)
        for (const auto& p : s.points)
            if (usable(p, ax.log, ay.log)) {
                xmin = std::min(xmin, p.x);
                xmax = std::max(xmax, p.x);
                ymin = std::min(ymin, p.y);
                ymax = std::max(ymax, p.y);
            }
    fitAxis(ax, xmin, xmax);
    fitAxis(ay, ymin, ymax);
    ax.pixLo = left;
    ax.pixHi = spec.width - right;
    ay.pixLo = spec.height - bottom; // y grows downwards in SVG
    ay.pixHi = top;

    std::ostringstream o;
    o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << spec.width << "\" height=\""
      << spec.height << "\" viewBox=\"0 0 " << spec.width << " " << spec.height
      << "\" font-family=\"sans-serif\" font-size=\"12\">\n";
    o << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    o << "<text x=\"" << fmtTenths(spec.width / 2.0 - right / 2 + left / 2)
      << "\" y=\"24\" text-anchor=\"middle\" "
         "font-size=\"15\" font-weight=\"bold\">"
      << escape(spec.title) << "</text>\n";

    // Grid, ticks and tick labels.
    for (double t : ax.ticks()) {
        if (t < ax.lo * (1 - 1e-9) || t > ax.hi * (1 + 1e-9))
            continue;
        const double x = ax.map(t);
        o << "<line x1=\"" << fmtTenths(x) << "\" y1=\"" << fmtTenths(ay.pixHi) << "\" x2=\""
          << fmtTenths(x) << "\" y2=\"" << fmtTenths(ay.pixLo) << "\" stroke=\"#e4e4e4\"/>\n";
        o << "<text x=\"" << fmtTenths(x) << "\" y=\"" << fmtTenths(ay.pixLo + 18)
          << "\" text-anchor=\"middle\">" << tickLabel(t, ax.log) << "</text>\n";
    }
    for (double t : ay.ticks()) {
        if (t < ay.lo * (1 - 1e-9) || t > ay.hi * (1 + 1e-9))
            continue;
        const double y = ay.map(t);
        o << "<line x1=\"" << fmtTenths(ax.pixLo) << "\" y1=\"" << fmtTenths(y) << "\" x2=\""
          << fmtTenths(ax.pixHi) << "\" y2=\"" << fmtTenths(y) << "\" stroke=\"#e4e4e4\"/>\n";
        o << "<text x=\"" << fmtTenths(ax.pixLo - 6) << "\" y=\"" << fmtTenths(y + 4)
          << "\" text-anchor=\"end\">" << tickLabel(t, ay.log) << "</text>\n";
    }
    o << "<rect x=\"" << fmtTenths(ax.pixLo) << "\" y=\"" << fmtTenths(ay.pixHi) << "\" width=\""
      << fmtTenths(ax.pixHi - ax.pixLo) << "\" height=\"" << fmtTenths(ay.pixLo - ay.pixHi)
      << "\" fill=\"none\" stroke=\"black\"/>\n";
    o << "<text x=\"" << fmtTenths((ax.pixLo + ax.pixHi) / 2) << "\" y=\""
      << fmtTenths(spec.height - 16) << "\" text-anchor=\"middle\">" << escape(spec.xLabel)
      << "</text>\n";
    o << "<text transform=\"translate(20," << fmtTenths((ay.pixLo + ay.pixHi) / 2)
      << ") rotate(-90)\" text-anchor=\"middle\">" << escape(spec.yLabel) << "</text>\n";

    // The Pareto front: a staircase through its points (time ascending), drawn under the series.
    std::vector<PlotPoint> front;
    for (const auto& p : spec.front)
        if (usable(p, ax.log, ay.log))
            front.push_back(p);
    std::sort(front.begin(), front.end(),
              [](const PlotPoint& a, const PlotPoint& b) { return a.x < b.x; });
    if (!front.empty()) {
        o << "<polyline fill=\"none\" stroke=\"#999\" stroke-width=\"6\" stroke-opacity=\"0.35\" "
             "stroke-linejoin=\"round\" points=\"";
        for (size_t i = 0; i < front.size(); ++i) {
            if (i > 0)
                o << fmtTenths(ax.map(front[i].x)) << "," << fmtTenths(ay.map(front[i - 1].y))
                  << " ";
            o << fmtTenths(ax.map(front[i].x)) << "," << fmtTenths(ay.map(front[i].y)) << " ";
        }
        o << "\"/>\n";
        for (const auto& p : front)
            o << "<circle cx=\"" << fmtTenths(ax.map(p.x)) << "\" cy=\"" << fmtTenths(ay.map(p.y))
              << "\" r=\"8\" fill=\"none\" stroke=\"#555\" stroke-width=\"1.2\"/>\n";
    }

    // Series.
    for (size_t si = 0; si < spec.series.size(); ++si) {
        const PlotSeries& s = spec.series[si];
        const std::string color = s.color.empty() ? kPalette[si % std::size(kPalette)] : s.color;
        std::vector<const PlotPoint*> pts;
        for (const auto& p : s.points)
            if (usable(p, ax.log, ay.log))
                pts.push_back(&p);
        if (s.connect && pts.size() > 1) {
            o << "<polyline fill=\"none\" stroke=\"" << color << "\" stroke-width=\"1.5\""
              << (s.dashed ? " stroke-dasharray=\"5,4\"" : "") << " points=\"";
            for (const PlotPoint* p : pts)
                o << fmtTenths(ax.map(p->x)) << "," << fmtTenths(ay.map(p->y)) << " ";
            o << "\"/>\n";
        }
        if (s.markers)
            for (const PlotPoint* p : pts) {
                o << "<circle cx=\"" << fmtTenths(ax.map(p->x)) << "\" cy=\""
                  << fmtTenths(ay.map(p->y)) << "\" r=\"4\" fill=\"" << (s.hollow ? "white" : color)
                  << "\" stroke=\"" << color << "\" stroke-width=\"" << (s.hollow ? 2 : 1)
                  << "\"><title>" << escape(s.name)
                  << (p->label.empty() ? "" : ": " + escape(p->label)) << "</title></circle>\n";
                if (s.annotate && !p->label.empty())
                    o << "<text x=\"" << fmtTenths(ax.map(p->x) + 6) << "\" y=\""
                      << fmtTenths(ay.map(p->y) - 6) << "\" font-size=\"10\" fill=\"" << color
                      << "\">" << escape(p->label) << "</text>\n";
            }
    }

    // Legend, right of the plot.
    double ly = top + 6;
    const double lx = ax.pixHi + 16;
    auto legendRow = [&](const std::string& color, const std::string& name, bool hollow, bool line,
                         bool dashed) {
        if (line)
            o << "<line x1=\"" << fmtTenths(lx) << "\" y1=\"" << fmtTenths(ly) << "\" x2=\""
              << fmtTenths(lx + 18) << "\" y2=\"" << fmtTenths(ly) << "\" stroke=\"" << color
              << "\" stroke-width=\"1.5\"" << (dashed ? " stroke-dasharray=\"5,4\"" : "") << "/>\n";
        o << "<circle cx=\"" << fmtTenths(lx + 9) << "\" cy=\"" << fmtTenths(ly)
          << "\" r=\"4\" fill=\"" << (hollow ? "white" : color) << "\" stroke=\"" << color
          << "\" stroke-width=\"" << (hollow ? 2 : 1) << "\"/>\n";
        o << "<text x=\"" << fmtTenths(lx + 24) << "\" y=\"" << fmtTenths(ly + 4) << "\">"
          << escape(name) << "</text>\n";
        ly += 18;
    };
    for (size_t si = 0; si < spec.series.size(); ++si) {
        const PlotSeries& s = spec.series[si];
        const std::string color = s.color.empty() ? kPalette[si % std::size(kPalette)] : s.color;
        legendRow(color, s.name, s.hollow, s.connect, s.dashed);
    }
    if (!front.empty()) {
        o << "<line x1=\"" << fmtTenths(lx) << "\" y1=\"" << fmtTenths(ly) << "\" x2=\""
          << fmtTenths(lx + 18) << "\" y2=\"" << fmtTenths(ly)
          << "\" stroke=\"#999\" stroke-width=\"6\" stroke-opacity=\"0.35\"/>\n";
        o << "<circle cx=\"" << fmtTenths(lx + 9) << "\" cy=\"" << fmtTenths(ly)
          << "\" r=\"8\" fill=\"none\" stroke=\"#555\" stroke-width=\"1.2\"/>\n";
        o << "<text x=\"" << fmtTenths(lx + 24) << "\" y=\"" << fmtTenths(ly + 4) << "\">"
          << escape(spec.frontName) << "</text>\n";
    }
    o << "</svg>\n";
    return o.str();
}

} // namespace dvrx::report
