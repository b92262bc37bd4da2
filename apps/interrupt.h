#pragma once
/// \file interrupt.h
/// Ctrl-C and SIGTERM for the dvrx command (docs/outputs.md, "Interrupts"): the first SIGINT or
/// SIGTERM cancels one process-wide CancelToken, which every render of the command reads
/// (RenderOptions::cancel = &interruptToken(): render, compare, crossval, probe, bench, stress)
/// and every OutputSet checks between files and before its renames. The command then throws
/// dvrx::Cancelled; the outputs it had staged are removed, the previous ones stay, and main prints
/// "interrupted" on a line of its own (after the progress bar) and exits with 128 + the signal
/// (130 for Ctrl-C, 143 for SIGTERM).

#include "core/render_harness.h"

namespace dvrx::app {

/// The token SIGINT and SIGTERM cancel; it lives as long as the process.
const CancelToken& interruptToken();

/// The signal that cancelled interruptToken() (SIGINT or SIGTERM), 0 when none did.
int interruptSignal();

/// Install the handlers; once, in main before the command runs. Each of SIGINT and SIGTERM
/// cancels interruptToken() the first time and then has its default action again
/// (SA_RESETHAND), so a second Ctrl-C ends the process at once, even mid-write (it may then
/// leave `.tmp-*` files, never a partial file under an output's name).
void installInterruptHandler();

} // namespace dvrx::app
