#pragma once
/// \file progress.h
/// Progress on a terminal: a one-line bar on stderr, redrawn at most ~10 times a second, shown
/// only when enabled and stderr is a TTY (SPEC §8: not in --json/--quiet). Thread-safe.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

namespace dvrx {

/// One progress line as Progress draws it, without the leading "\r": the label, a bar of 30
/// characters for `fraction` ∈ [0, 1], the percentage, the seconds so far and — while not final
/// and once 1 % of the work is done — the time left at the rate so far,
/// `elapsed·(1 − fraction)/fraction`, as "ETA 12s" (seconds below a minute, "3m05s" below an
/// hour, "2h07m" above).
std::string progressLine(const std::string& label, double fraction, double elapsedSeconds,
                         bool final);

/// "12s", "3m05s", "2h07m": a duration in seconds (rounded) as progress lines show it.
std::string durationText(double seconds);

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

/// A note on stderr for a step that turns out slow: if the step is still running after
/// `delaySeconds`, "<text> ..." is printed, and when it ends (the destructor) " done (1.2 s)"
/// follows on that line; a step that ends sooner prints nothing. Only when `enabled` and stderr
/// is a TTY (SPEC §8) — or always, with a `sink` (tests), which then receives both texts. A
/// delay ≤ 0 prints "<text> ..." at once.
/// Used for loading a volume (`dvrx render`, `info`, ...).
class SlowStepNotice {
public:
    using Sink = std::function<void(const std::string&)>;
    SlowStepNotice(std::string text, bool enabled, double delaySeconds = 0.5, Sink sink = {});
    ~SlowStepNotice();
    SlowStepNotice(const SlowStepNotice&) = delete;
    SlowStepNotice& operator=(const SlowStepNotice&) = delete;

private:
    void emit(const std::string& s);
    std::string m_text;
    Sink m_sink;
    std::mutex m_mutex;
    std::condition_variable m_wake;
    bool m_done = false, m_printed = false;
    std::chrono::steady_clock::time_point m_start;
    std::thread m_waiter;
};

} // namespace dvrx
