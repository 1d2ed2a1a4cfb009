// The AKD profile: the 0x60C2 encoding both ways, the unit conversions
// (rounding, clamping, non-finite input), the fault texts and CiA 301 error
// code classes.
#include "gearshift/akd/akd_profile.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include <gtest/gtest.h>

namespace gearshift::akd {
namespace {

TEST(InterpolationPeriod, ControlRatesEncodeWithTheLargestIndex) {
  EXPECT_EQ(interpolation_period(250'000), (InterpolationPeriod{25, -5}));
  EXPECT_EQ(interpolation_period(500'000), (InterpolationPeriod{5, -4}));
  EXPECT_EQ(interpolation_period(1'000'000), (InterpolationPeriod{1, -3}));
  EXPECT_EQ(interpolation_period(2'000'000), (InterpolationPeriod{2, -3}));
  EXPECT_EQ(interpolation_period(4'000'000), (InterpolationPeriod{4, -3}));
  EXPECT_EQ(interpolation_period(1'250'000), (InterpolationPeriod{125, -5}));
}

TEST(InterpolationPeriod, PeriodsOutsideTheAkdRangeOrWithoutAnExactEncodingHaveNone) {
  EXPECT_FALSE(interpolation_period(249'999));
  EXPECT_FALSE(interpolation_period(4'000'001));
  EXPECT_FALSE(interpolation_period(0));
  EXPECT_FALSE(interpolation_period(-1'000'000));
  // 333.333 us (3 kHz) and 256 us need more than a u8 of units.
  EXPECT_FALSE(interpolation_period(333'333));
  EXPECT_FALSE(interpolation_period(256'000));
}

TEST(InterpolationPeriod, EveryEncodedPeriodDecodesToItself) {
  int encoded = 0;
  for (std::int64_t ns = kMinCycleNs; ns <= kMaxCycleNs; ns += 1'000) {
    const auto period = interpolation_period(ns);
    if (period) {
      ++encoded;
      EXPECT_EQ(cycle_ns(*period), ns) << ns;
    }
  }
  EXPECT_GT(encoded, 100);
}

TEST(InterpolationPeriod, OtherEncodingsOfTheSamePeriodDecodeToo) {
  EXPECT_EQ(cycle_ns({250, -6}), 250'000);
  EXPECT_EQ(cycle_ns({10, -4}), 1'000'000);
  EXPECT_EQ(cycle_ns({100, -5}), 1'000'000);
  EXPECT_EQ(cycle_ns({40, -4}), 4'000'000);
}

TEST(InterpolationPeriod, EncodingsOutsideTheRangeDecodeToNothing) {
  EXPECT_FALSE(cycle_ns({5, -3}));     // 5 ms
  EXPECT_FALSE(cycle_ns({1, 0}));      // 1 s
  EXPECT_FALSE(cycle_ns({0, -3}));     // 0
  EXPECT_FALSE(cycle_ns({24, -5}));    // 240 us
  EXPECT_FALSE(cycle_ns({1, 2}));      // 100 s
  EXPECT_FALSE(cycle_ns({255, -12}));  // 0.255 ns
}

constexpr double kPi = std::numbers::pi;

Scaling akd_scaling() {
  Scaling scaling;
  scaling.rated_torque_nm = 1.2;  // an AKM-sized motor: 0x6076 = 1200 mN*m
  return scaling;
}

TEST(TorqueConversion, PerMilleOfRatedTorqueRoundsToTheNearestUnit) {
  const Scaling scaling = akd_scaling();
  EXPECT_EQ(torque_per_mille(0.6, scaling, 3000), 500);
  EXPECT_EQ(torque_per_mille(-0.6, scaling, 3000), -500);
  EXPECT_EQ(torque_per_mille(0.0006, scaling, 3000), 1);     // 0.5 per mille rounds away
  EXPECT_EQ(torque_per_mille(0.00059, scaling, 3000), 0);    // 0.49 rounds to 0
  EXPECT_EQ(torque_per_mille(-0.00061, scaling, 3000), -1);  // -0.51
  EXPECT_DOUBLE_EQ(torque_nm(500, scaling), 0.6);
  EXPECT_DOUBLE_EQ(torque_nm(-1000, scaling), -1.2);
}

TEST(TorqueConversion, TargetsAreClampedToTheMaxTorqueAndTheI16Range) {
  const Scaling scaling = akd_scaling();
  EXPECT_EQ(torque_per_mille(10.0, scaling, 2500), 2500);
  EXPECT_EQ(torque_per_mille(-10.0, scaling, 2500), -2500);
  EXPECT_EQ(torque_per_mille(1e9, scaling, 65535), 32767);
  EXPECT_EQ(torque_per_mille(-1e9, scaling, 65535), -32767);
  EXPECT_EQ(torque_per_mille(0.6, scaling, 0), 0);
}

TEST(TorqueConversion, NonFiniteTorqueOrAnUnknownRatedTorqueCommandsZero) {
  const Scaling scaling = akd_scaling();
  EXPECT_EQ(torque_per_mille(std::numeric_limits<double>::quiet_NaN(), scaling, 3000), 0);
  EXPECT_EQ(torque_per_mille(std::numeric_limits<double>::infinity(), scaling, 3000), 0);
  EXPECT_EQ(torque_per_mille(-std::numeric_limits<double>::infinity(), scaling, 3000), 0);
  Scaling unknown;  // rated torque 0: not read yet
  EXPECT_EQ(torque_per_mille(0.6, unknown, 3000), 0);
  unknown.rated_torque_nm = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(torque_per_mille(0.6, unknown, 3000), 0);
}

TEST(PositionConversion, CountsPerRevolutionGiveRadians) {
  const Scaling scaling = akd_scaling();  // 2^20 counts per revolution
  EXPECT_DOUBLE_EQ(position_rad(1 << 20, scaling), 2.0 * kPi);
  EXPECT_DOUBLE_EQ(position_rad(-(1 << 18), scaling), -kPi / 2.0);
  EXPECT_DOUBLE_EQ(position_rad(0, scaling), 0.0);
  Scaling broken;
  broken.counts_per_rev = 0.0;
  EXPECT_EQ(position_rad(1000, broken), 0.0);
}

TEST(VelocityConversion, ThousandthsOfRpmConvertBothWaysAndRound) {
  const Scaling scaling = akd_scaling();                           // 0.001 rpm per unit
  EXPECT_NEAR(velocity_rad_s(60'000, scaling), 2.0 * kPi, 1e-12);  // 60 rpm
  EXPECT_EQ(velocity_units(2.0 * kPi, scaling), 60'000);
  EXPECT_EQ(velocity_units(-2.0 * kPi, scaling), -60'000);
  for (const std::int32_t units : {-123'457, -1, 0, 1, 999, 3'000'000}) {
    EXPECT_EQ(velocity_units(velocity_rad_s(units, scaling), scaling), units) << units;
  }
}

TEST(VelocityConversion, NonFiniteOrHugeVelocitiesAreZeroOrClamped) {
  const Scaling scaling = akd_scaling();
  EXPECT_EQ(velocity_units(std::numeric_limits<double>::quiet_NaN(), scaling), 0);
  EXPECT_EQ(velocity_units(std::numeric_limits<double>::infinity(), scaling), 0);
  EXPECT_EQ(velocity_units(1e12, scaling), std::numeric_limits<std::int32_t>::max());
  EXPECT_EQ(velocity_units(-1e12, scaling), std::numeric_limits<std::int32_t>::min());
}

TEST(AkdFaults, TheFaultsTheRigInjectsHaveTheirManualTexts) {
  EXPECT_STREQ(fault_text(501), "Bus over voltage");
  EXPECT_STREQ(fault_text(502), "Bus under voltage");
  EXPECT_STREQ(fault_text(301), "Motor overheated");
  EXPECT_STREQ(fault_text(602), "Safe torque off");
  EXPECT_STREQ(fault_text(702), "Fieldbus communication lost");
  EXPECT_STREQ(fault_text(706), "Fieldbus cyclic setpoints missing");
  EXPECT_STREQ(fault_text(125), "Fieldbus synchronization lost");
  EXPECT_STREQ(fault_text(417), "Broken wire in primary feedback");
}

TEST(AkdFaults, NumbersOutsideTheTableHaveNoText) {
  EXPECT_EQ(fault_text(0), nullptr);
  EXPECT_EQ(fault_text(999), nullptr);
  EXPECT_EQ(fault_text(65535), nullptr);
  EXPECT_EQ(fault_text(422), nullptr);
}

TEST(AkdFaults, EveryFaultReportsAnErrorCodeOfItsClass) {
  EXPECT_EQ(error_code_for_fault(0), 0x0000);
  EXPECT_EQ(error_code_for_fault(501), 0x3210);
  EXPECT_EQ(error_code_for_fault(502), 0x3220);
  EXPECT_STREQ(error_code_class(error_code_for_fault(503)), "voltage");
  EXPECT_STREQ(error_code_class(error_code_for_fault(301)), "temperature");
  EXPECT_STREQ(error_code_class(error_code_for_fault(702)), "communication");
  EXPECT_STREQ(error_code_class(error_code_for_fault(706)), "communication");
  EXPECT_STREQ(error_code_class(error_code_for_fault(125)), "communication");
  EXPECT_STREQ(error_code_class(error_code_for_fault(525)), "current");
  EXPECT_STREQ(error_code_class(error_code_for_fault(602)), "external");
  // A number without an entry gets its hundred's class.
  EXPECT_STREQ(error_code_class(error_code_for_fault(599)), "voltage");
  EXPECT_STREQ(error_code_class(error_code_for_fault(799)), "communication");
  EXPECT_STREQ(error_code_class(error_code_for_fault(450)), "additional modules");
  EXPECT_STREQ(error_code_class(error_code_for_fault(901)), "generic");
  // No fault ever reports "no error".
  for (std::uint32_t number = 1; number <= 0xFFFF; ++number) {
    ASSERT_NE(error_code_for_fault(static_cast<std::uint16_t>(number)), 0) << number;
  }
}

TEST(AkdFaults, TheTableCoversEachAkdFaultGroupAndNothingOutsideThem) {
  // The AKD numbers its faults by hundreds: 1xx firmware and fieldbus
  // sync, 2xx memory, 3xx motor, 4xx feedback, 5xx power, 6xx safety and
  // configuration, 7xx fieldbus.
  std::array<int, 10> per_group{};
  for (std::uint32_t number = 0; number <= 0xFFFF; ++number) {
    if (fault_text(static_cast<std::uint16_t>(number)) == nullptr) {
      continue;
    }
    ASSERT_GE(number, 100U);
    ASSERT_LT(number, 800U);
    ++per_group[number / 100];
  }
  for (int group = 1; group <= 7; ++group) {
    EXPECT_GT(per_group[static_cast<std::size_t>(group)], 0) << group;
  }
}

TEST(ErrorCodeClasses, EachClassOfCia301IsNamed) {
  EXPECT_STREQ(error_code_class(0x0000), "no error");
  EXPECT_STREQ(error_code_class(0x0010), "no error");
  EXPECT_STREQ(error_code_class(0x1000), "generic");
  EXPECT_STREQ(error_code_class(0x2310), "current");
  EXPECT_STREQ(error_code_class(0x3210), "voltage");
  EXPECT_STREQ(error_code_class(0x4310), "temperature");
  EXPECT_STREQ(error_code_class(0x5000), "device hardware");
  EXPECT_STREQ(error_code_class(0x6320), "device software");
  EXPECT_STREQ(error_code_class(0x7300), "additional modules");
  EXPECT_STREQ(error_code_class(0x8000), "monitoring");
  EXPECT_STREQ(error_code_class(0x8110), "communication");
  EXPECT_STREQ(error_code_class(0x8210), "protocol");
  EXPECT_STREQ(error_code_class(0x8611), "monitoring");
  EXPECT_STREQ(error_code_class(0x9000), "external");
  EXPECT_STREQ(error_code_class(0xF000), "additional functions");
  EXPECT_STREQ(error_code_class(0xFF01), "device specific");
  EXPECT_STREQ(error_code_class(0xA000), "reserved");
  EXPECT_STREQ(error_code_class(0x0100), "reserved");
}

}  // namespace
}  // namespace gearshift::akd
