#include "gearshift/control/safety_envelope.hpp"

#include <cmath>
#include <limits>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "gearshift/core/random.hpp"

namespace gearshift::control {
namespace {

const kinematics::SphericalLever kLever({0.20, 0.03});

SafetyLimits limits() {
  SafetyLimits l{};
  l.max_knob_force_n = 100.0;
  l.stiff_headroom = 0.2;
  l.max_joint_torque_nm = {30.0, 30.0};
  l.ramp_in_s = 0.0;  // forces at once; the soft-start tests set their own
  return l;
}

SafetyLimits ramping_limits() {
  SafetyLimits l = limits();
  l.ramp_in_s = 0.5;
  return l;
}

// A cycle at rest at joint angles q (knob where q puts it) asking for a
// force on the stiff part, which may use the whole budget.
EnvelopeInput at(double time_s, kinematics::JointAngles q, Vec2 stiff_force_n,
                 Vec2 gravity_torque_nm = {}) {
  EnvelopeInput in{};
  in.time_s = time_s;
  in.angles = q;
  in.knob_position_m = kLever.knob_coordinates(q);
  in.stiff_force_n = stiff_force_n;
  in.gravity_torque_nm = gravity_torque_nm;
  return in;
}

Vec2 torque_of(const EnvelopeOutput& out) {
  return {out.command.joint_torque_nm[0], out.command.joint_torque_nm[1]};
}

TEST(SafetyEnvelope, UnarmedEnvelopeCommandsZeroTorque) {
  SafetyEnvelope envelope(kLever, limits());
  const EnvelopeOutput out = envelope.apply(at(1.0, {0.1, -0.1}, {50.0, 20.0}, {0.3, 0.2}));
  EXPECT_EQ(torque_of(out), Vec2{});
  EXPECT_EQ(out.ramp_scale, 0.0);
  EXPECT_EQ(out.fault, FaultCause::None);
}

TEST(SafetyEnvelope, ForcesRampInSmoothlyOverTheConfiguredTime) {
  SafetyEnvelope envelope(kLever, ramping_limits());
  envelope.arm(2.0);
  double previous = -1.0;
  for (int i = 0; i <= 60; ++i) {
    const EnvelopeOutput out = envelope.apply(at(2.0 + 0.01 * i, {0.0, 0.0}, {0.0, 40.0}));
    EXPECT_GE(out.ramp_scale, previous);
    EXPECT_LE(out.ramp_scale, 1.0);
    EXPECT_NEAR(out.knob_force_n.y, 40.0 * out.ramp_scale, 1e-12);
    previous = out.ramp_scale;
  }
  SafetyEnvelope fresh(kLever, ramping_limits());
  fresh.arm(2.0);
  EXPECT_EQ(fresh.apply(at(2.0, {}, {0.0, 40.0})).ramp_scale, 0.0);
  // The ramp's slope vanishes at its start (no jerk when forces start).
  EXPECT_LT(fresh.apply(at(2.0 + 1e-4, {}, {0.0, 40.0})).ramp_scale, 1e-6);
  EXPECT_NEAR(fresh.apply(at(2.25, {}, {0.0, 40.0})).ramp_scale, 0.5, 1e-12);
  EXPECT_EQ(fresh.apply(at(2.5, {}, {0.0, 40.0})).ramp_scale, 1.0);
}

TEST(SafetyEnvelope, SoftStartWaitsUntilTheKnobIsNearNeutralOrTheForceIsSmall) {
  SafetyEnvelope envelope(kLever, ramping_limits());
  envelope.arm(0.0);
  // Far from neutral (a gear engaged, 50 mm) with a large request: off.
  const kinematics::JointAngles in_gear{0.0, 0.25};
  ASSERT_GT(norm(kLever.knob_coordinates(in_gear)), 0.04);
  for (int i = 0; i < 100; ++i) {
    const EnvelopeOutput out = envelope.apply(at(0.01 * i, in_gear, {0.0, 40.0}));
    EXPECT_TRUE(out.waiting_to_start);
    EXPECT_EQ(torque_of(out), Vec2{});
  }
  // The request becomes small there: the ramp starts now, not at arm().
  EnvelopeOutput out = envelope.apply(at(1.0, in_gear, {0.0, 2.0}));
  EXPECT_FALSE(out.waiting_to_start);
  EXPECT_EQ(out.ramp_scale, 0.0);
  out = envelope.apply(at(1.25, in_gear, {0.0, 40.0}));
  EXPECT_NEAR(out.ramp_scale, 0.5, 1e-12);
  // Near neutral it starts at once, whatever the request.
  SafetyEnvelope near(kLever, ramping_limits());
  near.arm(0.0);
  EXPECT_FALSE(near.apply(at(0.0, {0.001, 0.001}, {0.0, 90.0})).waiting_to_start);
}

TEST(SafetyEnvelope, NonFiniteValuesAnywhereAreANamedFaultWithZeroTorque) {
  SafetyEnvelope envelope(kLever, limits());
  envelope.arm(0.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (const Vec2 force : {Vec2{nan, 0.0}, Vec2{0.0, inf}, Vec2{-inf, nan}}) {
    const EnvelopeOutput out = envelope.apply(at(5.0, {0.0, 0.0}, force));
    EXPECT_EQ(out.fault, FaultCause::NonFiniteCommand);
    EXPECT_EQ(torque_of(out), Vec2{});
  }
  EnvelopeInput soft = at(5.0, {}, {});
  soft.soft_force_n = {nan, 1.0};
  EXPECT_EQ(envelope.apply(soft).fault, FaultCause::NonFiniteCommand);
  EXPECT_EQ(envelope.apply(at(5.0, {nan, 0.0}, {1.0, 1.0})).fault, FaultCause::NonFiniteCommand);
  EXPECT_EQ(envelope.apply(at(5.0, {}, {1.0, 1.0}, {nan, 0.0})).fault,
            FaultCause::NonFiniteCommand);
  EnvelopeInput moving = at(5.0, {}, {});
  moving.knob_velocity_m_s = {inf, 0.0};
  EXPECT_EQ(envelope.apply(moving).fault, FaultCause::NonFiniteCommand);
}

TEST(SafetyEnvelope, SoftPartIsClampedBelowTheBudgetAndTheStiffPartUsesTheHeadroom) {
  SafetyEnvelope envelope(kLever, limits());
  envelope.arm(0.0);
  EnvelopeInput in = at(10.0, {}, {});
  in.soft_force_n = {250.0, -300.0};
  EnvelopeOutput out = envelope.apply(in);
  EXPECT_TRUE(out.force_clamped);
  EXPECT_NEAR(out.knob_force_n.x, 80.0, 1e-9);  // (1 - 0.2) * 100 N
  EXPECT_NEAR(out.knob_force_n.y, -80.0, 1e-9);
  // A wall on top of the profile reaches the whole budget, never more.
  in.stiff_force_n = {15.0, -15.0};
  out = envelope.apply(in);
  EXPECT_NEAR(out.knob_force_n.x, 95.0, 1e-9);
  EXPECT_NEAR(out.knob_force_n.y, -95.0, 1e-9);
  in.stiff_force_n = {150.0, -150.0};
  out = envelope.apply(in);
  EXPECT_NEAR(out.knob_force_n.x, 100.0, 1e-9);
  EXPECT_NEAR(out.knob_force_n.y, -100.0, 1e-9);
}

TEST(SafetyEnvelope, CommandsAreDividedByTheCalibratedTorqueCoefficientBeforeTheClamp) {
  SafetyEnvelope plain(kLever, limits());
  SafetyEnvelope calibrated(kLever, limits());
  // The drives apply 0.9 and 1.25 of each N*m commanded (calibrate torque).
  calibrated.set_torque_coefficients({0.9, 1.25});
  plain.arm(0.0);
  calibrated.arm(0.0);
  const EnvelopeInput in = at(10.0, {0.05, -0.1}, {20.0, -30.0});
  const Vec2 base = torque_of(plain.apply(in));
  const Vec2 scaled = torque_of(calibrated.apply(in));
  EXPECT_NEAR(scaled.x, base.x / 0.9, 1e-12);
  EXPECT_NEAR(scaled.y, base.y / 1.25, 1e-12);
  // The clamp bounds what is commanded; the force it reports is what the
  // drive delivers of the clamped command (c x command).
  SafetyLimits tight = limits();
  tight.max_joint_torque_nm = {2.0, 2.0};
  SafetyEnvelope clamped(kLever, tight);
  clamped.set_torque_coefficients({0.5, 0.5});
  clamped.arm(0.0);
  const EnvelopeOutput out = clamped.apply(at(10.0, {}, {10.0, 0.0}));
  EXPECT_TRUE(out.torque_clamped);
  EXPECT_NEAR(std::abs(out.command.joint_torque_nm[0]), 2.0, 1e-12);
  const Vec2 delivered = kLever.knob_force_from_joint_torque(
      {}, {0.5 * out.command.joint_torque_nm[0], 0.5 * out.command.joint_torque_nm[1]});
  EXPECT_NEAR(out.knob_force_n.x, delivered.x, 1e-9);
  // A coefficient that is no coefficient (0, negative, NaN) is taken as 1.
  SafetyEnvelope ignored(kLever, limits());
  ignored.set_torque_coefficients({0.0, std::nan("")});
  ignored.arm(0.0);
  const Vec2 same = torque_of(ignored.apply(in));
  EXPECT_EQ(same.x, base.x);
  EXPECT_EQ(same.y, base.y);
}

TEST(SafetyEnvelope, JointTorqueIsClampedToDriveLimit) {
  SafetyLimits l = limits();
  l.max_knob_force_n = 1000.0;
  l.max_joint_torque_nm = {5.0, 8.0};
  SafetyEnvelope envelope(kLever, l);
  envelope.arm(0.0);
  const EnvelopeOutput out = envelope.apply(at(10.0, {0.0, 0.0}, {60.0, 60.0}));
  EXPECT_EQ(out.fault, FaultCause::None);
  EXPECT_TRUE(out.torque_clamped);
  EXPECT_LE(std::abs(out.command.joint_torque_nm[0]), 5.0);
  EXPECT_LE(std::abs(out.command.joint_torque_nm[1]), 8.0);
  // The reported knob force is the one the clamped torque actually produces.
  const Vec2 tau = kLever.joint_torque_from_knob_force({0.0, 0.0}, out.knob_force_n);
  EXPECT_NEAR(tau.x, out.command.joint_torque_nm[0], 1e-9);
  EXPECT_NEAR(tau.y, out.command.joint_torque_nm[1], 1e-9);
}

TEST(SafetyEnvelope, RequestFarBeyondTheDrivesIsATorqueLimitFaultNotAClamp) {
  SafetyLimits l = limits();
  l.max_knob_force_n = 1e6;
  l.torque_fault_factor = 4.0;
  SafetyEnvelope envelope(kLever, l);
  envelope.arm(0.0);
  // 30 N m limit, lever radius 0.2 m: 150 N is 1x, 700 N is over 4x.
  EnvelopeInput in = at(1.0, {}, {});
  in.soft_force_n = {0.0, 150.0};
  EXPECT_EQ(envelope.apply(in).fault, FaultCause::None);
  in.soft_force_n = {0.0, 700.0};
  const EnvelopeOutput out = envelope.apply(in);
  EXPECT_EQ(out.fault, FaultCause::TorqueLimit);
  EXPECT_EQ(torque_of(out), Vec2{});
  // A wall pressed far in by a strong hand is clamped, not a fault.
  EXPECT_EQ(envelope.apply(at(1.0, {}, {0.0, 700.0})).fault, FaultCause::None);
}

TEST(SafetyEnvelope, VelocityLimiterOnlyEverTakesForceAway) {
  SafetyLimits l = limits();
  l.max_knob_force_n = 1000.0;
  l.max_joint_torque_nm = {1e3, 1e3};
  l.velocity_limit_m_s = 1.0;
  l.velocity_band_m_s = 0.5;
  l.max_knob_velocity_m_s = 0.0;  // watchdog off: the limiter alone
  SafetyEnvelope envelope(kLever, l);
  envelope.arm(0.0);
  Random random(7);
  int limited = 0;
  for (int i = 0; i < 2000; ++i) {
    EnvelopeInput in = at(10.0, {}, {random.uniform(-50.0, 50.0), random.uniform(-50.0, 50.0)});
    in.knob_velocity_m_s = {random.uniform(-2.0, 2.0), random.uniform(-2.0, 2.0)};
    const EnvelopeOutput out = envelope.apply(in);
    const double speed = norm(in.knob_velocity_m_s);
    EXPECT_LE(norm(out.knob_force_n), norm(in.stiff_force_n) + 1e-9);
    const Vec2 along = in.knob_velocity_m_s / speed;
    const double before = dot(in.stiff_force_n, along);
    const double after = dot(out.knob_force_n, along);
    if (speed <= 1.0 || before <= 0.0) {
      // Slow, or braking the motion: untouched.
      EXPECT_NEAR(out.knob_force_n.x, in.stiff_force_n.x, 1e-9);
      EXPECT_NEAR(out.knob_force_n.y, in.stiff_force_n.y, 1e-9);
    } else {
      EXPECT_LE(after, before + 1e-9);
      EXPECT_GE(after, -1e-9);  // it never brakes: only takes the push away
      if (speed >= 1.5) {
        EXPECT_NEAR(after, 0.0, 1e-9);
      }
      ++limited;
    }
  }
  EXPECT_GT(limited, 100);
}

TEST(SafetyEnvelope, KnobFasterThanTheSafeMaximumIsAVelocityFault) {
  SafetyLimits l = limits();
  l.max_knob_velocity_m_s = 3.0;
  SafetyEnvelope envelope(kLever, l);
  envelope.arm(0.0);
  EnvelopeInput in = at(1.0, {}, {0.0, 10.0});
  in.knob_velocity_m_s = {0.0, 2.9};
  EXPECT_EQ(envelope.apply(in).fault, FaultCause::None);
  in.knob_velocity_m_s = {-2.2, 2.2};
  const EnvelopeOutput out = envelope.apply(in);
  EXPECT_EQ(out.fault, FaultCause::VelocityLimit);
  EXPECT_EQ(torque_of(out), Vec2{});
}

TEST(SafetyEnvelope, WorkspaceLimitRemovesOnlyOutwardForceAndFaultsBeyondTheMargin) {
  SafetyLimits l = limits();
  l.workspace = {true, {-0.05, -0.06}, {0.05, 0.06}, 0.01};
  SafetyEnvelope envelope(kLever, l);
  envelope.arm(0.0);
  EnvelopeInput in = at(10.0, {}, {20.0, -20.0});
  in.knob_position_m = {0.055, -0.061};  // outside on +selection and -engagement
  EnvelopeOutput out = envelope.apply(in);
  EXPECT_TRUE(out.motion_limited);
  EXPECT_NEAR(out.knob_force_n.x, 0.0, 1e-12);  // outward: gone
  EXPECT_NEAR(out.knob_force_n.y, 0.0, 1e-12);
  in.stiff_force_n = {-20.0, 20.0};  // back inside: kept
  out = envelope.apply(in);
  EXPECT_NEAR(out.knob_force_n.x, -20.0, 1e-12);
  EXPECT_NEAR(out.knob_force_n.y, 20.0, 1e-12);
  in.knob_position_m = {0.0, 0.071};
  out = envelope.apply(in);
  EXPECT_EQ(out.fault, FaultCause::WorkspaceLimit);
  EXPECT_EQ(torque_of(out), Vec2{});
}

TEST(SafetyEnvelope, TorqueSlewRateIsLimitedPerJoint) {
  SafetyLimits l = limits();
  l.ramp_in_s = 0.0;
  l.max_torque_rate_nm_per_s = {1000.0, 2000.0};
  SafetyEnvelope envelope(kLever, l);
  envelope.arm(0.0);
  Vec2 previous{};
  for (int i = 0; i < 20; ++i) {
    EnvelopeInput in = at(0.001 * i, {}, {i < 10 ? 90.0 : -90.0, i < 10 ? -90.0 : 90.0});
    in.period_s = 0.001;
    const EnvelopeOutput out = envelope.apply(in);
    const Vec2 torque = torque_of(out);
    EXPECT_LE(std::abs(torque.x - previous.x), 1.0 + 1e-12);
    EXPECT_LE(std::abs(torque.y - previous.y), 2.0 + 1e-12);
    // The knob force reported is what the limited torque gives.
    const Vec2 tau = kLever.joint_torque_from_knob_force(in.angles, out.knob_force_n);
    EXPECT_NEAR(tau.x, torque.x, 1e-9);
    EXPECT_NEAR(tau.y, torque.y, 1e-9);
    previous = torque;
  }
}

TEST(SafetyEnvelope, CommandIsJacobianTransposeOfForcePlusGravityTorque) {
  SafetyEnvelope envelope(kLever, limits());
  const kinematics::JointAngles q{0.01, -0.015};  // within the soft start's 8 mm of neutral
  envelope.arm(0.0);
  const Vec2 force{12.0, -30.0};
  const Vec2 gravity{0.4, -0.2};
  const EnvelopeOutput out = envelope.apply(at(10.0, q, force, gravity));
  const Vec2 expected = kLever.joint_torque_from_knob_force(q, force) + gravity;
  EXPECT_NEAR(out.command.joint_torque_nm[0], expected.x, 1e-12);
  EXPECT_NEAR(out.command.joint_torque_nm[1], expected.y, 1e-12);
  EXPECT_FALSE(out.force_clamped);
  EXPECT_FALSE(out.torque_clamped);
}

TEST(FaultCause, EveryCauseHasADistinctPrintableNameThatParsesBack) {
  std::set<std::string> names;
  for (int i = 0; i <= static_cast<int>(kLastFaultCause); ++i) {
    const auto cause = static_cast<FaultCause>(i);
    const std::string name = to_string(cause);
    EXPECT_NE(name, "unknown");
    EXPECT_TRUE(names.insert(name).second) << name;
    EXPECT_EQ(fault_cause_from_string(name), cause);
  }
  EXPECT_FALSE(fault_cause_from_string("no_such_cause").has_value());
}

}  // namespace
}  // namespace gearshift::control
