#pragma once
/// \file image_compare.h
/// The comparison vocabulary (STYLE point 10, after OpenImageIO's idiff): one results struct
/// per compared channel, one tolerances struct, exit codes like idiff's.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace dvrx::crossval {

struct Tolerances {
    double fail = 1e-6;        ///< |Δ| above this counts a pixel as failing
    double failRelative = 0.0; ///< ... and also above failRelative·max(|a|, |b|) (0: off)
    double failPercent = 0.0;  ///< a comparison fails when more than this % of pixels fail
    double hardFail = 0.0;     ///< any pixel above this fails the comparison (0: off)
};

struct ChannelDiff {
    std::string channel;
    double rms = 0, meanAbs = 0, maxAbs = 0;
    int maxX = -1, maxY = -1;    ///< pixel of the largest |Δ|
    double psnr = 0;             ///< 20·log10(peak/RMS) with peak 1 (infinite when equal)
    long long overTolerance = 0; ///< pixels with |Δ| > fail
    long long pixels = 0;
    long long nonFinite = 0; ///< pixels where either side is NaN or Inf
};

enum class Verdict { Pass = 0, Fail = 1 };

/// Compare two channels of the same size (row-major, width × height).
ChannelDiff compareChannel(const std::string& name, const std::vector<float>& a,
                           const std::vector<float>& b, int width, double failTolerance);

/// The same with every tolerance of `t` applied per pixel (absolute and relative).
ChannelDiff compareChannel(const std::string& name, const std::vector<float>& a,
                           const std::vector<float>& b, int width, const Tolerances& t);

/// A number as tables and reports show it: %.4g, "inf" for infinity.
std::string formatShort(double v);

/// One summary row as JSON: channel, rms, mean_abs, max_abs, max_pixel [x, y], psnr (null when
/// infinite), over_tolerance, pixels, non_finite.
nlohmann::json toJson(const ChannelDiff& d);

/// Pass when no pixel exceeds the hard limit and the share over `fail` ≤ failPercent.
Verdict judge(const ChannelDiff& d, const Tolerances& t);

} // namespace dvrx::crossval
