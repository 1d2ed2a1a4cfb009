// Table-driven tests of the gearbox state machines (docs/gearbox-rendering.md):
// every transition of the selection and engagement machines, the
// selected-plane hysteresis and the illegal moves. Each row walks the knob
// along a path and states the expected state before the last position (the
// "from" state) and after it (the "to" state), so a failing row names the
// transition that broke.
#include "gearshift/gearbox/state_machines.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gearbox/test_gearbox.hpp"
#include "gearshift/core/random.hpp"
#include "gearshift/core/vec.hpp"

namespace gearshift::gearbox {
namespace {

using test::gear_index;
using test::gear_name;
using test::kPlane12_m;
using test::kPlane34_m;
using test::kPlane56_m;
using test::kPlaneR_m;

using Sel = SelectionState;
using Eng = EngagementState;

const GearboxProfile& six_r() {
  static const GearboxProfile profile = test::six_plus_reverse();
  return profile;
}

const GearboxProfile& blocked() {
  static const GearboxProfile profile = test::five_plus_reverse_blocked();
  return profile;
}

struct Expect {
  Sel selection;
  Eng engagement;
  const char* plane;
  const char* gear;     // gear being moved, "-" for none
  const char* engaged;  // engaged gear, "-" for none
  bool lane_wall;
  bool gate_wall;
};

std::string describe(const Expect& e) {
  std::ostringstream out;
  out << to_string(e.selection) << " / " << to_string(e.engagement) << " / plane " << e.plane
      << " / gear " << e.gear << " / engaged " << e.engaged << " / lane wall " << e.lane_wall
      << " / gate wall " << e.gate_wall;
  return out.str();
}

// Full comparison text of a state (names resolved through the profile).
std::string state_text(const GearboxState& s, const GearboxProfile& profile) {
  const std::string gear = gear_name(profile, s.gear);
  const std::string engaged = gear_name(profile, s.engaged_gear);
  return describe(Expect{s.selection, s.engagement, profile.planes[s.selected_plane].name.c_str(),
                         gear.c_str(), engaged.c_str(), s.lane_wall_contact, s.gate_wall_contact});
}

enum class Layout { SixR, Blocked };

struct Row {
  const char* name;
  Layout layout;
  Vec2 start;
  std::vector<Vec2> path;  // updates after reset(start); the last one is the transition
  Expect from;             // after reset + all but the last position
  Expect to;               // after the last position
};

std::ostream& operator<<(std::ostream& out, const Row& row) { return out << row.name; }

const GearboxProfile& profile_of(Layout layout) {
  return layout == Layout::SixR ? six_r() : blocked();
}

class Transition : public ::testing::TestWithParam<Row> {};

TEST_P(Transition, ReachesTheExpectedStateFromTheExpectedState) {
  const Row& row = GetParam();
  const GearboxProfile& profile = profile_of(row.layout);
  ASSERT_FALSE(row.path.empty());
  GearboxStateMachine machine(profile);
  machine.reset(row.start);
  for (std::size_t i = 0; i + 1 < row.path.size(); ++i) {
    machine.update(row.path[i]);
  }
  EXPECT_EQ(state_text(machine.state(), profile), describe(row.from)) << "before the last step";
  const std::uint32_t transitions_before = machine.state().transitions;
  machine.update(row.path.back());
  EXPECT_EQ(state_text(machine.state(), profile), describe(row.to)) << "after the last step";
  const bool changed =
      row.from.selection != row.to.selection || row.from.engagement != row.to.engagement ||
      std::string(row.from.plane) != row.to.plane || std::string(row.from.gear) != row.to.gear;
  EXPECT_EQ(machine.state().transitions, transitions_before + (changed ? 1U : 0U))
      << "transitions counts one per tick that changes (selection, engagement, plane, gear)";
}

constexpr double kIn = 0.05;  // engaged position along s

// Short names for the expectations.
Expect lane(Sel sel, const char* plane, bool lane_wall = false) {
  return {sel, Eng::Neutral, plane, "-", "-", lane_wall, false};
}
Expect gate(Eng eng, const char* plane, const char* gear, bool gate_wall = false) {
  return {Sel::InGate, eng, plane, gear, "-", false, gate_wall};
}
Expect locked(const char* plane, const char* gear, bool gate_wall = false) {
  return {Sel::Locked, Eng::Engaged, plane, gear, gear, false, gate_wall};
}

const std::vector<Row>& selection_rows() {
  static const std::vector<Row> rows = {
      {"FreeInLaneToCrossgate",
       Layout::SixR,
       {0, 0},
       {{0.003, 0}, {0.006, 0}},
       lane(Sel::FreeInLane, "3-4"),
       lane(Sel::Crossgate, "3-4")},
      {"FreeInLaneToCrossgateAtWindowEdge",
       Layout::SixR,
       {0, 0},
       {{0.004, 0}, {0.0041, 0}},
       lane(Sel::FreeInLane, "3-4"),
       lane(Sel::Crossgate, "3-4")},
      {"CrossgateToFreeInLane",
       Layout::SixR,
       {0, 0},
       {{0.006, 0}, {0.003, 0}},
       lane(Sel::Crossgate, "3-4"),
       lane(Sel::FreeInLane, "3-4")},
      {"CrossgateToFreeInLaneOfTheNeighbour",
       Layout::SixR,
       {0, 0},
       {{0.013, 0}, {0.017, 0}},
       lane(Sel::Crossgate, "5-6"),
       lane(Sel::FreeInLane, "5-6")},
      {"FreeInLaneToInGate",
       Layout::SixR,
       {0, 0},
       {{0, 0.003}, {0, 0.008}},
       lane(Sel::FreeInLane, "3-4"),
       gate(Eng::Engaging, "3-4", "3")},
      {"InGateToFreeInLane",
       Layout::SixR,
       {0, 0},
       {{0, 0.010}, {0, 0.008}, {0, 0.004}},
       gate(Eng::Disengaging, "3-4", "3"),
       lane(Sel::FreeInLane, "3-4")},
      {"InGateToLocked",
       Layout::SixR,
       {0, 0},
       {{0, 0.035}, {0, 0.045}},
       gate(Eng::Engaging, "3-4", "3"),
       locked("3-4", "3")},
      {"LockedToInGate",
       Layout::SixR,
       {0, 0},
       {{0, kIn}, {0, 0.029}},
       locked("3-4", "3"),
       gate(Eng::Disengaging, "3-4", "3")},
  };
  return rows;
}

const std::vector<Row>& engagement_rows() {
  static const std::vector<Row> rows = {
      {"NeutralToEngaging",
       Layout::SixR,
       {0, 0},
       {{0, 0.003}, {0, 0.007}},
       lane(Sel::FreeInLane, "3-4"),
       gate(Eng::Engaging, "3-4", "3")},
      {"NeutralToEngagingTowardNegativeEngagement",
       Layout::SixR,
       {kPlane12_m, 0},
       {{kPlane12_m, -0.003}, {kPlane12_m, -0.007}},
       lane(Sel::FreeInLane, "1-2"),
       gate(Eng::Engaging, "1-2", "2")},
      // At the lane's edge the gate's mouth is as wide as the window (the
      // funnel narrows it further in, see the GateFunnel rows).
      {"NeutralToEngagingAtTheWindowEdge",
       Layout::SixR,
       {0, 0},
       {{0.004, 0}, {0.004, 0.006}},
       lane(Sel::FreeInLane, "3-4"),
       gate(Eng::Engaging, "3-4", "3")},
      {"EngagingToSynchronizing",
       Layout::SixR,
       {0, 0},
       {{0, 0.010}, {0, 0.016}},
       gate(Eng::Engaging, "3-4", "3"),
       gate(Eng::Synchronizing, "3-4", "3")},
      {"SynchronizingToEngagingPastSync",
       Layout::SixR,
       {0, 0},
       {{0, 0.016}, {0, 0.020}},
       gate(Eng::Synchronizing, "3-4", "3"),
       gate(Eng::Engaging, "3-4", "3")},
      {"EngagingToEngaged",
       Layout::SixR,
       {0, 0},
       {{0, 0.020}, {0, 0.041}},
       gate(Eng::Engaging, "3-4", "3"),
       locked("3-4", "3")},
      {"SynchronizingToEngagedInOneBigStep",
       Layout::SixR,
       {0, 0},
       {{0, 0.016}, {0, 0.045}},
       gate(Eng::Synchronizing, "3-4", "3"),
       locked("3-4", "3")},
      {"NeutralToEngagedInOneBigStep",
       Layout::SixR,
       {0, 0},
       {{0, 0.003}, {0, kIn}},
       lane(Sel::FreeInLane, "3-4"),
       locked("3-4", "3")},
      {"EngagedHoldsAboveTheDisengageThreshold",
       Layout::SixR,
       {0, 0},
       {{0, kIn}, {0, 0.031}},
       locked("3-4", "3"),
       locked("3-4", "3")},
      {"EngagedToDisengaging",
       Layout::SixR,
       {0, 0},
       {{0, kIn}, {0, 0.029}},
       locked("3-4", "3"),
       gate(Eng::Disengaging, "3-4", "3")},
      {"DisengagingToNeutral",
       Layout::SixR,
       {0, 0},
       {{0, kIn}, {0, 0.029}, {0, 0.010}, {0, 0.005}},
       gate(Eng::Disengaging, "3-4", "3"),
       lane(Sel::FreeInLane, "3-4")},
      {"EngagingHoldsWithinTheBranchHysteresis",
       Layout::SixR,
       {0, 0},
       {{0, 0.020}, {0, 0.0196}},
       gate(Eng::Engaging, "3-4", "3"),
       gate(Eng::Engaging, "3-4", "3")},
      {"EngagingToDisengagingOnReversal",
       Layout::SixR,
       {0, 0},
       {{0, 0.020}, {0, 0.0196}, {0, 0.0194}},
       gate(Eng::Engaging, "3-4", "3"),
       gate(Eng::Disengaging, "3-4", "3")},
      {"SynchronizingToDisengagingOnReversal",
       Layout::SixR,
       {0, 0},
       {{0, 0.0168}, {0, 0.0162}},
       gate(Eng::Synchronizing, "3-4", "3"),
       gate(Eng::Disengaging, "3-4", "3")},
      {"DisengagingHoldsWithinTheBranchHysteresis",
       Layout::SixR,
       {0, 0},
       {{0, 0.025}, {0, 0.020}, {0, 0.0204}},
       gate(Eng::Disengaging, "3-4", "3"),
       gate(Eng::Disengaging, "3-4", "3")},
      {"DisengagingToEngagingOnRePush",
       Layout::SixR,
       {0, 0},
       {{0, 0.025}, {0, 0.020}, {0, 0.0206}},
       gate(Eng::Disengaging, "3-4", "3"),
       gate(Eng::Engaging, "3-4", "3")},
      {"DisengagingToSynchronizingOnRePush",
       Layout::SixR,
       {0, 0},
       {{0, 0.025}, {0, 0.010}, {0, 0.016}},
       gate(Eng::Disengaging, "3-4", "3"),
       gate(Eng::Synchronizing, "3-4", "3")},
      {"DisengagingToEngagedOnRePush",
       Layout::SixR,
       {0, 0},
       {{0, kIn}, {0, 0.029}, {0, 0.041}},
       gate(Eng::Disengaging, "3-4", "3"),
       locked("3-4", "3")},
      {"DisengagingRePushBelowTheEngageThresholdIsEngaging",
       Layout::SixR,
       {0, 0},
       {{0, kIn}, {0, 0.029}, {0, 0.039}},
       gate(Eng::Disengaging, "3-4", "3"),
       gate(Eng::Engaging, "3-4", "3")},
      {"EngagingBackIntoTheLaneIsNeutral",
       Layout::SixR,
       {0, 0},
       {{0, 0.0062}, {0, 0.0059}},
       gate(Eng::Engaging, "3-4", "3"),
       lane(Sel::FreeInLane, "3-4")},
      {"ReverseEngagesOnlyFromItsOwnPlane",
       Layout::SixR,
       {0, 0},
       {{kPlaneR_m, 0}, {kPlaneR_m, kIn}},
       lane(Sel::FreeInLane, "R"),
       locked("R", "R")},
      {"JumpAcrossTheLaneReleasesTheOldGearFirst",
       Layout::SixR,
       {0, 0},
       {{0, kIn}, {0, -kIn}},
       locked("3-4", "3"),
       locked("3-4", "4")},
  };
  return rows;
}

// Planes 3-4 (0) and 5-6 (+0.02): midpoint 0.010, hysteresis 0.002.
const std::vector<Row>& plane_rows() {
  static const std::vector<Row> rows = {
      {"PlaneHoldsBeforeMidpointPlusHysteresis",
       Layout::SixR,
       {0, 0},
       {{0.006, 0}, {0.0115, 0}},
       lane(Sel::Crossgate, "3-4"),
       lane(Sel::Crossgate, "3-4")},
      {"PlaneSwitchesPastMidpointPlusHysteresis",
       Layout::SixR,
       {0, 0},
       {{0.0115, 0}, {0.0125, 0}},
       lane(Sel::Crossgate, "3-4"),
       lane(Sel::Crossgate, "5-6")},
      {"PlaneHoldsOnTheWayBackUntilMidpointMinusHysteresis",
       Layout::SixR,
       {0, 0},
       {{0.0125, 0}, {0.0095, 0}, {0.0085, 0}},
       lane(Sel::Crossgate, "5-6"),
       lane(Sel::Crossgate, "5-6")},
      {"PlaneSwitchesBackPastMidpointMinusHysteresis",
       Layout::SixR,
       {0, 0},
       {{0.0125, 0}, {0.0085, 0}, {0.0075, 0}},
       lane(Sel::Crossgate, "5-6"),
       lane(Sel::Crossgate, "3-4")},
      {"PlaneSwitchesTowardLowerPlanesPastMidpointMinusHysteresis",
       Layout::SixR,
       {0, 0},
       {{-0.0115, 0}, {-0.0125, 0}},
       lane(Sel::Crossgate, "3-4"),
       lane(Sel::Crossgate, "1-2")},
      {"PlaneCrossesSeveralPlanesInOneStep",
       Layout::SixR,
       {0, 0},
       {{0.001, 0}, {kPlaneR_m, 0}},
       lane(Sel::FreeInLane, "3-4"),
       lane(Sel::FreeInLane, "R")},
      {"PlaneFrozenInAGate",
       Layout::SixR,
       {0, 0},
       {{0, 0.010}, {0.013, 0.010}},
       gate(Eng::Engaging, "3-4", "3"),
       gate(Eng::Engaging, "3-4", "3", true)},
      {"PlaneFrozenWhileEngaged",
       Layout::SixR,
       {0, 0},
       {{0, kIn}, {0.013, kIn}},
       locked("3-4", "3"),
       locked("3-4", "3", true)},
  };
  return rows;
}

const std::vector<Row>& illegal_rows() {
  static const std::vector<Row> rows = {
      {"PushFromCrossgateHitsTheLaneWall",
       Layout::SixR,
       {0, 0},
       {{0.008, 0}, {0.008, 0.010}},
       lane(Sel::Crossgate, "3-4"),
       lane(Sel::Crossgate, "3-4", true)},
      {"PushFromCrossgateStaysNeutralEvenInOneBigStep",
       Layout::SixR,
       {0, 0},
       {{0.008, 0}, {0.008, kIn}},
       lane(Sel::Crossgate, "3-4"),
       lane(Sel::Crossgate, "3-4", true)},
      {"PushFromCrossgateOfTheNeighbourHitsTheLaneWall",
       Layout::SixR,
       {0, 0},
       {{0.0125, 0}, {0.0125, -0.010}},
       lane(Sel::Crossgate, "5-6"),
       lane(Sel::Crossgate, "5-6", true)},
      {"LaneWallReleasesBackInTheLane",
       Layout::SixR,
       {0, 0},
       {{0.008, 0.010}, {0.008, 0.003}},
       lane(Sel::Crossgate, "3-4", true),
       lane(Sel::Crossgate, "3-4")},
      {"LaneWallSlidingIntoTheGateWindowEntersTheGate",
       Layout::SixR,
       {0, 0},
       {{0.008, 0.008}, {0.003, 0.008}},
       lane(Sel::Crossgate, "3-4", true),
       gate(Eng::Engaging, "3-4", "3")},
      {"PushTowardABlockedDirectionHitsTheLaneWall",
       Layout::Blocked,
       {kPlane56_m, 0},
       {{kPlane56_m, -0.003}, {kPlane56_m, -0.010}},
       lane(Sel::FreeInLane, "5"),
       lane(Sel::FreeInLane, "5", true)},
      {"PushTowardTheOpenDirectionOfAOneGearPlaneEngages",
       Layout::Blocked,
       {kPlane56_m, 0},
       {{kPlane56_m, 0.003}, {kPlane56_m, 0.010}},
       lane(Sel::FreeInLane, "5"),
       gate(Eng::Engaging, "5", "5")},
      {"LeavingTheGateWhileEngagedHitsTheGateWall",
       Layout::SixR,
       {0, 0},
       {{0, kIn}, {0.001, kIn}, {0.002, kIn}},
       locked("3-4", "3"),
       locked("3-4", "3", true)},
      {"LeavingTheGateWhileEngagedTheFarWayKeepsThePlane",
       Layout::SixR,
       {kPlane12_m, 0},
       {{kPlane12_m, kIn}, {kPlane12_m + 0.001, kIn}, {kPlane12_m + 0.025, kIn}},
       locked("1-2", "1"),
       locked("1-2", "1", true)},
      {"ChangingPlaneInAGateHitsTheGateWall",
       Layout::SixR,
       {0, 0},
       {{0, 0.010}, {0.003, 0.010}, {0.0045, 0.010}},
       gate(Eng::Engaging, "3-4", "3"),
       gate(Eng::Engaging, "3-4", "3", true)},
      // The gate funnels from the 4 mm window at s = 6 mm to the 1.5 mm
      // backlash at the disengage threshold (30 mm): at s = 25 mm the free
      // play is 4 - 2.5 * 19 / 24 = 2.02 mm each side.
      {"GateFunnelHitsTheGateWallInsideTheWindowWidthFurtherIn",
       Layout::SixR,
       {0, 0},
       {{0, 0.010}, {0, 0.025}, {0.003, 0.025}},
       gate(Eng::Engaging, "3-4", "3"),
       gate(Eng::Engaging, "3-4", "3", true)},
      {"GateFunnelHoldsTheSameOffsetFreeNearTheMouth",
       Layout::SixR,
       {0, 0},
       {{0, 0.010}, {0.003, 0.010}},
       gate(Eng::Engaging, "3-4", "3"),
       gate(Eng::Engaging, "3-4", "3")},
      {"GateFunnelMovingInAtAFixedOffsetReachesTheWall",
       Layout::SixR,
       {0, 0},
       {{0, 0.010}, {0.003, 0.010}, {0.003, 0.025}},
       gate(Eng::Engaging, "3-4", "3"),
       gate(Eng::Engaging, "3-4", "3", true)},
      {"ReverseCannotBeEngagedFromThePlaneNextToIt",
       Layout::SixR,
       {0, 0},
       {{-0.029, 0}, {-0.029, 0.010}},
       lane(Sel::Crossgate, "1-2"),
       lane(Sel::Crossgate, "1-2", true)},
  };
  return rows;
}

std::string row_name(const ::testing::TestParamInfo<Row>& info) { return info.param.name; }

INSTANTIATE_TEST_SUITE_P(Selection, Transition, ::testing::ValuesIn(selection_rows()), row_name);
INSTANTIATE_TEST_SUITE_P(Engagement, Transition, ::testing::ValuesIn(engagement_rows()), row_name);
INSTANTIATE_TEST_SUITE_P(SelectedPlane, Transition, ::testing::ValuesIn(plane_rows()), row_name);
INSTANTIATE_TEST_SUITE_P(IllegalMoves, Transition, ::testing::ValuesIn(illegal_rows()), row_name);

// ---------------------------------------------------------------------------

// Walks from the current knob position to `to` in steps of at most step_m and
// records the name of each gear as it becomes engaged.
struct Walker {
  GearboxStateMachine& machine;
  Vec2 knob;
  std::vector<std::string> engaged_in_order;

  void walk_to(Vec2 to, double step_m) {
    const Vec2 delta = to - knob;
    const int steps = std::max(1, static_cast<int>(std::ceil(norm(delta) / step_m)));
    const Vec2 start = knob;
    for (int i = 1; i <= steps; ++i) {
      const int before = machine.state().engaged_gear;
      knob = start + delta * (static_cast<double>(i) / steps);
      const GearboxState& s = machine.update(knob);
      if (s.engaged_gear != kNoGear && s.engaged_gear != before) {
        engaged_in_order.push_back(gear_name(machine.profile(), s.engaged_gear));
      }
    }
  }
};

TEST(GearboxStateMachine, FullShiftSequenceEngagesTheGearsInOrder) {
  const GearboxProfile& profile = six_r();
  GearboxStateMachine machine(profile);
  machine.reset({kPlane34_m, 0});
  Walker walker{machine, {kPlane34_m, 0}, {}};
  const double step_m = 0.0005;
  const char* sequence[] = {"1", "2", "3", "4", "5", "6", "N", "R"};
  for (const char* name : sequence) {
    walker.walk_to({walker.knob.x, 0}, step_m);  // back to the lane
    if (std::string(name) == "N") {
      walker.walk_to({kPlane34_m, 0}, step_m);
      EXPECT_EQ(machine.state().engagement, Eng::Neutral);
      EXPECT_EQ(machine.state().selection, Sel::FreeInLane);
      EXPECT_EQ(profile.planes[machine.state().selected_plane].name, "3-4");
      continue;
    }
    const GearProfile& gear = profile.gears[static_cast<std::size_t>(gear_index(profile, name))];
    const double plane_m = profile.planes[gear.plane].selection_m;
    walker.walk_to({plane_m, 0}, step_m);
    walker.walk_to({plane_m, gear.direction * gear.engaged_m}, step_m);
    EXPECT_EQ(gear_name(profile, machine.state().engaged_gear), name);
  }
  const std::vector<std::string> expected = {"1", "2", "3", "4", "5", "6", "R"};
  EXPECT_EQ(walker.engaged_in_order, expected);
}

TEST(GearboxStateMachine, RandomWalkNeverEngagesTwoGearsOrAGearOutsideItsPlane) {
  const GearboxProfile& profile = six_r();
  GearboxStateMachine machine(profile);
  machine.reset({0, 0});
  Random random(20261212);
  // A drifting random walk: toward a random target (a gear's engaged
  // position, a lane point or anywhere) plus noise; every step is bounded.
  const double max_step_m = 0.003;
  Vec2 knob{0, 0};
  Vec2 target{0, 0};
  Vec2 final_target{0, 0};  // a gear target is approached through its plane in the lane
  int engaged_ticks = 0;
  int lane_wall_ticks = 0;
  int gate_wall_ticks = 0;
  std::vector<bool> seen_engaged(profile.gears.size(), false);
  int previous_engaged = kNoGear;
  for (int step = 0; step < 10000; ++step) {
    if (norm(target - knob) < 0.002 && !(target == final_target)) {
      target = final_target;
    } else if (norm(target - knob) < 0.002 || random.uniform() < 0.01) {
      const double pick = random.uniform();
      if (pick < 0.5) {
        const auto g = static_cast<std::size_t>(random.uniform(0.0, 0.999) * profile.gears.size());
        const GearProfile& gear = profile.gears[g];
        final_target = {profile.planes[gear.plane].selection_m, gear.direction * gear.engaged_m};
        target = {final_target.x, 0.0};
      } else if (pick < 0.8) {
        target = {random.uniform(-0.045, 0.025), random.uniform(-0.004, 0.004)};
        final_target = target;
      } else {
        target = {random.uniform(-0.05, 0.03), random.uniform(-0.055, 0.055)};
        final_target = target;
      }
    }
    Vec2 move = target - knob;
    const double length = norm(move);
    if (length > 0.0015) {
      move = move * (0.0015 / length);
    }
    move += Vec2{random.uniform(-0.0015, 0.0015), random.uniform(-0.0015, 0.0015)};
    ASSERT_LE(std::abs(move.x), max_step_m);
    ASSERT_LE(std::abs(move.y), max_step_m);
    knob += move;
    const GearboxState& s = machine.update(knob);
    SCOPED_TRACE("step " + std::to_string(step));
    if (s.engaged_gear != kNoGear) {
      ++engaged_ticks;
      seen_engaged[static_cast<std::size_t>(s.engaged_gear)] = true;
      const GearProfile& gear = profile.gears[static_cast<std::size_t>(s.engaged_gear)];
      ASSERT_EQ(gear.plane, s.selected_plane);
      ASSERT_EQ(s.gear, s.engaged_gear);
      ASSERT_EQ(s.engagement, Eng::Engaged);
      ASSERT_EQ(s.selection, Sel::Locked);
      ASSERT_GE(gear.direction * knob.y, gear.disengage_threshold_m);
      // A different gear only after a tick with none (bounded steps cannot
      // jump the 12 mm lane).
      ASSERT_TRUE(previous_engaged == kNoGear || previous_engaged == s.engaged_gear);
    } else {
      ASSERT_NE(s.engagement, Eng::Engaged);
    }
    if (s.engagement == Eng::Neutral) {
      ASSERT_EQ(s.gear, kNoGear);
    }
    ASSERT_GE(s.return_blend, 0.0);
    ASSERT_LE(s.return_blend, 1.0);
    lane_wall_ticks += s.lane_wall_contact ? 1 : 0;
    gate_wall_ticks += s.gate_wall_contact ? 1 : 0;
    previous_engaged = s.engaged_gear;
  }
  // The property is not vacuous: the walk engaged several gears and made
  // illegal moves (lane and gate walls).
  EXPECT_GT(engaged_ticks, 100);
  EXPECT_GT(lane_wall_ticks, 0);
  EXPECT_GT(gate_wall_ticks, 0);
  int distinct = 0;
  for (const bool seen : seen_engaged) {
    distinct += seen ? 1 : 0;
  }
  EXPECT_GE(distinct, 3);
  RecordProperty("engaged_ticks", engaged_ticks);
  RecordProperty("distinct_gears_engaged", distinct);
  RecordProperty("lane_wall_ticks", lane_wall_ticks);
  RecordProperty("gate_wall_ticks", gate_wall_ticks);
  RecordProperty("transitions", static_cast<int>(machine.state().transitions));
}

TEST(GateFreePlay, FunnelsLinearlyFromTheWindowAtTheLaneEdgeToTheBacklash) {
  const GearboxProfile& profile = six_r();
  const VirtualGrid& grid = profile.grid;
  const GearProfile& gear = profile.gears[0];
  const double mouth_m = grid.neutral_lane_half_width_m;
  const double end_m = gear.disengage_threshold_m;
  ASSERT_LT(gear.backlash_m, grid.gate_half_width_m);
  // The window's width at the mouth (and in the lane), the backlash from the
  // disengage threshold on: an engaged gear always has exactly its backlash.
  EXPECT_DOUBLE_EQ(gate_free_play(grid, gear, 0.0).half_width_m, grid.gate_half_width_m);
  EXPECT_DOUBLE_EQ(gate_free_play(grid, gear, mouth_m).half_width_m, grid.gate_half_width_m);
  EXPECT_DOUBLE_EQ(gate_free_play(grid, gear, end_m).half_width_m, gear.backlash_m);
  EXPECT_DOUBLE_EQ(gate_free_play(grid, gear, gear.engage_threshold_m).half_width_m,
                   gear.backlash_m);
  EXPECT_DOUBLE_EQ(gate_free_play(grid, gear, gear.engaged_m).half_width_m, gear.backlash_m);
  EXPECT_EQ(gate_free_play(grid, gear, gear.engaged_m).slope, 0.0);
  EXPECT_EQ(gate_free_play(grid, gear, 0.5 * mouth_m).slope, 0.0);
  // Linear in between, narrowing, with the slope it reports.
  const double expected_slope = (gear.backlash_m - grid.gate_half_width_m) / (end_m - mouth_m);
  const double mid_m = 0.5 * (mouth_m + end_m);
  const GateFreePlay mid = gate_free_play(grid, gear, mid_m);
  EXPECT_NEAR(mid.half_width_m, 0.5 * (grid.gate_half_width_m + gear.backlash_m), 1e-15);
  EXPECT_NEAR(mid.slope, expected_slope, 1e-12);
  EXPECT_LT(mid.slope, 0.0);
  // Continuous and monotone along the whole travel.
  double previous_m = gate_free_play(grid, gear, 0.0).half_width_m;
  for (double s_m = 0.0; s_m <= gear.engaged_m; s_m += 1e-5) {
    const double width_m = gate_free_play(grid, gear, s_m).half_width_m;
    EXPECT_LE(width_m, previous_m + 1e-15) << "s " << s_m;
    EXPECT_LE(previous_m - width_m, std::abs(expected_slope) * 1e-5 + 1e-15) << "s " << s_m;
    previous_m = width_m;
  }
}

TEST(GearboxStateMachine, GateWallContactFollowsTheFunnelAndLockedTheBacklash) {
  const GearboxProfile& profile = six_r();
  const GearProfile& gear3 = profile.gears[static_cast<std::size_t>(gear_index(profile, "3"))];
  GearboxStateMachine machine(profile);
  machine.reset({0, 0});
  // Walk gear 3 in at the plane, then probe the contact flag just inside and
  // just outside the funnel's free play at every millimetre of travel.
  for (double s_m = 0.007; s_m < gear3.engaged_m; s_m += 0.001) {
    const double width_m = gate_free_play(profile.grid, gear3, s_m).half_width_m;
    machine.update({0.0, s_m});
    machine.update({width_m - 1e-5, s_m});
    EXPECT_FALSE(machine.state().gate_wall_contact) << "s " << s_m;
    machine.update({width_m + 1e-5, s_m});
    EXPECT_TRUE(machine.state().gate_wall_contact) << "s " << s_m;
    if (machine.state().selection == Sel::Locked) {
      EXPECT_NEAR(width_m, gear3.backlash_m, 1e-15) << "s " << s_m;
    }
  }
  EXPECT_EQ(machine.state().selection, Sel::Locked);
}

TEST(GearboxStateMachine, TravelReversesOnlyAfterTheFullBranchHysteresis) {
  const GearboxProfile& profile = six_r();
  const double h = profile.grid.branch_hysteresis_m;
  GearboxStateMachine machine(profile);
  machine.reset({0, 0});
  machine.update({0, 0.030});
  EXPECT_EQ(machine.state().travel, +1);
  // Back by 90 % of the hysteresis: still moving in.
  machine.update({0, 0.030 - 0.9 * h});
  EXPECT_EQ(machine.state().travel, +1);
  // Forward again (a new maximum), then back just beyond the hysteresis.
  machine.update({0, 0.031});
  machine.update({0, 0.031 - 0.9 * h});
  EXPECT_EQ(machine.state().travel, +1) << "the extremum moved with travel";
  machine.update({0, 0.031 - 1.1 * h});
  EXPECT_EQ(machine.state().travel, -1);
  // And the same the other way.
  machine.update({0, 0.025});
  machine.update({0, 0.025 + 0.9 * h});
  EXPECT_EQ(machine.state().travel, -1);
  machine.update({0, 0.025 + 1.1 * h});
  EXPECT_EQ(machine.state().travel, +1);
}

TEST(GearboxStateMachine, ReturnBlendIsContinuousAndFollowsTravelNotTime) {
  const GearboxProfile& profile = six_r();
  const double h = profile.grid.branch_hysteresis_m;
  // In to 30 mm, out to 25 mm, in to 35 mm, out to 20 mm, in fine steps.
  const double turns[] = {0.030, 0.025, 0.035, 0.020};
  for (const double step_m : {0.00005, 0.00013}) {
    SCOPED_TRACE("step " + std::to_string(step_m));
    GearboxStateMachine machine(profile);
    machine.reset({0, 0});
    machine.update({0, 0.010});
    double s = 0.010;
    double blend = machine.state().return_blend;
    EXPECT_EQ(blend, 0.0);
    for (const double turn : turns) {
      while (std::abs(turn - s) > 1e-12) {
        const double next = turn > s ? std::min(turn, s + step_m) : std::max(turn, s - step_m);
        machine.update({0, next});
        const double new_blend = machine.state().return_blend;
        EXPECT_LE(std::abs(new_blend - blend), std::abs(next - s) / h + 1e-9);
        blend = new_blend;
        s = next;
      }
      // At the end of each leg (> h of travel): fully on the branch of the
      // direction of travel.
      EXPECT_EQ(blend, turn == 0.030 || turn == 0.035 ? 0.0 : 1.0) << "at " << turn;
    }
    // Rate independence: 0.3 mm back from a maximum is 60 % of the band,
    // whatever the step size that got there.
    machine.update({0, 0.030});
    machine.update({0, 0.030 - 0.6 * h});
    EXPECT_NEAR(machine.state().return_blend, 0.6, 1e-9);
  }
}

TEST(GearboxStateMachine, EnteringAGateFromNeutralRestartsOnThePushBranch) {
  GearboxStateMachine machine(six_r());
  machine.reset({0, 0});
  machine.update({0, 0.020});
  machine.update({0, 0.010});  // pulled out: return branch
  ASSERT_EQ(machine.state().travel, -1);
  ASSERT_EQ(machine.state().return_blend, 1.0);
  machine.update({0, 0.002});   // neutral
  machine.update({0, 0.0065});  // in again, barely past the lane
  EXPECT_EQ(machine.state().engagement, Eng::Engaging);
  EXPECT_EQ(machine.state().travel, +1);
  EXPECT_EQ(machine.state().return_blend, 0.0);
}

TEST(GearboxStateMachine, ResetPicksTheNearestPlaneAndCountsNoTransition) {
  const GearboxProfile& profile = six_r();
  GearboxStateMachine machine(profile);
  machine.reset({-0.0105, 0});  // nearer 1-2 than 3-4, inside no window
  EXPECT_EQ(profile.planes[machine.state().selected_plane].name, "1-2");
  EXPECT_EQ(machine.state().selection, Sel::Crossgate);
  EXPECT_EQ(machine.state().transitions, 0U);
  machine.reset({kPlane56_m, -kIn});  // starting in gear
  EXPECT_EQ(gear_name(profile, machine.state().engaged_gear), "6");
  EXPECT_EQ(machine.state().selection, Sel::Locked);
  EXPECT_EQ(machine.state().transitions, 0U);
}

TEST(GearboxStateMachine, TransitionsCountEveryChangedTick) {
  GearboxStateMachine machine(six_r());
  machine.reset({0, 0});
  machine.update({0.001, 0});           // no change
  machine.update({0.006, 0});           // Crossgate
  machine.update({0.013, 0});           // plane 5-6
  machine.update({kPlane56_m, 0});      // FreeInLane
  machine.update({kPlane56_m, 0.010});  // InGate + Engaging: one tick, one count
  machine.update({kPlane56_m, 0.012});  // no change
  EXPECT_EQ(machine.state().transitions, 4U);
}

TEST(GearboxStateMachine, NamesEveryState) {
  EXPECT_STREQ(to_string(Sel::FreeInLane), "free-in-lane");
  EXPECT_STREQ(to_string(Sel::Crossgate), "crossgate");
  EXPECT_STREQ(to_string(Sel::InGate), "in-gate");
  EXPECT_STREQ(to_string(Sel::Locked), "locked");
  EXPECT_STREQ(to_string(Eng::Neutral), "neutral");
  EXPECT_STREQ(to_string(Eng::Engaging), "engaging");
  EXPECT_STREQ(to_string(Eng::Synchronizing), "synchronizing");
  EXPECT_STREQ(to_string(Eng::Engaged), "engaged");
  EXPECT_STREQ(to_string(Eng::Disengaging), "disengaging");
}

}  // namespace
}  // namespace gearshift::gearbox
