#include "gearshift/ethercat_sim/fault_injection.hpp"

#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/ethercat/sii.hpp"
#include "gearshift/ethercat_sim/generic_slave.hpp"
#include "sdo_client.hpp"
#include "sim_bus.hpp"

namespace gearshift::ethercat::sim::fault_injection_test {

using namespace testing_support;

constexpr std::uint32_t kLogical = 0x10000;

std::string parse_error(const std::string& text) {
  try {
    parse_fault_spec(text, "--inject");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// ----- the spec parser

TEST(FaultSpecParser, ReadsKindKeysAndTime) {
  const FaultSpec spec = parse_fault_spec("refuse:slave=1,from=safeop,to=op,code=0x001D@2.5", "x");
  EXPECT_EQ(spec.kind, FaultKind::refuse_state);
  EXPECT_EQ(spec.slave, 1U);
  EXPECT_EQ(spec.from, AlState::safeop);
  EXPECT_EQ(spec.to, AlState::op);
  EXPECT_EQ(spec.code, 0x001DU);
  ASSERT_TRUE(spec.at_s.has_value());
  EXPECT_DOUBLE_EQ(*spec.at_s, 2.5);
  const FaultSpec wkc = parse_fault_spec("wkc:delta=-2,command=lrw,frames=3", "x");
  EXPECT_EQ(wkc.wkc_delta, -2);
  EXPECT_EQ(wkc.command, Command::lrw);
  EXPECT_EQ(wkc.frames, 3U);
  EXPECT_FALSE(wkc.at_s.has_value());
  EXPECT_EQ(parse_fault_spec("break-chain", "x").kind, FaultKind::break_chain);
  EXPECT_DOUBLE_EQ(parse_fault_spec("drift:slave=0,ppm=-120.5", "x").ppm, -120.5);
  EXPECT_EQ(parse_fault_spec("clock-step:slave=0,ns=-50000", "x").step_ns, -50000);
  EXPECT_EQ(parse_fault_spec("sdo-abort:slave=0,index=0x1C12,code=0x06010002", "x").code,
            0x06010002U);
}

TEST(FaultSpecParser, ErrorsAreOneLineNamingTheSpecAndWhatWasExpected) {
  EXPECT_EQ(parse_error("melt:slave=1"),
            "--inject: fault 'melt:slave=1': unknown kind 'melt' (expected one of power-off, "
            "power-on, break-chain, mend-chain, wkc, refuse, sdo-abort, clock-step, drift, "
            "freeze-watchdog, emergency, corrupt-sii)");
  EXPECT_EQ(parse_error("power-off"), "--inject: fault 'power-off': power-off needs slave=...");
  EXPECT_EQ(parse_error("power-off:slave=x"),
            "--inject: fault 'power-off:slave=x': slave must be a whole number from 0 to 65535 "
            "(decimal or 0x-hex), got 'x'");
  EXPECT_EQ(parse_error("power-off:slave=1,ppm=3"),
            "--inject: fault 'power-off:slave=1,ppm=3': power-off takes keys slave, got 'ppm'");
  EXPECT_EQ(parse_error("drift:slave=1,ppm=20000"),
            "--inject: fault 'drift:slave=1,ppm=20000': ppm must be a number within +-10000, got "
            "'20000'");
  EXPECT_EQ(parse_error("refuse:slave=0,from=run,to=op,code=1"),
            "--inject: fault 'refuse:slave=0,from=run,to=op,code=1': from must be init, preop, "
            "safeop, op or boot, got 'run'");
  EXPECT_EQ(parse_error("power-off:slave=1@-1"),
            "--inject: fault 'power-off:slave=1@-1': the time after @ must be seconds >= 0");
  EXPECT_EQ(parse_error("wkc:delta"),
            "--inject: fault 'wkc:delta': expected key=value, got 'delta'");
  EXPECT_EQ(parse_error("power-off:slave=1,slave=2"),
            "--inject: fault 'power-off:slave=1,slave=2': key 'slave' given twice");
  EXPECT_EQ(parse_error(""), "--inject: fault '': empty; expected KIND[:key=value,...][@SECONDS]");
}

TEST(FaultSpecParser, ASlaveBeyondTheChainIsRefused) {
  const FaultSpec spec = parse_fault_spec("power-off:slave=2", "x");
  EXPECT_NO_THROW(check_fault_spec(spec, 3, "--inject"));
  try {
    check_fault_spec(spec, 2, "--inject");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "--inject: fault names slave 2, but the chain has 2 (positions 0 to 1)");
  }
  EXPECT_NO_THROW(check_fault_spec(parse_fault_spec("break-chain", "x"), 0, "--inject"));
}

TEST(FaultSpecParser, DescribesTheFault) {
  EXPECT_EQ(describe_fault(parse_fault_spec("power-off:slave=1@2", "x")),
            "slave 1 loses power at 2.000000 s");
  EXPECT_EQ(describe_fault(parse_fault_spec("refuse:slave=0,from=preop,to=safeop,code=0x1d", "x")),
            "slave 0 refuses PREOP -> SAFEOP with AL status code 0x001D (invalid output "
            "configuration)");
}

// ----- the faults on a chain in OP

struct ThreeInOp : ::testing::Test {
  SimBus bus{generic_chain_configs(3)};

  void SetUp() override {
    bus.assign_addresses();
    for (std::size_t i = 0; i < 3; ++i) {
      bus.configure_mailboxes(i);
      ASSERT_EQ(bus.request_state(i, kPreop).first, kPreop);
      bus.configure_process_data(i, kLogical + static_cast<std::uint32_t>(16 * i));
      ASSERT_EQ(bus.request_state(i, kSafeop).first, kSafeop);
    }
    lrw();
    for (std::size_t i = 0; i < 3; ++i) {
      ASSERT_EQ(bus.request_state(i, kOp).first, kOp);
    }
  }
  Reply lrw() { return bus.lrw(kLogical, std::vector<std::uint8_t>(48, 0)); }
  void inject(const std::string& text) { apply_fault(bus.chain(), parse_fault_spec(text, "test")); }
};

TEST_F(ThreeInOp, APoweredOffSlaveAndThoseBehindItStopAnsweringButTheFrameReturns) {
  EXPECT_EQ(lrw().wkc, 9);
  inject("power-off:slave=1");
  const Reply reply = lrw();
  ASSERT_TRUE(reply.returned);
  EXPECT_EQ(reply.wkc, 3);
  EXPECT_EQ(bus.read(Command::brd, 0, reg::kType, 1).wkc, 1);
  // Slave 0 lost the link on port 1 (DL status bit 5), its loop closed (bit 10).
  const std::uint16_t dl = bus.fprd16(0, reg::kDlStatus);
  EXPECT_EQ(dl & 0x0020, 0);
  EXPECT_NE(dl & 0x0400, 0);
  inject("power-on:slave=1");
  EXPECT_EQ(bus.read(Command::brd, 0, reg::kType, 1).wkc, 3);
  EXPECT_EQ(bus.read(Command::aprd, auto_increment_address(1), reg::kAlStatus, 2).u16(), 0x0001);
}

TEST_F(ThreeInOp, WithTheFirstSlavePoweredOffNothingComesBack) {
  inject("power-off:slave=0");
  EXPECT_FALSE(lrw().returned);
}

TEST_F(ThreeInOp, ABrokenChainLosesEveryFrameUntilMended) {
  inject("break-chain");
  EXPECT_FALSE(lrw().returned);
  EXPECT_FALSE(bus.read(Command::brd, 0, reg::kType, 1).returned);
  inject("mend-chain");
  EXPECT_EQ(lrw().wkc, 9);
}

TEST_F(ThreeInOp, AWorkingCounterErrorChangesOnlyTheNamedCommandForItsFrames) {
  inject("wkc:delta=-1,command=lrw,frames=2");
  EXPECT_EQ(bus.read(Command::brd, 0, reg::kType, 1).wkc, 3);  // not an LRW: counts a frame
  EXPECT_EQ(lrw().wkc, 8);
  EXPECT_EQ(lrw().wkc, 9);
}

TEST_F(ThreeInOp, ARefusedTransitionAnswersWithTheInjectedCode) {
  inject("refuse:slave=2,from=safeop,to=op,code=0x001D");
  EXPECT_EQ(bus.request_state(2, kSafeop).first, kSafeop);
  lrw();
  const auto [status, code] = bus.request_state(2, kOp);
  EXPECT_EQ(status, kSafeop | kAlErrorFlag);
  EXPECT_EQ(code, al_code::kInvalidOutputConfiguration);
}

TEST_F(ThreeInOp, AnInjectedSdoAbortAnswersThatIndex) {
  inject("sdo-abort:slave=1,index=0x1018,code=0x08000020");
  SdoClient client(bus, 1);
  EXPECT_EQ(client.upload({0x1018, 1}).abort_code, 0x08000020U);
}

TEST_F(ThreeInOp, AFrozenWatchdogExpiresThoughOutputsKeepComing) {
  bus.write16(Command::bwr, 0, reg::kWatchdogTimeSm, 10);  // 1 ms
  lrw();
  inject("freeze-watchdog:slave=0");
  for (int k = 0; k < 5; ++k) {
    bus.advance(500'000);
    lrw();
  }
  EXPECT_EQ(bus.fprd16(0, reg::kAlStatus), kSafeop | kAlErrorFlag);
  EXPECT_EQ(bus.fprd16(0, reg::kAlStatusCode), al_code::kSyncManagerWatchdog);
  EXPECT_EQ(bus.fprd16(1, reg::kAlStatus), kOp);
  EXPECT_EQ(lrw().wkc, 7);  // slave 0 counts its inputs only
}

TEST_F(ThreeInOp, AnEmergencyFaultQueuesAnEmergency) {
  inject("emergency:slave=1,code=0x8110,register=0x11");
  bus.read(Command::brd, 0, reg::kType, 1);
  SdoClient client(bus, 1);
  const auto message = client.receive();
  ASSERT_TRUE(message.has_value());
  Emergency emergency;
  ASSERT_EQ(decode_emergency(*message, emergency), MailboxError::none);
  EXPECT_EQ(emergency.error_code, 0x8110);
}

// A clock that jumps: the loop follows at its bound only.
TEST(ClockFaults, AStepOfFiftyMicrosecondsShowsInTheDifferenceAndIsFollowedSlowly) {
  auto configs = generic_chain_configs(2);
  for (auto& config : configs) {
    config.esc.drift_ppm = 0.0;  // the step alone
  }
  SimBus bus(std::move(configs));
  bus.assign_addresses();
  // Offsets as a master would set them (slave 1 one hop behind).
  bus.exchange(Command::bwr, 0, reg::kDcReceiveTimePort0, {0, 0, 0, 0});
  const std::uint64_t t0 = bus.read(Command::fprd, station(0), reg::kDcReceiveTimeUnit, 8).u64();
  const std::uint64_t t1 = bus.read(Command::fprd, station(1), reg::kDcReceiveTimeUnit, 8).u64();
  bus.exchange(Command::fpwr, station(1), reg::kDcSystemTimeOffset, le_bytes(t0 + 500 - t1, 8));
  bus.exchange(Command::fpwr, station(1), reg::kDcSystemTimeDelay, le_bytes(500, 4));
  const auto run = [&](int cycles) {
    for (int k = 0; k < cycles; ++k) {
      bus.advance(1'000'000);
      bus.read(Command::frmw, station(0), reg::kDcSystemTime, 8);
    }
    return bus.read(Command::fprd, station(1), reg::kDcSystemTimeDifference, 4).u32();
  };
  EXPECT_LT(run(20) & 0x7FFFFFFF, 100U);
  apply_fault(bus.chain(), parse_fault_spec("clock-step:slave=1,ns=50000", "test"));
  const std::uint32_t after = run(20);
  EXPECT_EQ(after & 0x80000000U, 0U);      // ahead of the reference
  EXPECT_GT(after & 0x7FFFFFFF, 40'000U);  // 20 ms at 244 ppm make up only ~5 us
}

}  // namespace gearshift::ethercat::sim::fault_injection_test

namespace gearshift::ethercat::sim::fault_injection_test {

TEST(SiiFaults, ACorruptedSiiNoLongerPassesTheChecksumCheckWhileTheOtherSlaveStillDoes) {
  SlaveChain chain(generic_chain_configs(2));
  apply_fault(chain, parse_fault_spec("corrupt-sii:slave=1", "test"));
  const auto image_of = [&](std::size_t position) {
    const auto bytes = chain.slave(position).esc().eeprom().image();
    return std::vector<std::uint8_t>(bytes.begin(), bytes.end());
  };
  EXPECT_NO_THROW(parse_sii_image(image_of(0)));
  try {
    parse_sii_image(image_of(1));
    FAIL() << "the corrupted image passed its checksum";
  } catch (const SiiError& e) {
    EXPECT_NE(std::string(e.what()).find("word 0x0007"), std::string::npos) << e.what();
  }
}

}  // namespace gearshift::ethercat::sim::fault_injection_test
