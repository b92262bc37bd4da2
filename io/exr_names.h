#pragma once
/// \file exr_names.h
/// dvrx's EXR channel names before 2026-12 and today's (SPEC §7), for the tools that read old
/// files: `dvrx inspect` and scripts/exr_identical.cpp. Plain C++ with no other dependency, so
/// that the standalone script can compile this file beside its own.
///
/// The legacy forms and what they become:
/// - a comparison file (at least one channel name starts with "a."):
///   `<m>.a` → `a.<m>`, `<m>.b` → `b.<m>`, `<m>.diff` → `diff.<m>` (ncells.a → a.ncells,
///   err.b → b.err, pdepth.diff → diff.pdepth) for any prefix `<m>` (the text before the last
///   '.') that is not itself a layer name (a, b, diff, sim, agree);
/// - a single render (no channel starts with "a."): a bare metric name (ncells vdist pdepth
///   nsamples reached vmax vmin first) → `metrics.<m>`;
/// - everything else is unchanged (R G B A, a.R, diff.A, sim.*, agree.*, a.w, metrics.*, ...).
/// The mapping is idempotent: a name already in today's form maps to itself.

#include <string>
#include <vector>

namespace dvrx {

/// True when the names are those of a comparison (some channel starts with "a.").
bool isComparisonChannelSet(const std::vector<std::string>& names);

/// Today's name of a channel, given whether its file is a comparison (isComparisonChannelSet).
std::string canonicalChannelName(const std::string& name, bool isComparison);

/// The metric names of SPEC §6 as they appear in channel names, in SPEC order.
const std::vector<std::string>& legacyMetricNames();

} // namespace dvrx
