#include "apps/interrupt.h"

#include <signal.h> // sigaction (POSIX)

namespace dvrx::app {

namespace {

/// Constant-initialised (CancelToken's constructor is constexpr), so it exists before main and
/// the handler never meets it unconstructed.
constinit CancelToken g_interrupt;

/// Async-signal-safe: one store to a lock-free atomic.
void onInterrupt(int) {
    g_interrupt.cancel();
}

} // namespace

const CancelToken& interruptToken() {
    return g_interrupt;
}

void installInterruptHandler() {
    struct sigaction action {};
    action.sa_handler = onInterrupt;
    sigemptyset(&action.sa_mask);
    // SA_RESTART: a read or write interrupted by the signal goes on (the command stops at its
    // next render, not with a spurious I/O error).
    action.sa_flags = SA_RESETHAND | SA_RESTART;
    sigaction(SIGINT, &action, nullptr);
}

} // namespace dvrx::app
