#include <gtest/gtest.h>

#include "gearshift/ethercat_sim/generic_slave.hpp"
#include "sim_bus.hpp"

namespace gearshift::ethercat::sim::process_data_test {

using namespace testing_support;

constexpr std::uint32_t kLogical = 0x00010000;
constexpr std::size_t kSlaveImage = 16;  // 6 output + 10 input bytes

// Two generic slaves with one logical image: slave i's outputs at
// kLogical + 16 i, its inputs right after them.
struct TwoSlaves : ::testing::Test {
  SimBus bus{generic_chain_configs(2)};

  void SetUp() override {
    bus.assign_addresses();
    for (std::size_t i = 0; i < 2; ++i) {
      bus.configure_mailboxes(i);
      ASSERT_EQ(bus.request_state(i, kPreop).first, kPreop);
      bus.configure_process_data(i, kLogical + static_cast<std::uint32_t>(kSlaveImage * i));
      ASSERT_EQ(bus.request_state(i, kSafeop).first, kSafeop);
    }
  }
  std::vector<std::uint8_t> image(std::uint16_t word0, std::uint16_t word1) const {
    std::vector<std::uint8_t> bytes(2 * kSlaveImage, 0);
    store_le16(bytes.data(), word0);
    store_le16(bytes.data() + kSlaveImage, word1);
    return bytes;
  }
  void to_op() {
    bus.lrw(kLogical, image(0, 0));
    for (std::size_t i = 0; i < 2; ++i) {
      ASSERT_EQ(bus.request_state(i, kOp).first, kOp);
    }
  }
};

TEST_F(TwoSlaves, LrwOverBothSlavesCountsThreePerSlave) {
  EXPECT_EQ(bus.lrw(kLogical, image(0, 0)).wkc, 6);
  to_op();
  EXPECT_EQ(bus.lrw(kLogical, image(1, 2)).wkc, 6);
}

TEST_F(TwoSlaves, InOpTheInputWordEchoesTheOutputWordOneCycleLater) {
  to_op();
  bus.lrw(kLogical, image(0x1234, 0xBEEF));
  const Reply reply = bus.lrw(kLogical, image(0x1234, 0xBEEF));
  EXPECT_EQ(load_le16(reply.data.data() + 6), 0x1234);
  EXPECT_EQ(load_le16(reply.data.data() + kSlaveImage + 6), 0xBEEF);
  // The cycle counter (0x6000:03) advances once per exchange.
  const std::uint32_t count = load_le32(reply.data.data() + 12);
  const Reply next = bus.lrw(kLogical, image(0x1234, 0xBEEF));
  EXPECT_EQ(load_le32(next.data.data() + 12), count + 1);
}

TEST_F(TwoSlaves, InSafeopTheOutputsAreNotAppliedSoTheEchoStaysZero) {
  bus.lrw(kLogical, image(0x1234, 0x5678));
  const Reply reply = bus.lrw(kLogical, image(0x1234, 0x5678));
  EXPECT_EQ(load_le16(reply.data.data() + 6), 0);
  EXPECT_EQ(bus.slave(0).dictionary().find(0x7000, 1)->as_unsigned(), 0U);
  EXPECT_GT(load_le32(reply.data.data() + 12), 0U);  // but the inputs are updated
}

TEST_F(TwoSlaves, LogicalReadAndWriteCountOnlyTheirDirection) {
  to_op();
  std::vector<std::uint8_t> lrd(2 * kSlaveImage, 0);
  // LRD/LWR through the same FMMUs: 1 per slave each.
  const auto read = bus.exchange(Command::lrd, static_cast<std::uint16_t>(kLogical),
                                 static_cast<std::uint16_t>(kLogical >> 16), lrd);
  EXPECT_EQ(read.wkc, 2);
  const auto write = bus.exchange(Command::lwr, static_cast<std::uint16_t>(kLogical),
                                  static_cast<std::uint16_t>(kLogical >> 16), lrd);
  EXPECT_EQ(write.wkc, 2);
}

TEST_F(TwoSlaves, AnLrwMissingTheImageCountsNothing) {
  EXPECT_EQ(bus.lrw(0x00020000, std::vector<std::uint8_t>(32, 0)).wkc, 0);
}

TEST_F(TwoSlaves, SmWatchdogExpiryInOpDropsToSafeopWithErrorAndZeroesOutputs) {
  // 2498 + 2 ticks of 40 ns = 100 us; 10 of them: 1 ms.
  bus.write16(Command::bwr, 0, reg::kWatchdogTimeSm, 10);
  to_op();
  bus.lrw(kLogical, image(0x4242, 0x4242));
  ASSERT_EQ(bus.slave(1).dictionary().find(0x7000, 1)->as_unsigned(), 0x4242U);
  bus.advance(500'000);
  EXPECT_EQ(bus.lrw(kLogical, image(0x4242, 0x4242)).wkc, 6);  // in time
  bus.advance(1'500'000);
  bus.read(Command::brd, 0, reg::kAlStatus, 2);  // the firmware sees the expiry after this frame
  const Reply late = bus.read(Command::fprd, station(1), reg::kAlStatus, 6);
  EXPECT_EQ(late.u16(0), kSafeop | kAlErrorFlag);
  EXPECT_EQ(late.u16(4), al_code::kSyncManagerWatchdog);
  EXPECT_EQ(bus.slave(1).dictionary().find(0x7000, 1)->as_unsigned(), 0U);
  EXPECT_EQ(bus.fprd16(1, reg::kWatchdogStatusSm) & 0x01, 0);
  // Both slaves missed the outputs; while the error stands their outputs
  // no longer count: 1 + 1 for the inputs.
  EXPECT_EQ(bus.fprd16(0, reg::kAlStatus), kSafeop | kAlErrorFlag);
  const std::uint32_t count = load_le32(bus.lrw(kLogical, image(0, 0)).data.data() + 12);
  const Reply held = bus.lrw(kLogical, image(0, 0));
  EXPECT_EQ(held.wkc, 2);
  EXPECT_EQ(load_le32(held.data.data() + 12), count + 1);  // the inputs still refresh
  // Acknowledge one: its outputs count again.
  EXPECT_EQ(bus.request_state(1, kSafeop | kAlErrorFlag).first, kSafeop);
  EXPECT_EQ(bus.lrw(kLogical, image(0, 0)).wkc, 4);
  EXPECT_EQ(bus.request_state(1, kOp).first, kOp);
}

TEST_F(TwoSlaves, TheWatchdogIsDisabledWithATimeOfZero) {
  bus.write16(Command::bwr, 0, reg::kWatchdogTimeSm, 0);
  to_op();
  bus.lrw(kLogical, image(1, 1));
  bus.advance(5'000'000'000);
  bus.lrw(kLogical, image(1, 1));
  EXPECT_EQ(bus.fprd16(0, reg::kAlStatus), kOp);
}

}  // namespace gearshift::ethercat::sim::process_data_test
