#include "gearshift/ethercat_master/state_machine.hpp"

#include <gtest/gtest.h>

#include "ethercat_master/fake_slaves.hpp"
#include "ethercat_master/thrown_by.hpp"
#include "gearshift/ethercat/in_process_transport.hpp"
#include "gearshift/ethercat/registers.hpp"

namespace gearshift::ethercat::master::state_machine_test {

using testing_support::thrown_by;

struct Bus {
  explicit Bus(std::size_t count) : chain(count), transport(chain), link(transport, "test0") {
    for (std::size_t i = 0; i < count; ++i) {
      chain.slaves[i].set_u16(reg::kStationAddress, static_cast<std::uint16_t>(0x1001 + i));
    }
  }
  fake::FakeChain chain;
  InProcessTransport transport;
  Link link;
};

TEST(StateMachine, AllSlavesReachTheRequestedState) {
  Bus bus(2);
  StateMachine states(bus.link);
  const std::array<SlaveAddress, 2> slaves{SlaveAddress{0, 0x1001}, SlaveAddress{1, 0x1002}};
  states.change_all(slaves, AlState::preop);
  EXPECT_EQ(states.status(slaves[0]).state, AlState::preop);
  EXPECT_EQ(states.status(slaves[1]).state, AlState::preop);
}

TEST(StateMachine, ARefusalThrowsWithTheCodeAndItsTextAndIsAcknowledged) {
  Bus bus(2);
  bus.chain.slaves[1].set_u16(reg::kAlStatus, static_cast<std::uint16_t>(AlState::preop));
  bus.chain.slaves[1].refuse[static_cast<std::uint8_t>(AlState::safeop)] =
      al_code::kInvalidOutputConfiguration;
  StateMachine states(bus.link);
  const SlaveAddress slave{1, 0x1002};
  const Error error = thrown_by([&] { states.change(slave, AlState::safeop); });
  EXPECT_STREQ(error.what(),
               "slave 1 (0x1002): PREOP -> SAFEOP refused: AL status 0x001D invalid output "
               "configuration");
  EXPECT_EQ(error.al_status_code(), 0x001D);
  // Acknowledged: AL control holds the current state with the acknowledge bit.
  EXPECT_EQ(bus.chain.slaves[1].u16(reg::kAlControl),
            static_cast<std::uint16_t>(AlState::preop) | kAlErrorFlag);
  EXPECT_FALSE(states.status(slave).error);
}

TEST(StateMachine, APendingErrorIsAcknowledgedWithTheRequest) {
  Bus bus(1);
  bus.chain.slaves[0].set_u16(reg::kAlStatus,
                              static_cast<std::uint16_t>(AlState::safeop) | kAlErrorFlag);
  bus.chain.slaves[0].set_u16(reg::kAlStatusCode, al_code::kSyncManagerWatchdog);
  StateMachine states(bus.link);
  const SlaveAddress slave{0, 0x1001};
  EXPECT_EQ(describe(states.status(slave)), "SAFEOP+ERR 0x001B sync manager watchdog");
  states.change(slave, AlState::preop);
  EXPECT_EQ(bus.chain.slaves[0].u16(reg::kAlControl),
            static_cast<std::uint16_t>(AlState::preop) | kAlErrorFlag);
  EXPECT_EQ(describe(states.status(slave)), "PREOP");
}

TEST(StateMachine, ASlaveThatNeverGetsThereTimesOutNamingItsState) {
  Bus bus(1);
  // A request the fake ignores: state 0 is not a state.
  bus.chain.slaves[0].set_u16(reg::kAlStatus, static_cast<std::uint16_t>(AlState::init));
  StateChangeSettings settings;
  settings.timeout_ns = 5'000'000;
  StateMachine states(bus.link, settings);
  const Error error = thrown_by([&] { states.change(SlaveAddress{0, 0x1001}, AlState::none); });
  EXPECT_STREQ(error.what(), "slave 0 (0x1001): INIT -> NONE timed out after 5 ms (still in INIT)");
}

}  // namespace gearshift::ethercat::master::state_machine_test
