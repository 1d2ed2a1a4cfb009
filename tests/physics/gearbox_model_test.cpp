#include "gearshift/physics/gearbox_model.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/core/vec.hpp"

namespace gearshift::physics {
namespace {

constexpr double kDt = 5e-5;  // 20 kHz, as the recorder integrates
constexpr double kHandMassKg = 0.8;

// A C635-like box built in code (the defaults of the parameter structs are
// typical nominal values, assumptions): R | 1-2 | 3-4 | 5-6 at 20 mm pitch, R
// forward only, an inhibitor before R.
GearboxModelParams test_box() {
  GearboxModelParams p;
  p.name = "test";
  p.gearbox = "test";
  p.planes = {{"R", -0.04}, {"1-2", -0.02}, {"3-4", 0.0}, {"5-6", 0.02}};
  p.selection.rest_plane = 2;
  p.selection.stop_min_m = -0.046;
  p.selection.stop_max_m = 0.026;
  p.reverse_inhibitor = {true, -0.027, -0.032, 35.0, 0.001};
  const auto gear = [](std::string name, std::size_t plane, int direction) {
    ModelGear g;
    g.name = std::move(name);
    g.plane = plane;
    g.direction = direction;
    return g;
  };
  p.gears = {gear("1", 1, +1), gear("2", 1, -1), gear("3", 2, +1), gear("4", 2, -1),
             gear("5", 3, +1), gear("6", 3, -1), gear("R", 0, +1)};
  return p;
}

constexpr std::size_t kThird = 2;

// Runs `steps` steps with the operator force given by `force(model)`;
// calls `observe(model, force)` after each step.
void run(GearboxModel& model, int steps, const std::function<Vec2(const GearboxModel&)>& force,
         const std::function<void(const GearboxModel&, Vec2)>& observe = nullptr) {
  for (int i = 0; i < steps; ++i) {
    const Vec2 f = force(model);
    model.step(f, kDt);
    if (observe) {
      observe(model, f);
    }
  }
}

// A stiff position servo standing in for a hand: F = Kp (x_d - x) - Kd v.
Vec2 servo(const GearboxModel& model, Vec2 target_m) {
  constexpr double kKp = 2.0e4;
  constexpr double kKd = 300.0;
  return (target_m - model.position_m()) * kKp - model.velocity_m_s() * kKd;
}

// Released from each strained state without an operator, the mechanism may
// only lose energy. Semi-implicit Euler's energy error is bounded by about
// omega * dt of the oscillating energy (~2 % for the stiffest contact).
void expect_energy_never_grows(const GearboxModelParams& params, const std::vector<Vec2>& starts) {
  for (const Vec2 start : starts) {
    GearboxModel model(params);
    model.set_attached_mass_kg(kHandMassKg);
    model.reset(start);
    const double initial = model.energy_j();
    ASSERT_GT(initial, 0.0) << start.x << ", " << start.y;
    double highest = initial;
    run(
        model, 20000, [](const GearboxModel&) { return Vec2{}; },
        [&](const GearboxModel& m, Vec2) { highest = std::max(highest, m.energy_j()); });
    EXPECT_LE(highest, initial * 1.02) << "from " << start.x << ", " << start.y;
    EXPECT_LT(model.energy_j(), initial) << "from " << start.x << ", " << start.y;
  }
}

TEST(GearboxModel, StoredEnergyNeverGrowsWithoutAnOperator) {
  // Released from strained states (bias spring, neutral detent, crossgate
  // detent, gate wall, end stop, in-gear detent), the mechanism may only
  // lose energy. Semi-implicit Euler's energy error is bounded by about
  // omega * dt of the oscillating energy (~2 % for the stiffest contact).
  const GearboxModelParams params = test_box();
  const ModelGear& third = params.gears[kThird];
  expect_energy_never_grows(params, {{-0.015, 0.0},
                                     {0.0, 0.003},
                                     {-0.0215, 0.0},
                                     {0.002, 0.04},
                                     {0.0, third.end_stop_m + 0.002},
                                     {0.0, third.engaged_m - 0.005}});
}

// A servo takes the knob through `path` from rest in neutral (1st armed for a
// dynamic synchronization, teeth tip to tip): the operator's work, the least
// over time of that work less the energy stored since the start (never below
// zero for a passive mechanism), and where the knob ends.
struct ShiftCycle {
  double work_j{0.0};
  double worst_j{0.0};
  Vec2 end_m{};
};

ShiftCycle run_shift_cycle(const GearboxModelParams& params, const std::vector<Vec2>& path) {
  GearboxModel model(params);
  model.set_attached_mass_kg(kHandMassKg);
  model.reset({});
  model.arm_gear(0, 80.0, 1.0);
  const double initial = model.energy_j();
  ShiftCycle cycle;
  for (const Vec2 target : path) {
    run(
        model, 16000, [&](const GearboxModel& m) { return servo(m, target); },
        [&](const GearboxModel& m, Vec2 f) {
          cycle.work_j += dot(f, m.velocity_m_s()) * kDt;
          cycle.worst_j = std::min(cycle.worst_j, cycle.work_j - (m.energy_j() - initial));
        });
  }
  cycle.end_m = model.position_m();
  return cycle;
}

TEST(GearboxModel, ClosedShiftCycleAbsorbsTheOperatorsWork) {
  // Rest plane neutral -> 1st (across the 1-2 gate, through a dynamic sync,
  // the dog teeth, the detent, into the end stop) -> neutral -> R (across
  // the inhibitor) -> neutral: at every instant the work put in covers the
  // energy stored (passivity); back at rest the net work is positive.
  // With rigid (Karnopp) and with presliding (Dahl) linkage friction.
  for (const double friction_stiffness : {0.0, 4.0e4}) {
    GearboxModelParams params = test_box();
    params.engagement.friction_stiffness_n_per_m = friction_stiffness;
    const ShiftCycle cycle = run_shift_cycle(params, {{-0.02, 0.0},
                                                      {-0.02, 0.056},
                                                      {-0.02, 0.0},
                                                      {0.0, 0.0},
                                                      {-0.04, 0.0},
                                                      {-0.04, 0.052},
                                                      {-0.04, 0.0},
                                                      {0.0, 0.0}});
    EXPECT_GT(cycle.work_j, 0.0) << "friction stiffness " << friction_stiffness;
    // Allowance: the integrator's bounded energy error (~2 % of what the
    // stiffest contact stores, here < 0.02 J).
    EXPECT_GE(cycle.worst_j, -0.02) << "friction stiffness " << friction_stiffness;
    EXPECT_LT(std::abs(cycle.end_m.y), 0.001) << "friction stiffness " << friction_stiffness;
  }
}

// The knob in 3rd's gate at s = 10 mm (free travel: no elastic force there)
// under a push along s that rises over 0.5 s (slowly: a step would make the
// knob overshoot on the presliding spring) and is then held, for
// `duration_s` in all; returns its travel.
double travel_under_push(double friction_stiffness, double push_n, double duration_s) {
  GearboxModelParams params = test_box();
  params.engagement.friction_stiffness_n_per_m = friction_stiffness;
  GearboxModel model(params);
  model.set_attached_mass_kg(kHandMassKg);
  model.reset({0.0, 0.010});
  model.arm_gear(kThird, 0.0, 0.0);
  run(model, static_cast<int>(duration_s / kDt), [&](const GearboxModel& m) {
    return Vec2{0.0, push_n * std::min(1.0, m.time_s() / 0.5)};
  });
  return model.position_m().y - 0.010;
}

TEST(GearboxModel, PreslidingFrictionHoldsAForceInsideTheBandAfterItsCreep) {
  const GearboxModelParams params = test_box();
  const double friction_n = params.engagement.friction_n;
  constexpr double kStiffness = 4.0e4;
  // Two thirds of the friction: the knob creeps by at least Dahl's
  // quasi-static -(F_c / sigma) ln(1 - F / F_c), and by less than twice that
  // (the knob rings on the presliding spring where the push's ramp starts
  // and ends, and Dahl's force drifts along with such small cycles), then
  // stays there.
  const double push_n = 2.0 / 3.0 * friction_n;
  const double creep_m = -(friction_n / kStiffness) * std::log(1.0 - push_n / friction_n);
  const double held = travel_under_push(kStiffness, push_n, 1.0);
  EXPECT_GE(held, creep_m);
  EXPECT_LT(held, 2.0 * creep_m);
  EXPECT_NEAR(travel_under_push(kStiffness, push_n, 2.0), held, 0.1 * creep_m);
  // Rigid friction holds the same push without any travel.
  EXPECT_LT(std::abs(travel_under_push(0.0, push_n, 1.0)), 1e-9);
  // Beyond the friction the knob keeps going.
  const double slipping = travel_under_push(kStiffness, 4.0 / 3.0 * friction_n, 0.8);
  EXPECT_GT(slipping, 20.0 * creep_m);
}

struct SyncRun {
  double operator_impulse_n_s{0.0};
  double axial_impulse_n_s{0.0};  // blocker contact + strut, at the knob
  double duration_s{0.0};
  double max_travel_m{0.0};    // knob travel during blocking after the first 20 ms
  double travel_after_m{0.0};  // 50 ms after unblocking
};

// Knob at rest touching 3rd's blocker (no approach, so no impact momentum);
// a push of `push_n` (rising over 20 ms) along s until the ring has
// synchronized, then 50 ms more.
SyncRun push_through_sync(double push_n, double speed_difference_rad_s) {
  const GearboxModelParams params = test_box();
  const ModelGear& gear = params.gears[kThird];
  GearboxModel model(params);
  model.set_attached_mass_kg(kHandMassKg);
  model.arm_gear(kThird, speed_difference_rad_s, 0.0);
  model.reset({0.0, gear.blocker_m});
  SyncRun result;
  double t = 0.0;
  bool started = false;
  bool ended = false;
  double start_s = 0.0;
  double end_s = 0.0;
  double settled_s = 0.0;
  double min_s = 1.0;
  double max_s = -1.0;
  double at_end_m = 0.0;
  for (int i = 0; i < 40000 && !(ended && t > end_s + 0.05); ++i) {
    const Vec2 f{0.0, push_n * std::min(1.0, t / 0.02)};
    model.step(f, kDt);
    t += kDt;
    const bool blocking = model.sync_phase(kThird) == SyncPhase::Blocking;
    if (blocking && !started) {
      started = true;
      start_s = t;
    }
    if (started && !ended) {
      result.operator_impulse_n_s += f.y * kDt;
      result.axial_impulse_n_s += (model.blocker_force_n() + params.engagement.strut_force_n) * kDt;
      if (t > start_s + 0.02) {
        min_s = std::min(min_s, model.position_m().y);
        max_s = std::max(max_s, model.position_m().y);
        settled_s = t;
      }
      if (!blocking) {
        ended = true;
        end_s = t;
        at_end_m = model.position_m().y;
      }
    }
    if (ended) {
      result.travel_after_m = model.position_m().y - at_end_m;
    }
  }
  EXPECT_TRUE(ended) << "push " << push_n;
  result.duration_s = end_s - start_s;
  result.max_travel_m = settled_s > 0.0 ? max_s - min_s : 0.0;
  return result;
}

TEST(GearboxModel, AxialSyncImpulseFollowsTheConeEquationWhateverThePush) {
  const GearboxModelParams params = test_box();
  const double expected = sync_impulse_n_s(params, kThird, 100.0);
  for (const double push_n : {40.0, 80.0, 140.0}) {
    const SyncRun run_result = push_through_sync(push_n, 100.0);
    EXPECT_NEAR(run_result.axial_impulse_n_s, expected, 0.01 * expected) << "push " << push_n;
  }
}

TEST(GearboxModel, OperatorSyncImpulseDoesNotDependOnThePushBeyondFriction) {
  // A soft, long push and a hard, short one meet the same impulse; they
  // differ only by what the linkage friction takes over the sync time.
  const GearboxModelParams params = test_box();
  const SyncRun soft = push_through_sync(60.0, 100.0);
  const SyncRun hard = push_through_sync(120.0, 100.0);
  EXPECT_GT(soft.duration_s, 1.6 * hard.duration_s);
  const double friction_bound =
      params.engagement.friction_n * (soft.duration_s + hard.duration_s) + 0.05;
  EXPECT_LE(std::abs(soft.operator_impulse_n_s - hard.operator_impulse_n_s), friction_bound);
  EXPECT_LT(std::abs(soft.operator_impulse_n_s / hard.operator_impulse_n_s - 1.0), 0.05);
}

TEST(GearboxModel, SyncImpulseIsProportionalToTheSpeedDifference) {
  const SyncRun low = push_through_sync(80.0, 50.0);
  const SyncRun high = push_through_sync(80.0, 100.0);
  EXPECT_NEAR(high.axial_impulse_n_s / low.axial_impulse_n_s, 2.0, 0.02);
}

TEST(GearboxModel, BlockingHoldsTheKnobStillAndReleasesItQuickly) {
  const SyncRun result = push_through_sync(80.0, 100.0);
  // Stiff contact: 80 N compresses it well under a millimetre, and the
  // knob barely moves once the push has risen.
  EXPECT_LT(result.max_travel_m, 0.0006);
  EXPECT_GT(result.duration_s, 0.05);
  // Unblocked, the sleeve flies on: > 10 mm within 50 ms.
  EXPECT_GT(result.travel_after_m, 0.010);
}

TEST(GearboxModel, StaticEngagementSynchronizesAlmostAtOnce) {
  const GearboxModelParams params = test_box();
  const SyncRun dynamic =
      push_through_sync(40.0, params.gears[kThird].speed_difference_dynamic_rad_s);
  const SyncRun engine_off =
      push_through_sync(40.0, params.gears[kThird].speed_difference_static_rad_s);
  EXPECT_LT(engine_off.axial_impulse_n_s, 0.05 * dynamic.axial_impulse_n_s);
  EXPECT_LT(engine_off.duration_s, 0.1 * dynamic.duration_s);
}

TEST(GearboxModel, EngagedKnobCannotLeaveItsGateSideways) {
  const GearboxModelParams params = test_box();
  GearboxModel model(params);
  model.set_attached_mass_kg(kHandMassKg);
  model.reset({0.0, params.gears[kThird].engaged_m});
  // Hold engaged, push 60 N sideways for 0.5 s.
  run(model, 10000, [&](const GearboxModel& m) {
    return Vec2{60.0, servo(m, {m.position_m().x, params.gears[kThird].engaged_m}).y};
  });
  const double allowed =
      params.selection.gate_half_width_m + 60.0 / params.selection.wall_stiffness_n_per_m + 2e-4;
  EXPECT_LT(model.position_m().x, allowed);
  // The same push in the neutral lane carries the knob well across.
  model.reset({});
  run(model, 10000, [](const GearboxModel&) { return Vec2{60.0, 0.0}; });
  EXPECT_GT(model.position_m().x, 0.01);
}

TEST(GearboxModel, KnobCannotEngageBetweenGatesOrWhereAPlaneHasNoGear) {
  const GearboxModelParams params = test_box();
  const double lane = params.selection.neutral_lane_half_width_m;
  const double allowed = lane + 40.0 / params.selection.wall_stiffness_n_per_m + 2e-4;
  GearboxModel model(params);
  model.set_attached_mass_kg(kHandMassKg);
  // Between the 3-4 and 5-6 gates.
  model.reset({0.01, 0.0});
  run(model, 10000, [](const GearboxModel& m) { return Vec2{servo(m, {0.01, 0.0}).x, 40.0}; });
  EXPECT_LT(model.position_m().y, allowed);
  // The R plane has no rearward gear.
  model.reset({-0.04, 0.0});
  run(model, 10000, [](const GearboxModel& m) { return Vec2{servo(m, {-0.04, 0.0}).x, -40.0}; });
  EXPECT_GT(model.position_m().y, -allowed);
  // In a gate the same push goes through.
  model.reset({0.0, 0.0});
  model.arm_gear(kThird, 0.0, 0.0);
  run(model, 10000, [](const GearboxModel& m) { return Vec2{servo(m, {0.0, 0.0}).x, 40.0}; });
  EXPECT_GT(model.position_m().y, params.gears[kThird].dog_m);
}

// Operator force along selection needed to sweep the knob at constant slow
// speed from `from` to `to`, sampled at `at` (knob position).
double sweep_force_at(GearboxModel& model, double from, double to, double at) {
  constexpr double kSpeed = 0.02;
  const double duration = std::abs(to - from) / kSpeed;
  const int steps = static_cast<int>(duration / kDt);
  double force_at = 0.0;
  double best = 1.0;
  double t = 0.0;
  run(
      model, steps,
      [&](const GearboxModel& m) {
        t += kDt;
        const double x_d = from + (to - from) * std::min(1.0, t / duration);
        return servo(m, {x_d, 0.0});
      },
      [&](const GearboxModel& m, Vec2 f) {
        if (std::abs(m.position_m().x - at) < best) {
          best = std::abs(m.position_m().x - at);
          force_at = f.x;
        }
      });
  return force_at;
}

TEST(GearboxModel, ReverseInhibitorResistsOnlyTowardR) {
  const GearboxModelParams params = test_box();
  const ReverseInhibitorParams& inhibitor = params.reverse_inhibitor;
  const double middle = 0.5 * (inhibitor.from_m + inhibitor.to_m);
  GearboxModel model(params);
  model.set_attached_mass_kg(kHandMassKg);
  model.reset({-0.02, 0.0});
  ASSERT_TRUE(model.reverse_inhibitor_armed());
  // Toward R (negative selection): the operator pushes toward -x.
  const double toward_r = sweep_force_at(model, -0.02, -0.04, middle);
  EXPECT_FALSE(model.reverse_inhibitor_armed());
  const double back = sweep_force_at(model, -0.04, -0.02, middle);
  EXPECT_TRUE(model.reverse_inhibitor_armed());
  // Toward R the push is larger by the inhibitor (less twice the friction).
  EXPECT_GT(-toward_r - -back, inhibitor.force_n - 2.0 * params.selection.friction_n - 1.0);
  // Across the other planes, both ways differ by friction only.
  model.reset({0.0, 0.0});
  const double out = sweep_force_at(model, 0.0, 0.02, 0.011);
  const double in = sweep_force_at(model, 0.02, 0.0, 0.011);
  EXPECT_LT(std::abs(out - in), 2.0 * params.selection.friction_n + 1.0);
}

// Peak of the servo force along s over [from, to] while the knob is driven
// slowly through the dog-teeth region of 3rd.
double dog_region_peak(double alignment) {
  const GearboxModelParams params = test_box();
  const ModelGear& gear = params.gears[kThird];
  GearboxModel model(params);
  model.set_attached_mass_kg(kHandMassKg);
  model.arm_gear(kThird, 0.0, alignment);
  model.reset({0.0, gear.dog_m - 0.003});
  constexpr double kSpeed = 0.05;
  double t = 0.0;
  double peak = -1e9;
  run(
      model, 3000,
      [&](const GearboxModel& m) {
        t += kDt;
        return servo(m, {0.0, gear.dog_m - 0.003 + kSpeed * t});
      },
      [&](const GearboxModel& m, Vec2 f) {
        if (m.position_m().y > gear.dog_m - 0.001) {
          peak = std::max(peak, f.y);
        }
      });
  return peak;
}

TEST(GearboxModel, SecondBumpDependsOnTheToothAlignment) {
  const GearboxModelParams params = test_box();
  const double aligned = dog_region_peak(0.0);
  const double tip_on_tip = dog_region_peak(1.0);
  EXPECT_GT(tip_on_tip - aligned, 0.8 * params.engagement.dog_slip_force_n);
  // Teeth meeting the gaps leave only the mechanism's small forces there.
  EXPECT_LT(aligned, params.engagement.friction_n + params.engagement.pull_in_force_n);
}

TEST(GearboxModel, RestsAtTheEngagedPositionInGear) {
  const GearboxModelParams params = test_box();
  const ModelGear& gear = params.gears[kThird];
  GearboxModel model(params);
  model.set_attached_mass_kg(kHandMassKg);
  // Let go near the bottom of the in-gear detent: it pulls the knob in.
  model.reset({0.0, gear.engaged_m - 0.004});
  model.arm_gear(kThird, 0.0, 0.0);
  run(model, 20000, [](const GearboxModel&) { return Vec2{}; });
  // Within the friction band of the steep part of the detent.
  const double band = params.engagement.friction_n * params.engagement.in_gear_detent_width_m /
                      params.engagement.pull_in_force_n;
  EXPECT_NEAR(model.position_m().y, gear.engaged_m, band + 1e-4);
}

// ---- The second model family's structure (data/models/rd6.toml) ----------

// The test box with the rail-detent family's structure: a ridge at the
// lane's edge instead of a centred notch, selection springs that let go in
// the gates, Stribeck friction on both axes.
GearboxModelParams rail_detent_box() {
  GearboxModelParams p = test_box();
  p.engagement.neutral_detent = NeutralDetent::LaneEdge;
  p.engagement.neutral_detent_peak_n = 10.0;
  p.engagement.neutral_detent_half_width_m = 0.0015;
  p.engagement.friction_n = 2.5;
  p.engagement.friction_law = {3.0, 0.005};
  p.selection.springs_in_gates = false;
  p.selection.spring_release_depth_m = 0.003;
  p.selection.friction_n = 1.5;
  p.selection.friction_law = {2.5, 0.005};
  return p;
}

TEST(GearboxModel, LaneEdgeRidgeResistsEnteringAGateUpToItsCrestWhereverAlongTheLane) {
  const GearboxModelParams params = rail_detent_box();
  const GearboxModel model(params);
  const double lane = params.selection.neutral_lane_half_width_m;
  const double h = params.engagement.neutral_detent_half_width_m;
  // In a plane and half way between two planes (no gate there): the same.
  for (const double x : {0.0, -0.01}) {
    for (const int side : {+1, -1}) {
      const auto along = [&](double depth) {
        return side * model.elastic_force_at({x, side * depth}).y;
      };
      EXPECT_EQ(along(0.0005), 0.0) << "the lane's middle is flat";
      EXPECT_EQ(along(lane - 2.0 * h - 0.0002), 0.0) << "before the ridge";
      // Toward neutral up to the crest, its peak half way up the flank ...
      EXPECT_NEAR(along(lane - 1.5 * h), -params.engagement.neutral_detent_peak_n, 1e-9);
      // ... toward the gate beyond it.
      EXPECT_NEAR(along(lane - 0.5 * h), params.engagement.neutral_detent_peak_n, 1e-9);
    }
  }
  // The first family's notch is centred on the lane instead.
  const GearboxModel centred(test_box());
  EXPECT_LT(centred.elastic_force_at({0.0, 0.0025}).y, -10.0);
}

TEST(GearboxModel, SelectionSpringsLetGoInTheGatesOfTheSecondFamily) {
  const GearboxModelParams params = rail_detent_box();
  const GearboxModel model(params);
  const GearboxModel first(test_box());
  const double lane = params.selection.neutral_lane_half_width_m;
  const double plane = params.planes[1].selection_m;  // 1-2, 20 mm from the rest plane
  const Vec2 in_lane{plane + 0.0005, 0.0};
  const Vec2 deep_in_gate{plane + 0.0005, lane + params.selection.spring_release_depth_m + 0.004};
  // In the lane both families pull toward the rest plane alike.
  EXPECT_GT(model.elastic_force_at(in_lane).x, 20.0);
  EXPECT_DOUBLE_EQ(model.elastic_force_at(in_lane).x, first.elastic_force_at(in_lane).x);
  // Deep in the gate: nothing across it in the second family, the bias in the first.
  EXPECT_EQ(model.elastic_force_at(deep_in_gate).x, 0.0);
  EXPECT_GT(first.elastic_force_at(deep_in_gate).x, 20.0);
  // Half way through the release the force is half (linear fade).
  const Vec2 half{plane + 0.0005, lane + 0.5 * params.selection.spring_release_depth_m};
  EXPECT_NEAR(model.elastic_force_at(half).x,
              0.5 * first.elastic_force_at({plane + 0.00025, 0.0}).x, 0.05);
}

TEST(GearboxModel, SecondFamilyStoresNoEnergyItDidNotGetAndShiftsPassively) {
  const GearboxModelParams params = rail_detent_box();
  // Let go on the ridge's flank, in a gate's release zone off its centre,
  // against a gate wall: the mechanism only loses energy.
  const double lane = params.selection.neutral_lane_half_width_m;
  expect_energy_never_grows(params, {Vec2{0.0, lane - 0.002}, Vec2{-0.0195, lane + 0.0015},
                                     Vec2{0.002, 0.04}, Vec2{-0.015, 0.0}});
  // Into 1st through the release zone and back, then across to R: the work
  // put in always covers what is stored.
  const ShiftCycle cycle = run_shift_cycle(params, {{-0.02, 0.0},
                                                    {-0.0195, 0.056},
                                                    {-0.0205, 0.0},
                                                    {0.0, 0.0},
                                                    {-0.04, 0.0},
                                                    {-0.04, 0.052},
                                                    {-0.04, 0.0},
                                                    {0.0, 0.0}});
  EXPECT_GT(cycle.work_j, 0.0);
  EXPECT_GE(cycle.worst_j, -0.02);
}

// The knob at rest in 3rd's free travel under a push that rises slowly to
// `push_n` and is held: its speed after 0.4 s.
double speed_under_push(const GearboxModelParams& params, double push_n) {
  GearboxModel model(params);
  model.set_attached_mass_kg(kHandMassKg);
  model.reset({0.0, 0.010});
  model.arm_gear(kThird, 0.0, 0.0);
  run(model, static_cast<int>(0.4 / kDt), [&](const GearboxModel& m) {
    return Vec2{0.0, push_n * std::min(1.0, m.time_s() / 0.2)};
  });
  return model.velocity_m_s().y;
}

TEST(GearboxModel, StribeckFrictionHoldsBelowTheBreakawayAndSlidesOnTheLowerSlidingFriction) {
  const GearboxModelParams params = rail_detent_box();
  const double sliding = params.engagement.friction_n;
  const double breakaway = params.engagement.friction_law.static_friction_n;
  ASSERT_GT(breakaway, sliding + 0.4);
  // Between the sliding friction and the breakaway: held.
  EXPECT_EQ(speed_under_push(params, 0.5 * (sliding + breakaway)), 0.0);
  // Plain Coulomb friction of the same sliding value lets that push slide.
  GearboxModelParams coulomb = params;
  coulomb.engagement.friction_law = {};
  EXPECT_GT(speed_under_push(coulomb, 0.5 * (sliding + breakaway)), 0.01);
  // Once moving, the friction is the sliding value: a push above the
  // breakaway accelerates the knob by (push - sliding) / mass, well above
  // (push - breakaway) / mass (damping 8 N s/m at the end speed included).
  GearboxModel model(params);
  model.set_attached_mass_kg(kHandMassKg);
  model.reset({0.0, 0.010});
  model.arm_gear(kThird, 0.0, 0.0);
  const double push = breakaway + 0.5;
  run(model, static_cast<int>(0.05 / kDt), [&](const GearboxModel&) { return Vec2{0.0, push}; });
  const double v = model.velocity_m_s().y;
  const double mass = model.moving_mass_kg();
  const double damping = params.engagement.damping_n_s_per_m * v;
  EXPECT_NEAR(v / 0.05, (push - sliding - 0.5 * damping) / mass, 0.15 * (push - sliding) / mass);
}

}  // namespace
}  // namespace gearshift::physics
