// Ctrl-C and SIGTERM end a run cleanly: the handler only notes the time and
// sets a flag (async-signal-safe); the driver polls it at the top of every
// cycle and trips StopRequested (zero torque first, control/drivers.hpp);
// the session then writes the fault dump and flushes the log.
#pragma once

#include <atomic>
#include <cstdint>

namespace gearshift::control {

// Installs handlers for SIGINT and SIGTERM that set `flag` (which must live
// for the rest of the process). A second signal while the flag is set
// restores the default action, so a hung run can still be killed.
void install_stop_signal_handlers(std::atomic<bool>& flag) noexcept;

// When the first stop signal arrived, on CLOCK_MONOTONIC (SteadyClock's
// time base), and which one; 0 before any. The handler reads the clock
// itself (clock_gettime is async-signal-safe), so the time from the signal
// to the zero torque it caused can be measured (docs/safety.md).
std::int64_t stop_signal_time_ns() noexcept;
int stop_signal_number() noexcept;
// "SIGINT", "SIGTERM" ("a signal" for any other number).
const char* stop_signal_name(int signal_number) noexcept;

}  // namespace gearshift::control
