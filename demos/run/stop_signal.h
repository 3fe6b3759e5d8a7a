// Stopping a run cleanly: SIGINT and SIGTERM only set a flag, which the frame loop reads between
// frames, so outputs end on a whole step. A second signal of the same kind ends the process at once.
#pragma once

namespace cleave::run {

// Installs the handlers for SIGINT and SIGTERM (once per process).
void installStopHandlers();
// The signal that asked the run to stop, or 0 when none has arrived.
int stopSignal();
// "SIGINT", "SIGTERM", or "signal N".
const char* signalName(int signal);

}  // namespace cleave::run
