// Drivers run the control cycle. Both call the same ControlLoop::tick():
//  - run_simulated_time: deterministic, as fast as possible; simulated time
//    advances by exactly one period per cycle.
//  - WallClockDriver: absolute deadlines on a Clock; a cycle that ends past
//    its successor's deadline is an overrun, and the driver skips the missed
//    deadlines instead of bursting to catch up (ros2_control
//    sleep_for_periodic_cycle). It records the cycle timing (wake-up
//    latency, tick duration, period) every cycle in fixed memory, and trips
//    the loop (OverrunBurst) after too many overruns in a row.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>

#include "control/clock.hpp"
#include "control/control_loop.hpp"
#include "control/timing_stats.hpp"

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
};

struct RunStats {
  std::uint64_t cycles{0};
  std::uint64_t overruns{0};          // cycles that ended after the next deadline
  std::uint64_t missed_deadlines{0};  // deadlines skipped because of overruns
  double sim_time_s{0.0};
  double wall_time_s{0.0};
  bool stopped_early{false};  // the stop flag ended the run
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
  // On the heap: about 120 KiB, too much for a pre-faulted control-thread
  // stack.
  std::unique_ptr<CycleTiming> timing_;
};

}  // namespace gearshift::control
