#include "apps/interrupt.h"

#include <atomic>
#include <signal.h> // sigaction (POSIX)

namespace dvrx::app {

namespace {

/// Constant-initialised (CancelToken's constructor is constexpr), so it exists before main and
/// the handler never meets it unconstructed.
constinit CancelToken g_interrupt;
constinit std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free);

/// Async-signal-safe: stores to lock-free atomics only.
void onInterrupt(int signal) {
    int none = 0;
    g_signal.compare_exchange_strong(none, signal, std::memory_order_relaxed);
    g_interrupt.cancel();
}

} // namespace

const CancelToken& interruptToken() {
    return g_interrupt;
}

int interruptSignal() {
    return g_signal.load(std::memory_order_relaxed);
}

void installInterruptHandler() {
    struct sigaction action {};
    action.sa_handler = onInterrupt;
    sigemptyset(&action.sa_mask);
    // SA_RESTART: a read or write interrupted by the signal goes on (the command stops at its
    // next check, not with a spurious I/O error).
    action.sa_flags = SA_RESETHAND | SA_RESTART;
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
}

} // namespace dvrx::app
