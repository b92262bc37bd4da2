#include "core/metrics.h"

#include <cmath>
#include <sstream>

#include "core/error.h"

namespace dvrx {

std::string metricChannel(Metric m) {
    return roleChannel(kMetricsLayer, metricName(m));
}

std::string roleChannel(std::string_view role, std::string_view name) {
    std::string s(role);
    s += '.';
    s += name;
    return s;
}

std::string_view metricName(Metric m) {
    switch (m) {
    case Metric::NCells:
        return "ncells";
    case Metric::VDist:
        return "vdist";
    case Metric::PDepth:
        return "pdepth";
    case Metric::NSamples:
        return "nsamples";
    case Metric::Reached:
        return "reached";
    case Metric::VMax:
        return "vmax";
    case Metric::VMin:
        return "vmin";
    case Metric::First:
        return "first";
    }
    return "?";
}

std::string_view stopKindName(StopKind k) {
    return k == StopKind::Intensity ? "intensity" : "opacity";
}

std::optional<StopKind> parseStopKind(std::string_view name) {
    if (name == "opacity")
        return StopKind::Opacity;
    if (name == "intensity")
        return StopKind::Intensity;
    return std::nullopt;
}

std::string_view metricDescription(Metric m) {
    switch (m) {
    case Metric::NCells:
        return "cells traversed from volume entry up to and including the cell where the condition "
               "holds";
    case Metric::VDist:
        return "distance from volume entry to the midpoint of that final cell's segment";
    case Metric::PDepth:
        return "distance from volume entry to the exact point where the condition (A or I >= T) "
               "first holds";
    case Metric::NSamples:
        return "distinct sample points used until the condition";
    case Metric::Reached:
        return "1 if the condition held on this ray, else 0";
    case Metric::VMax:
        return "largest data value met until the condition";
    case Metric::VMin:
        return "smallest data value met until the condition";
    case Metric::First:
        return "distance from entry to the first segment with alpha > 0 (-1 if none)";
    }
    return "?";
}

MetricSet MetricSet::parse(const std::string& list) {
    if (list == "all" || list.empty())
        return all();
    if (list == "none")
        return none();
    MetricSet s = none();
    std::stringstream ss(list);
    std::string name;
    while (std::getline(ss, name, ',')) {
        bool found = false;
        for (Metric m : kAllMetrics)
            if (metricName(m) == name) {
                s.insert(m);
                found = true;
            }
        if (!found)
            throw InputError("", "--metrics", name,
                             "unknown metric (ncells, vdist, pdepth, nsamples, reached, vmax, "
                             "vmin, first, all, none)");
    }
    return s;
}

std::vector<Metric> MetricSet::list() const {
    std::vector<Metric> out;
    for (Metric m : kAllMetrics)
        if (contains(m))
            out.push_back(m);
    return out;
}

std::string MetricSet::toString() const {
    if (empty())
        return "none";
    std::string s;
    for (Metric m : list()) {
        if (!s.empty())
            s += ",";
        s += metricName(m);
    }
    return s;
}

double constantSigmaDepth(double tIn, double tOut, double alpha, double x) {
    if (x <= 0.0)
        return tIn;
    if (x >= alpha)
        return tOut;
    // Optical depth grows linearly: τ(t) = τ_k·(t − tIn)/L, opacity 1 − e^{−τ}.
    const double f = std::log1p(-x) / std::log1p(-alpha);
    return tIn + (tOut - tIn) * f;
}

double constantSigmaDepthAtLuminance(double tIn, double tOut, double alpha, double lum, double x) {
    if (!(x > 0.0))
        return tIn;
    if (!(x < lum))
        return tOut;
    // Partial luminance (lum/α)·a(t) with a(t) the partial opacity: a = x·α/lum < α.
    return constantSigmaDepth(tIn, tOut, alpha, x / lum * alpha);
}

void MetricAccumulator::beginRay(double tEntry) {
    *this = MetricAccumulator(m_threshold, m_kind);
    m_tEntry = tEntry;
}

void MetricAccumulator::countSegment(const SegmentMetricInput& s) {
    ++m_ncells;
    m_nsamples += s.samples;
    m_lastMid = 0.5 * (s.tIn + s.tOut);
    m_vmin = std::min(m_vmin, s.vMin);
    m_vmax = std::max(m_vmax, s.vMax);
    if (m_first < 0.0 && s.alpha > 0.0)
        m_first = s.tIn - m_tEntry;
}

double MetricAccumulator::constantModelDepth(StopKind kind, const SegmentMetricInput& s, double x) {
    return kind == StopKind::Opacity
               ? constantSigmaDepth(s.tIn, s.tOut, s.alpha, x)
               : constantSigmaDepthAtLuminance(s.tIn, s.tOut, s.alpha, s.luminance, x);
}

void MetricAccumulator::addSegment(const SegmentMetricInput& s, double aBefore) {
    addSegment(s, aBefore, [&](StopKind kind, double x) { return constantModelDepth(kind, s, x); });
}

PixelMetrics MetricAccumulator::finish(double tExit) const {
    if (m_ncells == 0)
        return PixelMetrics::miss();
    PixelMetrics p;
    p[Metric::NCells] = double(m_ncells);
    p[Metric::VDist] = m_lastMid - m_tEntry;
    p[Metric::PDepth] = m_reached ? m_pdepth : tExit - m_tEntry;
    p[Metric::NSamples] = double(m_nsamples);
    p[Metric::Reached] = m_reached ? 1.0 : 0.0;
    p[Metric::VMax] = m_vmax;
    p[Metric::VMin] = m_vmin;
    p[Metric::First] = m_first;
    return p;
}

} // namespace dvrx
