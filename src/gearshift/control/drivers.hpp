// Drivers run the control cycle. Both call the same ControlLoop::tick():
//  - run_simulated_time: deterministic, as fast as possible; simulated time
//    advances by exactly one period per cycle.
//  - WallClockDriver: absolute deadlines on a Clock; a cycle that ends past
//    its successor's deadline is an overrun, and the driver skips the missed
//    deadlines instead of bursting to catch up (ros2_control
//    sleep_for_periodic_cycle). It records the cycle timing (wake-up
//    latency, tick duration, period) every cycle in fixed memory, and trips
//    the loop (OverrunBurst) after too many overruns in a row, and at once
//    (ControlStall) when one command was held longer than the stall limit:
//    a thread that could not run for a while finds out the moment it runs
//    again and writes zero before anything else.
// Both end a run on a stop request at the top of a cycle, before anything
// is written, and trip the loop (StopRequested): zero torque is the first
// thing the ticking thread does after it sees the stop.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>

#include "gearshift/control/clock.hpp"
#include "gearshift/control/control_loop.hpp"
#include "gearshift/control/timing_stats.hpp"

namespace gearshift::control {

// Called after every cycle outside the tick (simulation physics, waiting for
// logger space in simulated time). Non-real-time code may live here only in
// simulated time.
class CycleHook {
 public:
  virtual ~CycleHook() = default;
  virtual void after_cycle(std::uint64_t cycle, double time_s) noexcept = 0;
  // True ends the run after this cycle, before the cycle count, as a normal
  // end (not stopped_early): e.g. once an operator that waits for the knob
  // has finished its plan.
  virtual bool finished() const noexcept { return false; }
  // True stops the run at the top of the next cycle, as the stop flag does
  // (e.g. a process-wide signal flag the session watches besides its own).
  virtual bool stop_requested() const noexcept { return false; }
};

struct RunStats {
  std::uint64_t cycles{0};
  std::uint64_t overruns{0};          // cycles that ended after the next deadline
  std::uint64_t missed_deadlines{0};  // deadlines skipped because of overruns
  double sim_time_s{0.0};
  double wall_time_s{0.0};
  bool stopped_early{false};  // the stop flag ended the run
  // Wall clock only: the clock's time when the stop's zero torque was
  // written (0: no stop).
  Nanoseconds stopped_at_ns{0};
  // Wall clock only (zero in simulated time): the figures of the driver's
  // CycleTiming at the end of the run (WallClockDriver::timing() has the
  // histograms).
  CycleTimingSummary timing{};
};

// Runs `cycles` cycles. `stop` (may be null) is polled once per cycle.
RunStats run_simulated_time(ControlLoop& loop, std::uint64_t cycles, CycleHook* hook,
                            const std::atomic<bool>* stop);

struct DriverSettings {
  // This many overruns in a row trip the loop with FaultCause::OverrunBurst
  // (zero torque, latched); the driver keeps running. 0 or less: never.
  // Assumption: 5 cycles (5 ms at 1 kHz) of a late command is the most a
  // hand-held lever should see; libfranka stops after 20 lost packets.
  int max_consecutive_overruns{5};
  // A command held longer than this trips the loop with
  // FaultCause::ControlStall: two cycle starts this far apart (checked on
  // waking, before the tick) or one cycle's work lasting this long (checked
  // right after it). 0 or less: never. Assumption: 10 ms, the same bound as
  // the device's communication timeout (control_loop.hpp); the development
  // VM's worst wake-up latency is 3-4 ms at 1 kHz (docs/realtime.md).
  double stall_limit_s{0.010};
};

class WallClockDriver {
 public:
  // Allocates the timing histograms here, never in run().
  WallClockDriver(ControlLoop& loop, Clock& clock, CycleHook* hook,
                  const DriverSettings& settings = DriverSettings{});
  RunStats run(std::uint64_t cycles, const std::atomic<bool>* stop);

  // The last run's timing (cleared when a run starts). Read it after run()
  // has returned, on a thread that joined the one that ran it.
  const CycleTiming& timing() const noexcept { return *timing_; }

 private:
  ControlLoop& loop_;
  Clock& clock_;
  CycleHook* hook_;
  DriverSettings settings_;
  Nanoseconds period_ns_;
  Nanoseconds stall_limit_ns_;
  // On the heap: about 120 KiB, too much for a pre-faulted control-thread
  // stack.
  std::unique_ptr<CycleTiming> timing_;
};

}  // namespace gearshift::control
