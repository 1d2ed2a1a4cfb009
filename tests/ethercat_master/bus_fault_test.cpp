// Every bus fault against the simulated slaves: detected within its stated
// number of cycles (bus_supervisor.hpp), the safe state (zero outputs, every
// answering slave sent to SAFEOP), no recovery without the explicit call,
// and Master::recover() back to OP with zero outputs.
#include <functional>
#include <thread>

#include <gtest/gtest.h>

#include "ethercat_master/sim_master_bus.hpp"
#include "gearshift/ethercat/wire.hpp"

namespace gearshift::ethercat::master::bus_fault_test {

using sim_bus::SimMasterBus;

// A bus of `count` slaves in OP whose outputs echo 0x5A5A (slave 1's
// output word comes back as its input word).
struct FaultBench {
  explicit FaultBench(std::size_t count = 2, BusConfig config = SimMasterBus::quick_config())
      : bus(count) {
    bus.bring_up(AlState::op, std::move(config));
    write_output_word(0x5A5A);
    bus.cycles(3);
    EXPECT_EQ(echoed_word(), 0x5A5A);
  }
  CyclicExchange& exchange() { return bus.master.cyclic(); }
  void write_output_word(std::uint16_t value) {
    const auto at = exchange().layout().slaves[1].find_output(0x7000, 1);
    store_le16(exchange().slave_outputs(1).data() + at->byte_offset, value);
  }
  std::uint16_t echoed_word() {
    const auto at = exchange().layout().slaves[1].find_input(0x6000, 1);
    return load_le16(exchange().slave_inputs(1).data() + at->byte_offset);
  }
  // Cycles until the fault is latched (0: not within `limit`).
  int cycles_to_detect(int limit = 50) {
    for (int cycle = 1; cycle <= limit; ++cycle) {
      if (bus.cycle().fault != BusFault::none) {
        return cycle;
      }
    }
    return 0;
  }
  // The safe state, and no way out of it but recover().
  void expect_safe_state(BusFault cause) {
    write_output_word(0x7777);  // the application tries again: must not go out
    bus.cycles(5);
    for (const auto byte : exchange().outputs()) {
      EXPECT_EQ(byte, 0);
    }
    for (std::size_t i = 0; i < bus.chain.live_slaves(); ++i) {
      EXPECT_NE(bus.chain.slave(i).state(), AlState::op) << "slave " << i << " still in OP";
    }
    bus.cycles(50);
    EXPECT_EQ(exchange().fault(), cause) << "the fault went away without recover()";
  }
  // recover(): OP again, outputs zero until the application writes.
  void expect_recovery() {
    const BringUpReport report = bus.master.recover();
    EXPECT_EQ(report.reached, AlState::op);
    EXPECT_EQ(exchange().fault(), BusFault::none);
    for (const auto byte : exchange().outputs()) {
      EXPECT_EQ(byte, 0);
    }
    bus.cycles(3);
    EXPECT_EQ(echoed_word(), 0);
    for (std::size_t i = 0; i < bus.chain.size(); ++i) {
      EXPECT_EQ(bus.chain.slave(i).state(), AlState::op);
    }
    write_output_word(0x1234);
    bus.cycles(3);
    EXPECT_EQ(echoed_word(), 0x1234);
    EXPECT_EQ(exchange().fault(), BusFault::none);
  }
  SimMasterBus bus;
};

TEST(BusFault, LinkDownIsDetectedInOneCycleAndRecovered) {
  FaultBench bench;
  bench.bus.transport.set_link_up(false);
  EXPECT_EQ(bench.cycles_to_detect(), 1);
  EXPECT_EQ(bench.exchange().fault(), BusFault::link_down);
  bench.bus.transport.set_link_up(true);  // the slaves can be reached for the safe state
  bench.expect_safe_state(BusFault::link_down);
  bench.bus.transport.set_link_up(false);
  EXPECT_THROW(bench.bus.master.recover(), Error);  // still down: stays latched
  EXPECT_EQ(bench.exchange().fault(), BusFault::link_down);
  bench.bus.transport.set_link_up(true);
  bench.expect_recovery();
}

TEST(BusFault, ABrokenLineIsDetectedAfterThreeLostFrames) {
  FaultBench bench;
  bench.bus.chain.set_broken(true);
  EXPECT_EQ(bench.cycles_to_detect(), 3);
  EXPECT_EQ(bench.exchange().fault(), BusFault::frames_lost);
  bench.bus.chain.set_broken(false);
  bench.expect_safe_state(BusFault::frames_lost);
  bench.expect_recovery();
}

TEST(BusFault, ASlaveThatStopsAnsweringIsNamedWithinTwoCycles) {
  FaultBench bench(3);
  bench.bus.chain.power_off(2);
  EXPECT_EQ(bench.cycles_to_detect(), 2);
  const FaultReport fault = bench.exchange().diagnostics().fault;
  EXPECT_EQ(fault.cause, BusFault::slave_lost);
  EXPECT_EQ(fault.position, 2);
  EXPECT_EQ(describe(fault).rfind("slave_lost: slave 2 (0x1003) does not answer", 0), 0U);
  bench.expect_safe_state(BusFault::slave_lost);
  EXPECT_THROW(bench.bus.master.recover(), Error);  // still without power
  EXPECT_EQ(bench.exchange().fault(), BusFault::slave_lost);
}

TEST(BusFault, ASlaveBackFromAPowerCycleIsScannedAgainAndTheBusRecovered) {
  FaultBench bench(3);
  bench.bus.chain.power_off(2);
  EXPECT_EQ(bench.cycles_to_detect(), 2);
  bench.bus.chain.power_on(2);  // back in INIT, without its station address
  bench.bus.cycles(5);
  EXPECT_EQ(bench.exchange().fault(), BusFault::slave_lost);
  const BringUpReport report = bench.bus.master.recover();
  ASSERT_GE(report.steps.size(), 2U);
  EXPECT_EQ(report.steps[1].name, "scan again");
  bench.expect_recovery();
}

TEST(BusFault, AWrongWorkingCounterIsDetectedAfterThreeCycles) {
  FaultBench bench;
  bench.bus.chain.add_working_counter_error(-1, Command::lrw);
  EXPECT_EQ(bench.cycles_to_detect(), 3);
  const FaultReport fault = bench.exchange().diagnostics().fault;
  EXPECT_EQ(fault.cause, BusFault::working_counter);
  EXPECT_EQ(fault.working_counter, 5);
  EXPECT_EQ(fault.expected_working_counter, 6);
  EXPECT_EQ(describe(fault).rfind("working_counter: process data working counter 5, expected 6", 0),
            0U);
  bench.bus.chain.clear_working_counter_error();
  bench.expect_safe_state(BusFault::working_counter);
  bench.expect_recovery();
}

TEST(BusFault, ASlaveLeavingOpIsNamedWithItsAlCodeWithinTwoCycles) {
  FaultBench bench;
  bench.bus.chain.slave(0).esc().set_al_status(AlState::safeop, true, al_code::kSyncError);
  EXPECT_EQ(bench.cycles_to_detect(), 2);
  const FaultReport fault = bench.exchange().diagnostics().fault;
  EXPECT_EQ(fault.cause, BusFault::slave_state);
  EXPECT_EQ(fault.position, 0);
  EXPECT_EQ(fault.al_status_code, 0x001A);
  EXPECT_EQ(describe(fault).rfind(
                "slave_state: slave 0 (0x1001) in SAFEOP+ERR 0x001A synchronization error", 0),
            0U);
  bench.expect_safe_state(BusFault::slave_state);
  bench.expect_recovery();
}

TEST(BusFault, AnExpiredSmWatchdogIsNamedWithinTwoCyclesOfTheSlavesReport) {
  BusConfig config = SimMasterBus::quick_config();
  config.slaves.resize(2);
  config.slaves[1].sm_watchdog_100us = 100;  // 10 ms: well above a stall of the test machine
  FaultBench bench(2, config);
  bench.bus.chain.slave(1).freeze_watchdog(true);  // process data no longer retriggers it
  int left_op = 0;
  int detected = 0;
  for (int cycle = 1; cycle <= 2000 && detected == 0; ++cycle) {
    std::this_thread::sleep_for(std::chrono::microseconds(100));
    const CycleResult result = bench.bus.cycle();
    if (left_op == 0 && bench.bus.chain.slave(1).state() != AlState::op) {
      left_op = cycle;
    }
    if (result.fault != BusFault::none) {
      detected = cycle;
    }
  }
  ASSERT_GT(left_op, 0);
  EXPECT_LE(detected - left_op, 2);
  const FaultReport fault = bench.exchange().diagnostics().fault;
  EXPECT_EQ(fault.cause, BusFault::sm_watchdog);
  EXPECT_EQ(fault.position, 1);
  EXPECT_EQ(fault.al_status_code, 0x001B);
  bench.bus.chain.slave(1).freeze_watchdog(false);
  bench.expect_safe_state(BusFault::sm_watchdog);
  bench.expect_recovery();
}

TEST(BusFault, DcDriftBeyondTheBoundIsDetectedAfterThreeReadings) {
  FaultBench bench;
  bench.bus.chain.slave(1).esc().dc().step(30'000);  // the slave's clock jumps 30 us
  int above = 0;
  int detected = 0;
  for (int cycle = 1; cycle <= 50 && detected == 0; ++cycle) {
    const CycleResult result = bench.bus.cycle();
    if (above == 0 && std::llabs(bench.exchange().diagnostics().slaves[1].dc_deviation_ns) >
                          bench.bus.master.config().supervision.dc_drift_bound_ns) {
      above = cycle;
    }
    if (result.fault != BusFault::none) {
      detected = cycle;
    }
  }
  ASSERT_GT(above, 0);
  EXPECT_EQ(detected - above + 1, 3);  // 3 readings of the one follower, one per cycle
  const FaultReport fault = bench.exchange().diagnostics().fault;
  EXPECT_EQ(fault.cause, BusFault::dc_drift);
  EXPECT_EQ(fault.position, 1);
  EXPECT_GT(std::llabs(fault.dc_deviation_ns), 10'000);
  bench.expect_safe_state(BusFault::dc_drift);
  bench.expect_recovery();
}

}  // namespace gearshift::ethercat::master::bus_fault_test
