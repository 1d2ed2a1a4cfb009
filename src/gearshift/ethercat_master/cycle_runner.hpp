// The cycle thread: runs the cyclic exchange at a fixed rate (250 Hz to
// 8 kHz) on absolute deadlines (clock_nanosleep TIMER_ABSTIME on
// CLOCK_MONOTONIC), then the application's per-cycle hook, and records how
// late each wake-up was (the figure cyclictest measures for the machine).
// A cycle that ends after the next deadline is an overrun: the deadlines
// already past are skipped, not run back to back.
//
// The thread asks for SCHED_FIFO and locks memory (mlockall) when the
// process may (CAP_SYS_NICE or an rtprio limit; CAP_IPC_LOCK or a memlock
// limit); what it could not get is said in realtime().messages and it runs
// with normal scheduling and unlocked memory instead. Memory is not locked
// in sanitizer builds (their shadow memory cannot be).
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "gearshift/ethercat_master/cyclic_exchange.hpp"
#include "gearshift/ethercat_master/duration_histogram.hpp"
#include "gearshift/realtime/realtime_thread.hpp"

namespace gearshift::ethercat::master {

// The application's part of every cycle, called on the cycle thread right
// after the exchange (fresh inputs, outputs for the next frame). It must
// keep the real-time rules: no allocation, no lock, no I/O, bounded.
class CycleHook {
 public:
  virtual ~CycleHook() = default;
  virtual void on_cycle(CyclicExchange& exchange, const CycleResult& result) noexcept = 0;
};

struct CycleRunnerSettings {
  static constexpr double kMinRateHz = 250.0;
  static constexpr double kMaxRateHz = 8000.0;

  double rate_hz = 1000.0;
  // SCHED_FIFO 80 and locked memory by default (realtime/realtime_thread.hpp).
  realtime::RealtimeSettings realtime{};
  std::uint64_t max_cycles = 0;  // stop by itself after this many; 0: until stop()
};

struct RunnerStatistics {
  std::uint64_t cycles = 0;
  std::uint64_t overruns = 0;          // cycles that ended after the next deadline
  std::uint64_t missed_deadlines = 0;  // deadlines skipped because of overruns
  DurationHistogram wakeup_latency{};  // wake-up minus deadline, 500 ns bins
  DurationHistogram cycle_work{};      // exchange and hook
};

class CycleRunner {
 public:
  // Throws Error for a rate outside 250..8000 Hz, InputError for real-time
  // settings out of range (realtime::validate).
  CycleRunner(CyclicExchange& exchange, CycleRunnerSettings settings);
  ~CycleRunner();
  CycleRunner(const CycleRunner&) = delete;
  CycleRunner& operator=(const CycleRunner&) = delete;

  // Starts the thread and returns once it has set itself up. `hook` may be
  // null; it must outlive the run. Call start and stop from the thread that
  // makes the master's non-cyclic calls.
  void start(CycleHook* hook = nullptr);
  // Asks the thread to stop after its current cycle and joins it.
  void stop();
  bool running() const noexcept { return thread_.joinable(); }
  // The thread ended by itself (max_cycles reached).
  bool finished() const noexcept { return finished_.load(std::memory_order_acquire); }

  std::int64_t period_ns() const noexcept { return period_ns_; }
  const realtime::RealtimeReport& realtime() const noexcept { return realtime_; }
  // Read after stop().
  const RunnerStatistics& statistics() const noexcept { return statistics_; }
  std::uint64_t cycles() const noexcept { return cycles_.load(std::memory_order_acquire); }

 private:
  void run(CycleHook* hook) noexcept;

  CyclicExchange& exchange_;
  CycleRunnerSettings settings_;
  std::int64_t period_ns_ = 0;
  realtime::RealtimeReport realtime_{};
  RunnerStatistics statistics_{};
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> started_{false};
  std::atomic<bool> finished_{false};
  std::atomic<std::uint64_t> cycles_{0};
};

}  // namespace gearshift::ethercat::master
