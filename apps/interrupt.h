#pragma once
/// \file interrupt.h
/// Ctrl-C for the dvrx command: SIGINT cancels one process-wide CancelToken, which every
/// render of the command reads (RenderOptions::cancel = &interruptToken()). The render then
/// throws dvrx::Cancelled, and main prints "dvrx: cancelled" and exits with 130 (128 + SIGINT)
/// before any output is written (outputs are written only after rendering).

#include "core/render_harness.h"

namespace dvrx::app {

/// The token SIGINT cancels; it lives as long as the process.
const CancelToken& interruptToken();

/// Install the SIGINT handler; once, in main before the command runs. The first Ctrl-C cancels
/// interruptToken() and restores the default action (SA_RESETHAND), so a second Ctrl-C ends
/// the process at once, also outside a render (reading a volume, writing a report).
void installInterruptHandler();

} // namespace dvrx::app
