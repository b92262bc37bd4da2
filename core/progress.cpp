#include "core/progress.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <unistd.h>

namespace dvrx {

Progress::Progress(std::string label, int64_t total, bool enabled)
    : m_label(std::move(label)), m_total(total > 0 ? total : 1),
      m_active(enabled && ::isatty(STDERR_FILENO) == 1), m_start(std::chrono::steady_clock::now()),
      m_lastDraw(m_start) {}

Progress::~Progress() {
    // Unwinding (a Ctrl-C's Cancelled, an error): end the bar's line where it stood, so the
    // message that follows starts on a line of its own and no 100 % is claimed.
    if (std::uncaught_exceptions() > 0 && m_active) {
        std::lock_guard lock(m_mutex);
        if (!m_finished) {
            m_finished = true;
            std::fputc('\n', stderr);
        }
        return;
    }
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
    // "\033[K" clears the rest of the line: the final line, without the ETA, is shorter.
    std::fprintf(stderr, "\r%s\033[K%s", progressLine(m_label, f, secs, final).c_str(),
                 final ? "\n" : "");
    std::fflush(stderr);
}

std::string durationText(double seconds) {
    const long s = std::lround(std::max(0.0, seconds));
    char b[32];
    if (s < 60)
        std::snprintf(b, sizeof b, "%lds", s);
    else if (s < 3600)
        std::snprintf(b, sizeof b, "%ldm%02lds", s / 60, s % 60);
    else
        std::snprintf(b, sizeof b, "%ldh%02ldm", s / 3600, (s % 3600) / 60);
    return b;
}

std::string progressLine(const std::string& label, double fraction, double elapsedSeconds,
                         bool final) {
    const double f = std::clamp(final ? 1.0 : fraction, 0.0, 1.0);
    const int width = 30;
    const int filled = int(f * width + 0.5);
    std::string bar(size_t(filled), '#');
    bar.resize(size_t(width), '.');
    char b[256];
    std::snprintf(b, sizeof b, "%-16s [%s] %5.1f%%  %6.2fs", label.c_str(), bar.c_str(), 100.0 * f,
                  elapsedSeconds);
    std::string line = b;
    if (!final && f >= 0.01 && f < 1.0)
        line += "  ETA " + durationText(elapsedSeconds * (1.0 - f) / f);
    return line;
}

SlowStepNotice::SlowStepNotice(std::string text, bool enabled, double delaySeconds, Sink sink)
    : m_text(std::move(text)), m_sink(std::move(sink)), m_start(std::chrono::steady_clock::now()) {
    if (!m_sink && !(enabled && ::isatty(STDERR_FILENO) == 1))
        return;
    if (!(delaySeconds > 0)) { // no delay: say it now (no thread to race the step's end)
        m_printed = true;
        emit(m_text + " ...");
        return;
    }
    m_waiter = std::thread([this, delaySeconds] {
        std::unique_lock lock(m_mutex);
        const auto until =
            m_start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                          std::chrono::duration<double>(delaySeconds));
        if (m_wake.wait_until(lock, until, [this] { return m_done; }))
            return; // ended in time: nothing to say
        m_printed = true;
        emit(m_text + " ...");
    });
}

SlowStepNotice::~SlowStepNotice() {
    if (m_waiter.joinable()) {
        {
            std::lock_guard lock(m_mutex);
            m_done = true;
        }
        m_wake.notify_all();
        m_waiter.join();
    }
    if (m_printed) {
        const double secs =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count();
        char b[64];
        std::snprintf(b, sizeof b, " done (%.1f s)\n", secs);
        emit(b);
    }
}

void SlowStepNotice::emit(const std::string& s) {
    if (m_sink) {
        m_sink(s);
        return;
    }
    std::fputs(s.c_str(), stderr);
    std::fflush(stderr);
}

} // namespace dvrx
