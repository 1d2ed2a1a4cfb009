#include <gtest/gtest.h>

#include "gearshift/ethercat_sim/generic_slave.hpp"
#include "sim_bus.hpp"

namespace gearshift::ethercat::sim::state_machine_test {

using namespace testing_support;

struct Slave : ::testing::Test {
  SimBus bus{generic_chain_configs(2)};
  void SetUp() override { bus.assign_addresses(); }
  void to_safeop(std::size_t position, std::uint32_t logical) {
    bus.configure_mailboxes(position);
    ASSERT_EQ(bus.request_state(position, kPreop).first, kPreop);
    bus.configure_process_data(position, logical);
    ASSERT_EQ(bus.request_state(position, kSafeop).first, kSafeop);
  }
};

TEST_F(Slave, GoesToPreopWithItsMailboxSyncManagersConfigured) {
  bus.configure_mailboxes(0);
  const auto [status, code] = bus.request_state(0, kPreop);
  EXPECT_EQ(status, kPreop);
  EXPECT_EQ(code, al_code::kNoError);
}

TEST_F(Slave, RefusesPreopWithoutMailboxSyncManagers) {
  const auto [status, code] = bus.request_state(0, kPreop);
  EXPECT_EQ(status, kInit | kAlErrorFlag);
  EXPECT_EQ(code, al_code::kInvalidMailboxConfiguration);
}

TEST_F(Slave, RefusesPreopWithAMailboxAtAnotherAddress) {
  std::vector<std::uint8_t> sms(16, 0);
  SyncManagerRecord{0x1200, 128, kSmControlMailboxWrite, 0, 1, 0}.encode(
      std::span<std::uint8_t, 8>(sms.data(), 8));
  SyncManagerRecord{0x1080, 128, kSmControlMailboxRead, 0, 1, 0}.encode(
      std::span<std::uint8_t, 8>(sms.data() + 8, 8));
  bus.exchange(Command::fpwr, station(0), sm_register(0), sms);
  EXPECT_EQ(bus.request_state(0, kPreop).second, al_code::kInvalidMailboxConfiguration);
}

TEST_F(Slave, RefusesASkippedStateWith0x0011AndKeepsItsState) {
  bus.configure_mailboxes(0);
  const auto [status, code] = bus.request_state(0, kSafeop);
  EXPECT_EQ(status, kInit | kAlErrorFlag);
  EXPECT_EQ(code, al_code::kInvalidStateChange);
  EXPECT_EQ(bus.request_state(0, kOp).second, al_code::kInvalidStateChange);
}

TEST_F(Slave, IgnoresAnUpwardRequestUntilTheErrorIsAcknowledged) {
  bus.configure_mailboxes(0);
  bus.request_state(0, kSafeop);  // refused: error flag set
  auto [status, code] = bus.request_state(0, kPreop);
  EXPECT_EQ(status, kInit | kAlErrorFlag);  // not taken without the acknowledge
  EXPECT_EQ(code, al_code::kInvalidStateChange);
  std::tie(status, code) = bus.request_state(0, kPreop | kAck);
  EXPECT_EQ(status, kPreop);
  EXPECT_EQ(code, al_code::kNoError);
}

TEST_F(Slave, AcknowledgingTheCurrentStateClearsTheErrorFlag) {
  bus.request_state(0, kOp);
  const auto [status, code] = bus.request_state(0, kInit | kAck);
  EXPECT_EQ(status, kInit);
  EXPECT_EQ(code, 0);
}

TEST_F(Slave, RefusesUnknownStatesAndBoot) {
  EXPECT_EQ(bus.request_state(0, 0x0005).second, al_code::kUnknownState);
  bus.request_state(0, kInit | kAck);
  EXPECT_EQ(bus.request_state(0, 0x0003).second, al_code::kBootstrapNotSupported);
}

TEST_F(Slave, GoesToSafeopWithProcessDataSyncManagersAndFmmusMatchingTheMapping) {
  to_safeop(0, 0x10000);
  EXPECT_EQ(bus.slave(0).outputs_layout().bytes, 6U);
  EXPECT_EQ(bus.slave(0).inputs_layout().bytes, 10U);
}

TEST_F(Slave, RefusesSafeopWhenTheOutputSyncManagerLengthDiffersFromTheMapping) {
  bus.configure_mailboxes(0);
  bus.request_state(0, kPreop);
  bus.configure_process_data(0, 0x10000);
  bus.exchange(Command::fpwr, station(0), sm_register(2) + 6, {0});  // disable to change it
  bus.write16(Command::fpwr, station(0), sm_register(2) + 2, 4);
  bus.exchange(Command::fpwr, station(0), sm_register(2) + 6, {1});
  const auto [status, code] = bus.request_state(0, kSafeop);
  EXPECT_EQ(status, kPreop | kAlErrorFlag);
  EXPECT_EQ(code, al_code::kInvalidOutputConfiguration);
}

TEST_F(Slave, RefusesSafeopWithoutAnInputFmmu) {
  bus.configure_mailboxes(0);
  bus.request_state(0, kPreop);
  bus.configure_process_data(0, 0x10000);
  bus.exchange(Command::fpwr, station(0), fmmu_register(1) + 12, {0});  // deactivate
  EXPECT_EQ(bus.request_state(0, kSafeop).second, al_code::kInvalidInputConfiguration);
}

TEST_F(Slave, RefusesOpBeforeOutputsWereReceivedInSafeop) {
  to_safeop(0, 0x10000);
  const auto [status, code] = bus.request_state(0, kOp);
  EXPECT_EQ(status, kSafeop | kAlErrorFlag);
  EXPECT_EQ(code, al_code::kNoValidOutputs);
}

TEST_F(Slave, GoesToOpAfterOneProcessDataExchange) {
  to_safeop(0, 0x10000);
  bus.lrw(0x10000, std::vector<std::uint8_t>(16, 0));
  EXPECT_EQ(bus.request_state(0, kOp).first, kOp);
}

TEST_F(Slave, StepsDownAlwaysAndToInitStopsTheMailbox) {
  to_safeop(0, 0x10000);
  EXPECT_EQ(bus.request_state(0, kInit).first, kInit);
  // In INIT a message written into SM0 is not answered.
  bus.exchange(Command::fpwr, station(0), 0x1000, std::vector<std::uint8_t>(128, 0));
  bus.read(Command::fprd, station(0), reg::kAlStatus, 2);
  EXPECT_EQ(bus.read(Command::fprd, station(0), sm_register(1) + 5, 1).data[0] & 0x08, 0);
}

}  // namespace gearshift::ethercat::sim::state_machine_test
