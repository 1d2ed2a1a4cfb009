// The firmware's own say in a simulated slave (SlaveApplication): it
// refuses SDO writes and state changes the generic rules allow, and it
// refreshes its inputs between frames (a drive latching at SYNC0) so that
// the next frame reads them without a cycle in between.
#include <gtest/gtest.h>

#include "gearshift/ethercat_sim/generic_slave.hpp"
#include "gearshift/ethercat_sim/slave_application.hpp"
#include "sdo_client.hpp"
#include "sim_bus.hpp"

namespace gearshift::ethercat::sim::firmware_hooks_test {

using namespace testing_support;

constexpr std::uint32_t kLogical = 0x00010000;
constexpr std::uint32_t kRefusedValueAbort = sdo_abort::kValueOutOfRange;
constexpr std::uint16_t kRefusedSafeop = 0x0035;

// The generic slave's echo, with a firmware that refuses 0x7000:02 = 13 by
// SDO and SAFEOP while 0x7000:01 holds 0xDEAD.
class PickyFirmware final : public SlaveApplication {
 public:
  void bind(ObjectDictionary& dictionary) override {
    echo_.bind(dictionary);
    word_ = dictionary.find(0x7000, 1);
    input_value_ = dictionary.find(0x6000, 2);
  }
  void cycle(const CycleContext& context) noexcept override { echo_.cycle(context); }
  std::uint32_t check_sdo_write(SdoAddress address, std::span<const std::uint8_t> data,
                                AlState /*state*/) noexcept override {
    return address.index == 0x7000 && address.subindex == 2 && data.size() == 4 && data[0] == 13
               ? kRefusedValueAbort
               : 0;
  }
  std::uint16_t check_state_change(AlState from, AlState to) noexcept override {
    return from == AlState::preop && to == AlState::safeop && word_->as_unsigned() == 0xDEAD
               ? kRefusedSafeop
               : 0;
  }
  ObjectEntry* input_value() const noexcept { return input_value_; }

 private:
  EchoApplication echo_;
  ObjectEntry* word_ = nullptr;
  ObjectEntry* input_value_ = nullptr;
};

struct PickySlave : ::testing::Test {
  static std::vector<SlaveConfig> configs() {
    SlaveConfig config = generic_io_slave_config(0);
    config.make_application = [] { return std::make_unique<PickyFirmware>(); };
    return {config};
  }
  void SetUp() override {
    bus.assign_addresses();
    bus.configure_mailboxes(0);
    ASSERT_EQ(bus.request_state(0, kPreop).first, kPreop);
  }
  PickyFirmware& firmware() { return dynamic_cast<PickyFirmware&>(bus.slave(0).application()); }

  SimBus bus{configs()};
};

TEST_F(PickySlave, AnSdoWriteTheFirmwareRefusesAbortsWithItsCodeAndLeavesTheValue) {
  SdoClient client(bus, 0);
  EXPECT_EQ(client.download({0x7000, 2}, le_bytes(13, 4)).abort_code, kRefusedValueAbort);
  EXPECT_EQ(bus.slave(0).dictionary().find(0x7000, 2)->as_unsigned(), 0U);
  EXPECT_EQ(client.download({0x7000, 2}, le_bytes(14, 4)).abort_code, 0U);
  EXPECT_EQ(bus.slave(0).dictionary().find(0x7000, 2)->as_unsigned(), 14U);
}

TEST_F(PickySlave, AStateChangeTheFirmwareRefusesKeepsTheStateWithItsAlStatusCode) {
  bus.configure_process_data(0, kLogical);
  bus.slave(0).dictionary().find(0x7000, 1)->set_unsigned(0xDEAD);
  const auto refused = bus.request_state(0, kSafeop);
  EXPECT_EQ(refused.first, kPreop | kAlErrorFlag);
  EXPECT_EQ(refused.second, kRefusedSafeop);
  bus.slave(0).dictionary().find(0x7000, 1)->set_unsigned(0);
  EXPECT_EQ(bus.request_state(0, kSafeop | kAck).first, kSafeop);
}

TEST_F(PickySlave, InputsRefreshedBetweenFramesAreWhatTheNextFrameReads) {
  bus.configure_process_data(0, kLogical);
  ASSERT_EQ(bus.request_state(0, kSafeop).first, kSafeop);
  bus.lrw(kLogical, std::vector<std::uint8_t>(16, 0));
  firmware().input_value()->set_unsigned(0x12345678);
  // Without the refresh the frame shows what the last cycle wrote.
  const std::uint32_t before =
      load_le32(bus.lrw(kLogical, std::vector<std::uint8_t>(16, 0)).data.data() + 8);
  EXPECT_NE(before, 0x12345678U);
  firmware().input_value()->set_unsigned(0x12345678);
  bus.slave(0).refresh_inputs();
  const Reply reply = bus.lrw(kLogical, std::vector<std::uint8_t>(16, 0));
  EXPECT_EQ(load_le32(reply.data.data() + 8), 0x12345678U);
}

}  // namespace gearshift::ethercat::sim::firmware_hooks_test
