#pragma once
/// \file svg_plot.h
/// Small hand-written SVG plots (the benchmarks, docs/benchmarks.md; sweeps, docs/sweep.md):
/// scatter series with optional connecting lines on linear or log axes, a marked Pareto front,
/// labelled axes and a legend. Self-contained SVG 1.1 text, no fonts or scripts beyond the
/// browser's sans-serif.

#include <string>
#include <vector>

namespace dvrx::report {

struct PlotPoint {
    double x = 0, y = 0;
    std::string label; ///< shown as a tooltip (<title>) and, when `annotate`, beside the point
};

struct PlotSeries {
    std::string name; ///< legend entry
    std::vector<PlotPoint> points;
    bool connect = false; ///< draw a polyline through the points in order
    bool dashed = false;  ///< dashed polyline (fits, ideal lines)
    bool markers = true;
    bool hollow = false;   ///< hollow markers (peers)
    bool annotate = false; ///< write each point's label beside it
    std::string color;     ///< "" → from the palette by series index
};

struct PlotSpec {
    std::string title, xLabel, yLabel;
    bool logX = false, logY = false;
    int width = 860, height = 520;
    std::vector<PlotSeries> series;
    /// Points of the Pareto front (drawn as a grey staircase under the series, ringed).
    std::vector<PlotPoint> front;
    std::string frontName = "Pareto front";
};

/// The plot as SVG text. Non-finite points and, on log axes, points ≤ 0 are left out.
std::string renderSvgPlot(const PlotSpec& spec);

} // namespace dvrx::report
