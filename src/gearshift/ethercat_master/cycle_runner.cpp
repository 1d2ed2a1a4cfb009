#include "gearshift/ethercat_master/cycle_runner.hpp"

#include <cmath>

#include <fmt/format.h>

#include "gearshift/ethercat_master/monotonic_sleep.hpp"

namespace gearshift::ethercat::master {

CycleRunner::CycleRunner(CyclicExchange& exchange, CycleRunnerSettings settings)
    : exchange_(exchange), settings_(settings) {
  if (!(settings_.rate_hz >= CycleRunnerSettings::kMinRateHz &&
        settings_.rate_hz <= CycleRunnerSettings::kMaxRateHz)) {
    throw Error(fmt::format("cycle rate {} Hz outside {}..{} Hz", settings_.rate_hz,
                            CycleRunnerSettings::kMinRateHz, CycleRunnerSettings::kMaxRateHz));
  }
  realtime::validate(settings_.realtime);
  period_ns_ = static_cast<std::int64_t>(std::llround(1e9 / settings_.rate_hz));
}

CycleRunner::~CycleRunner() { stop(); }

void CycleRunner::start(CycleHook* hook) {
  if (thread_.joinable()) {
    throw Error("the cycle thread is already running");
  }
  stop_.store(false);
  started_.store(false);
  finished_.store(false);
  statistics_ = RunnerStatistics{};
  exchange_.set_runner_active(true);
  thread_ = std::thread([this, hook] {
    realtime_ = realtime::make_current_thread_realtime(settings_.realtime);
    started_.store(true, std::memory_order_release);
    run(hook);
  });
  while (!started_.load(std::memory_order_acquire)) {
    std::this_thread::yield();
  }
}

void CycleRunner::stop() {
  if (!thread_.joinable()) {
    return;
  }
  stop_.store(true, std::memory_order_release);
  thread_.join();
  exchange_.set_runner_active(false);
}

void CycleRunner::run(CycleHook* hook) noexcept {
  std::int64_t next = monotonic_now_ns() + period_ns_;
  while (!stop_.load(std::memory_order_acquire)) {
    if (settings_.max_cycles != 0 && statistics_.cycles >= settings_.max_cycles) {
      break;
    }
    sleep_until_ns(next);
    const std::int64_t woke = monotonic_now_ns();
    statistics_.wakeup_latency.record(woke - next);
    const CycleResult result = exchange_.run_cycle(woke);
    if (hook != nullptr) {
      hook->on_cycle(exchange_, result);
    }
    const std::int64_t done = monotonic_now_ns();
    statistics_.cycle_work.record(done - woke);
    ++statistics_.cycles;
    cycles_.store(statistics_.cycles, std::memory_order_release);
    next += period_ns_;
    if (done > next) {
      ++statistics_.overruns;
      const std::int64_t missed = (done - next) / period_ns_ + 1;
      statistics_.missed_deadlines += static_cast<std::uint64_t>(missed);
      next += missed * period_ns_;
    }
  }
  finished_.store(true, std::memory_order_release);
}

}  // namespace gearshift::ethercat::master
