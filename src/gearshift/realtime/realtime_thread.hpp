// Making a cycle thread real-time (the control loop's, the EtherCAT bus
// cycle's, the simulated slaves'): SCHED_FIFO at a chosen
// priority, all memory locked (mlockall MCL_CURRENT | MCL_FUTURE), optional
// CPU affinity and a pre-faulted stack, so the cycle neither waits behind
// ordinary threads nor takes a page fault. Every step is attempted; a step
// the process may not take (no CAP_SYS_NICE, no rtprio limit, a memlock
// limit, a CPU outside the cpuset) is reported in one line and the thread
// runs anyway (libfranka's RealtimeConfig::kIgnore, ros2_control's
// realtime_helpers). docs/realtime.md.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace gearshift::realtime {

struct RealtimeSettings {
  bool enabled{true};  // false: leave the thread as it is
  // SCHED_FIFO priority, 1..99 (assumption: 80, above ros2_control's 50 and
  // kernel threads' default 50 on PREEMPT_RT, below the watchdog's 99).
  int priority{80};
  int cpu{-1};  // pin to this CPU; -1: any
  bool lock_memory{true};
  // Touched once so its pages are mapped before the first cycle.
  std::size_t prefault_stack_bytes{std::size_t{256} * 1024};
};

inline constexpr int kMinRealtimePriority = 1;
inline constexpr int kMaxRealtimePriority = 99;

// InputError("--priority", ...) for a priority outside 1..99, ("--cpu", ...)
// for a CPU below -1 or not below std::thread::hardware_concurrency().
void validate(const RealtimeSettings& settings);

// What make_current_thread_realtime obtained.
struct RealtimeReport {
  bool requested{false};      // settings.enabled
  bool sched_fifo{false};     // the thread runs SCHED_FIFO ...
  int priority{0};            // ... at this priority (0: normal scheduling)
  bool memory_locked{false};  // mlockall(MCL_CURRENT | MCL_FUTURE) succeeded
  int cpu{-1};                // pinned to this CPU, -1: not pinned
  std::size_t prefaulted_stack_bytes{0};
  bool preempt_rt_kernel{false};  // /sys/kernel/realtime is 1 or uname says PREEMPT_RT
  std::string kernel;             // uname -r
  // One line per thing asked for and not obtained: what, why, the fix, and
  // what the thread does instead.
  std::vector<std::string> messages;

  // Everything that was asked for was obtained.
  bool complete() const noexcept { return messages.empty(); }
};

// Applies the settings to the calling thread (validate() first: invalid
// settings throw InputError). Missing privileges never throw: they are
// reported in `messages` and the thread keeps what it had. Call it before
// the control loop starts, not from the tick (it allocates the report).
// Memory is not locked in AddressSanitizer or ThreadSanitizer builds (their
// shadow memory cannot be locked); that is reported as well.
RealtimeReport make_current_thread_realtime(const RealtimeSettings& settings);

// Runs `body` on a new std::thread that first makes itself real-time with
// `settings` (validated here, on the calling thread). `on_started` (may be
// empty) is called on the calling thread with the report as soon as the new
// thread has set itself up, while `body` runs; the call returns once `body`
// has returned, and rethrows what `body` threw. Returns the report.
RealtimeReport run_on_realtime_thread(
    const RealtimeSettings& settings, const std::function<void()>& body,
    const std::function<void(const RealtimeReport&)>& on_started = {});

// Keeps the calling thread, and every thread it creates from now on, off
// `cpu` (its affinity mask without that CPU), so the control thread pinned
// there (RealtimeSettings::cpu) runs alone on it: the live session's HTTP,
// pump and main threads then never share its core or its cache. Returns
// false, and changes nothing, when there is no other CPU to run on or the
// mask cannot be set. Call it before the other threads start.
bool keep_current_thread_off_cpu(int cpu);

// One line for people: "SCHED_FIFO priority 80, memory locked, CPU 1, stack
// pre-faulted (256 KiB)" or "normal scheduling, memory not locked, ...".
std::string describe(const RealtimeReport& report);

}  // namespace gearshift::realtime
