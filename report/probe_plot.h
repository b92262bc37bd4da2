#pragma once
/// \file probe_plot.h
/// The pixel probe as a picture (report/): the segment lists of crossval::probePixel plotted
/// along the ray.

#include <filesystem>
#include <string>
#include <vector>

#include "crossval/probe.h"

namespace dvrx::report {

using crossval::PixelProbe;

/// An SVG plot: depth t on x; per algorithm the data value (right axis), α_k and the
/// accumulated opacity A (left axis, 0…1); axes with labels, a legend. Atomic.
void writePixelProbeSvg(const std::vector<PixelProbe>& probes, const std::string& title,
                        const std::filesystem::path& path);

} // namespace dvrx::report
