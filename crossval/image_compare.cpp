#include "crossval/image_compare.h"

#include <cmath>
#include <limits>

#include "core/error.h"

namespace dvrx::crossval {

ChannelDiff compareChannel(const std::string& name, const std::vector<float>& a,
                           const std::vector<float>& b, int width, double failTolerance) {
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
        if (ad > failTolerance)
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

Verdict judge(const ChannelDiff& d, const Tolerances& t) {
    if (d.nonFinite > 0)
        return Verdict::Fail;
    if (t.hardFail > 0 && d.maxAbs > t.hardFail)
        return Verdict::Fail;
    const double percent = d.pixels ? 100.0 * double(d.overTolerance) / double(d.pixels) : 0.0;
    return percent > t.failPercent ? Verdict::Fail : Verdict::Pass;
}

} // namespace dvrx::crossval
