#include "crossval/image_compare.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/error.h"

namespace dvrx::crossval {

ChannelDiff compareChannel(const std::string& name, const std::vector<float>& a,
                           const std::vector<float>& b, int width, double failTolerance) {
    Tolerances t;
    t.fail = failTolerance;
    return compareChannel(name, a, b, width, t);
}

ChannelDiff compareChannel(const std::string& name, const std::vector<float>& a,
                           const std::vector<float>& b, int width, const Tolerances& t) {
    const double failTolerance = t.fail;
    DVRX_CHECK_EQ(a.size(), b.size());
    ChannelDiff d;
    d.channel = name;
    d.pixels = (long long)a.size();
    double sumSq = 0, sumAbs = 0;
    for (size_t i = 0; i < a.size(); ++i) {
        if (!std::isfinite(a[i]) || !std::isfinite(b[i])) {
            ++d.nonFinite;
            ++d.overTolerance;
            continue;
        }
        const double diff = double(a[i]) - double(b[i]);
        const double ad = std::abs(diff);
        sumSq += diff * diff;
        sumAbs += ad;
        if (ad > d.maxAbs || d.maxX < 0) {
            if (ad > d.maxAbs || (d.maxX < 0 && ad == 0.0)) {
                d.maxAbs = ad;
                d.maxX = int(i % size_t(width));
                d.maxY = int(i / size_t(width));
            }
        }
        const double rel =
            t.failRelative * std::max(std::abs(double(a[i])), std::abs(double(b[i])));
        if (ad > failTolerance && (t.failRelative <= 0 || ad > rel))
            ++d.overTolerance;
    }
    const double n = double(d.pixels - d.nonFinite);
    if (n > 0) {
        d.rms = std::sqrt(sumSq / n);
        d.meanAbs = sumAbs / n;
    }
    d.psnr = d.rms > 0 ? -20.0 * std::log10(d.rms) : std::numeric_limits<double>::infinity();
    return d;
}

std::string formatShort(double v) {
    char buf[32];
    if (std::isinf(v))
        return v > 0 ? "inf" : "-inf";
    std::snprintf(buf, sizeof buf, "%.4g", v);
    return buf;
}

nlohmann::json toJson(const ChannelDiff& d) {
    nlohmann::json j = {{"channel", d.channel},
                        {"rms", d.rms},
                        {"mean_abs", d.meanAbs},
                        {"max_abs", d.maxAbs},
                        {"max_pixel", {d.maxX, d.maxY}},
                        {"over_tolerance", d.overTolerance},
                        {"pixels", d.pixels},
                        {"non_finite", d.nonFinite}};
    j["psnr"] = std::isfinite(d.psnr) ? nlohmann::json(d.psnr) : nlohmann::json(nullptr);
    return j;
}

Verdict judge(const ChannelDiff& d, const Tolerances& t) {
    if (d.nonFinite > 0)
        return Verdict::Fail;
    if (t.hardFail > 0 && d.maxAbs > t.hardFail)
        return Verdict::Fail;
    const double percent = d.pixels ? 100.0 * double(d.overTolerance) / double(d.pixels) : 0.0;
    return percent > t.failPercent ? Verdict::Fail : Verdict::Pass;
}

} // namespace dvrx::crossval
