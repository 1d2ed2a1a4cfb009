#include "gearshift/ethercat_master/scan.hpp"

#include <gtest/gtest.h>

#include "ethercat_master/fake_slaves.hpp"
#include "ethercat_master/thrown_by.hpp"
#include "gearshift/ethercat/in_process_transport.hpp"
#include "gearshift/ethercat/registers.hpp"

namespace gearshift::ethercat::master::scan_test {

using testing_support::thrown_by;

TEST(ScanBus, ThreeSlavesGetStationAddressesByPositionAndAreInInit) {
  fake::FakeChain chain(3);
  for (auto& slave : chain.slaves) {
    slave.set_u16(reg::kAlStatus, static_cast<std::uint16_t>(AlState::preop));
    slave.memory[reg::kDcActivation] = 0x03;  // left running by an earlier master
  }
  InProcessTransport transport(chain);
  Link link(transport, "test0");
  StateMachine states(link);
  const auto slaves = scan_bus(link, states);
  ASSERT_EQ(slaves.size(), 3U);
  for (std::uint16_t i = 0; i < 3; ++i) {
    EXPECT_EQ(slaves[i].address.position, i);
    EXPECT_EQ(slaves[i].address.station, 0x1001 + i);
    EXPECT_EQ(chain.slaves[i].u16(reg::kStationAddress), 0x1001 + i);
    EXPECT_EQ(slaves[i].al.state, AlState::init);
    EXPECT_TRUE(slaves[i].esc.distributed_clocks());
    EXPECT_EQ(chain.slaves[i].memory[reg::kDcActivation], 0);
  }
}

TEST(ScanBus, OneSlaveWithoutDistributedClocksIsFoundAsSuch) {
  fake::FakeChain chain(1);
  chain.slaves[0].set_u16(reg::kFeatures, 0);
  InProcessTransport transport(chain);
  Link link(transport, "test0");
  StateMachine states(link);
  const auto slaves = scan_bus(link, states);
  ASSERT_EQ(slaves.size(), 1U);
  EXPECT_FALSE(slaves[0].esc.distributed_clocks());
}

TEST(ScanBus, AnEmptyBusIsNamedByItsInterface) {
  fake::FakeChain chain(1);
  chain.returns_frames = false;
  InProcessTransport transport(chain);
  LinkSettings settings;
  settings.reply_timeout_ns = 100'000;
  Link link(transport, "ecm0", settings);
  StateMachine states(link);
  const Error error = thrown_by([&] { scan_bus(link, states); });
  EXPECT_STREQ(error.what(), "no slave answered on ecm0");
}

TEST(ScanBus, MoreSlavesThanTheMasterDrivesAreRefused) {
  fake::FakeChain chain(kMaxSlaves + 1);
  InProcessTransport transport(chain);
  Link link(transport, "ecm0");
  StateMachine states(link);
  const Error error = thrown_by([&] { scan_bus(link, states); });
  EXPECT_STREQ(error.what(), "9 slaves answered on ecm0, more than the 8 this master drives");
}

TEST(ScanBus, ASlaveThatStaysOutOfInitIsNamedWithItsState) {
  fake::FakeChain chain(2);
  chain.slaves[1].set_u16(reg::kAlStatus, static_cast<std::uint16_t>(AlState::preop));
  chain.slaves[1].refuse[static_cast<std::uint8_t>(AlState::init)] = al_code::kUnspecified;
  InProcessTransport transport(chain);
  Link link(transport, "ecm0");
  StateMachine states(link);
  const Error error = thrown_by([&] { scan_bus(link, states); });
  EXPECT_STREQ(error.what(),
               "slave 1 (0x1002): PREOP -> INIT refused: AL status 0x0001 unspecified error");
  EXPECT_EQ(error.al_status_code(), 0x0001);
}

}  // namespace gearshift::ethercat::master::scan_test
