#include "io/exr_names.h"

#include <algorithm>

namespace dvrx {

namespace {

bool isLayerName(const std::string& s) {
    return s == "a" || s == "b" || s == "diff" || s == "sim" || s == "agree";
}

} // namespace

const std::vector<std::string>& legacyMetricNames() {
    static const std::vector<std::string> kNames = {"ncells",  "vdist", "pdepth", "nsamples",
                                                    "reached", "vmax",  "vmin",   "first"};
    return kNames;
}

bool isComparisonChannelSet(const std::vector<std::string>& names) {
    return std::any_of(names.begin(), names.end(),
                       [](const std::string& n) { return n.rfind("a.", 0) == 0; });
}

std::string canonicalChannelName(const std::string& name, bool isComparison) {
    if (isComparison) {
        const auto dot = name.rfind('.');
        if (dot == std::string::npos || dot == 0)
            return name;
        const std::string prefix = name.substr(0, dot);
        const std::string suffix = name.substr(dot + 1);
        if (isLayerName(prefix))
            return name; // already "<layer>.<x>"
        if (suffix == "a" || suffix == "b" || suffix == "diff")
            return suffix + "." + prefix;
        return name;
    }
    const auto& metrics = legacyMetricNames();
    if (std::find(metrics.begin(), metrics.end(), name) != metrics.end())
        return "metrics." + name;
    return name;
}

} // namespace dvrx
