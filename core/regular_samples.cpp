#include "core/regular_samples.h"

namespace dvrx {

double defaultRegularStep(const Grid& grid) {
    const glm::dvec3 s = grid.spacing();
    return 0.5 * std::min({s.x, s.y, s.z});
}

RegularSamples::RegularSamples(double step, double q, double dirDotForward, double tEntry,
                               double tExit)
    : m_h(step), m_q(q), m_df(dirDotForward), m_t0(tEntry), m_t1(tExit) {
    // An estimate from the plane coordinate, corrected by comparing the mid-plane crossings
    // themselves so that first/last agree with part() exactly.
    m_first = int64_t(std::floor((m_t0 * m_df + m_q) / m_h + 0.5));
    while (planeT(double(m_first) + 0.5) <= m_t0)
        ++m_first;
    while (planeT(double(m_first) - 0.5) > m_t0)
        --m_first;
    m_last = int64_t(std::ceil((m_t1 * m_df + m_q) / m_h - 0.5));
    while (planeT(double(m_last) + 0.5) < m_t1)
        ++m_last;
    while (m_last >= m_first && planeT(double(m_last) - 0.5) >= m_t1)
        --m_last;
}

} // namespace dvrx
