#include "gearshift/control/drivers.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>

namespace gearshift::control {
namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

bool stop_requested(const std::atomic<bool>* stop, const CycleHook* hook) noexcept {
  return (stop != nullptr && stop->load(std::memory_order_relaxed)) ||
         (hook != nullptr && hook->stop_requested());
}

}  // namespace

RunStats run_simulated_time(ControlLoop& loop, std::uint64_t cycles, CycleHook* hook,
                            const std::atomic<bool>* stop) {
  RunStats stats{};
  const auto wall_start = std::chrono::steady_clock::now();
  const double rate_hz = loop.rate_hz();
  for (std::uint64_t cycle = 0; cycle < cycles; ++cycle) {
    if (stop_requested(stop, hook)) {
      loop.trip(FaultCause::StopRequested);  // zero torque before anything else
      stats.stopped_early = true;
      break;
    }
    // Time from the cycle index, not by accumulation, so it never drifts;
    // divided by the rate, not multiplied by the period (which 1 ms is not
    // exactly), so that cycle 9 at 1 kHz is 0.009 s, not 0.009000000000000001.
    const double time_s = static_cast<double>(cycle) / rate_hz;
    loop.tick(time_s);
    if (hook != nullptr) {
      hook->after_cycle(cycle, time_s);
    }
    ++stats.cycles;
    if (hook != nullptr && hook->finished()) {
      break;
    }
  }
  stats.sim_time_s = static_cast<double>(stats.cycles) / rate_hz;
  stats.wall_time_s = seconds_since(wall_start);
  return stats;
}

WallClockDriver::WallClockDriver(ControlLoop& loop, Clock& clock, CycleHook* hook,
                                 const DriverSettings& settings)
    : loop_(loop),
      clock_(clock),
      hook_(hook),
      settings_(settings),
      period_ns_(std::max<Nanoseconds>(1, std::llround(loop.period_s() * 1e9))),
      stall_limit_ns_(settings.stall_limit_s > 0.0 ? std::llround(settings.stall_limit_s * 1e9)
                                                   : 0),
      timing_(std::make_unique<CycleTiming>(period_ns_)) {}

RunStats WallClockDriver::run(std::uint64_t cycles, const std::atomic<bool>* stop) {
  RunStats stats{};
  CycleTiming& timing = *timing_;
  timing.clear();
  const Nanoseconds period_ns = period_ns_;
  const Nanoseconds start = clock_.now();
  Nanoseconds deadline = start;
  Nanoseconds previous_wake = start;
  std::uint64_t overruns_in_a_row = 0;
  // The command written at `since` has been held until `now`: past the
  // limit the loop trips (zero torque first, the cause latched).
  const auto check_stall = [&](Nanoseconds since, Nanoseconds now) noexcept {
    const Nanoseconds held = now - since;
    if (stall_limit_ns_ <= 0 || held <= stall_limit_ns_) {
      return;
    }
    loop_.trip(FaultCause::ControlStall);
    if (timing.stalls++ == 0) {
      timing.first_stall_detected_ns = now;
    }
    timing.longest_stall_ns = std::max(timing.longest_stall_ns, held);
  };
  for (std::uint64_t cycle = 0; cycle < cycles; ++cycle) {
    if (stop_requested(stop, hook_)) {
      loop_.trip(FaultCause::StopRequested);  // zero torque before anything else
      stats.stopped_at_ns = clock_.now();
      stats.stopped_early = true;
      break;
    }
    // The first cycle starts at once; every later one woke from a sleep
    // toward `deadline`.
    const Nanoseconds wake = cycle == 0 ? start : clock_.now();
    if (cycle > 0) {
      check_stall(previous_wake, wake);
      timing.wakeup_latency.record(wake - deadline);
      timing.period.record(wake - previous_wake);
    }
    previous_wake = wake;

    // Divided, not multiplied by 1e-9 (not exact): 4.645 s, not 4.6450000000000005.
    const double time_s = static_cast<double>(deadline - start) / 1e9;
    loop_.tick(time_s);
    if (hook_ != nullptr) {
      hook_->after_cycle(cycle, time_s);
    }
    ++stats.cycles;
    const Nanoseconds finished = clock_.now();
    check_stall(wake, finished);
    timing.tick_duration.record(finished - wake);
    if (hook_ != nullptr && hook_->finished()) {
      break;
    }

    deadline += period_ns;
    if (finished > deadline) {
      // Overrun: the cycle ended after its successor should have started.
      // Skip every deadline already in the past instead of running the
      // missed cycles back to back.
      const Nanoseconds missed = (finished - deadline) / period_ns + 1;
      deadline += missed * period_ns;
      ++timing.overruns;
      timing.missed_deadlines += static_cast<std::uint64_t>(missed);
      ++overruns_in_a_row;
      timing.longest_overrun_run = std::max(timing.longest_overrun_run, overruns_in_a_row);
      if (settings_.max_consecutive_overruns > 0 &&
          overruns_in_a_row == static_cast<std::uint64_t>(settings_.max_consecutive_overruns)) {
        // Zero torque now; the loop keeps writing zero while it is faulted.
        loop_.trip(FaultCause::OverrunBurst);
      }
    } else {
      overruns_in_a_row = 0;
    }
    clock_.sleep_until(deadline);
  }
  stats.overruns = timing.overruns;
  stats.missed_deadlines = timing.missed_deadlines;
  stats.sim_time_s = static_cast<double>(deadline - start) * 1e-9;
  stats.wall_time_s = static_cast<double>(clock_.now() - start) * 1e-9;
  stats.timing = summarize(timing);
  return stats;
}

}  // namespace gearshift::control
