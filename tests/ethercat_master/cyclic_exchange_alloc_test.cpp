// The cyclic exchange allocates nothing: every path of run_cycle (frames
// back, lost, late, foreign, wrong working counters, the probes, a fault and
// its safe state, the recovery's clear), the link's datagrams carried in the
// cyclic frame, and the cycle runner's loop. Its own executable: it replaces
// the global allocation functions.
#include <thread>

#include <gtest/gtest.h>

#include "allocation_counter.hpp"
#include "ethercat_master/fake_process_bus.hpp"
#include "gearshift/ethercat_master/cycle_runner.hpp"

namespace gearshift::ethercat::master::alloc_test {

using testing_support::CountAllocations;

using fake::ProcessBus;

TEST(CyclicExchangeAllocation, CounterSeesAnAllocation) {
  const CountAllocations counter;
  void* const p = ::operator new(sizeof(int));
  ::operator delete(p);
  EXPECT_GE(counter.count(), 1);
}

TEST(CyclicExchangeAllocation, EveryPathOfTheCycleAllocatesNothing) {
  ProcessBus bus(3);
  bus.set_all(AlState::op);
  bus.link.set_carrier(bus.exchange.get());
  std::array<std::uint8_t, kMaxFrameBytes> stray{};
  FrameBuilder builder(stray);
  builder.reset(MacAddress{0x04, 0x04, 0x04, 0x04, 0x04, 0x04});
  builder.append(Command::brd, 0x80, 0, 0x0130, 2);
  const auto stray_frame = builder.finish();
  long allocations = 0;
  BusFault latched = BusFault::none;
  {
    const CountAllocations counter;
    bus.exchange->request_supervision(true);
    for (int k = 0; k < 200; ++k) {
      bus.exchange->outputs()[0] = static_cast<std::uint8_t>(k);
      bus.exchange->run_cycle(monotonic_now_ns());
    }
    bus.transport.delay_replies(1);  // late
    bus.transport.drop_replies(1);   // lost
    bus.transport.inject_frame(stray_frame);
    bus.run(10);
    // The link's datagrams in the cyclic frame.
    for (int k = 0; k < 20; ++k) {
      bus.link.fprd<std::uint16_t>(0x1001, 0x0130);
    }
    // A slave leaving OP: probe, fault, safe state, then the clear.
    bus.chain.slaves[1].set_u16(0x0130, 0x0014);
    bus.chain.slaves[1].set_u16(0x0134, 0x001B);
    bus.run(20);
    latched = bus.exchange->fault();
    bus.exchange->request_supervision(false);
    bus.exchange->request_clear_fault();
    bus.exchange->request_statistics_reset();
    bus.run(BusDiagnostics::kSummaryCycles + 5);  // and a percentile refresh
    allocations = counter.count();
  }
  EXPECT_EQ(latched, BusFault::sm_watchdog);  // the fault path really ran
  EXPECT_EQ(allocations, 0);
}

class CountingHook final : public CycleHook {
 public:
  void on_cycle(CyclicExchange& exchange, const CycleResult& result) noexcept override {
    exchange.outputs()[1] = static_cast<std::uint8_t>(result.cycle);
    cycles.fetch_add(1);
  }
  std::atomic<int> cycles{0};
};

TEST(CyclicExchangeAllocation, TheCycleRunnersLoopAllocatesNothing) {
  ProcessBus bus(2);
  CycleRunnerSettings settings;
  settings.rate_hz = 2000;
  settings.realtime.enabled = false;
  CycleRunner runner(*bus.exchange, settings);
  CountingHook hook;
  runner.start(&hook);
  while (hook.cycles.load() < 5) {
    std::this_thread::yield();
  }
  long allocations = 0;
  {
    const CountAllocations counter;
    const int start = hook.cycles.load();
    while (hook.cycles.load() < start + 100) {
      std::this_thread::yield();
    }
    allocations = counter.count();
  }
  runner.stop();
  EXPECT_EQ(allocations, 0);
}

}  // namespace gearshift::ethercat::master::alloc_test
