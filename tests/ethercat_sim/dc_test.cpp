#include <cstdlib>

#include <gtest/gtest.h>

#include "gearshift/ethercat_sim/dc_unit.hpp"
#include "gearshift/ethercat_sim/generic_slave.hpp"
#include "sim_bus.hpp"

namespace gearshift::ethercat::sim::dc_test {

using namespace testing_support;

constexpr std::int64_t kCycleNs = 1'000'000;

std::vector<std::uint8_t> le64(std::uint64_t v) { return le_bytes(v, 8); }

std::int64_t signed_difference(std::uint32_t reg) {
  const auto magnitude = static_cast<std::int64_t>(reg & 0x7FFFFFFFU);
  return (reg & 0x80000000U) != 0 ? -magnitude : magnitude;
}

// Latches the receive times and reads each slave's port 0 / port 1 times
// and its 64-bit receive time at the processing unit.
struct Latch {
  std::uint32_t port0 = 0;
  std::uint32_t port1 = 0;
  std::uint64_t unit = 0;
};

std::vector<Latch> latch(SimBus& bus) {
  EXPECT_EQ(bus.exchange(Command::bwr, 0, reg::kDcReceiveTimePort0, {0, 0, 0, 0}).wkc,
            bus.chain().size());
  std::vector<Latch> latches;
  for (std::size_t i = 0; i < bus.chain().size(); ++i) {
    const Reply times = bus.read(Command::fprd, station(i), reg::kDcReceiveTimePort0, 8);
    const Reply unit = bus.read(Command::fprd, station(i), reg::kDcReceiveTimeUnit, 8);
    latches.push_back({times.u32(0), times.u32(4), unit.u64()});
  }
  return latches;
}

TEST(DistributedClocks, AWriteOf0x0900LatchesPortTimesThatShowTheLoopDelay) {
  SimBus bus(generic_chain_configs(3), ChainConfig{500});
  bus.assign_addresses();
  const std::vector<Latch> t = latch(bus);
  // Through the slaves behind and back: 2 hops per slave behind.
  EXPECT_EQ(t[0].port1 - t[0].port0, 2000U);
  EXPECT_EQ(t[1].port1 - t[1].port0, 1000U);
  EXPECT_EQ(t[2].port1, 0U);  // port 1 closed: not latched
  EXPECT_EQ(static_cast<std::uint32_t>(t[0].unit), t[0].port0);
  // What a master derives: slave 1 is one hop behind slave 0.
  EXPECT_EQ(((t[0].port1 - t[0].port0) - (t[1].port1 - t[1].port0)) / 2, 500U);
  // Each local clock has its own offset.
  EXPECT_NE(t[0].unit, t[1].unit);
}

TEST(DistributedClocks, SystemTimeReadsLocalTimePlusOffsetMinusDelay) {
  SimBus bus(generic_chain_configs(1));
  bus.assign_addresses();
  const std::uint64_t local = latch(bus)[0].unit;
  bus.exchange(Command::fpwr, station(0), reg::kDcSystemTimeOffset, le64(1'000'000'000));
  bus.exchange(Command::fpwr, station(0), reg::kDcSystemTimeDelay, {100, 0, 0, 0});
  bus.advance(10'000);
  const std::uint64_t system = bus.read(Command::fprd, station(0), reg::kDcSystemTime, 8).u64();
  EXPECT_EQ(system, local + 10'000 + 1'000'000'000 - 100);
}

// Two slaves, the second running 50 ppm fast; offsets and delay set as a
// master would from one latch; then one FRMW of the reference's system
// time per 1 ms cycle.
struct DriftingPair : ::testing::Test {
  SimBus bus{[] {
    auto configs = generic_chain_configs(2);
    configs[0].esc.drift_ppm = 0.0;  // the reference: nominal
    configs[1].esc.drift_ppm = 50.0;
    return configs;
  }()};

  void SetUp() override {
    bus.assign_addresses();
    const std::vector<Latch> t = latch(bus);
    const std::uint32_t delay = ((t[0].port1 - t[0].port0) - 0U) / 2;  // slave 1 is last
    const std::uint64_t offset = t[0].unit + delay - t[1].unit;
    bus.exchange(Command::fpwr, station(1), reg::kDcSystemTimeOffset, le64(offset));
    bus.exchange(Command::fpwr, station(1), reg::kDcSystemTimeDelay,
                 {static_cast<std::uint8_t>(delay), static_cast<std::uint8_t>(delay >> 8), 0, 0});
    bus.write16(Command::fpwr, station(1), reg::kDcSpeedCounterStart, 0x1000);  // reset the loop
  }
  void cycles(int n, bool compensate) {
    for (int k = 0; k < n; ++k) {
      bus.advance(kCycleNs);
      if (compensate) {
        bus.read(Command::frmw, station(0), reg::kDcSystemTime, 8);
      } else {
        bus.read(Command::brd, 0, reg::kAlStatus, 2);
      }
    }
  }
  std::int64_t difference() {
    return signed_difference(
        bus.read(Command::fprd, station(1), reg::kDcSystemTimeDifference, 4).u32());
  }
  std::int64_t system_time_gap() {
    const auto replies = bus.frame({{Command::fprd, station(0), reg::kDcSystemTime, le64(0)},
                                    {Command::fprd, station(1), reg::kDcSystemTime, le64(0)}});
    return static_cast<std::int64_t>(replies[1].u64() - replies[0].u64());
  }
};

TEST_F(DriftingPair, WithoutCompensationTheClocksDriftApartAtFiftyPpm) {
  cycles(100, false);
  EXPECT_NEAR(static_cast<double>(system_time_gap()), 5000.0, 100.0);  // 50 ppm of 100 ms
}

TEST_F(DriftingPair, FrmwEveryCycleBringsTheDifferenceBelowOneHundredNs) {
  cycles(400, true);
  EXPECT_LT(std::llabs(difference()), 100);
  EXPECT_LT(std::llabs(system_time_gap()), 100);
  // The loop now runs the clock 50 ppm slow to make up for its drift.
  EXPECT_NEAR(static_cast<double>(bus.slave(1).esc().dc().correction_ppb()), -50'000.0, 2'000.0);
  cycles(200, true);  // and stays there
  EXPECT_LT(std::llabs(difference()), 100);
}

TEST_F(DriftingPair, TheReferenceClockIsNotSteered) {
  cycles(100, true);
  EXPECT_EQ(bus.slave(0).esc().dc().correction_ppb(), 0);
}

TEST_F(DriftingPair, ADriftBeyondTheLoopsBoundIsNotFollowed) {
  bus.slave(1).esc().dc().set_drift_ppm(1000.0);  // the bound is 1/4096 = 244 ppm
  cycles(100, true);
  // (1000 - 244) ppm of 100 ms: the difference grows by ~76 us.
  EXPECT_GT(difference(), 50'000);
  EXPECT_EQ(bus.slave(1).esc().dc().correction_ppb(),
            -bus.slave(1).esc().dc().correction_bound_ppb());
}

// SYNC0 on the reference: 1 ms cycle, starting 10 ms ahead.
TEST(DistributedClocks, Sync0PulsesAtTheCycleTimeFromTheStartTime) {
  SimBus bus(generic_chain_configs(1));
  bus.assign_addresses();
  const std::uint64_t now = bus.read(Command::fprd, station(0), reg::kDcSystemTime, 8).u64();
  const std::uint64_t start = now + 10'000'000;
  bus.exchange(Command::fpwr, station(0), reg::kDcStartTime, le64(start));
  bus.exchange(Command::fpwr, station(0), reg::kDcSync0CycleTime, le_bytes(kCycleNs, 4));
  bus.exchange(Command::fpwr, station(0), reg::kDcActivation, {0x03});
  EXPECT_EQ(bus.read(Command::fprd, station(0), reg::kDcStartTime, 8).u64(), start);  // next pulse
  for (int k = 0; k < 100; ++k) {
    bus.advance(kCycleNs);
    bus.read(Command::brd, 0, reg::kAlStatus, 2);
  }
  const Sync0Status& sync0 = bus.slave(0).esc().dc().sync0();
  EXPECT_TRUE(sync0.active);
  EXPECT_EQ(sync0.first_pulse_system_ns, start);
  EXPECT_NEAR(static_cast<double>(sync0.pulses), 90.0, 1.0);  // 100 ms, the first 10 ms idle
  EXPECT_EQ(sync0.last_pulse_system_ns - sync0.first_pulse_system_ns,
            (sync0.pulses - 1) * static_cast<std::uint64_t>(kCycleNs));
  // 0x1C32:01 now says DC SYNC0, 0x1C32:02 the cycle.
  EXPECT_EQ(bus.slave(0).dictionary().find(0x1C32, 1)->as_unsigned(), 2U);
  EXPECT_EQ(bus.slave(0).dictionary().find(0x1C32, 2)->as_unsigned(), 1'000'000U);
}

TEST(DistributedClocks, Sync0WithAStartTimeInThePastNeverPulses) {
  SimBus bus(generic_chain_configs(1));
  bus.assign_addresses();
  const std::uint64_t now = bus.read(Command::fprd, station(0), reg::kDcSystemTime, 8).u64();
  bus.exchange(Command::fpwr, station(0), reg::kDcStartTime, le64(now - 1000));
  bus.exchange(Command::fpwr, station(0), reg::kDcSync0CycleTime, le_bytes(kCycleNs, 4));
  bus.exchange(Command::fpwr, station(0), reg::kDcActivation, {0x03});
  for (int k = 0; k < 10; ++k) {
    bus.advance(kCycleNs);
    bus.read(Command::brd, 0, reg::kAlStatus, 2);
  }
  EXPECT_TRUE(bus.slave(0).esc().dc().sync0().start_time_missed);
  EXPECT_EQ(bus.slave(0).esc().dc().sync0().pulses, 0U);
}

TEST(DcUnit, AdvancesByTheDriftWithoutLosingNanoseconds) {
  DcUnit dc(0, 10.0);
  dc.begin_frame(0);
  for (int k = 1; k <= 1000; ++k) {
    dc.begin_frame(k * 1'000'000LL);  // 1 s in 1 ms steps
  }
  EXPECT_EQ(dc.frame_local_ns(), 1'000'010'000U);  // 10 ppm of 1 s
  DcUnit jump(0, -25.0);
  jump.begin_frame(0);
  jump.begin_frame(4'000'000'000LL);
  EXPECT_EQ(jump.frame_local_ns(), 3'999'900'000U);
}

}  // namespace gearshift::ethercat::sim::dc_test
