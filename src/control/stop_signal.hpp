// Ctrl-C and SIGTERM end a run cleanly (issue 6): the handler only sets a
// flag (async-signal-safe); the driver polls it once per cycle, the session
// then trips StopRequested (zero torque first), writes the fault dump and
// flushes the log.
#pragma once

#include <atomic>

namespace gearshift::control {

// Installs handlers for SIGINT and SIGTERM that set `flag` (which must live
// for the rest of the process). A second signal while the flag is set
// restores the default action, so a hung run can still be killed.
void install_stop_signal_handlers(std::atomic<bool>& flag) noexcept;

// The signal that set the flag (SIGINT or SIGTERM), 0 before one came.
int received_stop_signal() noexcept;

}  // namespace gearshift::control
