// The ripple/cogging compensator on its own (no plant): eq. (2) of
// control/ripple_compensation.hpp against sums written out here, identity
// for an empty map, the guarded denominator, the speed fade-out, the
// lookahead, the rotor-angle bookkeeping and input validation. The
// identification on the simulated plant is in
// tests/calibration/ripple_identification_test.cpp.
#include "gearshift/control/ripple_compensation.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/core/constants.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/core/random.hpp"

namespace gearshift::control {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kCountsPerRev = 1048576.0;  // 2^20, the AKD's default FB1.PSCALE
constexpr double kRatio = 10.0;

device::DeviceCapabilities capabilities() {
  device::DeviceCapabilities caps;
  for (device::AxisCapabilities& axis : caps.axes) {
    axis.transmission_ratio = kRatio;
    axis.encoder_counts_per_motor_rev = kCountsPerRev;
  }
  caps.command_delay_cycles = 1;
  return caps;
}

// A map shaped like a brushless motor's, with both axes different.
RippleMap motor_like_map() {
  RippleMap map;
  map.axes[0].cogging_nm = HarmonicSeries({{18.0, 0.08, -0.05}, {36.0, 0.02, 0.01}}, "test");
  map.axes[0].ripple = HarmonicSeries({{6.0, 0.01, 0.003}, {18.0, -0.015, 0.012}}, "test");
  map.axes[1].cogging_nm = HarmonicSeries({{18.0, -0.03, 0.1}}, "test");
  map.axes[1].ripple = HarmonicSeries({{12.0, 0.02, 0.0}, {36.0, 0.0, -0.008}}, "test");
  return map;
}

double sum_of(const std::vector<RippleHarmonic>& terms, double phi) {
  double sum = 0.0;
  for (const RippleHarmonic& t : terms) {
    sum +=
        t.sin_coefficient * std::sin(t.order * phi) + t.cos_coefficient * std::cos(t.order * phi);
  }
  return sum;
}

TEST(RippleCompensator, DefaultAndEmptyMapCompensatorsAreTheIdentity) {
  const RippleCompensator defaulted;
  const RippleCompensator empty(RippleMap{}, capabilities());
  EXPECT_TRUE(defaulted.empty());
  EXPECT_TRUE(empty.empty());
  Random random(3);
  for (int k = 0; k < 200; ++k) {
    const kinematics::JointAngles q{random.uniform(-0.4, 0.4), random.uniform(-0.4, 0.4)};
    const Vec2 velocity{random.uniform(-5.0, 5.0), random.uniform(-5.0, 5.0)};
    const Vec2 desired{random.uniform(-30.0, 30.0), random.uniform(-30.0, 30.0)};
    for (const RippleCompensator* c : {&defaulted, &empty}) {
      EXPECT_EQ(c->compensate(q, velocity, desired), desired);
      EXPECT_EQ(c->compensate(q, desired), desired);
      EXPECT_EQ(c->delivered_torque(q, velocity, desired), desired);
    }
  }
}

TEST(RippleCompensator, CommandIsDesiredMinusCoggingOverOnePlusRipple) {
  RippleCompensator compensator(motor_like_map(), capabilities());
  compensator.set_rotor_offsets({0.7, -2.1});
  const std::vector<RippleHarmonic> cogging0 = {{18.0, 0.08, -0.05}, {36.0, 0.02, 0.01}};
  const std::vector<RippleHarmonic> ripple0 = {{6.0, 0.01, 0.003}, {18.0, -0.015, 0.012}};
  const std::vector<RippleHarmonic> cogging1 = {{18.0, -0.03, 0.1}};
  const std::vector<RippleHarmonic> ripple1 = {{12.0, 0.02, 0.0}, {36.0, 0.0, -0.008}};
  Random random(5);
  for (int k = 0; k < 500; ++k) {
    const kinematics::JointAngles q{random.uniform(-0.4, 0.4), random.uniform(-0.4, 0.4)};
    const Vec2 desired{random.uniform(-20.0, 20.0), random.uniform(-20.0, 20.0)};
    const double phi0 = kRatio * q.theta1_rad + 0.7;
    const double phi1 = kRatio * q.theta2_rad - 2.1;
    const Vec2 command = compensator.compensate(q, desired);
    EXPECT_NEAR(command.x, (desired.x - sum_of(cogging0, phi0)) / (1.0 + sum_of(ripple0, phi0)),
                1e-9);
    EXPECT_NEAR(command.y, (desired.y - sum_of(cogging1, phi1)) / (1.0 + sum_of(ripple1, phi1)),
                1e-9);
    // And the map's forward model delivers exactly the desired torque.
    const Vec2 delivered = compensator.delivered_torque(q, {}, command);
    EXPECT_NEAR(delivered.x, desired.x, 1e-9);
    EXPECT_NEAR(delivered.y, desired.y, 1e-9);
  }
}

TEST(RippleCompensator, GuardedDenominatorKeepsTheCommandFiniteAndBounded) {
  // A (broken) ripple map that drives 1 + ripple through zero and below.
  RippleMap map;
  map.axes[0].ripple = HarmonicSeries({{3.0, 1.5, 0.0}}, "test");
  map.axes[0].cogging_nm = HarmonicSeries({{3.0, 0.0, 0.2}}, "test");
  RippleCompensatorConfig config;
  config.min_ripple_gain = 0.5;
  const RippleCompensator compensator(map, capabilities(), config);
  bool saw_guard = false;
  for (int k = 0; k <= 20000; ++k) {
    const double theta = -0.35 + 0.7 * k / 20000.0;
    const double phi = kRatio * theta;
    const double desired = 10.0;
    const double command = compensator.compensate({theta, 0.0}, {desired, 0.0}).x;
    ASSERT_TRUE(std::isfinite(command)) << theta;
    const double cogging = 0.2 * std::cos(3.0 * phi);
    EXPECT_LE(std::abs(command), std::abs(desired - cogging) / 0.5 + 1e-12);
    saw_guard = saw_guard || 1.0 + 1.5 * std::sin(3.0 * phi) < 0.5;
  }
  EXPECT_TRUE(saw_guard);  // the sweep did cross the guarded region
}

TEST(RippleCompensator, NonFiniteInputsNeverTurnIntoNonFiniteCommands) {
  const RippleCompensator compensator(motor_like_map(), capabilities());
  const Vec2 desired{3.0, -4.0};
  // A non-finite angle or velocity disables the compensation (identity).
  for (const double bad : {kNan, kInf, -kInf}) {
    EXPECT_EQ(compensator.compensate({bad, bad}, {0.1, 0.1}, desired), desired);
    EXPECT_EQ(compensator.compensate({0.1, 0.2}, {bad, bad}, desired), desired);
    EXPECT_EQ(compensator.compensate({0.1, 0.2}, {}, desired, bad), desired);
  }
  // Huge but finite angles stay finite.
  const Vec2 far = compensator.compensate({1e12, -1e15}, desired);
  EXPECT_TRUE(is_finite(far));
  // A non-finite desired torque is passed through for the envelope to reject,
  // and does not spill into the other axis.
  const Vec2 out = compensator.compensate({0.1, 0.2}, {kNan, 2.0});
  EXPECT_TRUE(std::isnan(out.x));
  EXPECT_TRUE(std::isfinite(out.y));
}

TEST(RippleCompensator, CompensationFadesOutLinearlyBetweenTheConfiguredMotorSpeeds) {
  RippleCompensatorConfig config;
  config.fade_start_motor_rad_s = 20.0;
  config.fade_end_motor_rad_s = 60.0;
  const RippleCompensator fading(motor_like_map(), capabilities(), config);
  const RippleCompensator full(motor_like_map(), capabilities());
  const kinematics::JointAngles q{0.0321, -0.1234};
  const Vec2 desired{5.0, -7.0};
  const Vec2 at_rest = full.compensate(q, desired);
  // Motor speed = ratio * joint speed.
  EXPECT_EQ(fading.compensate(q, {1.9, -1.9}, desired), at_rest);
  EXPECT_EQ(fading.compensate(q, {6.0, -6.0}, desired), desired);
  EXPECT_EQ(fading.compensate(q, {100.0, 100.0}, desired), desired);
  // Halfway: both maps at half strength.
  const Vec2 half = fading.compensate(q, {4.0, -4.0}, desired);
  const Vec2 half_strength = full.compensate(q, {}, desired, 0.5);
  EXPECT_NEAR(half.x, half_strength.x, 1e-12);
  EXPECT_NEAR(half.y, half_strength.y, 1e-12);
  EXPECT_NE(half.x, at_rest.x);
  EXPECT_NE(half.x, desired.x);
}

TEST(RippleCompensator, ZeroStrengthIsTheIdentityAndFullStrengthTheWholeMap) {
  const RippleCompensator compensator(motor_like_map(), capabilities());
  const kinematics::JointAngles q{-0.2, 0.15};
  const Vec2 desired{1.0, 2.0};
  EXPECT_EQ(compensator.compensate(q, {}, desired, 0.0), desired);
  EXPECT_EQ(compensator.compensate(q, {}, desired, -1.0), desired);  // clamped to 0
  EXPECT_EQ(compensator.compensate(q, {}, desired, 1.0), compensator.compensate(q, desired));
  EXPECT_EQ(compensator.compensate(q, {}, desired, 7.0), compensator.compensate(q, desired));
}

TEST(RippleCompensator, LookaheadLooksTheMapUpWhereTheRotorWillBe) {
  RippleCompensatorConfig config;
  config.lookahead_s = 0.0015;
  const RippleCompensator ahead(motor_like_map(), capabilities(), config);
  const RippleCompensator now(motor_like_map(), capabilities());
  const double phi = 1.234;
  const double speed = 40.0;  // motor rad/s
  EXPECT_NEAR(ahead.compensate_axis(0, phi, speed, 8.0),
              now.compensate_axis(0, phi + speed * 0.0015, 0.0, 8.0), 1e-12);
  EXPECT_NE(ahead.compensate_axis(0, phi, speed, 8.0), now.compensate_axis(0, phi, 0.0, 8.0));
  // (command_delay_cycles + 1/2) periods.
  EXPECT_DOUBLE_EQ(recommended_lookahead_s(capabilities(), 0.001), 0.0015);
}

TEST(RippleCompensator, RotorAngleComesFromTheRegisterModuloOneTurn) {
  EXPECT_EQ(rotor_angle_from_counts(0, kCountsPerRev), 0.0);
  EXPECT_NEAR(rotor_angle_from_counts(262144, kCountsPerRev), kPi / 2.0, 1e-12);
  EXPECT_NEAR(rotor_angle_from_counts(1048576 + 524288, kCountsPerRev), kPi, 1e-12);
  // The register reads as unsigned 32 bits: -1 is the last count of a turn.
  EXPECT_NEAR(rotor_angle_from_counts(-1, kCountsPerRev), kTwoPi * (1.0 - 1.0 / kCountsPerRev),
              1e-12);
  // Continuous across the 32-bit wrap (2^20 divides 2^32).
  const double before =
      rotor_angle_from_counts(std::numeric_limits<std::int32_t>::max(), kCountsPerRev);
  const double after =
      rotor_angle_from_counts(std::numeric_limits<std::int32_t>::min(), kCountsPerRev);
  EXPECT_NEAR(std::remainder(after - before, kTwoPi), kTwoPi / kCountsPerRev, 1e-12);
  EXPECT_EQ(rotor_angle_from_counts(12345, 0.0), 0.0);
}

TEST(RippleCompensator, AlignMakesTheTickAngleEqualTheRegistersRotorAngle) {
  RippleCompensator compensator(motor_like_map(), capabilities());
  device::DeviceReading reading{};
  reading.axes[0].raw_counts = 369649 + 1048576 * 7;
  reading.axes[0].angle_rad = 0.0123;
  reading.axes[1].raw_counts = -811203;
  reading.axes[1].angle_rad = -0.2987;
  compensator.align(reading);
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const double from_register = rotor_angle_from_counts(reading.axes[i].raw_counts, kCountsPerRev);
    EXPECT_NEAR(
        std::remainder(compensator.rotor_angle_rad(i, reading.axes[i].angle_rad) - from_register,
                       kTwoPi),
        0.0, 1e-9);
  }
  // A reading with a non-finite angle leaves the offsets alone.
  const double kept = compensator.frames()[0].rotor_offset_rad;
  reading.axes[0].angle_rad = kNan;
  compensator.align(reading);
  EXPECT_EQ(compensator.frames()[0].rotor_offset_rad, kept);
}

TEST(HarmonicSeries, RmsOverARevolutionFollowsParseval) {
  const HarmonicSeries series({{18.0, 0.08, -0.05}, {36.0, 0.02, 0.01}, {5.0, 0.0, 0.3}}, "test");
  const HarmonicSeries other({{18.0, 0.07, -0.05}, {7.0, 0.1, 0.0}}, "test");
  double sum_sq = 0.0;
  double diff_sq = 0.0;
  constexpr int kPoints = 10000;
  for (int k = 0; k < kPoints; ++k) {
    const double phi = kTwoPi * k / kPoints;
    sum_sq += series.evaluate(phi) * series.evaluate(phi);
    const double d = series.evaluate(phi) - other.evaluate(phi);
    diff_sq += d * d;
  }
  EXPECT_NEAR(series.rms(), std::sqrt(sum_sq / kPoints), 1e-12);
  EXPECT_NEAR(rms_difference(series, other), std::sqrt(diff_sq / kPoints), 1e-12);
  EXPECT_NEAR(rms_difference(other, series), std::sqrt(diff_sq / kPoints), 1e-12);
  EXPECT_EQ(series.term_of_order(36.0).sin_coefficient, 0.02);
  EXPECT_EQ(series.term_of_order(12.0).amplitude(), 0.0);
}

TEST(HarmonicSeries, RejectsMapsThatAreNoMotorsWithInputError) {
  EXPECT_THROW(HarmonicSeries({{0.0, 0.1, 0.0}}, "map"), InputError);
  EXPECT_THROW(HarmonicSeries({{2.5, 0.1, 0.0}}, "map"), InputError);
  EXPECT_THROW(HarmonicSeries({{kNan, 0.1, 0.0}}, "map"), InputError);
  EXPECT_THROW(HarmonicSeries({{6.0, kInf, 0.0}}, "map"), InputError);
  EXPECT_THROW(HarmonicSeries({{6.0, 0.1, 0.0}, {6.0, 0.0, 0.1}}, "map"), InputError);
  std::vector<RippleHarmonic> too_many;
  for (std::size_t h = 1; h <= kMaxRippleHarmonics + 1; ++h) {
    too_many.push_back({static_cast<double>(h), 0.01, 0.0});
  }
  EXPECT_THROW(HarmonicSeries(too_many, "map"), InputError);
  too_many.pop_back();
  EXPECT_NO_THROW(HarmonicSeries(too_many, "map"));
  try {
    HarmonicSeries({{6.0, 0.1, 0.0}, {-3.0, 0.1, 0.0}}, "ripple.toml: axis.selection.ripple");
    ADD_FAILURE() << "accepted a negative order";
  } catch (const InputError& error) {
    EXPECT_EQ(error.where(), "ripple.toml: axis.selection.ripple[1].order");
  }
}

TEST(RippleCompensator, RejectsAnInconsistentConfigWithInputError) {
  const auto make = [](const RippleCompensatorConfig& config) {
    return RippleCompensator(motor_like_map(), capabilities(), config);
  };
  RippleCompensatorConfig c;
  c.fade_start_motor_rad_s = 50.0;
  c.fade_end_motor_rad_s = 10.0;
  EXPECT_THROW(make(c), InputError);
  c = {};
  c.fade_start_motor_rad_s = kNan;
  EXPECT_THROW(make(c), InputError);
  c = {};
  c.lookahead_s = -0.001;
  EXPECT_THROW(make(c), InputError);
  c = {};
  c.min_ripple_gain = 0.0;
  EXPECT_THROW(make(c), InputError);
  c = {};
  c.min_ripple_gain = 1.5;
  EXPECT_THROW(make(c), InputError);
  device::DeviceCapabilities no_ratio = capabilities();
  no_ratio.axes[1].transmission_ratio = 0.0;
  EXPECT_THROW(RippleCompensator(motor_like_map(), no_ratio), InputError);
}

}  // namespace
}  // namespace gearshift::control
