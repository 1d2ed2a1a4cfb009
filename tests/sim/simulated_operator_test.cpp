#include "gearshift/sim/simulated_operator.hpp"

#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace gearshift::sim {
namespace {

ManeuverPlan press_plan() {
  PlannerSettings settings;
  settings.force_ramp_s = 0.2;
  // press 30 N forward along the engagement axis, held 1 s: ramp [0, 0.2),
  // hold [0.2, 1.2), release [1.2, 1.4).
  return ManeuverPlan::compile({"press:engagement:30:1"}, default_shift_pattern(), {0.0, 0.0},
                               settings);
}

TEST(SimulatedOperator, KnobHeldAtTheSetPointFeelsOnlyTheFeedforward) {
  SimulatedOperator hand_operator(grip_preset("firm"), press_plan());
  const Vec2 force = hand_operator.knob_force_n({0.7, {0.0, 0.0}, {0.0, 0.0}});
  EXPECT_NEAR(force.x, 0.0, 1e-12);
  EXPECT_NEAR(force.y, 30.0, 1e-12);
}

TEST(SimulatedOperator, KnobOnAMovingSetPointFeelsOnlyTheFeedforward) {
  const ManeuverPlan plan =
      ManeuverPlan::compile({"move:0.02,0.05"}, default_shift_pattern(), {0.0, 0.0});
  SimulatedOperator hand_operator(grip_preset("relaxed"), plan);
  const double t_s = 0.1;
  const HandTarget target = plan.evaluate(t_s);
  ASSERT_GT(norm(target.velocity_m_s), 0.01);  // really moving
  const Vec2 force = hand_operator.knob_force_n({t_s, target.position_m, target.velocity_m_s});
  EXPECT_NEAR(norm(force), 0.0, 1e-9);
}

TEST(SimulatedOperator, DisplacedKnobIsPulledBackTowardTheSetPoint) {
  const GripPreset& grip = grip_preset("relaxed");
  SimulatedOperator hand_operator(grip, press_plan());
  const double t_s = 0.7;  // during the hold: set-point (0, 0), 30 N forward
  const Vec2 force = hand_operator.knob_force_n({t_s, {0.01, 0.02}, {0.0, 0.0}});
  EXPECT_NEAR(force.x, -grip.stiffness_n_per_m * 0.01, 1e-9);
  EXPECT_NEAR(force.y, 30.0 - grip.stiffness_n_per_m * 0.02, 1e-9);
  EXPECT_LT(force.x, 0.0);
}

TEST(SimulatedOperator, MovingKnobIsDampedAgainstItsVelocity) {
  const GripPreset& grip = grip_preset("co-contracted");
  SimulatedOperator hand_operator(grip, press_plan());
  const Vec2 force = hand_operator.knob_force_n({2.0, {0.0, 0.0}, {0.5, -0.2}});
  EXPECT_NEAR(force.x, -grip.damping_n_s_per_m * 0.5, 1e-9);
  EXPECT_NEAR(force.y, grip.damping_n_s_per_m * 0.2, 1e-9);
}

TEST(SimulatedOperator, AttachedMassIsTheGripMass) {
  for (const GripPreset& grip : grip_presets()) {
    const SimulatedOperator hand_operator(grip, press_plan());
    EXPECT_DOUBLE_EQ(hand_operator.attached_mass_kg(), grip.mass_kg) << grip.name;
  }
}

TEST(SimulatedOperator, LastTargetIsThePlanAtTheKnobTime) {
  const ManeuverPlan plan =
      ManeuverPlan::compile({"move:0.02,0.05"}, default_shift_pattern(), {0.0, 0.0});
  SimulatedOperator hand_operator(grip_preset("firm"), plan);
  hand_operator.knob_force_n({0.12, {0.0, 0.0}, {0.0, 0.0}});
  const HandTarget expected = plan.evaluate(0.12);
  EXPECT_EQ(hand_operator.last_target().position_m, expected.position_m);
  EXPECT_EQ(hand_operator.last_target().velocity_m_s, expected.velocity_m_s);
}

// An internal model that expects a constant push-back and records what it saw.
class ConstantExpectation final : public ForceExpectation {
 public:
  explicit ConstantExpectation(Vec2 force_n) : force_n_(force_n) {}
  Vec2 expected_device_force_n(const HandTarget& planned, double time_s,
                               const KnobKinematics& measured) noexcept override {
    seen_time_s = time_s;
    seen_position_m = planned.position_m;
    seen_velocity_m_s = planned.velocity_m_s;
    seen_measured_m = measured.position_m;
    return force_n_;
  }
  Vec2 seen_measured_m{};
  double seen_time_s{-1.0};
  Vec2 seen_position_m{};
  Vec2 seen_velocity_m_s{};

 private:
  Vec2 force_n_;
};

TEST(SimulatedOperator, InternalModelFeedForwardCountersTheExpectedPushBack) {
  const ManeuverPlan plan =
      ManeuverPlan::compile({"move:0.02,0.05"}, default_shift_pattern(), {0.0, 0.0});
  ConstantExpectation expectation({-12.0, 30.0});
  SimulatedOperator anticipating(grip_preset("fingertip"), plan, &expectation);
  SimulatedOperator naive(grip_preset("fingertip"), plan);
  const KnobKinematics knob{0.1, {0.004, 0.01}, {0.02, 0.1}};
  const Vec2 with_model = anticipating.knob_force_n(knob);
  const Vec2 without = naive.knob_force_n(knob);
  // The hand adds exactly the opposite of what it expects the lever to do...
  EXPECT_NEAR(with_model.x - without.x, 12.0, 1e-9);
  EXPECT_NEAR(with_model.y - without.y, -30.0, 1e-9);
  // ...evaluated on its planned path, not at the measured knob.
  const HandTarget planned = plan.evaluate(0.1);
  EXPECT_EQ(expectation.seen_time_s, 0.1);
  EXPECT_EQ(expectation.seen_position_m, planned.position_m);
  EXPECT_EQ(expectation.seen_velocity_m_s, planned.velocity_m_s);
  EXPECT_EQ(expectation.seen_measured_m, knob.position_m);
}

TEST(SimulatedOperator, InternalModelForceIsStillSaturatedAtTheHandLimit) {
  const ManeuverPlan plan = ManeuverPlan::compile({"hold:1"}, default_shift_pattern(), {0.0, 0.0});
  ConstantExpectation expectation({0.0, -500.0});
  const GripPreset& grip = grip_preset("relaxed");
  SimulatedOperator anticipating(grip, plan, &expectation);
  const Vec2 force = anticipating.knob_force_n({0.5, {0.0, 0.0}, {0.0, 0.0}});
  EXPECT_NEAR(norm(force), grip.max_force_n, 1e-9);
  EXPECT_GT(force.y, 0.0);
}

TEST(PacedOperator, APlanFollowedByTheKnobRunsOnTheClock) {
  const ManeuverPlan plan =
      ManeuverPlan::compile({"move:0.02,0.05"}, default_shift_pattern(), {0.0, 0.0});
  Pacing pacing;
  pacing.wait_for_knob = true;
  SimulatedOperator hand_operator(grip_preset("relaxed"), plan, nullptr, pacing);
  for (int k = 1; k <= 500; ++k) {
    const double t = k * 1e-3;
    const HandTarget target = plan.evaluate(t);
    hand_operator.knob_force_n({t, target.position_m, target.velocity_m_s});
  }
  EXPECT_NEAR(hand_operator.plan_time_s(), 0.5, 0.002);
}

TEST(PacedOperator, WaitsForAKnobThatLagsAndNeverStopsCompletely) {
  const ManeuverPlan plan =
      ManeuverPlan::compile({"move:0,0.05:0.2"}, default_shift_pattern(), {0.0, 0.0});
  Pacing pacing;
  pacing.wait_for_knob = true;
  SimulatedOperator hand_operator(grip_preset("relaxed"), plan, nullptr, pacing);
  // The knob is held at the start: once the plan is more than wait_full_m
  // ahead, its clock runs at min_rate only.
  double full_rate_until_s = -1.0;
  for (int k = 1; k <= 2000; ++k) {
    const double t = k * 1e-3;
    hand_operator.knob_force_n({t, {0.0, 0.0}, {0.0, 0.0}});
    if (full_rate_until_s < 0.0 && hand_operator.plan_time_s() < t - 1e-9) {
      full_rate_until_s = t;
    }
  }
  const double lag_m = norm(hand_operator.last_target().position_m);
  // Full speed only until the lag passes wait_start_m, then at least
  // min_rate and at most full speed: between these bounds, far behind 2 s.
  ASSERT_GT(full_rate_until_s, 0.0);
  EXPECT_GE(hand_operator.plan_time_s(),
            full_rate_until_s + pacing.min_rate * (2.0 - full_rate_until_s) - 1e-3);
  EXPECT_LT(hand_operator.plan_time_s(), 0.5 * plan.duration_s() + pacing.min_rate * 2.0);
  EXPECT_GT(lag_m, pacing.wait_full_m);
  EXPECT_FALSE(hand_operator.finished());
}

}  // namespace
}  // namespace gearshift::sim
