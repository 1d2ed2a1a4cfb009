#include "gearshift/ethercat_master/cycle_runner.hpp"

#include <atomic>
#include <thread>

#include <gtest/gtest.h>

#include "ethercat_master/fake_process_bus.hpp"
#include "ethercat_master/thrown_by.hpp"

namespace gearshift::ethercat::master::cycle_runner_test {

using fake::ProcessBus;
using testing_support::thrown_by;

CycleRunnerSettings quiet(double rate_hz, std::uint64_t max_cycles = 0) {
  CycleRunnerSettings settings;
  settings.rate_hz = rate_hz;
  settings.max_cycles = max_cycles;
  settings.realtime.enabled = false;  // a test must not take the CPU from the rest
  return settings;
}

class EchoHook final : public CycleHook {
 public:
  void on_cycle(CyclicExchange& exchange, const CycleResult& result) noexcept override {
    // Writes the cycle number into slave 0's first output byte.
    exchange.slave_outputs(0)[0] = static_cast<std::uint8_t>(result.cycle);
    returned += result.returned ? 1 : 0;
    calls.fetch_add(1, std::memory_order_release);
  }
  int returned = 0;
  std::atomic<int> calls{0};
};

TEST(CycleRunner, RunsTheExchangeAndTheHookOncePerCycleAndRecordsEveryWakeUp) {
  ProcessBus bus;
  CycleRunner runner(*bus.exchange, quiet(2000, 40));
  EchoHook hook;
  runner.start(&hook);
  while (!runner.finished()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  runner.stop();
  EXPECT_EQ(runner.period_ns(), 500'000);
  EXPECT_EQ(runner.statistics().cycles, 40U);
  EXPECT_EQ(hook.calls.load(), 40);
  EXPECT_EQ(hook.returned, 40);
  EXPECT_EQ(runner.statistics().wakeup_latency.count(), 40U);
  EXPECT_GE(runner.statistics().wakeup_latency.min_ns(), 0);  // never woken before its deadline
  EXPECT_EQ(bus.exchange->cycles_done(), 40U);
  // The hook's output of cycle 39 went out in the 40th frame.
  EXPECT_EQ(bus.chain.slaves[0].memory[0x1100], 39);
}

TEST(CycleRunner, TheLinksTransactionsRideInTheRunningCycleFromAnotherThread) {
  ProcessBus bus;
  bus.link.set_carrier(bus.exchange.get());
  CycleRunner runner(*bus.exchange, quiet(4000));
  EchoHook hook;
  runner.start(&hook);
  for (int i = 0; i < 20; ++i) {
    const auto value = static_cast<std::uint16_t>(0x0100 + i);
    EXPECT_EQ(bus.link.fpwr<std::uint16_t>(0x1002, reg::kAlStatusCode, value), 1);
    EXPECT_EQ(bus.link.fprd<std::uint16_t>(0x1002, reg::kAlStatusCode).value, value);
  }
  runner.stop();
  EXPECT_GE(hook.calls.load(), 40);  // each transaction waited for a cycle of the runner
  EXPECT_FALSE(bus.exchange->runner_active());
  // With the runner stopped, a transaction runs a cycle itself.
  const std::uint64_t cycles = bus.exchange->cycles_done();
  EXPECT_EQ(bus.link.fprd<std::uint16_t>(0x1002, reg::kAlStatusCode).value, 0x0113);
  EXPECT_EQ(bus.exchange->cycles_done(), cycles + 1);
}

TEST(CycleRunner, DiagnosticsReachAnotherThreadWhileTheCycleRuns) {
  ProcessBus bus;
  CycleRunner runner(*bus.exchange, quiet(4000));
  runner.start();
  BusDiagnostics seen;
  std::uint64_t newest = 0;
  for (int i = 0; i < 200 && newest < 20; ++i) {
    if (bus.exchange->take_diagnostics(seen)) {
      EXPECT_GE(seen.cycles, newest);
      newest = seen.cycles;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  runner.stop();
  EXPECT_GE(newest, 20U);
  EXPECT_EQ(seen.frames_sent, seen.cycles);
}

TEST(CycleRunner, ARateOutsideTheSupportedRangeIsRefused) {
  ProcessBus bus;
  const Error error = thrown_by([&] { CycleRunner runner(*bus.exchange, quiet(9000)); });
  EXPECT_STREQ(error.what(), "cycle rate 9000 Hz outside 250..8000 Hz");
}

TEST(CycleRunner, SaysWhatItCouldNotGetOfTheRealtimeSetup) {
  ProcessBus bus;
  CycleRunnerSettings settings = quiet(1000, 5);
  settings.realtime.enabled = true;
  settings.realtime.priority = 1;  // the lowest: harmless where it is granted
  settings.realtime.lock_memory = false;
  CycleRunner runner(*bus.exchange, settings);
  runner.start();
  while (!runner.finished()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  runner.stop();
  const realtime::RealtimeReport& outcome = runner.realtime();
  // Either SCHED_FIFO was granted or a message says why not; never silence.
  EXPECT_TRUE(outcome.sched_fifo || !outcome.messages.empty());
  EXPECT_EQ(runner.statistics().cycles, 5U);
}

}  // namespace gearshift::ethercat::master::cycle_runner_test
