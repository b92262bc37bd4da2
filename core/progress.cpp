#include "core/progress.h"

#include <cstdio>
#include <unistd.h>

namespace dvrx {

Progress::Progress(std::string label, int64_t total, bool enabled)
    : m_label(std::move(label)), m_total(total > 0 ? total : 1),
      m_active(enabled && ::isatty(STDERR_FILENO) == 1), m_start(std::chrono::steady_clock::now()),
      m_lastDraw(m_start) {}

Progress::~Progress() {
    done();
}

Progress& Progress::silent() {
    static Progress p("", 1, false);
    return p;
}

void Progress::add(int64_t n) {
    m_count.fetch_add(n, std::memory_order_relaxed);
    if (!m_active)
        return;
    const auto now = std::chrono::steady_clock::now();
    std::unique_lock lock(m_mutex, std::try_to_lock);
    if (!lock.owns_lock() || now - m_lastDraw < std::chrono::milliseconds(100))
        return;
    m_lastDraw = now;
    draw(false);
}

void Progress::done() {
    if (!m_active)
        return;
    std::lock_guard lock(m_mutex);
    if (m_finished)
        return;
    m_finished = true;
    draw(true);
}

void Progress::draw(bool final) {
    const double f = std::min(1.0, double(m_count.load()) / double(m_total));
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count();
    const int width = 30;
    const int filled = int(f * width + 0.5);
    std::string bar(size_t(filled), '#');
    bar.resize(size_t(width), '.');
    std::fprintf(stderr, "\r%-16s [%s] %5.1f%%  %6.2fs%s", m_label.c_str(), bar.c_str(),
                 100.0 * (final ? 1.0 : f), secs, final ? "\n" : "");
    std::fflush(stderr);
}

} // namespace dvrx
