#include "gearshift/ethercat_master/bus_supervisor.hpp"

#include <gtest/gtest.h>

#include "ethercat_master/fake_process_bus.hpp"
#include "gearshift/ethercat/registers.hpp"

namespace gearshift::ethercat::master::bus_supervisor_test {

using fake::ProcessBus;

// A bus in OP exchanging outputs 0x5A.., supervised.
void arm(ProcessBus& bus) {
  bus.set_all(AlState::op);
  bus.exchange->request_supervision(true);
  for (auto& byte : bus.exchange->outputs()) {
    byte = 0x5A;
  }
  bus.run(3);
  ASSERT_EQ(bus.exchange->fault(), BusFault::none);
  ASSERT_EQ(bus.chain.slaves[1].memory[0x1100], 0x5A);
}

// The supervision on the fake chain, for what the simulated slaves do not
// show as directly: a slave that stops answering while the line still works,
// a slave that reports the watchdog code at once, a longer loss limit, DC
// readings that rotate over two followers, and the arming and clearing.
// bus_fault_test.cpp runs every fault against the simulated slaves.

// Cycles from the fault's injection to the cycle that latched it (0: never
// within `limit`).
int cycles_to_detect(ProcessBus& bus, int limit = 20) {
  for (int cycle = 1; cycle <= limit; ++cycle) {
    if (bus.run(1).fault != BusFault::none) {
      return cycle;
    }
  }
  return 0;
}

// After a fault: outputs zero on the wire whatever the application writes,
// SAFEOP requested, and the fault stays until cleared.
void expect_safe_state_until_cleared(ProcessBus& bus, BusFault cause) {
  for (auto& byte : bus.exchange->outputs()) {
    EXPECT_EQ(byte, 0);
    byte = 0x77;  // the application tries again
  }
  bus.run(5);
  EXPECT_EQ(bus.exchange->fault(), cause);
  EXPECT_TRUE(bus.exchange->diagnostics().outputs_held_zero);
  for (const fake::FakeSlave& slave : bus.chain.slaves) {
    if (slave.answering) {
      EXPECT_EQ(slave.memory[0x1100], 0) << "old or new outputs reached a slave";
      EXPECT_EQ(slave.u16(reg::kAlControl) & kAlStateMask,
                static_cast<std::uint16_t>(AlState::safeop));
    }
  }
  bus.run(50);
  EXPECT_EQ(bus.exchange->fault(), cause) << "recovered without the explicit call";
}

TEST(BusSupervisor, LostFramesAreDetectedAfterTheConfiguredNumberOfCycles) {
  CyclicSettings settings;
  settings.supervision.lost_frames_limit = 4;
  ProcessBus bus(2, settings);
  arm(bus);
  bus.chain.returns_frames = false;
  EXPECT_EQ(cycles_to_detect(bus), 4);
  EXPECT_EQ(bus.exchange->fault(), BusFault::frames_lost);
  bus.chain.returns_frames = true;
  expect_safe_state_until_cleared(bus, BusFault::frames_lost);
}

TEST(BusSupervisor, OneLostFrameIsCountedButIsNoFault) {
  ProcessBus bus;
  arm(bus);
  bus.transport.drop_replies(2);
  bus.run(10);
  EXPECT_EQ(bus.exchange->fault(), BusFault::none);
  EXPECT_EQ(bus.exchange->diagnostics().frames_missed, 2U);
}

TEST(BusSupervisor, ASlaveThatStopsAnsweringIsNamedWithinTwoCycles) {
  ProcessBus bus(3);
  arm(bus);
  bus.chain.slaves[1].answering = false;
  EXPECT_EQ(cycles_to_detect(bus), 2);
  const FaultReport fault = bus.exchange->diagnostics().fault;
  EXPECT_EQ(fault.cause, BusFault::slave_lost);
  EXPECT_EQ(fault.position, 1);
  EXPECT_EQ(describe(fault).rfind("slave_lost: slave 1 (0x1002) does not answer", 0), 0U);
  expect_safe_state_until_cleared(bus, BusFault::slave_lost);
}

TEST(BusSupervisor, AnSmWatchdogIsNamedAsSuchWithinTwoCycles) {
  ProcessBus bus;
  arm(bus);
  bus.chain.slaves[1].set_u16(reg::kAlStatus,
                              static_cast<std::uint16_t>(AlState::safeop) | kAlErrorFlag);
  bus.chain.slaves[1].set_u16(reg::kAlStatusCode, al_code::kSyncManagerWatchdog);
  EXPECT_EQ(cycles_to_detect(bus), 2);
  EXPECT_EQ(bus.exchange->fault(), BusFault::sm_watchdog);
  EXPECT_EQ(bus.exchange->diagnostics().fault.position, 1);
  expect_safe_state_until_cleared(bus, BusFault::sm_watchdog);
}

TEST(BusSupervisor, DcDriftIsDetectedAfterKReadingsOfTheSameSlave) {
  ProcessBus bus(3);  // two followers of the reference: each read every other cycle
  arm(bus);
  store_le32(bus.chain.slaves[2].memory.data() + reg::kDcSystemTimeDifference,
             0x8000'0000U | 25'000U);  // -25 us
  const int cycles = cycles_to_detect(bus);
  EXPECT_GE(cycles, 5);  // 3 readings, every 2nd cycle
  EXPECT_LE(cycles, 6);
  const FaultReport fault = bus.exchange->diagnostics().fault;
  EXPECT_EQ(fault.cause, BusFault::dc_drift);
  EXPECT_EQ(fault.position, 2);
  EXPECT_EQ(fault.dc_deviation_ns, -25'000);
  EXPECT_EQ(bus.exchange->diagnostics().slaves[2].dc_deviation_ns_max, 25'000);
  expect_safe_state_until_cleared(bus, BusFault::dc_drift);
}

TEST(BusSupervisor, NothingIsLatchedWhileNotArmed) {
  ProcessBus bus;
  bus.set_all(AlState::safeop);
  bus.chain.returns_frames = false;
  bus.run(10);
  EXPECT_EQ(bus.exchange->fault(), BusFault::none);
}

TEST(BusSupervisor, TheExplicitClearEndsTheFaultWithZeroOutputs) {
  ProcessBus bus;
  arm(bus);
  bus.transport.set_link_up(false);
  bus.run(3);
  bus.transport.set_link_up(true);
  ASSERT_EQ(bus.exchange->fault(), BusFault::link_down);
  bus.exchange->request_supervision(false);
  bus.exchange->request_clear_fault();
  bus.run(1);
  EXPECT_EQ(bus.exchange->fault(), BusFault::none);
  for (const auto byte : bus.exchange->outputs()) {
    EXPECT_EQ(byte, 0);
  }
  bus.exchange->outputs()[0] = 0x11;
  bus.run(1);
  EXPECT_EQ(bus.chain.slaves[0].memory[0x1100], 0x11);  // new outputs flow again
}

}  // namespace gearshift::ethercat::master::bus_supervisor_test
