#include "gearshift/ethercat_master/link.hpp"

#include <array>
#include <vector>

#include <gtest/gtest.h>

#include "ethercat_master/fake_slaves.hpp"
#include "ethercat_master/thrown_by.hpp"
#include "gearshift/ethercat/in_process_transport.hpp"
#include "gearshift/ethercat/registers.hpp"

namespace gearshift::ethercat::master::link_test {

using testing_support::thrown_by;

LinkSettings quick() {
  LinkSettings settings;
  settings.reply_timeout_ns = 1'000'000;
  settings.attempts = 3;
  return settings;
}

TEST(Link, BroadcastReadCountsEverySlaveInItsWorkingCounter) {
  fake::FakeChain chain(3);
  InProcessTransport transport(chain);
  Link link(transport, "test0", quick());
  EXPECT_EQ(link.brd<std::uint16_t>(reg::kType).working_counter, 3);
  EXPECT_EQ(link.counters().replies, 1U);
}

TEST(Link, ConfiguredWriteReachesOnlyTheAddressedSlaveAndReadsBack) {
  fake::FakeChain chain(2);
  chain.slaves[0].set_u16(reg::kStationAddress, 0x1001);
  chain.slaves[1].set_u16(reg::kStationAddress, 0x1002);
  InProcessTransport transport(chain);
  Link link(transport, "test0", quick());
  EXPECT_EQ(link.fpwr<std::uint32_t>(0x1002, reg::kDcSync0CycleTime, 250'000), 1);
  EXPECT_EQ(link.fprd<std::uint32_t>(0x1002, reg::kDcSync0CycleTime).value, 250'000U);
  EXPECT_EQ(link.fprd<std::uint32_t>(0x1001, reg::kDcSync0CycleTime).value, 0U);
  EXPECT_EQ(link.read_register<std::uint32_t>(SlaveAddress{1, 0x1002}, reg::kDcSync0CycleTime),
            250'000U);
}

TEST(Link, AutoIncrementAddressesTheSlaveAtThePosition) {
  fake::FakeChain chain(3);
  InProcessTransport transport(chain);
  Link link(transport, "test0", quick());
  EXPECT_EQ(link.apwr<std::uint16_t>(2, reg::kStationAddress, 0x1003), 1);
  EXPECT_EQ(chain.slaves[2].u16(reg::kStationAddress), 0x1003);
  EXPECT_EQ(chain.slaves[0].u16(reg::kStationAddress), 0);
  EXPECT_EQ(link.aprd<std::uint16_t>(2, reg::kStationAddress).value, 0x1003);
}

TEST(Link, ALostReplyIsRetriedAndTheRetryAnswers) {
  fake::FakeChain chain(1);
  InProcessTransport transport(chain);
  Link link(transport, "test0", quick());
  transport.drop_replies(2);
  EXPECT_EQ(link.brd<std::uint16_t>(reg::kType).working_counter, 1);
  EXPECT_EQ(link.counters().frames_sent, 3U);
  EXPECT_EQ(link.counters().timeouts, 2U);
}

TEST(Link, ALateReplyOfAnEarlierAttemptIsDroppedAndCountedNotTakenForTheAnswer) {
  fake::FakeChain chain(1);
  chain.slaves[0].set_u16(reg::kStationAddress, 0x1001);
  chain.slaves[0].set_u16(reg::kAlStatusCode, 0x0011);
  InProcessTransport transport(chain);
  Link link(transport, "test0", quick());
  // The first attempt's reply is held back and arrives after the retry's.
  transport.delay_replies(1);
  EXPECT_EQ(link.fprd<std::uint16_t>(0x1001, reg::kAlStatusCode).value, 0x0011);
  EXPECT_EQ(link.counters().late, 0U);
  chain.slaves[0].set_u16(reg::kAlStatusCode, 0x001B);
  // The held reply (same command and length, the old value) comes first now:
  // the next read must drop it and wait for its own.
  EXPECT_EQ(link.fprd<std::uint16_t>(0x1001, reg::kAlStatusCode).value, 0x001B);
  EXPECT_EQ(link.counters().late, 1U);
}

TEST(Link, AForeignFrameIsDroppedAndCounted) {
  fake::FakeChain chain(1);
  InProcessTransport transport(chain);
  Link link(transport, "test0", quick());
  std::array<std::uint8_t, kMaxFrameBytes> buffer{};
  FrameBuilder builder(buffer);
  builder.reset(MacAddress{0x04, 0x04, 0x04, 0x04, 0x04, 0x04});  // another master's
  builder.append(Command::brd, 0x00, 0, reg::kType, 2);           // the index the link uses next
  const auto stray = builder.finish();
  transport.inject_frame(stray);
  EXPECT_EQ(link.brd<std::uint16_t>(reg::kType).working_counter, 1);
  EXPECT_EQ(link.counters().foreign, 1U);
}

TEST(Link, NoReplyAfterEveryAttemptThrowsNamingTheDatagramAndTheInterface) {
  fake::FakeChain chain(1);
  chain.returns_frames = false;
  InProcessTransport transport(chain);
  Link link(transport, "ecm0", quick());
  const Error error = thrown_by([&] { link.fprd<std::uint16_t>(0x1001, reg::kAlStatus); });
  EXPECT_STREQ(error.what(),
               "no reply to FPRD 0x0130 of station 0x1001 on ecm0 after 3 attempts of 1 ms");
  EXPECT_EQ(link.counters().frames_sent, 3U);
}

TEST(Link, LinkDownIsReportedAsSuchWithoutRetrying) {
  fake::FakeChain chain(1);
  InProcessTransport transport(chain);
  transport.set_link_up(false);
  Link link(transport, "ecm0", quick());
  const Error error = thrown_by([&] { link.brd<std::uint16_t>(reg::kType); });
  EXPECT_STREQ(error.what(), "link down on ecm0 (BRD 0x0000)");
}

TEST(Link, ASlaveThatDoesNotAnswerACheckedReadIsNamed) {
  fake::FakeChain chain(1);
  InProcessTransport transport(chain);
  Link link(transport, "ecm0", quick());
  const Error error = thrown_by([&] {
    link.read_register<std::uint16_t>(SlaveAddress{0, 0x1001}, reg::kAlStatus);
  });
  EXPECT_STREQ(error.what(),
               "slave 0 (0x1001): FPRD of register 0x0130 answered with working counter 0 "
               "(expected 1)");
}

TEST(Link, ATransportThatNeverAnswersMakesEveryAttemptEndAtItsDeadline) {
  fake::SilentTransport transport;
  LinkSettings settings;
  settings.reply_timeout_ns = 2'000'000;
  settings.attempts = 2;
  Link link(transport, "ecm0", settings);
  const std::int64_t start = monotonic_now_ns();
  EXPECT_THROW(link.brd<std::uint16_t>(reg::kType), Error);
  const std::int64_t elapsed = monotonic_now_ns() - start;
  EXPECT_EQ(transport.sent, 2U);
  EXPECT_GE(elapsed, 4'000'000);
  EXPECT_LE(transport.latest_deadline_ns, start + elapsed);
}

}  // namespace gearshift::ethercat::master::link_test
