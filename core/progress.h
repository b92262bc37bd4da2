#pragma once
/// \file progress.h
/// Progress on a terminal: a one-line bar on stderr, redrawn at most ~10 times a second, shown
/// only when enabled and stderr is a TTY (SPEC §8: not in --json/--quiet). Thread-safe.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace dvrx {

class Progress {
public:
    /// `enabled` is the caller's wish; the bar still stays silent when stderr is not a TTY.
    Progress(std::string label, int64_t total, bool enabled);
    ~Progress();
    Progress(const Progress&) = delete;
    Progress& operator=(const Progress&) = delete;

    void add(int64_t n);
    void done();
    bool active() const { return m_active; }
    /// The sum of every add() so far (also when silent).
    int64_t count() const { return m_count.load(std::memory_order_relaxed); }

    /// A progress object that never prints (for library callers and tests).
    static Progress& silent();

private:
    void draw(bool final);
    std::string m_label;
    int64_t m_total;
    bool m_active;
    std::atomic<int64_t> m_count{0};
    std::mutex m_mutex;
    std::chrono::steady_clock::time_point m_start, m_lastDraw;
    bool m_finished = false;
};

} // namespace dvrx
