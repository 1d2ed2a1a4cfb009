#include "gearshift/sim/maneuver.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/sim/shift_pattern.hpp"

namespace gearshift::sim {
namespace {

ManeuverPlan compile(const std::vector<std::string>& specs, Vec2 start_m = {},
                     const PlannerSettings& settings = {}) {
  return ManeuverPlan::compile(specs, default_shift_pattern(), start_m, settings);
}

Vec2 slot_of(const std::string& gear) {
  const ShiftPattern& pattern = default_shift_pattern();
  if (gear == "N") return {pattern.neutral_selection_m, 0.0};
  const GearSlot* slot = pattern.find(gear);
  EXPECT_NE(slot, nullptr) << gear;
  return slot ? Vec2{slot->selection_m, slot->engagement_m} : Vec2{};
}

double peak_speed(const ManeuverPlan& plan, double from_s, double to_s, double dt_s = 1e-5) {
  double peak = 0.0;
  for (double t = from_s; t < to_s; t += dt_s) {
    peak = std::max(peak, norm(plan.evaluate(t).velocity_m_s));
  }
  return peak;
}

// ---------------------------------------------------------------- pattern

TEST(DefaultShiftPattern, PlacesSixGearsAndReverseOnTwentyMillimetrePlanes) {
  const ShiftPattern& pattern = default_shift_pattern();
  EXPECT_EQ(pattern.name, "generic-6r");
  EXPECT_DOUBLE_EQ(pattern.neutral_selection_m, 0.0);
  ASSERT_EQ(pattern.gears.size(), 7u);
  const struct {
    const char* gear;
    double selection_m;
    double engagement_m;
  } expected[] = {{"R", -0.040, 0.050}, {"1", -0.020, 0.050}, {"2", -0.020, -0.050},
                  {"3", 0.0, 0.050},    {"4", 0.0, -0.050},   {"5", 0.020, 0.050},
                  {"6", 0.020, -0.050}};
  for (const auto& e : expected) {
    const GearSlot* slot = pattern.find(e.gear);
    ASSERT_NE(slot, nullptr) << e.gear;
    EXPECT_EQ(slot->name, e.gear);
    EXPECT_NEAR(slot->selection_m, e.selection_m, 1e-12) << e.gear;
    EXPECT_NEAR(slot->engagement_m, e.engagement_m, 1e-12) << e.gear;
  }
}

TEST(DefaultShiftPattern, FindReturnsNullForAnUnknownGear) {
  EXPECT_EQ(default_shift_pattern().find("7"), nullptr);
  EXPECT_EQ(default_shift_pattern().find("N"), nullptr);  // neutral is not a slot
  EXPECT_EQ(default_shift_pattern().find(""), nullptr);
}

// ---------------------------------------------------------------- move

TEST(MinimumJerkMove, StartsAndEndsAtRestOnTheRequestedPoints) {
  const Vec2 start{-0.01, 0.005};
  const ManeuverPlan plan = compile({"move:0.02,0.05"}, start);
  ASSERT_FALSE(plan.segments().empty());
  const Segment& move = plan.segments().front();
  ASSERT_EQ(move.kind, SegmentKind::MinimumJerk);

  const HandTarget at_start = plan.evaluate(move.start_s);
  EXPECT_NEAR(at_start.position_m.x, start.x, 1e-12);
  EXPECT_NEAR(at_start.position_m.y, start.y, 1e-12);
  EXPECT_NEAR(norm(at_start.velocity_m_s), 0.0, 1e-12);

  const HandTarget at_end = plan.evaluate(move.end_s - 1e-9);
  EXPECT_NEAR(at_end.position_m.x, 0.02, 1e-9);
  EXPECT_NEAR(at_end.position_m.y, 0.05, 1e-9);
  EXPECT_NEAR(norm(at_end.velocity_m_s), 0.0, 1e-9);

  // Zero acceleration at both ends too: the speed grows only cubically.
  const double duration = move.end_s - move.start_s;
  const double early = 1e-3 * duration;
  const double peak = peak_speed(plan, move.start_s, move.end_s, duration / 1000.0);
  EXPECT_LT(norm(plan.evaluate(move.start_s + early).velocity_m_s), 1e-4 * peak);
  EXPECT_LT(norm(plan.evaluate(move.end_s - early).velocity_m_s), 1e-4 * peak);

  ASSERT_EQ(plan.steps().size(), 1u);
  EXPECT_NEAR(plan.steps()[0].target_m.x, 0.02, 1e-12);
  EXPECT_NEAR(plan.steps()[0].target_m.y, 0.05, 1e-12);
}

TEST(MinimumJerkMove, PeakSpeedIsTheRequestedSpeedWithinOnePercent) {
  for (const double speed : {0.3, 0.8, 1.5, 2.4}) {
    const ManeuverPlan plan = compile({"move:0,0.2:" + std::to_string(speed)});
    const Segment& move = plan.segments().front();
    ASSERT_GT(move.end_s - move.start_s, PlannerSettings{}.min_move_duration_s);
    EXPECT_NEAR(peak_speed(plan, move.start_s, move.end_s), speed, 0.01 * speed) << speed;
  }
}

TEST(MinimumJerkMove, UsesThePlannerPeakSpeedByDefault) {
  PlannerSettings settings;
  settings.peak_speed_m_s = 0.7;
  const ManeuverPlan plan = compile({"move:0.06,0.08"}, {}, settings);  // 0.1 m diagonal
  const Segment& move = plan.segments().front();
  EXPECT_NEAR(peak_speed(plan, move.start_s, move.end_s), 0.7, 0.007);
}

TEST(MinimumJerkMove, ShortMoveTakesTheMinimumDurationAndStaysSlower) {
  const ManeuverPlan plan = compile({"move:0,0.001"});
  const Segment& move = plan.segments().front();
  EXPECT_NEAR(move.end_s - move.start_s, PlannerSettings{}.min_move_duration_s, 1e-12);
  EXPECT_LT(peak_speed(plan, move.start_s, move.end_s), PlannerSettings{}.peak_speed_m_s);
}

TEST(MinimumJerkMove, AcceptsAnExplicitPlusSign) {
  const ManeuverPlan plan = compile({"move:+0.02,-0.05"});
  EXPECT_NEAR(plan.steps()[0].target_m.x, 0.02, 1e-12);
  EXPECT_NEAR(plan.steps()[0].target_m.y, -0.05, 1e-12);
}

// ---------------------------------------------------------------- hold

TEST(Hold, KeepsTheSetPointForTheRequestedTimePlusSettle) {
  const ManeuverPlan plan = compile({"move:0.02,0.05;hold:2"});
  ASSERT_EQ(plan.steps().size(), 2u);
  const ManeuverStep& hold = plan.steps()[1];
  EXPECT_NEAR(hold.end_s - hold.start_s, 2.0 + PlannerSettings{}.settle_s, 1e-12);
  for (double t = hold.start_s; t < hold.end_s; t += 0.01) {
    const HandTarget target = plan.evaluate(t);
    EXPECT_EQ(target.position_m, (Vec2{0.02, 0.05})) << t;
    EXPECT_EQ(target.velocity_m_s, (Vec2{})) << t;
    EXPECT_EQ(target.feedforward_force_n, (Vec2{})) << t;
  }
}

// ---------------------------------------------------------------- sweep

TEST(Sweep, ReachesPlusAndMinusAmplitudeAndEndsAtItsCentre) {
  const ManeuverPlan plan = compile({"move:0.01,0.02;sweep:engagement:0.01:0.8:3"});
  const ManeuverStep& sweep = plan.steps()[1];
  double highest = -1.0;
  double lowest = 1.0;
  int centre_crossings = 0;
  double previous_side = 0.0;
  for (double t = sweep.start_s; t < sweep.end_s; t += 1e-4) {
    const Vec2 p = plan.evaluate(t).position_m;
    EXPECT_NEAR(p.x, 0.01, 1e-12) << t;  // other axis untouched
    highest = std::max(highest, p.y);
    lowest = std::min(lowest, p.y);
    const double offset = p.y - 0.02;
    if (std::abs(offset) > 1e-6) {
      const double side = offset > 0 ? 1.0 : -1.0;
      if (previous_side != 0.0 && side != previous_side) ++centre_crossings;
      previous_side = side;
    }
  }
  EXPECT_NEAR(highest, 0.03, 1e-6);
  EXPECT_NEAR(lowest, 0.01, 1e-6);
  // c -> +A -> -A -> +A -> -A -> +A -> -A -> c: 2 C - 1 crossings for C = 3.
  EXPECT_EQ(centre_crossings, 5);
  EXPECT_NEAR(sweep.target_m.x, 0.01, 1e-12);
  EXPECT_NEAR(sweep.target_m.y, 0.02, 1e-12);
  const HandTarget after = plan.evaluate(sweep.end_s - 1e-9);
  EXPECT_NEAR(after.position_m.y, 0.02, 1e-9);
}

TEST(Sweep, LastsCyclesTimesPeriodPlusSettle) {
  const ManeuverPlan plan = compile({"sweep:selection:0.005:0.4:7"});
  const ManeuverStep& sweep = plan.steps()[0];
  EXPECT_NEAR(sweep.end_s - sweep.start_s, 7 * 0.4 + PlannerSettings{}.settle_s, 1e-9);
}

TEST(Sweep, UsesThePlannerDefaultsForPeriodAndCycles) {
  PlannerSettings settings;
  settings.default_sweep_period_s = 0.6;
  settings.default_sweep_cycles = 4;
  const ManeuverPlan plan = compile({"sweep:selection:0.005"}, {}, settings);
  EXPECT_NEAR(plan.duration_s(), 4 * 0.6 + settings.settle_s, 1e-9);
}

TEST(Sweep, SpeedIsTheSameOnHalfAndFullLegs) {
  // Peak 7.5 A / P on every leg: the quarter-period legs are not faster.
  const ManeuverPlan plan = compile({"sweep:selection:0.02:1:1"});
  const auto& segments = plan.segments();
  ASSERT_GE(segments.size(), 3u);
  const double first = peak_speed(plan, segments[0].start_s, segments[0].end_s);
  const double middle = peak_speed(plan, segments[1].start_s, segments[1].end_s);
  EXPECT_NEAR(first, middle, 0.01 * middle);
  EXPECT_NEAR(middle, 7.5 * 0.02 / 1.0, 0.01 * middle);
}

// ---------------------------------------------------------------- press

TEST(Press, ForceRampsUpHoldsAndRampsBackToZero) {
  PlannerSettings settings;
  settings.force_ramp_s = 0.3;
  const ManeuverPlan plan = compile({"press:selection:-40:0.5"}, {}, settings);
  const ManeuverStep& press = plan.steps()[0];
  const double t0 = press.start_s;
  EXPECT_NEAR(press.end_s - t0, 0.3 + 0.5 + 0.3 + settings.settle_s, 1e-12);

  EXPECT_NEAR(plan.evaluate(t0).feedforward_force_n.x, 0.0, 1e-12);
  // The smooth ramp is symmetric: half the force at half the ramp.
  EXPECT_NEAR(plan.evaluate(t0 + 0.15).feedforward_force_n.x, -20.0, 1e-9);
  double previous = 0.0;
  for (double t = t0; t < t0 + 0.3; t += 1e-3) {
    const Vec2 force = plan.evaluate(t).feedforward_force_n;
    EXPECT_EQ(force.y, 0.0);
    EXPECT_LE(force.x, previous + 1e-12) << t;  // grows in magnitude monotonically
    previous = force.x;
  }
  for (double t = t0 + 0.3; t < t0 + 0.8; t += 0.01) {
    EXPECT_NEAR(plan.evaluate(t).feedforward_force_n.x, -40.0, 1e-12) << t;
  }
  EXPECT_NEAR(plan.evaluate(t0 + 0.8 + 0.15).feedforward_force_n.x, -20.0, 1e-9);
  for (double t = t0 + 1.1; t < plan.duration_s() + 1.0; t += 0.01) {
    EXPECT_EQ(plan.evaluate(t).feedforward_force_n, (Vec2{})) << t;
  }
}

TEST(Press, ForceRampIsSmoothAtBothEnds) {
  const ManeuverPlan plan = compile({"press:engagement:60:0"});
  const double ramp = PlannerSettings{}.force_ramp_s;
  // Min-jerk shape: F < 10 F_max (t/T)^3 near the start (and mirrored at
  // the end): no step in the force or its slope.
  const double early = 1e-3 * ramp;
  EXPECT_LT(plan.evaluate(early).feedforward_force_n.y, 60.0 * 10.0 * 1e-9);
  EXPECT_GT(plan.evaluate(ramp - early).feedforward_force_n.y, 60.0 * (1.0 - 10.0 * 1e-9));
}

TEST(Press, SetPointStaysPutDuringThePress) {
  const Vec2 fifth = slot_of("5");
  const ManeuverPlan plan = compile({"press:engagement:25:1"}, fifth);
  for (double t = 0.0; t < plan.duration_s() + 0.5; t += 1e-3) {
    const HandTarget target = plan.evaluate(t);
    EXPECT_EQ(target.position_m, fifth) << t;
    EXPECT_EQ(target.velocity_m_s, (Vec2{})) << t;
  }
}

TEST(Press, DitherOnlyMovesTheSecondHalfOfTheHoldAroundThePush) {
  PlannerSettings settings;
  settings.force_ramp_s = 0.2;
  const ManeuverPlan plan = compile({"press:engagement:20:1:0.5:10"}, {}, settings);
  const double hold_from = plan.steps()[0].start_s + 0.2;
  for (double t = hold_from; t < hold_from + 0.5; t += 1e-3) {
    EXPECT_NEAR(plan.evaluate(t).feedforward_force_n.y, 20.0, 1e-12) << t;
  }
  double low = 1e9;
  double high = -1e9;
  for (double t = hold_from + 0.5; t < hold_from + 1.0; t += 1e-3) {
    const double f = plan.evaluate(t).feedforward_force_n.y;
    low = std::min(low, f);
    high = std::max(high, f);
  }
  EXPECT_NEAR(low, 19.5, 1e-3);
  EXPECT_NEAR(high, 20.5, 1e-3);
}

TEST(Push, RampsToTheNewLevelAndKeepsItUntilTheNextPush) {
  PlannerSettings settings;
  settings.settle_s = 0.0;
  const ManeuverPlan plan = compile(
      {"push:engagement:12:0.2", "hold:0.3", "push:engagement:5:0.1", "push:selection:3:0.1"}, {},
      settings);
  EXPECT_NEAR(plan.evaluate(0.1).feedforward_force_n.y, 6.0, 1e-9);  // symmetric ramp
  EXPECT_NEAR(plan.evaluate(0.4).feedforward_force_n.y, 12.0, 1e-12);
  EXPECT_NEAR(plan.evaluate(0.6).feedforward_force_n.y, 5.0, 1e-12);
  const Vec2 end = plan.evaluate(2.0).feedforward_force_n;
  EXPECT_NEAR(end.x, 3.0, 1e-12);
  EXPECT_NEAR(end.y, 5.0, 1e-12);  // the other axis keeps its push
  EXPECT_EQ(plan.evaluate(2.0).position_m, (Vec2{}));
}

// ---------------------------------------------------------------- sequence

const std::vector<std::string> kTour = {"N", "1", "2", "3", "4", "5", "6", "N", "R"};

TEST(Sequence, VisitsEachGearSlotInOrder) {
  const ManeuverPlan plan = compile({"sequence:N,1,2,3,4,5,6,N,R"});
  ASSERT_EQ(plan.steps().size(), 1u);
  // The set-point rests (a settle hold) once per gear, on that gear's slot.
  std::vector<Vec2> rests;
  for (const Segment& segment : plan.segments()) {
    if (segment.kind == SegmentKind::Hold) rests.push_back(segment.from_m);
  }
  ASSERT_EQ(rests.size(), kTour.size());
  for (std::size_t i = 0; i < kTour.size(); ++i) {
    const Vec2 slot = slot_of(kTour[i]);
    EXPECT_NEAR(rests[i].x, slot.x, 1e-12) << kTour[i];
    EXPECT_NEAR(rests[i].y, slot.y, 1e-12) << kTour[i];
  }
  EXPECT_EQ(plan.steps()[0].target_m, slot_of("R"));
}

TEST(Sequence, OneGearPerStepEndsEachStepOnThatGearsSlot) {
  std::vector<std::string> specs;
  for (const std::string& gear : kTour) specs.push_back("sequence:" + gear);
  const ManeuverPlan plan = compile(specs);
  ASSERT_EQ(plan.steps().size(), kTour.size());
  for (std::size_t i = 0; i < kTour.size(); ++i) {
    const Vec2 slot = slot_of(kTour[i]);
    const Vec2 reached = plan.evaluate(plan.steps()[i].end_s - 1e-9).position_m;
    EXPECT_NEAR(reached.x, slot.x, 1e-9) << kTour[i];
    EXPECT_NEAR(reached.y, slot.y, 1e-9) << kTour[i];
  }
}

void expect_plane_changes_only_in_the_neutral_lane(const ManeuverPlan& plan) {
  const double dt = 1e-4;
  Vec2 previous = plan.evaluate(0.0).position_m;
  int selection_changes = 0;
  for (double t = dt; t <= plan.duration_s() + dt; t += dt) {
    const HandTarget target = plan.evaluate(t);
    const bool selection_moving = target.position_m.x != previous.x || target.velocity_m_s.x != 0.0;
    if (selection_moving) {
      ++selection_changes;
      ASSERT_LT(std::abs(target.position_m.y), 1e-9) << "t = " << t;
      ASSERT_LT(std::abs(previous.y), 1e-9) << "t = " << t;
    }
    previous = target.position_m;
  }
  EXPECT_GT(selection_changes, 0);  // the check above did run
}

TEST(Sequence, ChangesPlaneOnlyInTheNeutralLane) {
  expect_plane_changes_only_in_the_neutral_lane(compile({"sequence:N,1,2,3,4,5,6,N,R"}));
}

TEST(Sequence, StartingInGearFirstLeavesTheGate) {
  const ManeuverPlan plan = compile({"sequence:2"}, slot_of("5"));
  expect_plane_changes_only_in_the_neutral_lane(plan);
  EXPECT_EQ(plan.steps()[0].target_m, slot_of("2"));
}

TEST(Sequence, NeutralReturnsToTheRestPlane) {
  const ManeuverPlan plan = compile({"sequence:N"}, slot_of("R"));
  expect_plane_changes_only_in_the_neutral_lane(plan);
  EXPECT_EQ(plan.steps()[0].target_m, slot_of("N"));
}

TEST(Sequence, ShiftsAtThePlannerSpeed) {
  // 3 -> 4 is one straight 0.1 m path: out of 3rd, through neutral, into 4th
  // as two 50 mm legs, each at the planner's peak speed.
  const ManeuverPlan plan = compile({"sequence:3,4"});
  const double peak = peak_speed(plan, 0.0, plan.duration_s());
  EXPECT_NEAR(peak, PlannerSettings{}.peak_speed_m_s, 0.01 * PlannerSettings{}.peak_speed_m_s);
}

// ---------------------------------------------------------------- composition

void expect_same_plan(const ManeuverPlan& a, const ManeuverPlan& b) {
  ASSERT_EQ(a.steps().size(), b.steps().size());
  for (std::size_t i = 0; i < a.steps().size(); ++i) {
    EXPECT_EQ(a.steps()[i].text, b.steps()[i].text);
    EXPECT_DOUBLE_EQ(a.steps()[i].start_s, b.steps()[i].start_s);
    EXPECT_DOUBLE_EQ(a.steps()[i].end_s, b.steps()[i].end_s);
    EXPECT_EQ(a.steps()[i].target_m, b.steps()[i].target_m);
  }
  EXPECT_DOUBLE_EQ(a.duration_s(), b.duration_s());
  for (double t = 0.0; t < a.duration_s(); t += 1e-3) {
    EXPECT_EQ(a.evaluate(t).position_m, b.evaluate(t).position_m) << t;
  }
}

TEST(Composition, SeveralSpecsAndSemicolonsDescribeTheSamePlan) {
  const ManeuverPlan separate =
      compile({"move:0.01,0.02", "hold:0.5", "sweep:selection:0.005", "press:engagement:10"});
  const ManeuverPlan grouped =
      compile({"move:0.01,0.02; hold:0.5", "sweep:selection:0.005;press:engagement:10"});
  const ManeuverPlan one_line =
      compile({" ;move:0.01,0.02;;hold:0.5 ;\tsweep:selection:0.005; press:engagement:10;"});
  ASSERT_EQ(separate.steps().size(), 4u);
  EXPECT_EQ(separate.steps()[1].text, "hold:0.5");
  expect_same_plan(separate, grouped);
  expect_same_plan(separate, one_line);
  EXPECT_EQ(one_line.steps()[2].text, "sweep:selection:0.005");
}

TEST(Composition, EachStepStartsWhereThePreviousOneEnded) {
  const ManeuverPlan plan =
      compile({"move:0.02,0.05;sweep:engagement:0.004:0.5:1", "sequence:3,R;press:selection:15"});
  const auto& steps = plan.steps();
  ASSERT_EQ(steps.size(), 4u);
  EXPECT_EQ(steps.front().start_s, 0.0);
  EXPECT_DOUBLE_EQ(steps.back().end_s, plan.duration_s());
  for (std::size_t i = 1; i < steps.size(); ++i) {
    EXPECT_DOUBLE_EQ(steps[i].start_s, steps[i - 1].end_s);
    const Vec2 at_start = plan.evaluate(steps[i].start_s).position_m;
    EXPECT_NEAR(at_start.x, steps[i - 1].target_m.x, 1e-12) << i;
    EXPECT_NEAR(at_start.y, steps[i - 1].target_m.y, 1e-12) << i;
  }
  // Segments tile [0, duration) without gaps and belong to ordered steps.
  const auto& segments = plan.segments();
  EXPECT_EQ(segments.front().start_s, 0.0);
  for (std::size_t i = 1; i < segments.size(); ++i) {
    EXPECT_EQ(segments[i].start_s, segments[i - 1].end_s);
    EXPECT_GE(segments[i].step_index, segments[i - 1].step_index);
    EXPECT_EQ(segments[i].from_m, segments[i - 1].to_m);
  }
  EXPECT_EQ(segments.back().end_s, plan.duration_s());
}

// ---------------------------------------------------------------- evaluation

ManeuverPlan everything_plan() {
  return compile({"move:-0.01,0.03:1.2;hold:0.2;sweep:selection:0.008:0.3:2",
                  "press:engagement:-30:0.2;sequence:N,1,6,R,N;move:0,0.001"},
                 {0.004, -0.002});
}

TEST(Evaluation, PositionIsContinuousAndVelocityIsItsDerivative) {
  const ManeuverPlan plan = everything_plan();
  const double dt = 1e-4;
  const double max_speed_m_s = 3.0;  // the grammar's speed limit
  Vec2 previous = plan.evaluate(-dt).position_m;
  for (double t = 0.0; t <= plan.duration_s() + dt; t += dt) {
    const HandTarget target = plan.evaluate(t);
    ASSERT_LE(norm(target.position_m - previous), max_speed_m_s * dt) << "t = " << t;
    // Central difference of the position matches the reported velocity
    // (truncation error dt^2/6 * jerk, about 1e-6 m/s here).
    const Vec2 slope =
        (plan.evaluate(t + dt / 2).position_m - plan.evaluate(t - dt / 2).position_m) / dt;
    ASSERT_LT(norm(slope - target.velocity_m_s), 1e-4) << "t = " << t;
    previous = target.position_m;
  }
}

TEST(Evaluation, BeforeTheStartIsTheStartAndAfterTheEndIsTheFinalPointAtRest) {
  const Vec2 start{0.004, -0.002};
  const ManeuverPlan plan = compile({"move:0.02,0.05;press:engagement:20:0.1"}, start);
  for (const double t : {-1.0, -1e-9, std::nan("")}) {
    const HandTarget target = plan.evaluate(t);
    EXPECT_EQ(target.position_m, start) << t;
    EXPECT_EQ(target.velocity_m_s, (Vec2{})) << t;
    EXPECT_EQ(target.feedforward_force_n, (Vec2{})) << t;
  }
  for (const double t : {plan.duration_s(), plan.duration_s() + 1.0, 1e9}) {
    const HandTarget target = plan.evaluate(t);
    EXPECT_EQ(target.position_m, (Vec2{0.02, 0.05})) << t;
    EXPECT_EQ(target.velocity_m_s, (Vec2{})) << t;
    EXPECT_EQ(target.feedforward_force_n, (Vec2{})) << t;  // released after the press
  }
}

TEST(Evaluation, AnyOrderOfTimesGivesTheSameTargetsAsForward) {
  const ManeuverPlan forward_plan = everything_plan();
  std::vector<double> times;
  for (double t = -0.1; t < forward_plan.duration_s() + 0.1; t += 0.0037) times.push_back(t);
  std::vector<HandTarget> forward;
  for (const double t : times) forward.push_back(forward_plan.evaluate(t));

  const ManeuverPlan shuffled_plan = everything_plan();
  std::vector<std::size_t> order(times.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::mt19937 random(1234);
  std::shuffle(order.begin(), order.end(), random);
  for (const std::size_t i : order) {
    const HandTarget target = shuffled_plan.evaluate(times[i]);
    ASSERT_EQ(target.position_m, forward[i].position_m) << times[i];
    ASSERT_EQ(target.velocity_m_s, forward[i].velocity_m_s) << times[i];
    ASSERT_EQ(target.feedforward_force_n, forward[i].feedforward_force_n) << times[i];
  }
  // And running backwards, one sample at a time.
  for (std::size_t i = times.size(); i-- > 0;) {
    ASSERT_EQ(shuffled_plan.evaluate(times[i]).position_m, forward[i].position_m) << times[i];
  }
}

TEST(Evaluation, EmptyPlanHoldsTheOrigin) {
  const ManeuverPlan plan;
  EXPECT_EQ(plan.duration_s(), 0.0);
  EXPECT_EQ(plan.evaluate(1.0).position_m, (Vec2{}));
  EXPECT_EQ(plan.step_at(1.0), -1);
}

TEST(StepAt, ReportsTheStepActiveAtEachTime) {
  const ManeuverPlan plan = compile({"hold:1;move:0.01,0.01;press:selection:5:0.2"});
  const auto& steps = plan.steps();
  ASSERT_EQ(steps.size(), 3u);
  for (std::size_t i = 0; i < steps.size(); ++i) {
    EXPECT_EQ(plan.step_at(0.5 * (steps[i].start_s + steps[i].end_s)), static_cast<int>(i));
    EXPECT_EQ(plan.step_at(steps[i].start_s), static_cast<int>(i));
  }
  EXPECT_EQ(plan.step_at(-1.0), 0);
  EXPECT_EQ(plan.step_at(plan.duration_s()), 2);
  EXPECT_EQ(plan.step_at(plan.duration_s() + 100.0), 2);
  // Segments agree with the steps they are tagged with.
  for (const Segment& segment : plan.segments()) {
    EXPECT_EQ(plan.step_at(segment.start_s), segment.step_index);
  }
}

TEST(Composition, TheExamplesInTheDocumentationCompile) {
  // docs/maneuvers.md "Examples".
  EXPECT_NO_THROW(compile({"sequence:1;hold:0.5;sequence:2,3,4,5,6,N,R"}));
  EXPECT_NO_THROW(compile({"move:0,0.055:1.2;press:engagement:40:2"}));
  EXPECT_NO_THROW(compile({"sweep:engagement:0.0002:0.05:20"}));
  EXPECT_NO_THROW(compile({"move:0.02,0", "sweep:selection:0.005:0.5:4"}));
}

// ---------------------------------------------------------------- bad specs

struct BadSpec {
  std::vector<std::string> specs;
  std::vector<std::string> message_parts;  // each must appear in the message
};

TEST(BadSpecs, EachIsRejectedWithTheStepAndTheExpectedForm) {
  const std::string move_form = "move:SEL_M,ENG_M[:SPEED_M_S]";
  const std::string hold_form = "hold:SECONDS";
  const std::string sweep_form = "sweep:AXIS:AMPLITUDE_M[:PERIOD_S[:CYCLES]]";
  const std::string press_form = "press:AXIS:FORCE_N[:HOLD_S[:DITHER_N[:DITHER_HZ]]]";
  const std::string gears = "expected one of N, 1, 2, 3, 4, 5, 6, R";
  const std::vector<BadSpec> cases = {
      {{}, {"no maneuver", "expected STEP"}},
      {{""}, {"maneuver 1 ''", "has no step", "hold, move, sweep, push, press, sequence"}},
      {{" ; ;"}, {"maneuver 1", "has no step"}},
      {{"hold:1", ""}, {"maneuver 2 ''", "has no step"}},
      {{"jump:1"},
       {"step 1 'jump:1'", "unknown step kind 'jump'",
        "expected one of hold, move, sweep, push, press, sequence"}},
      {{"HOLD:1"}, {"step 1 'HOLD:1'", "unknown step kind"}},
      {{"hold"}, {"step 1 'hold'", hold_form}},
      {{"hold:"}, {"step 1 'hold:'", hold_form}},
      {{"hold:1:2"}, {"step 1 'hold:1:2'", hold_form}},
      {{"hold:0"}, {"step 1 'hold:0'", "out of range", "0 < SECONDS <= 600", hold_form}},
      {{"hold:601"}, {"step 1 'hold:601'", "out of range", hold_form}},
      {{"hold:-2"}, {"out of range", hold_form}},
      {{"hold:nan"}, {"step 1 'hold:nan'", "not a finite number", hold_form}},
      {{"hold:inf"}, {"not a finite number", hold_form}},
      {{"hold:+-1"}, {"not a finite number", hold_form}},
      {{"hold:1;hold:2;hold:x"}, {"step 3 'hold:x'", "SECONDS 'x'", hold_form}},
      {{"move:0.1"}, {"step 1 'move:0.1'", "expected " + move_form}},
      {{"hold:1;move:0,0.03x"}, {"step 2 'move:0,0.03x'", "ENG_M '0.03x'", move_form}},
      {{"move:0.03x,0"}, {"SEL_M '0.03x'", move_form}},
      {{"move:,0.03"}, {"step 1 'move:,0.03'", "SEL_M", move_form}},
      {{"move:0,0,0"}, {"step 1 'move:0,0,0'", move_form}},
      {{"move:0,0.03:"}, {"SPEED_M_S", move_form}},
      {{"move:0,0.03:1:2"}, {"step 1 'move:0,0.03:1:2'", move_form}},
      {{"move:0,0.03:0"}, {"SPEED_M_S 0 is out of range", "0 < SPEED_M_S <= 3", move_form}},
      {{"move:0,0.03:5"}, {"SPEED_M_S 5 is out of range", move_form}},
      {{"move:0.3,0"}, {"SEL_M 0.3 is out of range", "|SEL_M| <= 0.2", move_form}},
      {{"move:0,-0.25"}, {"ENG_M -0.25 is out of range", move_form}},
      {{"move:1e999,0"}, {"not a finite number", move_form}},
      {{"move:0x10,0"}, {"SEL_M '0x10'", move_form}},
      {{"move:nan,0"}, {"not a finite number", move_form}},
      {{"sweep:engagement"}, {"step 1 'sweep:engagement'", sweep_form}},
      {{"sweep:roll:0.01"}, {"unknown AXIS 'roll'", "selection or engagement", sweep_form}},
      {{"sweep:engagement:0"}, {"AMPLITUDE_M 0 is out of range", sweep_form}},
      {{"sweep:engagement:0.2"}, {"AMPLITUDE_M 0.2 is out of range", sweep_form}},
      {{"sweep:engagement:0.01:0"}, {"PERIOD_S 0 is out of range", sweep_form}},
      {{"sweep:engagement:0.01:61"}, {"PERIOD_S 61 is out of range", sweep_form}},
      {{"sweep:engagement:0.01:1:0"}, {"CYCLES 0 is out of range", "1 <= CYCLES", sweep_form}},
      {{"sweep:engagement:0.01:1:1001"}, {"CYCLES 1001 is out of range", sweep_form}},
      {{"sweep:engagement:0.01:1:2.5"}, {"CYCLES '2.5' is not an integer", sweep_form}},
      {{"sweep:engagement:0.01:1:2:3"}, {"step 1", sweep_form}},
      {{"sweep:engagement:0.1:0.1"}, {"peak speed", "above 3 m/s", sweep_form}},
      {{"press:engagement"}, {"step 1 'press:engagement'", press_form}},
      {{"press:sideways:10"}, {"unknown AXIS 'sideways'", press_form}},
      {{"press:engagement:0"}, {"FORCE_N 0 is out of range", "0 < |FORCE_N| <= 200", press_form}},
      {{"press:engagement:-250"}, {"FORCE_N -250 is out of range", press_form}},
      {{"press:engagement:20:-1"}, {"HOLD_S -1 is out of range", press_form}},
      {{"press:engagement:20:1:1:5:1"}, {"step 1", press_form}},
      {{"press:engagement:20:1:30"}, {"DITHER_N 30 is out of range", press_form}},
      {{"press:engagement:20:1:1:0"}, {"DITHER_HZ 0 is out of range", press_form}},
      {{"push:engagement:300"}, {"FORCE_N 300 is out of range", "push:AXIS:FORCE_N[:RAMP_S]"}},
      {{"push:engagement:5:0"}, {"RAMP_S 0 is out of range", "push:AXIS:FORCE_N[:RAMP_S]"}},
      {{"push:sideways:5"}, {"unknown AXIS 'sideways'", "push:AXIS:FORCE_N[:RAMP_S]"}},
      {{"sequence:"}, {"step 1 'sequence:'", "empty gear name", "sequence:G1,G2,..."}},
      {{"sequence"}, {"step 1 'sequence'", "expected sequence:G1,G2,..."}},
      {{"sequence:1,,2"}, {"empty gear name", "N, 1, 2, 3, 4, 5, 6, R"}},
      {{"sequence:1,7"}, {"step 1 'sequence:1,7'", "unknown gear '7'", gears}},
      {{"sequence:n"}, {"unknown gear 'n'", gears}},
      {{"sequence:1:2"}, {"step 1 'sequence:1:2'", "expected sequence:G1,G2,..."}},
  };
  for (const BadSpec& bad : cases) {
    std::string label;
    for (const std::string& spec : bad.specs) label += "[" + spec + "]";
    try {
      compile(bad.specs);
      ADD_FAILURE() << "accepted " << label;
    } catch (const InputError& error) {
      EXPECT_EQ(error.where(), "--maneuver") << label;
      const std::string message = error.what();
      for (const std::string& part : bad.message_parts) {
        EXPECT_NE(message.find(part), std::string::npos)
            << label << ": '" << message << "' lacks '" << part << "'";
      }
    }
  }
}

TEST(BadSpecs, InvalidPlannerSettingsAreRejected) {
  PlannerSettings settings;
  settings.peak_speed_m_s = 0.0;
  EXPECT_THROW(compile({"hold:1"}, {}, settings), InputError);
  settings = {};
  settings.default_sweep_cycles = 0;
  EXPECT_THROW(compile({"hold:1"}, {}, settings), InputError);
}

}  // namespace
}  // namespace gearshift::sim
