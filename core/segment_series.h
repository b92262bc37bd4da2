#pragma once
/// \file segment_series.h
/// The constants of the small-optical-depth power series (docs/segment_models.md): shared by
/// the one-at-a-time series of core/segment_models.cpp and its vector lanes in
/// core/lanes.cpp, which must take the very same terms. Internal to core/.

#include <array>

namespace dvrx::detail {

/// Rounds of two terms each (seriesOneMinusTransmittance's bound: thirty-two terms leave
/// < 1e-30 for τ ≤ 0.5).
inline constexpr int kSeriesRounds = 16;
/// 1/n! for n = 0 … 2·kSeriesRounds + 3.
inline constexpr auto kSeriesInvFact = [] {
    std::array<double, 2 * kSeriesRounds + 4> r{};
    double f = 1.0;
    r[0] = 1.0;
    for (int n = 1; n < int(r.size()); ++n) {
        f *= n;
        r[size_t(n)] = 1.0 / f;
    }
    return r;
}();

} // namespace dvrx::detail
