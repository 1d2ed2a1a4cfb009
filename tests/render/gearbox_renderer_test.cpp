#include "gearshift/render/gearbox_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/core/random.hpp"
#include "render/test_gearbox_profile.hpp"

namespace gearshift::render {
namespace {

using gearbox::kNoGear;
using gearbox::SelectionState;
using test::kGear1;
using test::kGear2;
using test::kGear3;
using test::kGearR;
using test::kPlane12_m;
using test::kPlane34_m;
using test::kPlaneR_m;

constexpr double kStep_m = 1e-4;  // 0.1 mm quasi-static steps

Vec2 render_at(GearboxRenderer& renderer, Vec2 position_m, Vec2 velocity_m_s = {}) {
  return renderer.render(KnobState{0.0, position_m, velocity_m_s});
}

// Engagement force at each 0.1 mm step of a push of the gear at `plane_m`
// with `direction` from neutral to `peak_m` along s and back to neutral.
struct Traverse {
  std::vector<double> s_m;
  std::vector<double> force_y_n;
  std::vector<double> force_x_n;
  std::size_t reversal{0};  // index of the peak
};

Traverse push_and_return(GearboxRenderer& renderer, double plane_m, int direction, int peak_steps) {
  Traverse traverse;
  renderer.reset({plane_m, 0.0});
  const auto sample = [&](int i) {
    const double s_m = i * kStep_m;
    const Vec2 force_n = render_at(renderer, {plane_m, direction * s_m});
    traverse.s_m.push_back(s_m);
    traverse.force_y_n.push_back(force_n.y);
    traverse.force_x_n.push_back(force_n.x);
  };
  for (int i = 0; i <= peak_steps; ++i) {
    sample(i);
  }
  traverse.reversal = traverse.s_m.size() - 1;
  for (int i = peak_steps - 1; i >= 0; --i) {
    sample(i);
  }
  return traverse;
}

TEST(GearboxRenderer, QuasiStaticPushFollowsThePushBranchAndTheReturnThePullBranch) {
  const gearbox::GearboxProfile profile = test::six_plus_reverse();
  const gearbox::GearProfile& gear = profile.gears[kGear1];
  GearboxRenderer renderer(profile);
  const int peak_steps = 530;  // 53 mm: engaged, before the end stop at 54 mm
  ASSERT_LT(peak_steps * kStep_m, gear.end_stop_m);
  const Traverse t = push_and_return(renderer, kPlane12_m, +1, peak_steps);

  // Push: the push branch from neutral (the lane detent) to the peak.
  for (std::size_t i = 0; i <= t.reversal; ++i) {
    EXPECT_NEAR(t.force_y_n[i], -gear.push(t.s_m[i]), 1e-9) << "s = " << t.s_m[i];
  }
  // The push reached the gear; a further tick at the peak keeps it engaged.
  const double peak_m = t.s_m[t.reversal];
  EXPECT_GE(peak_m, gear.engage_threshold_m);
  // Return: once past the branch hysteresis, the pull branch all the way to
  // neutral (including the lane detent, which continues the gear's blend).
  const double hysteresis_m = profile.grid.branch_hysteresis_m;
  std::size_t pull_samples = 0;
  for (std::size_t i = t.reversal + 1; i < t.s_m.size(); ++i) {
    if (t.s_m[i] < peak_m - hysteresis_m - 1e-7) {
      EXPECT_NEAR(t.force_y_n[i], -gear.pull(t.s_m[i]), 1e-9) << "s = " << t.s_m[i];
      ++pull_samples;
    }
  }
  EXPECT_GT(pull_samples, 500U);
  EXPECT_EQ(renderer.state().gear, kNoGear);
}

TEST(GearboxRenderer, RingWithAnImpulseHoldsThePlateauUntilThePushHasGivenItThenLetsGo) {
  gearbox::GearboxProfile profile = test::six_plus_reverse();
  gearbox::GearProfile& gear = profile.gears[kGear1];
  constexpr double kImpulseNs = 3.0;
  gear.sync_impulse_n_s = kImpulseNs;
  GearboxRenderer renderer(profile);
  renderer.reset({kPlane12_m, 0.0});
  // Push to 16.4 mm on the 60 N plateau in 1 ms ticks, then hold there.
  double t_s = 0.0;
  const auto tick = [&](double s_m) {
    t_s += 0.001;
    return renderer.render(KnobState{t_s, {kPlane12_m, s_m}, {}}).y;
  };
  for (double s_m = 0.0; s_m < 0.0164; s_m += kStep_m) {
    tick(s_m);
  }
  const double impulse_on_arrival_n_s = renderer.last().sync_impulse_n_s;
  int held_ticks = 0;
  double force_n = tick(0.0164);
  while (!renderer.last().sync_released && held_ticks < 1000) {
    EXPECT_NEAR(force_n, -gear.push(0.0164), 1e-9);
    force_n = tick(0.0164);
    ++held_ticks;
  }
  // 60 N for (J - what the approach gave) / 60 N; from the next tick on the
  // branch after the plateau (18 N at 18 mm) where the knob stands.
  EXPECT_NEAR(held_ticks * 0.001, (kImpulseNs - impulse_on_arrival_n_s) / 60.0, 0.002);
  EXPECT_NEAR(tick(0.0164), -gear.push(0.018), 1e-9);
  // Without the impulse the same hold keeps 60 N.
  gear.sync_impulse_n_s = 0.0;
  GearboxRenderer position_timed(profile);
  position_timed.reset({kPlane12_m, 0.0});
  for (double s_m = 0.0; s_m < 0.0164; s_m += kStep_m) {
    position_timed.render(KnobState{0.0, {kPlane12_m, s_m}, {}});
  }
  for (int k = 0; k < 200; ++k) {
    EXPECT_NEAR(position_timed.render(KnobState{k * 0.001, {kPlane12_m, 0.0164}, {}}).y,
                -gear.push(0.0164), 1e-9);
  }
}

TEST(GearboxRenderer, ForceNeverStepsAlongAPushAndReturnIncludingTheReversalAndTheLaneEdge) {
  // F = -((1 - b) P + b Q) with |delta b| <= ds / Hb per step, so each step is
  // bounded by |dP| + |dQ| + (ds / Hb) |Q - P|. A hard branch switch (at the
  // reversal or where the gear falls back into the lane) steps by |Q - P|.
  const gearbox::GearboxProfile profile = test::six_plus_reverse();
  const gearbox::GearProfile& gear = profile.gears[kGear1];
  GearboxRenderer renderer(profile);
  const Traverse t = push_and_return(renderer, kPlane12_m, +1, 530);
  const double blend_step = kStep_m / profile.grid.branch_hysteresis_m;
  for (std::size_t i = 1; i < t.s_m.size(); ++i) {
    const double a = t.s_m[i - 1];
    const double b = t.s_m[i];
    const double gap_n =
        std::max(std::abs(gear.push(a) - gear.pull(a)), std::abs(gear.push(b) - gear.pull(b)));
    const double bound_n = std::abs(gear.push(b) - gear.push(a)) +
                           std::abs(gear.pull(b) - gear.pull(a)) + blend_step * gap_n + 1e-9;
    EXPECT_LE(std::abs(t.force_y_n[i] - t.force_y_n[i - 1]), bound_n)
        << "between s = " << a << " and " << b;
  }
}

TEST(GearboxRenderer, GearWithNegativeDirectionGivesMirroredForces) {
  // Gears 1 (+1) and 2 (-1) share plane 1-2 and the same curves.
  const gearbox::GearboxProfile profile = test::six_plus_reverse();
  ASSERT_EQ(profile.gears[kGear2].direction, -1);
  GearboxRenderer forward(profile);
  GearboxRenderer backward(profile);
  const Traverse one = push_and_return(forward, kPlane12_m, +1, 530);
  const Traverse two = push_and_return(backward, kPlane12_m, -1, 530);
  ASSERT_EQ(one.s_m.size(), two.s_m.size());
  for (std::size_t i = 0; i < one.s_m.size(); ++i) {
    EXPECT_NEAR(two.force_y_n[i], -one.force_y_n[i], 1e-12) << "s = " << one.s_m[i];
    EXPECT_NEAR(two.force_x_n[i], one.force_x_n[i], 1e-12) << "s = " << one.s_m[i];
  }
  // At the sync plateau of gear 2 (at -engagement) the reaction points to +y.
  GearboxRenderer at_sync(profile);
  at_sync.reset({kPlane12_m, -0.0164});
  EXPECT_EQ(at_sync.state().gear, kGear2);
  EXPECT_NEAR(render_at(at_sync, {kPlane12_m, -0.0164}).y, profile.gears[kGear2].push(0.0164),
              1e-9);
  EXPECT_GT(at_sync.last().profile_force_n.y, 0.0);
}

TEST(GearboxRenderer, DampingAppearsWithVelocityAndDissipates) {
  const gearbox::GearboxProfile profile = test::six_plus_reverse();
  const double c_selection = profile.selection.damping_n_s_per_m;
  const double c_gear = profile.gears[kGear1].damping_n_s_per_m;
  struct Case {
    Vec2 position_m;
    double expected_c_y;  // damping coefficient along engagement
  };
  const Case cases[] = {
      {{kPlane34_m + 0.001, 0.002}, c_selection},  // in the lane: selection damping on both axes
      {{kPlane12_m + 0.001, 0.020}, c_gear},       // in the gate of gear 1, engaging
      {{kPlane12_m + 0.0005, 0.050}, c_gear},      // gear 1 engaged
  };
  const Vec2 velocities[] = {{0.1, 0.0}, {0.0, 0.1}, {-0.2, 0.3}, {0.05, -0.4}};
  for (const Case& c : cases) {
    for (const Vec2& v : velocities) {
      GearboxRenderer still(profile);
      GearboxRenderer moving(profile);
      still.reset(c.position_m);
      moving.reset(c.position_m);
      const Vec2 f_still = render_at(still, c.position_m);
      const Vec2 f_moving = render_at(moving, c.position_m, v);
      const Vec2 damping = moving.last().damping_force_n;
      EXPECT_NEAR(damping.x, -c_selection * v.x, 1e-12);
      EXPECT_NEAR(damping.y, -c.expected_c_y * v.y, 1e-12);
      EXPECT_LT(dot(damping, v), 0.0);
      // No wall is touched here: the velocity changes the force by exactly the damping.
      EXPECT_NEAR(f_moving.x - f_still.x, damping.x, 1e-12);
      EXPECT_NEAR(f_moving.y - f_still.y, damping.y, 1e-12);
      EXPECT_EQ(still.last().damping_force_n, Vec2{});
    }
  }
}

TEST(GearboxRenderer, LaneWallInACrossgatePositionRestoresWithGrowingDepth) {
  const gearbox::GearboxProfile profile = test::six_plus_reverse();
  const double lane_m = profile.grid.neutral_lane_half_width_m;
  const double k = profile.grid.wall_stiffness_n_per_m;
  const double x_m = -0.01;  // between planes 1-2 and 3-4
  for (const int side : {+1, -1}) {
    GearboxRenderer renderer(profile);
    renderer.reset({x_m, 0.0});
    double previous_n = 0.0;
    for (int i = 0; i <= 85; ++i) {  // to 8.5 mm: 2.5 mm into the wall
      const double y_m = side * i * kStep_m;
      const Vec2 force_n = render_at(renderer, {x_m, y_m});
      EXPECT_EQ(renderer.state().selection, SelectionState::Crossgate);
      const double depth_m = std::abs(y_m) - lane_m;
      if (depth_m > 1e-12) {
        EXPECT_TRUE(renderer.state().lane_wall_contact);
        EXPECT_NEAR(force_n.y, -side * k * depth_m, 1e-9);
        EXPECT_GT(-side * force_n.y, -side * previous_n);  // grows with depth
      } else if (depth_m < -1e-12) {
        // No gate here, so no neutral detent either.
        EXPECT_EQ(force_n.y, 0.0);
      }
      previous_n = force_n.y;
    }
  }
}

TEST(GearboxRenderer, GateWallsHoldSelectionInsideAGateAndTheSelectionSpringsLeanOnThem) {
  const gearbox::GearboxProfile profile = test::six_plus_reverse();
  const double y_m = 0.020;  // gear 1, between sync and engagement
  // The gate's free play at this depth of the funnel.
  const double w_m = gearbox::gate_free_play(profile.grid, profile.gears[kGear1], y_m).half_width_m;
  ASSERT_LT(w_m, profile.grid.gate_half_width_m);
  const double k = profile.grid.wall_stiffness_n_per_m;
  const gearbox::Curve& crossgate = profile.selection.crossgate;
  GearboxRenderer renderer(profile);
  renderer.reset({kPlane12_m, y_m});
  ASSERT_EQ(renderer.state().selection, SelectionState::InGate);

  // Beyond the free play the wall pushes back, and the springs act where the
  // wall stops the selector: at the wall's surface, however deep the knob is.
  for (const double side : {+1.0, -1.0}) {
    for (const double depth_m : {0.0005, 0.001}) {
      const Vec2 force_n = render_at(renderer, {kPlane12_m + side * (w_m + depth_m), y_m});
      EXPECT_EQ(renderer.state().selection, SelectionState::InGate);
      EXPECT_NEAR(renderer.last().wall_force_n.x, -side * k * depth_m, 1e-9);
      EXPECT_NEAR(renderer.last().profile_force_n.x, -crossgate(kPlane12_m + side * w_m), 1e-9);
      EXPECT_NEAR(force_n.x, -side * k * depth_m - crossgate(kPlane12_m + side * w_m), 1e-9);
    }
  }
  // Inside the gate's free play: no wall, and the bias toward the rest plane
  // (not zero at this plane) that the hand holds against, as in the lane.
  const double inside_m = kPlane12_m + w_m - 0.0005;
  ASSERT_GT(std::abs(crossgate(inside_m)), 1.0);
  EXPECT_NEAR(render_at(renderer, {inside_m, y_m}).x, -crossgate(inside_m), 1e-9);
  EXPECT_EQ(renderer.last().wall_force_n.x, 0.0);
}

// The selection force where the knob crosses the lane's edge into gear 1's
// gate, at the plane and off it, is the same on both sides of the edge.
void expect_no_step_where_the_knob_enters_gear_1s_gate(const gearbox::GearboxProfile& profile) {
  const double lane_m = profile.grid.neutral_lane_half_width_m;
  const double inside_window_m = profile.grid.gate_half_width_m - 0.0005;
  for (const double offset_m : {0.0, inside_window_m, -inside_window_m}) {
    const double x_m = kPlane12_m + offset_m;
    GearboxRenderer renderer(profile);
    renderer.reset({x_m, 0.0});
    const double in_lane_n = render_at(renderer, {x_m, lane_m - 1e-6}).x;
    ASSERT_NE(renderer.state().selection, SelectionState::InGate);
    const double in_gate_n = render_at(renderer, {x_m, lane_m + 1e-6}).x;
    ASSERT_EQ(renderer.state().selection, SelectionState::InGate);
    EXPECT_NEAR(in_gate_n, in_lane_n, 0.01) << "offset " << offset_m;
  }
}

TEST(GearboxRenderer, SelectionForceDoesNotStepWhereTheKnobEntersAGate) {
  expect_no_step_where_the_knob_enters_gear_1s_gate(test::six_plus_reverse());
}

TEST(GearboxRenderer, AGearsCurveAcrossItsGateReplacesTheSelectionSpringsThereOnly) {
  gearbox::GearboxProfile profile = test::six_plus_reverse();
  // Gear 1's gate: the springs' force at the plane at the lane's edge,
  // nothing from 3 mm on (a box whose springs let go in the gates).
  const double lane_m = profile.grid.neutral_lane_half_width_m;
  const double at_plane_n = profile.selection.crossgate(kPlane12_m);
  ASSERT_GT(std::abs(at_plane_n), 1.0);
  profile.gears[kGear1].across =
      gearbox::Curve({lane_m, lane_m + 0.003, 0.054}, {at_plane_n, 0.0, 0.0},
                     gearbox::Interpolation::Linear, "across");
  const gearbox::GearboxProfile springs = test::six_plus_reverse();
  for (const double y_m : {0.012, 0.030, 0.050}) {
    GearboxRenderer renderer(profile);
    renderer.reset({kPlane12_m + 0.0005, y_m});
    const Vec2 force_n = render_at(renderer, {kPlane12_m + 0.0005, y_m});
    EXPECT_EQ(renderer.last().profile_force_n.x, 0.0) << y_m;
    EXPECT_EQ(renderer.last().wall_force_n.x, 0.0) << y_m;
    EXPECT_EQ(force_n.x, renderer.last().damping_force_n.x) << y_m;
    // The profile without the curve keeps the springs there.
    GearboxRenderer with_springs(springs);
    with_springs.reset({kPlane12_m + 0.0005, y_m});
    render_at(with_springs, {kPlane12_m + 0.0005, y_m});
    EXPECT_GT(std::abs(with_springs.last().profile_force_n.x), 1.0) << y_m;
  }
  // Half way through the release, half the force; no step entering the gate.
  GearboxRenderer renderer(profile);
  renderer.reset({kPlane12_m, 0.0});
  const double in_lane_n = render_at(renderer, {kPlane12_m, lane_m - 1e-6}).x;
  const double in_gate_n = render_at(renderer, {kPlane12_m, lane_m + 1e-6}).x;
  EXPECT_NEAR(in_gate_n, in_lane_n, 0.01);
  render_at(renderer, {kPlane12_m, lane_m + 0.0015});
  EXPECT_NEAR(renderer.last().profile_force_n.x, -0.5 * at_plane_n, 1e-9);
  // Another gear's gate keeps the springs.
  GearboxRenderer other(profile);
  other.reset({kPlane12_m, -0.030});
  render_at(other, {kPlane12_m, -0.030});
  EXPECT_NEAR(other.last().profile_force_n.x, -profile.selection.crossgate(kPlane12_m), 1e-9);
}

TEST(GearboxRenderer, AGearsCurveAcrossItsGateTakesOverWithoutAStepOffTheGatesCentre) {
  gearbox::GearboxProfile profile = test::six_plus_reverse();
  const double lane_m = profile.grid.neutral_lane_half_width_m;
  profile.gears[kGear1].across = gearbox::Curve({lane_m, lane_m + 0.003, 0.054}, {-5.0, 0.0, 0.0},
                                                gearbox::Interpolation::Linear, "across");
  expect_no_step_where_the_knob_enters_gear_1s_gate(profile);
}

TEST(GearboxRenderer, ALaneWideDetentKeepsItsBranchWhereTheNearestGearChanges) {
  gearbox::GearboxProfile profile = test::six_plus_reverse();
  profile.grid.lane_detent = gearbox::LaneDetent::Lane;
  ASSERT_GT(std::abs(profile.gears[kGear1].push(0.003) - profile.gears[kGear1].pull(0.003)), 1.0);
  GearboxRenderer renderer(profile);
  // Out of the lane's middle on gear 1's side, back a little (the return
  // branch), then across the lane at that depth past the midpoint between
  // 1-2 and 3-4, where gear 3 becomes the nearest (the same branches here).
  const double mid_m = 0.5 * (kPlane12_m + kPlane34_m);
  renderer.reset({kPlane12_m, 0.0});
  for (double y_m = 0.0; y_m <= 0.004; y_m += kStep_m) {
    render_at(renderer, {kPlane12_m, y_m});
  }
  for (double y_m = 0.004; y_m >= 0.003; y_m -= kStep_m) {
    render_at(renderer, {kPlane12_m, y_m});
  }
  double before_n = 0.0;
  for (double x_m = kPlane12_m; x_m <= mid_m + 0.002; x_m += kStep_m) {
    const double force_y_n = render_at(renderer, {x_m, 0.003}).y;
    if (x_m > kPlane12_m) {
      EXPECT_NEAR(force_y_n, before_n, 1e-9) << "at x = " << x_m;
    }
    before_n = force_y_n;
  }
  EXPECT_NEAR(before_n, -profile.gears[kGear1].pull(0.003), 1e-9);
}

TEST(GearboxRenderer, LaneWideDetentsAreFeltAtTheLaneEdgeAwayFromTheGatesWindow) {
  gearbox::GearboxProfile profile = test::six_plus_reverse();
  // Half way between R's plane and 1-2's, near the lane's edge on the +side:
  // outside every gate's window.
  const double x_m = 0.5 * (kPlaneR_m + kPlane12_m) + 0.001;
  ASSERT_GT(std::abs(x_m - kPlane12_m), profile.grid.gate_half_width_m);
  ASSERT_GT(std::abs(x_m - kPlaneR_m), profile.grid.gate_half_width_m);
  const double s_m = 0.0025;  // the push branch's detent crest (12 N)
  GearboxRenderer gate_only(profile);
  gate_only.reset({x_m, 0.0});
  render_at(gate_only, {x_m, s_m});
  EXPECT_EQ(gate_only.last().profile_force_n.y, 0.0);
  profile.grid.lane_detent = gearbox::LaneDetent::Lane;
  GearboxRenderer lane_wide(profile);
  lane_wide.reset({x_m, 0.0});
  render_at(lane_wide, {x_m, s_m});
  // The nearer plane's gear on that side (1-2's gear 1 is 1 mm nearer than R).
  EXPECT_NEAR(lane_wide.last().profile_force_n.y, -profile.gears[kGear1].push(s_m), 1e-9);
  EXPECT_LT(lane_wide.last().profile_force_n.y, -10.0);
}

TEST(GearboxRenderer, BacklashWallsWhileLockedAreNarrowerThanTheGateWalls) {
  const gearbox::GearboxProfile profile = test::six_plus_reverse();
  const double backlash_m = profile.gears[kGear1].backlash_m;
  const double k = profile.grid.wall_stiffness_n_per_m;
  const gearbox::Curve& crossgate = profile.selection.crossgate;
  ASSERT_LT(backlash_m + 0.0005, profile.grid.gate_half_width_m);
  const double offset_m = backlash_m + 0.0005;  // beyond the backlash, inside the gate

  GearboxRenderer locked(profile);
  locked.reset({kPlane12_m, 0.050});
  ASSERT_EQ(locked.state().selection, SelectionState::Locked);
  EXPECT_NEAR(render_at(locked, {kPlane12_m + offset_m, 0.050}).x,
              -k * 0.0005 - crossgate(kPlane12_m + backlash_m), 1e-9);
  EXPECT_NEAR(render_at(locked, {kPlane12_m - offset_m, 0.050}).x,
              k * 0.0005 - crossgate(kPlane12_m - backlash_m), 1e-9);
  const double inside_m = kPlane12_m + backlash_m - 0.0002;
  EXPECT_NEAR(render_at(locked, {inside_m, 0.050}).x, -crossgate(inside_m), 1e-9);
  EXPECT_EQ(locked.last().wall_force_n.x, 0.0);
  EXPECT_EQ(locked.state().selection, SelectionState::Locked);

  GearboxRenderer in_gate(profile);
  in_gate.reset({kPlane12_m, 0.020});
  ASSERT_EQ(in_gate.state().selection, SelectionState::InGate);
  render_at(in_gate, {kPlane12_m + offset_m, 0.020});
  EXPECT_EQ(in_gate.last().wall_force_n.x, 0.0);
}

// The knob that used to start the fingertip's buzz on the shipped boxes: it
// entered the gate and drifted 3.5 mm off the plane (inside the gate's 4 mm),
// and when the gear engaged the free play stepped to the 1 mm backlash, which
// put it 2.5 mm deep into a 60 N/mm wall in one tick (a 150 N kick). The gate
// funnels instead: pushed in at a fixed offset, the knob meets the narrowing
// wall progressively and the wall force never steps, engagement included.
TEST(GearboxRenderer, GateFunnelsToTheBacklashSoTheWallForceNeverStepsWhenTheGearEngages) {
  const gearbox::GearboxProfile profile = test::six_plus_reverse();
  const gearbox::GearProfile& gear = profile.gears[kGear1];
  const double k = profile.grid.wall_stiffness_n_per_m;
  const double offset_m = 0.0035;
  ASSERT_LT(offset_m, profile.grid.gate_half_width_m);
  ASSERT_GT(offset_m - gear.backlash_m, 0.002);
  const double max_slope = (profile.grid.gate_half_width_m - gear.backlash_m) /
                           (gear.disengage_threshold_m - profile.grid.neutral_lane_half_width_m);
  GearboxRenderer renderer(profile);
  renderer.reset({kPlane12_m + offset_m, 0.0});
  double previous_n = 0.0;
  bool engaged = false;
  for (int i = 0; i <= 500; ++i) {  // s = 0 .. 50 mm in 0.1 mm steps, at rest
    const double s_m = i * kStep_m;
    render_at(renderer, {kPlane12_m + offset_m, s_m});
    const double wall_n = renderer.last().wall_force_n.x;
    // One step moves the funnel's wall by at most slope * step.
    EXPECT_LE(std::abs(wall_n - previous_n), k * max_slope * kStep_m * (1.0 + 1e-9))
        << "s " << 1e3 * s_m << " mm, " << gearbox::to_string(renderer.state().selection);
    EXPECT_LE(wall_n, 0.0) << "pushes back toward the plane";
    previous_n = wall_n;
    engaged = engaged || renderer.state().engaged_gear == kGear1;
  }
  ASSERT_TRUE(engaged);
  ASSERT_EQ(renderer.state().selection, SelectionState::Locked);
  // At the engaged position: the backlash wall, as before.
  EXPECT_NEAR(previous_n, -k * (offset_m - gear.backlash_m), 1e-9);
  // Inside the mouth of the gate the knob was free.
  GearboxRenderer mouth(profile);
  mouth.reset({kPlane12_m + offset_m, 0.0});
  render_at(mouth, {kPlane12_m + offset_m, profile.grid.neutral_lane_half_width_m + kStep_m});
  ASSERT_EQ(mouth.state().selection, SelectionState::InGate);
  EXPECT_EQ(mouth.last().wall_force_n.x, 0.0);
}

// The funnel's wall is slanted: it pushes along its normal, back across the
// gate and, where the gate narrows, back along it toward neutral (for both
// gear directions); where the gate no longer narrows (engaged) only across.
TEST(GearboxRenderer, FunnelWallPushesBackAlongTheGateWhereTheGateNarrows) {
  const gearbox::GearboxProfile profile = test::six_plus_reverse();
  for (const int g : {kGear1, kGear2}) {
    const gearbox::GearProfile& gear = profile.gears[static_cast<std::size_t>(g)];
    const double d = gear.direction;
    const double s_m = 0.020;
    const gearbox::GateFreePlay free_play = gearbox::gate_free_play(profile.grid, gear, s_m);
    ASSERT_LT(free_play.slope, 0.0);
    for (const double side : {+1.0, -1.0}) {
      GearboxRenderer renderer(profile);
      renderer.reset({kPlane12_m, d * s_m});
      render_at(renderer, {kPlane12_m + side * (free_play.half_width_m + 0.0005), d * s_m});
      ASSERT_EQ(renderer.state().selection, SelectionState::InGate);
      const Vec2 wall_n = renderer.last().wall_force_n;
      EXPECT_LT(side * wall_n.x, 0.0) << "gear " << gear.name << " side " << side;
      EXPECT_LT(d * wall_n.y, 0.0) << "gear " << gear.name << ": toward neutral";
      EXPECT_NEAR(wall_n.y, d * free_play.slope * std::abs(wall_n.x), 1e-9);
    }
    GearboxRenderer locked(profile);
    locked.reset({kPlane12_m, d * gear.engaged_m});
    render_at(locked, {kPlane12_m + gear.backlash_m + 0.0005, d * gear.engaged_m});
    ASSERT_EQ(locked.state().selection, SelectionState::Locked);
    EXPECT_LT(locked.last().wall_force_n.x, 0.0);
    EXPECT_EQ(locked.last().wall_force_n.y, 0.0) << "gear " << gear.name;
  }
}

// With its component along the gate the funnel wall's spring is the gradient
// of 0.5 K depth^2, so a knob taken round a closed loop through it (at rest:
// no damping) gets no net work: the wall stores energy and gives it back and
// cannot pump the knob. An across-only wall on a narrowing gate would.
TEST(GearboxRenderer, FunnelWallSpringDoesNoNetWorkAroundAClosedLoop) {
  const gearbox::GearboxProfile profile = test::six_plus_reverse();
  GearboxRenderer renderer(profile);
  renderer.reset({kPlane12_m, 0.010});
  // Rectangle in (offset, s): 3.0-4.5 mm off the plane, s = 10-25 mm, where
  // the funnel's free play falls from about 3.5 to 1.8 mm.
  const std::vector<Vec2> corners = {{kPlane12_m + 0.0030, 0.010},
                                     {kPlane12_m + 0.0030, 0.025},
                                     {kPlane12_m + 0.0045, 0.025},
                                     {kPlane12_m + 0.0045, 0.010},
                                     {kPlane12_m + 0.0030, 0.010}};
  constexpr int kStepsPerLeg = 20000;
  double loop_work_j = 0.0;
  double largest_leg_work_j = 0.0;
  Vec2 position_m = corners[0];
  Vec2 force_n = renderer.render({0.0, position_m, {}});
  force_n = renderer.last().wall_force_n;
  for (std::size_t leg = 0; leg + 1 < corners.size(); ++leg) {
    double leg_work_j = 0.0;
    const Vec2 step_m = (corners[leg + 1] - corners[leg]) * (1.0 / kStepsPerLeg);
    for (int i = 1; i <= kStepsPerLeg; ++i) {
      const Vec2 next_m = corners[leg] + step_m * static_cast<double>(i);
      render_at(renderer, next_m);
      ASSERT_EQ(renderer.state().selection, SelectionState::InGate);
      const Vec2 next_force_n = renderer.last().wall_force_n;
      leg_work_j += 0.5 * dot(force_n + next_force_n, next_m - position_m);  // trapezoid
      position_m = next_m;
      force_n = next_force_n;
    }
    loop_work_j += leg_work_j;
    largest_leg_work_j = std::max(largest_leg_work_j, std::abs(leg_work_j));
  }
  ASSERT_GT(largest_leg_work_j, 1e-3);  // the loop goes deep into the wall
  EXPECT_LT(std::abs(loop_work_j), 1e-4 * largest_leg_work_j)
      << "loop work " << loop_work_j << " J, largest leg " << largest_leg_work_j << " J";
}

TEST(GearboxRenderer, EndStopPushesBackTowardNeutralBeyondEndStop) {
  const gearbox::GearboxProfile profile = test::six_plus_reverse();
  for (const int gear_index : {kGear1, kGear2}) {
    const gearbox::GearProfile& gear = profile.gears[static_cast<std::size_t>(gear_index)];
    const double d = gear.direction;
    GearboxRenderer renderer(profile);
    renderer.reset({kPlane12_m, d * 0.050});
    render_at(renderer, {kPlane12_m, d * (gear.end_stop_m - 0.0001)});
    EXPECT_EQ(renderer.last().wall_force_n.y, 0.0);
    render_at(renderer, {kPlane12_m, d * (gear.end_stop_m + 0.001)});
    EXPECT_NEAR(renderer.last().wall_force_n.y, -d * gear.end_stop_stiffness_n_per_m * 0.001, 1e-9);
    EXPECT_NEAR(renderer.last().deepest_penetration_m, 0.001, 1e-12);
  }
}

TEST(GearboxRenderer, WallsPushOutButNeverPullWhenTheKnobLeavesFast) {
  const gearbox::GearboxProfile profile = test::six_plus_reverse();
  const double depth_m = 0.0005;
  const double lane_m = profile.grid.neutral_lane_half_width_m;
  const gearbox::GearProfile& gear = profile.gears[kGear1];
  const double w_m = gearbox::gate_free_play(profile.grid, gear, 0.02).half_width_m;
  struct Case {
    const char* wall;
    Vec2 reset_m;
    Vec2 position_m;
    Vec2 outward;  // direction the wall pushes
  };
  const Case cases[] = {
      {"lane", {-0.01, 0.0}, {-0.01, lane_m + depth_m}, {0.0, -1.0}},
      {"gate", {kPlane12_m, 0.02}, {kPlane12_m + w_m + depth_m, 0.02}, {-1.0, 0.0}},
      {"backlash", {kPlane12_m, 0.05}, {kPlane12_m - gear.backlash_m - depth_m, 0.05}, {1.0, 0.0}},
      {"end stop", {kPlane12_m, 0.05}, {kPlane12_m, gear.end_stop_m + depth_m}, {0.0, -1.0}},
      {"outer stop",
       {profile.grid.selection_min_m, 0.0},
       {profile.grid.selection_min_m - depth_m, 0.0},
       {1.0, 0.0}},
  };
  for (const Case& c : cases) {
    for (const double speed_m_s : {-2.0, -0.001, 0.0, 0.5, 2.0}) {  // > 0: into the wall
      GearboxRenderer renderer(profile);
      renderer.reset(c.reset_m);
      render_at(renderer, c.position_m, c.outward * (-speed_m_s));
      const double push_n = dot(renderer.last().wall_force_n, c.outward);
      EXPECT_GE(push_n, 0.0) << c.wall << " at " << speed_m_s << " m/s";
      if (speed_m_s >= 0.0) {
        EXPECT_GT(push_n, 0.0) << c.wall << " at " << speed_m_s << " m/s";
      }
      if (speed_m_s <= -2.0) {
        EXPECT_EQ(push_n, 0.0) << c.wall << ": damping would pull, the wall must not";
      }
      EXPECT_NEAR(renderer.last().deepest_penetration_m, depth_m, 1e-12) << c.wall;
    }
  }
}

TEST(GearboxRenderer, LaneSweepRendersCrossgateAndBeyondTheBoundaryTheReverseCrossing) {
  const gearbox::GearboxProfile profile = test::six_plus_reverse();
  const gearbox::SelectionProfiles& selection = profile.selection;
  GearboxRenderer renderer(profile);
  renderer.reset({kPlane34_m, 0.0});
  std::size_t window_samples = 0;
  std::size_t reverse_samples = 0;
  const auto check = [&](double x_m) {
    const Vec2 force_n = render_at(renderer, {x_m, 0.0});
    const bool beyond = (x_m - selection.reverse_boundary_m) * selection.reverse_side > 0.0;
    const double expected_n = beyond ? -selection.reverse(x_m) : -selection.crossgate(x_m);
    EXPECT_NEAR(force_n.x, expected_n, 1e-9) << "x = " << x_m;
    if (std::abs(x_m - kPlane34_m) <= profile.grid.gate_half_width_m) {
      EXPECT_EQ(renderer.state().selection, SelectionState::FreeInLane);
      EXPECT_NEAR(force_n.x, -selection.crossgate(x_m), 1e-9) << "x = " << x_m;
      ++window_samples;
    }
    reverse_samples += beyond ? 1 : 0;
  };
  for (int i = 0; i <= 450; ++i) {  // to -45 mm, through R's plane
    check(kPlane34_m - i * kStep_m);
  }
  for (int i = 450; i >= -250; --i) {  // back to +25 mm
    check(kPlane34_m - i * kStep_m);
  }
  EXPECT_GT(window_samples, 100U);
  EXPECT_GT(reverse_samples, 200U);
  // The reverse curve differs from the crossgate's held end value there, so
  // the sweep tells the two apart.
  ASSERT_GT(std::abs(selection.reverse(-0.035) - selection.crossgate(-0.035)), 10.0);
  EXPECT_EQ(renderer.violations().total(), 0U);
}

TEST(GearboxRenderer, DeepWallPenetrationCountsAViolationEachTick) {
  const gearbox::GearboxProfile profile = test::six_plus_reverse();
  const double lane_m = profile.grid.neutral_lane_half_width_m;
  const double allowed_m = profile.grid.allowed_penetration_m;
  GearboxRenderer renderer(profile);
  renderer.reset({-0.01, 0.0});
  render_at(renderer, {-0.01, lane_m + allowed_m - 0.0005});
  EXPECT_NEAR(renderer.last().deepest_penetration_m, allowed_m - 0.0005, 1e-12);
  EXPECT_EQ(renderer.violations().wall_penetration, 0U);
  for (std::uint32_t tick = 1; tick <= 3; ++tick) {
    render_at(renderer, {-0.01, lane_m + allowed_m + 0.001});
    EXPECT_EQ(renderer.violations().wall_penetration, tick);
  }
  EXPECT_NEAR(renderer.last().deepest_penetration_m, allowed_m + 0.001, 1e-12);
  // Two walls at once (outer stop 2 mm, lane wall 1 mm): the deeper one counts.
  GearboxRenderer corner(profile);
  const Vec2 corner_m{profile.grid.selection_min_m - 0.002, lane_m + 0.001};
  corner.reset({profile.grid.selection_min_m, 0.0});
  render_at(corner, corner_m);
  EXPECT_TRUE(corner.state().lane_wall_contact);
  EXPECT_NEAR(corner.last().deepest_penetration_m, 0.002, 1e-12);
}

TEST(GearboxRenderer, OrdinaryShiftSequenceCountsNoViolation) {
  const gearbox::GearboxProfile profile = test::six_plus_reverse();
  GearboxRenderer renderer(profile);
  renderer.reset({kPlane34_m, 0.0});
  double x_m = kPlane34_m;
  std::vector<int> engaged;
  const auto move_x = [&](double to_m) {
    const int steps = static_cast<int>(std::lround(std::abs(to_m - x_m) / kStep_m));
    const double from_m = x_m;
    for (int i = 1; i <= steps; ++i) {
      x_m = from_m + (to_m - from_m) * i / steps;
      render_at(renderer, {x_m, 0.0});
    }
  };
  const auto shift = [&](int direction) {
    for (int i = 0; i <= 500; ++i) {
      render_at(renderer, {x_m, direction * i * kStep_m});
    }
    engaged.push_back(renderer.state().engaged_gear);
    for (int i = 499; i >= 0; --i) {
      render_at(renderer, {x_m, direction * i * kStep_m});
    }
  };
  move_x(kPlane12_m);
  shift(+1);
  shift(-1);
  move_x(kPlane34_m);
  shift(+1);
  move_x(kPlaneR_m);  // through the reverse inhibitor
  shift(+1);
  EXPECT_EQ(engaged, (std::vector<int>{kGear1, kGear2, kGear3, kGearR}));
  EXPECT_EQ(renderer.violations().total(), 0U);
}

TEST(GearboxRenderer, PlaneChangeInOneTickFromAnEngagedGearCountsAGateCrossing) {
  const gearbox::GearboxProfile profile = test::six_plus_reverse();
  GearboxRenderer renderer(profile);
  renderer.reset({kPlane12_m, 0.050});
  ASSERT_EQ(renderer.state().engaged_gear, kGear1);
  render_at(renderer, {kPlane12_m, 0.050});
  EXPECT_EQ(renderer.violations().gate_crossing_engaged, 0U);
  render_at(renderer, {kPlane34_m, 0.0});  // a jump: engaged 1 to the 3-4 plane
  EXPECT_EQ(renderer.violations().gate_crossing_engaged, 1U);
  render_at(renderer, {kPlane34_m, 0.0});
  EXPECT_EQ(renderer.violations().gate_crossing_engaged, 1U);
  EXPECT_EQ(renderer.violations().two_gears, 0U);
}

TEST(GearboxRenderer, RandomWalkGivesFiniteForcesAndAConsistentPenetrationCount) {
  const gearbox::GearboxProfile profile = test::six_plus_reverse();
  GearboxRenderer renderer(profile);
  renderer.reset({kPlane34_m, 0.0});
  Random random(20261212);
  Vec2 position_m{kPlane34_m, 0.0};
  std::uint32_t recount = 0;
  for (int tick = 0; tick < 10000; ++tick) {
    if (random.uniform() < 0.02) {
      position_m = {random.uniform(-0.055, 0.035), random.uniform(-0.065, 0.065)};
    } else {
      position_m += Vec2{random.normal(0.0, 0.001), random.normal(0.0, 0.001)};
      position_m.x = std::clamp(position_m.x, -0.055, 0.035);
      position_m.y = std::clamp(position_m.y, -0.065, 0.065);
    }
    const Vec2 velocity_m_s{random.normal(0.0, 0.3), random.normal(0.0, 0.3)};
    const Vec2 force_n = render_at(renderer, position_m, velocity_m_s);
    ASSERT_TRUE(is_finite(force_n)) << "tick " << tick;
    const double deepest_m = renderer.last().deepest_penetration_m;
    ASSERT_TRUE(std::isfinite(deepest_m));
    ASSERT_GE(deepest_m, 0.0);
    if (deepest_m > profile.grid.allowed_penetration_m) {
      ++recount;
    }
  }
  EXPECT_GT(recount, 0U);  // the walk does reach deep into walls
  EXPECT_EQ(renderer.violations().wall_penetration, recount);
}

TEST(GearboxRenderer, ResetClearsViolationsAndStartsAtThePosition) {
  const gearbox::GearboxProfile profile = test::six_plus_reverse();
  GearboxRenderer renderer(profile);
  EXPECT_EQ(renderer.state().selected_plane, profile.rest_plane);
  renderer.reset({-0.01, 0.0});
  render_at(renderer, {-0.01, 0.015});
  ASSERT_GT(renderer.violations().total(), 0U);
  renderer.reset({kPlane12_m, 0.050});
  EXPECT_EQ(renderer.violations().total(), 0U);
  EXPECT_EQ(renderer.state().engaged_gear, kGear1);
}

}  // namespace
}  // namespace gearshift::render
