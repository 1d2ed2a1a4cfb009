#include "gearshift/session/recorder.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/random.hpp"
#include "gearshift/core/stopped.hpp"
#include "gearshift/core/text.hpp"
#include "gearshift/io/gearbox_model_loader.hpp"
#include "gearshift/sim/hand.hpp"
#include "gearshift/sim/maneuver.hpp"
#include "gearshift/sim/shift_pattern.hpp"

namespace gearshift::session {
namespace {

using physics::GearboxModel;
using physics::GearboxModelParams;
using physics::ModelGear;

constexpr const char* kManeuverOption = "--maneuver";
constexpr int kMaxRepetitions = 100;
constexpr double kMinRateHz = 50.0;
constexpr double kMaxRateHz = 20000.0;
constexpr double kMinPhysicsRateHz = 10000.0;

// The operator's timing and effort: assumptions inside typical ranges (shifts
// 0.15-0.5 s, knob speeds 0.3-1.5 m/s, hand force up to ~150 N, a push of
// 40-120 N rising in 30-80 ms; the ranges are assumptions too).
constexpr double kHoldNeutralS = 0.3;
constexpr double kHoldEngagedS = 0.3;
constexpr double kSettleInPlaneS = 0.15;
constexpr double kSelectSpeedM_S = 0.25;
constexpr double kDynamicPushSpeedM_S = 0.5;
constexpr double kDynamicPullSpeedM_S = 0.4;
constexpr double kStaticSpeedM_S = 0.08;
constexpr double kCrossgateSpeedM_S = 0.05;
constexpr double kCrossgateHoldS = 0.3;
constexpr double kDynamicPushN = 50.0;
constexpr double kDynamicPushRiseS = 0.06;
constexpr double kStaticPushN = 20.0;
constexpr double kStaticPushRiseS = 0.08;
constexpr double kPushReleaseS = 0.015;
// Out of a gear, a driver pulls through what holds the knob well short of
// neutral (a ridge at the lane's edge) with up to this much more, once the
// knob stands more than kPullThroughLagM short of it (assumption: friction
// and a centred detent leave a fast pull-out 6 mm short, which the plan's
// next move takes up, as the shipped C635 and C514 recordings show).
constexpr double kPullThroughN = 20.0;
constexpr double kPullThroughLagM = 0.007;
// The arm's push is force-limited with a velocity limit (assumption: a
// force-limited source, target 40-120 N rising in 30-80 ms, with a velocity
// limit of 0.3-1.5 m/s; Hill's force-velocity relation): it fades linearly
// to nothing as the knob's speed along the push reaches this (assumption:
// the middle of that range). Without it the push held through the free fly
// after the synchronizer drives the knob into the end stop at 2 m/s, and it
// rebounds 20-27 mm.
constexpr double kArmMaxSpeedM_S = 0.9;
// The hand feels the lever blocked when it lags the plan by this much along
// the stroke while (nearly) not moving.
constexpr double kBlockedLagM = 0.002;
constexpr double kBlockedSpeedM_S = 0.05;
// The plan's clock waits for a lagging knob (as sim::Pacing): full speed
// within 3 mm, stopped at 10 mm, never below 10 %.
constexpr double kWaitStartM = 0.003;
constexpr double kWaitFullM = 0.010;
constexpr double kMinPlanRate = 0.1;
// Finite-difference step for the planned acceleration.
constexpr double kAccelerationStepS = 1e-4;
constexpr double kFrictionSmoothingM_S = 0.01;
// The first part of a push aims this far past the blocker: the hand then
// meets the synchronizer nearly at rest.
constexpr double kIntoBlockerM = 0.0015;
constexpr double kIntoBlockerStaticM = 0.0005;
// The run ends when the plan has, plus this; at most kMaxStretch times the plan.
constexpr double kTailS = 0.2;
constexpr double kMaxStretch = 4.0;
// Sensor resolution written to the file (far below the noise).
// As counts per unit: dividing an integer by an exact power of ten gives the
// double nearest the decimal, which the CSV writer prints short.
constexpr double kTimeCountsPerS = 1e6;
constexpr double kPositionCountsPerM = 1e7;
constexpr double kForceCountsPerN = 1e3;

enum class StepKind { Dynamic, Static, Crossgate };

struct ManeuverItem {
  StepKind kind{StepKind::Dynamic};
  std::vector<std::size_t> gears;
  std::string text;
};

std::string gear_names(const GearboxModelParams& model) {
  std::string names;
  for (const ModelGear& gear : model.gears) {
    names += (names.empty() ? "" : ", ") + gear.name;
  }
  return names;
}

std::vector<ManeuverItem> parse_maneuver(const std::string& spec, const GearboxModelParams& model) {
  constexpr const char* kForms =
      "static:G1,G2,..., dynamic:G1,G2,... (G a gear name or all) or crossgate";
  std::vector<ManeuverItem> items;
  int number = 0;
  for (const std::string_view piece : split(spec, ';')) {
    const std::string_view text = trim(piece);
    if (text.empty()) {
      continue;
    }
    ++number;
    const auto fail = [&](const std::string& what) {
      throw InputError(kManeuverOption,
                       fmt::format("step {} '{}': {}", number, std::string(text), what));
    };
    ManeuverItem item;
    item.text = std::string(text);
    const std::size_t colon = text.find(':');
    const std::string_view kind = trim(text.substr(0, colon));
    if (kind == "crossgate") {
      if (colon != std::string_view::npos) {
        fail("crossgate takes no arguments: expected 'crossgate'");
      }
      item.kind = StepKind::Crossgate;
      items.push_back(std::move(item));
      continue;
    }
    if (kind == "static") {
      item.kind = StepKind::Static;
    } else if (kind == "dynamic") {
      item.kind = StepKind::Dynamic;
    } else {
      fail("unknown step kind '" + std::string(kind) + "': expected " + kForms);
    }
    if (colon == std::string_view::npos || trim(text.substr(colon + 1)).empty()) {
      fail("no gears: expected " + std::string(kind) + ":G1,G2,... or " + std::string(kind) +
           ":all with gears from " + gear_names(model));
    }
    for (const std::string_view name_piece : split(text.substr(colon + 1), ',')) {
      const std::string name(trim(name_piece));
      if (name == "all") {
        for (std::size_t g = 0; g < model.gears.size(); ++g) {
          item.gears.push_back(g);
        }
        continue;
      }
      const std::size_t g = model.find_gear(name);
      if (name.empty() || g == model.gears.size()) {
        fail("unknown gear '" + name + "' in model " + model.name + ": expected all or one of " +
             gear_names(model));
      }
      item.gears.push_back(g);
    }
    items.push_back(std::move(item));
  }
  if (items.empty()) {
    throw InputError(kManeuverOption, "no maneuver given: expected steps separated by ';', each " +
                                          std::string(kForms));
  }
  return items;
}

enum class Phase { Idle, Select, PushIn, HoldIn, PullOut };

// One engagement or crossgate sweep with its drawn variability.
struct Trial {
  StepKind kind{StepKind::Dynamic};
  std::size_t gear{0};
  int repetition{1};
  double speed_scale{1.0};
  double hand_scale{1.0};
  double push_n{0.0};
  double push_rise_s{0.1};
  double speed_difference_rad_s{0.0};
  double tooth_alignment{0.0};
  double aim_m{0.0};  // selection the operator aims at
  // Filled while running.
  double start_s{-1.0};
  double end_s{-1.0};
  double sync_start_s{-1.0};
  double sync_end_s{-1.0};
};

struct StepInfo {
  Phase phase{Phase::Idle};
  int trial{-1};
};

// Builds the operator's set-point path as maneuver steps ("move", "hold"),
// remembering what each step is for.
class PlanWriter {
 public:
  void hold(double seconds, int trial, Phase phase = Phase::Idle) {
    add(fmt::format("hold:{:.6f}", seconds), trial, phase);
  }
  void move(Vec2 to_m, double speed_m_s, int trial, Phase phase) {
    if (norm(to_m - at_m_) < 1e-9) {
      return;
    }
    add(fmt::format("move:{:.9f},{:.9f}:{:.6f}", to_m.x, to_m.y, speed_m_s), trial, phase);
    at_m_ = to_m;
  }
  Vec2 at_m() const noexcept { return at_m_; }
  std::vector<std::string> specs;
  std::vector<StepInfo> info;

 private:
  void add(std::string spec, int trial, Phase phase) {
    specs.push_back(std::move(spec));
    info.push_back({phase, trial});
  }
  Vec2 at_m_{};
};

double vary(Random& random, double half_range) {
  return 1.0 + random.uniform(-half_range, half_range);
}

double quantize(double value, double counts_per_unit) {
  return std::round(value * counts_per_unit) / counts_per_unit;
}

void check_options(const RecorderOptions& o) {
  if (o.repetitions < 1 || o.repetitions > kMaxRepetitions) {
    throw InputError("--repetitions", fmt::format("expected 1 to {} repetitions, got {}",
                                                  kMaxRepetitions, o.repetitions));
  }
  if (!std::isfinite(o.rate_hz) || o.rate_hz < kMinRateHz || o.rate_hz > kMaxRateHz) {
    throw InputError("--rate", fmt::format("expected a sample rate in [{}, {}] Hz, got {}",
                                           kMinRateHz, kMaxRateHz, o.rate_hz));
  }
  if (!std::isfinite(o.physics_rate_hz) || o.physics_rate_hz < kMinPhysicsRateHz) {
    throw InputError("physics_rate_hz", "expected at least 10 kHz");
  }
  // The CLI's --speed-variation: a relative half range; at 0.9 the slowest
  // move runs at a tenth of the plan's speed (assumption: slower is a hold).
  if (!(std::isfinite(o.speed_variation) && o.speed_variation >= 0.0 && o.speed_variation <= 0.9)) {
    throw InputError("--speed-variation", fmt::format("expected a relative half range in [0, 0.9], "
                                                      "got {:g}",
                                                      o.speed_variation));
  }
  const auto non_negative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!non_negative(o.force_noise_n) || !non_negative(o.position_noise_m) ||
      !non_negative(o.aim_error_m) || !non_negative(o.speed_variation) ||
      !non_negative(o.hand_variation) || !non_negative(o.speed_difference_variation) ||
      o.speed_variation >= 1.0 || o.hand_variation >= 1.0 || o.speed_difference_variation >= 1.0) {
    throw InputError("recorder options",
                     "noise and variability must be finite and non-negative (variations < 1)");
  }
}

// What the operator who knows the box adds to the hand's feed-forward at a
// point of the plan (an internal model, as sim::SimulatedOperator's
// ForceExpectation): the lever's elastic forces there, the inertia of hand
// and knob along the path (inverse dynamics, m a_planned: the knob arrives
// where and when the plan says instead of overshooting), and the Coulomb
// friction along the planned motion. The reverse inhibitor is felt: the hand
// keeps pushing while the knob is still in it, even once the plan has passed it.
Vec2 anticipated_force_n(const GearboxModel& model, const sim::ManeuverPlan& plan,
                         double plan_time_s, const sim::HandTarget& target, Vec2 knob_m) noexcept {
  const double before_s = std::max(0.0, plan_time_s - kAccelerationStepS);
  const double after_s = plan_time_s + kAccelerationStepS;
  const Vec2 planned_acceleration =
      (plan.evaluate(after_s).velocity_m_s - plan.evaluate(before_s).velocity_m_s) /
      (after_s - before_s);
  const GearboxModelParams& params = model.params();
  const Vec2 v = target.velocity_m_s;
  const Vec2 friction_n{params.selection.friction_n * std::tanh(v.x / kFrictionSmoothingM_S),
                        params.engagement.friction_n * std::tanh(v.y / kFrictionSmoothingM_S)};
  Vec2 expected_n = model.elastic_force_at(target.position_m);
  // Across the gate, the force the knob meets where it is along the stroke:
  // a box whose selection springs let go in the gates pushes sideways only
  // once the knob is back in the lane, however far ahead the plan is (the
  // same value wherever the springs act along the whole stroke).
  expected_n.x = model.elastic_force_at({target.position_m.x, knob_m.y}).x;
  const double inhibitor_planned_n = model.reverse_inhibitor_force_n(target.position_m.x);
  const double inhibitor_felt_n = model.reverse_inhibitor_force_n(knob_m.x);
  if (std::abs(inhibitor_felt_n) > std::abs(inhibitor_planned_n)) {
    expected_n.x += inhibitor_felt_n - inhibitor_planned_n;
  }
  return -expected_n + planned_acceleration * model.moving_mass_kg() + friction_n;
}

// Peak and integral over [start_s, end_s] of the sampled force along s,
// linear between samples: the trapezoid rule at the sample times, with the
// partial pieces at both ends using the force interpolated there.
void sync_peak_and_impulse(const std::vector<double>& time_s, const std::vector<Vec2>& force_n,
                           double direction, double start_s, double end_s, double& peak_n,
                           double& impulse_n_s) {
  const auto along_s_at = [&](std::size_t i) { return direction * force_n[i].y; };
  const auto interpolate = [&](double at_s) {
    const auto upper = std::upper_bound(time_s.begin(), time_s.end(), at_s);
    if (upper == time_s.begin()) {
      return along_s_at(0);
    }
    if (upper == time_s.end()) {
      return along_s_at(time_s.size() - 1);
    }
    const auto i = static_cast<std::size_t>(upper - time_s.begin());
    const double w = (at_s - time_s[i - 1]) / (time_s[i] - time_s[i - 1]);
    return (1.0 - w) * along_s_at(i - 1) + w * along_s_at(i);
  };
  double previous_t = start_s;
  double previous_f = interpolate(start_s);
  peak_n = previous_f;
  impulse_n_s = 0.0;
  const auto first = std::upper_bound(time_s.begin(), time_s.end(), start_s);
  for (auto i = static_cast<std::size_t>(first - time_s.begin());
       i < time_s.size() && time_s[i] < end_s; ++i) {
    impulse_n_s += 0.5 * (previous_f + along_s_at(i)) * (time_s[i] - previous_t);
    previous_t = time_s[i];
    previous_f = along_s_at(i);
    peak_n = std::max(peak_n, previous_f);
  }
  const double last_f = interpolate(end_s);
  impulse_n_s += 0.5 * (previous_f + last_f) * (end_s - previous_t);
  peak_n = std::max(peak_n, last_f);
}

}  // namespace

RecordResult record(const RecorderOptions& options, const ProgressCallback& progress,
                    const std::atomic<bool>* stop) {
  const GearboxModelParams model = io::load_gearbox_model(options.model, "--model");
  return record(model, model.origin, options, progress, stop);
}

RecordResult record(const GearboxModelParams& params, const std::string& model_origin,
                    const RecorderOptions& options, const ProgressCallback& progress,
                    const std::atomic<bool>* stop) {
  check_options(options);
  const sim::GripPreset& grip = sim::grip_preset(options.grip);
  const std::vector<ManeuverItem> items = parse_maneuver(options.maneuver, params);

  // Trials and their variability, drawn before anything runs (a separate
  // stream from the sensor noise, so the rate does not change them).
  Random trial_random(options.seed);
  std::vector<Trial> trials;
  for (const ManeuverItem& item : items) {
    const auto draw = [&](Trial trial) {
      trial.speed_scale = vary(trial_random, options.speed_variation);
      trial.hand_scale = vary(trial_random, options.hand_variation);
      trial.tooth_alignment = trial_random.uniform();
      trial.aim_m = options.aim_error_m * trial_random.normal();
      const double push_scale = vary(trial_random, options.hand_variation);
      const double dw_scale = vary(trial_random, options.speed_difference_variation);
      if (trial.kind != StepKind::Crossgate) {
        const ModelGear& gear = params.gears[trial.gear];
        const bool dynamic = trial.kind == StepKind::Dynamic;
        trial.push_n = (dynamic ? kDynamicPushN : kStaticPushN) * push_scale;
        trial.push_rise_s = dynamic ? kDynamicPushRiseS : kStaticPushRiseS;
        trial.speed_difference_rad_s = dw_scale * (dynamic ? gear.speed_difference_dynamic_rad_s
                                                           : gear.speed_difference_static_rad_s);
        trial.aim_m += params.planes[gear.plane].selection_m;
      }
      trials.push_back(trial);
    };
    for (int rep = 1; rep <= options.repetitions; ++rep) {
      if (item.kind == StepKind::Crossgate) {
        draw(Trial{StepKind::Crossgate, 0, rep});
      }
    }
    if (item.kind != StepKind::Crossgate) {
      for (const std::size_t g : item.gears) {
        for (int rep = 1; rep <= options.repetitions; ++rep) {
          draw(Trial{item.kind, g, rep});
        }
      }
    }
  }

  // The operator's path.
  std::vector<std::size_t> plane_order(params.planes.size());
  for (std::size_t p = 0; p < plane_order.size(); ++p) {
    plane_order[p] = p;
  }
  std::sort(plane_order.begin(), plane_order.end(), [&](std::size_t a, std::size_t b) {
    return params.planes[a].selection_m < params.planes[b].selection_m;
  });
  PlanWriter plan_writer;
  plan_writer.hold(kHoldNeutralS, -1);
  for (std::size_t t = 0; t < trials.size(); ++t) {
    const Trial& trial = trials[t];
    const int index = static_cast<int>(t);
    if (trial.kind == StepKind::Crossgate) {
      // Rest -> the lowest plane -> the highest -> rest, a hold at each plane.
      const double speed = kCrossgateSpeedM_S * trial.speed_scale;
      Random aim_random(options.seed + 7919 * (t + 1));
      const auto visit = [&](std::size_t p) {
        plan_writer.move(
            {params.planes[p].selection_m + options.aim_error_m * aim_random.normal(), 0.0}, speed,
            index, Phase::Select);
        plan_writer.hold(kCrossgateHoldS, index, Phase::Idle);
      };
      for (auto p = plane_order.rbegin(); p != plane_order.rend(); ++p) {
        if (params.planes[*p].selection_m < 0.0) {
          visit(*p);
        }
      }
      for (const std::size_t p : plane_order) {
        if (p != plane_order.front()) {
          visit(p);
        }
      }
      plan_writer.move({0.0, 0.0}, speed, index, Phase::Select);
      plan_writer.hold(kHoldNeutralS, index);
      continue;
    }
    const ModelGear& gear = params.gears[trial.gear];
    const bool dynamic = trial.kind == StepKind::Dynamic;
    const double push_speed =
        (dynamic ? kDynamicPushSpeedM_S : kStaticSpeedM_S) * trial.speed_scale;
    const double pull_speed =
        (dynamic ? kDynamicPullSpeedM_S : kStaticSpeedM_S) * trial.speed_scale;
    plan_writer.hold(kHoldNeutralS, index);
    plan_writer.move({trial.aim_m, 0.0}, kSelectSpeedM_S * trial.speed_scale, index, Phase::Select);
    plan_writer.hold(kSettleInPlaneS, index);
    // Like a driver who knows the box: briskly to the synchronizer, where the
    // hand arrives slowing down, then on into the gear (a knob slammed into
    // the stiff blocker would ring instead of blocking still).
    plan_writer.move(
        {trial.aim_m,
         gear.direction * (gear.blocker_m + (dynamic ? kIntoBlockerM : kIntoBlockerStaticM))},
        push_speed, index, Phase::PushIn);
    plan_writer.move({trial.aim_m, gear.direction * gear.engaged_m}, push_speed, index,
                     Phase::PushIn);
    plan_writer.hold(kHoldEngagedS, index, Phase::HoldIn);
    plan_writer.move({trial.aim_m, 0.0}, pull_speed, index, Phase::PullOut);
    plan_writer.hold(kHoldNeutralS, index);
    plan_writer.move({0.0, 0.0}, kSelectSpeedM_S * trial.speed_scale, index, Phase::Select);
  }
  plan_writer.hold(kHoldNeutralS, -1);
  sim::PlannerSettings settings;
  settings.settle_s = 0.0;
  settings.min_move_duration_s = 0.05;
  const sim::ManeuverPlan plan =
      sim::ManeuverPlan::compile(plan_writer.specs, sim::default_shift_pattern(), {}, settings);

  std::vector<sim::Hand> hands;
  hands.reserve(trials.size() + 1);
  for (const Trial& trial : trials) {
    sim::GripPreset varied = grip;
    varied.stiffness_n_per_m *= trial.hand_scale;
    varied.damping_n_s_per_m *= trial.hand_scale;
    hands.emplace_back(varied);
  }
  const sim::Hand nominal_hand(grip);

  // Run: physics at >= physics_rate_hz, sampled at rate_hz.
  GearboxModel model(params);
  model.set_attached_mass_kg(grip.mass_kg);
  model.reset({});
  // At least two sub-steps per sample, for the force channel's filter window.
  const int substeps =
      std::max(2, static_cast<int>(std::ceil(options.physics_rate_hz / options.rate_hz - 1e-9)));
  const double sample_period_s = 1.0 / options.rate_hz;
  const double dt = sample_period_s / substeps;
  const double max_time_s = kMaxStretch * plan.duration_s() + 1.0;

  std::vector<double> time_s;
  std::vector<Vec2> position_m;
  std::vector<Vec2> force_n;
  const auto expected_samples =
      static_cast<std::size_t>((plan.duration_s() + kTailS) * options.rate_hz * 1.5);
  time_s.reserve(expected_samples);
  position_m.reserve(expected_samples);
  force_n.reserve(expected_samples);

  double plan_time_s = 0.0;
  double push_n = 0.0;
  Vec2 push_direction{};
  int armed_trial = -1;
  int blocking_trial = -1;
  const int half_window = substeps / 2;
  Vec2 late_sum{};  // the previous period's second part
  constexpr double kProgressStep = 0.01;
  double next_progress = 0.0;
  for (std::size_t k = 0;; ++k) {
    const double t_s = static_cast<double>(k) * sample_period_s;
    if ((plan_time_s >= plan.duration_s() + kTailS) || t_s > max_time_s) {
      break;
    }
    throw_if_stopped(stop);
    const double done = plan_time_s / (plan.duration_s() + kTailS);
    if (progress && done >= next_progress) {
      progress(done, "recording");
      next_progress = done + kProgressStep;
    }
    Vec2 early_sum{};
    const Vec2 previous_late_sum = late_sum;
    late_sum = {};
    for (int sub = 0; sub < substeps; ++sub) {
      const Vec2 knob_m = model.position_m();
      const Vec2 knob_m_s = model.velocity_m_s();
      // Pacing: the plan's clock waits for a knob that lags.
      const double lag_m = norm(plan.evaluate(plan_time_s).position_m - knob_m);
      const double rate =
          std::clamp(1.0 - (lag_m - kWaitStartM) / (kWaitFullM - kWaitStartM), kMinPlanRate, 1.0);
      plan_time_s += dt * rate;
      sim::HandTarget target = plan.evaluate(plan_time_s);
      const int step = plan.step_at(plan_time_s);
      const StepInfo info =
          step >= 0 ? plan_writer.info[static_cast<std::size_t>(step)] : StepInfo{};
      if (info.trial >= 0 && info.trial != armed_trial) {
        // A new trial: its gear meets this trial's speed difference and teeth.
        armed_trial = info.trial;
        Trial& trial = trials[static_cast<std::size_t>(info.trial)];
        if (trial.kind != StepKind::Crossgate) {
          model.arm_gear(trial.gear, trial.speed_difference_rad_s, trial.tooth_alignment);
        }
      }
      target.feedforward_force_n = anticipated_force_n(model, plan, plan_time_s, target, knob_m);
      // Pushing harder where the lever resists more than expected: the
      // synchronizer, along the stroke during a push into gear.
      double push_target_n = 0.0;
      double push_rise_s = kDynamicPushRiseS;
      Vec2 toward{};
      const Vec2 to_target = target.position_m - knob_m;
      if (norm(to_target) > 0.0) {
        toward = to_target / norm(to_target);
      }
      if (info.trial >= 0) {
        Trial& trial = trials[static_cast<std::size_t>(info.trial)];
        if (trial.kind != StepKind::Crossgate) {
          if (info.phase == Phase::PushIn) {
            toward = {0.0, static_cast<double>(params.gears[trial.gear].direction)};
            push_target_n = trial.push_n;
            push_rise_s = trial.push_rise_s;
            if (trial.start_s < 0.0) {
              trial.start_s = model.time_s();
            }
          }
          // Out of the gear, but held short of neutral along the stroke:
          // pull through, as into the gear (never met by a box whose lane
          // holds no such ridge: the knob then follows the plan).
          if (info.phase != Phase::PushIn && info.phase != Phase::HoldIn &&
              std::abs(to_target.y) > kPullThroughLagM && std::abs(target.position_m.y) < 1e-9) {
            toward = {0.0, to_target.y > 0.0 ? 1.0 : -1.0};
            push_target_n = kPullThroughN;
            push_rise_s = kStaticPushRiseS;
          }
          // Back in neutral after the pull-out: the engagement is over.
          if (info.phase == Phase::Idle && trial.start_s >= 0.0 && trial.end_s < 0.0 &&
              std::abs(knob_m.y) < params.selection.neutral_lane_half_width_m) {
            trial.end_s = model.time_s();
          }
        }
      }
      // The push grows while the knob lags and stands, is kept while it
      // lags but moves, and relaxes once the knob has caught up.
      const bool lagging = push_target_n > 0.0 && dot(to_target, toward) > kBlockedLagM;
      if (lagging && dot(knob_m_s, toward) < kBlockedSpeedM_S) {
        push_direction = toward;
        push_n = std::min(push_target_n, push_n + dt * push_target_n / push_rise_s);
      } else if (!lagging) {
        push_n -= dt * push_n / kPushReleaseS;
      }
      const double push_speed_m_s = dot(knob_m_s, push_direction);
      const double push_capacity = std::clamp(1.0 - push_speed_m_s / kArmMaxSpeedM_S, 0.0, 1.0);
      target.feedforward_force_n += push_direction * (push_n * push_capacity);
      const sim::Hand& hand =
          info.trial >= 0 ? hands[static_cast<std::size_t>(info.trial)] : nominal_hand;
      // The arm drives the hand's mass, which grips the knob: the force on
      // the knob (what a load cell in the knob measures) is the arm's minus
      // what accelerates the hand, F = F_arm - m_hand a.
      const Vec2 arm_force = hand.force_n(target, knob_m, knob_m_s);
      if (sub == 0) {
        time_s.push_back(t_s);
        position_m.push_back(knob_m);
      }
      model.step(arm_force, dt);
      const Vec2 knob_force =
          arm_force - (model.velocity_m_s() - knob_m_s) * (hand.grip().mass_kg / dt);
      // The force channel's anti-alias filter: the mean over one sample
      // period centred on the sample time.
      (sub < half_window ? early_sum : late_sum) += knob_force;
      // The blocking interval of the engagement under way.
      const int active = model.active_gear();
      const bool blocking = active >= 0 && model.sync_phase(static_cast<std::size_t>(active)) ==
                                               physics::SyncPhase::Blocking;
      if (blocking && blocking_trial < 0 && info.trial >= 0) {
        Trial& trial = trials[static_cast<std::size_t>(info.trial)];
        if (trial.kind != StepKind::Crossgate && static_cast<int>(trial.gear) == active &&
            trial.sync_start_s < 0.0) {
          trial.sync_start_s = model.time_s();
          blocking_trial = info.trial;
        }
      } else if (!blocking && blocking_trial >= 0) {
        trials[static_cast<std::size_t>(blocking_trial)].sync_end_s = model.time_s();
        blocking_trial = -1;
      }
    }
    force_n.push_back(k == 0 ? early_sum / std::max(1, half_window)
                             : (previous_late_sum + early_sum) / substeps);
  }
  const double duration_s = time_s.back();

  RecordResult result;
  result.duration_s = duration_s;
  RecordingTruth& truth = result.truth;
  truth.model = params.name;
  truth.gearbox = params.gearbox;
  truth.rest_plane = params.planes[params.selection.rest_plane].name;
  for (const physics::ModelPlane& plane : params.planes) {
    truth.planes.push_back({plane.name, plane.selection_m});
  }
  for (const ModelGear& gear : params.gears) {
    truth.gears.push_back({gear.name, params.planes[gear.plane].name, gear.direction,
                           params.planes[gear.plane].selection_m, gear.engaged_m});
  }
  for (const Trial& trial : trials) {
    if (trial.kind == StepKind::Crossgate) {
      continue;
    }
    const ModelGear& gear = params.gears[trial.gear];
    EngagementTruth event;
    event.gear = gear.name;
    event.dynamic = trial.kind == StepKind::Dynamic;
    event.repetition = trial.repetition;
    event.start_s = trial.start_s;
    event.end_s = trial.end_s >= 0.0 ? trial.end_s : duration_s;
    event.speed_difference_rad_s = trial.speed_difference_rad_s;
    event.tooth_alignment = trial.tooth_alignment;
    event.model_sync_impulse_n_s =
        physics::sync_impulse_n_s(params, trial.gear, trial.speed_difference_rad_s);
    if (trial.sync_start_s >= 0.0) {
      event.synchronized = true;
      event.sync_start_s = trial.sync_start_s;
      event.sync_end_s = trial.sync_end_s >= 0.0 ? trial.sync_end_s : duration_s;
      sync_peak_and_impulse(time_s, force_n, gear.direction, event.sync_start_s, event.sync_end_s,
                            event.sync_peak_n, event.sync_impulse_n_s);
    }
    truth.engagements.push_back(event);
  }

  // The recording: what the sensors saw.
  io::Recording& recording = result.recording;
  recording.origin = "gearshift record";
  recording.add_meta("gearbox", params.gearbox);
  recording.add_meta("synthetic", "recorded from the lumped physics model " + params.name +
                                      " by gearshift record (not a measurement)");
  recording.add_meta("model", model_origin);
  recording.add_meta("maneuver", options.maneuver);
  recording.add_meta("repetitions", std::to_string(options.repetitions));
  recording.add_meta("rate_hz", fmt::format("{}", options.rate_hz));
  recording.add_meta("noise", fmt::format("force {} N, position {} mm", options.force_noise_n,
                                          options.position_noise_m * 1e3));
  recording.add_meta("grip", options.grip);
  recording.add_meta("seed", std::to_string(options.seed));
  Random noise(options.seed ^ 0x5e75a9cbd4f01e37ULL);
  for (std::size_t i = 0; i < time_s.size(); ++i) {
    const double sel = position_m[i].x + options.position_noise_m * noise.normal();
    const double eng = position_m[i].y + options.position_noise_m * noise.normal();
    const double f_sel = force_n[i].x + options.force_noise_n * noise.normal();
    const double f_eng = force_n[i].y + options.force_noise_n * noise.normal();
    recording.push_back(quantize(time_s[i], kTimeCountsPerS), quantize(sel, kPositionCountsPerM),
                        quantize(eng, kPositionCountsPerM), quantize(f_sel, kForceCountsPerN),
                        quantize(f_eng, kForceCountsPerN));
  }
  recording.check();
  return result;
}

nlohmann::json to_json(const RecordingTruth& truth) {
  nlohmann::json planes = nlohmann::json::array();
  for (const PlaneTruth& plane : truth.planes) {
    planes.push_back({{"name", plane.name}, {"selection_m", plane.selection_m}});
  }
  nlohmann::json gears = nlohmann::json::array();
  for (const GearTruth& gear : truth.gears) {
    gears.push_back({{"name", gear.name},
                     {"plane", gear.plane},
                     {"direction", gear.direction},
                     {"selection_m", gear.selection_m},
                     {"engaged_m", gear.engaged_m}});
  }
  nlohmann::json events = nlohmann::json::array();
  for (const EngagementTruth& e : truth.engagements) {
    nlohmann::json event = {{"gear", e.gear},
                            {"mode", e.dynamic ? "dynamic" : "static"},
                            {"repetition", e.repetition},
                            {"start_s", e.start_s},
                            {"end_s", e.end_s},
                            {"synchronized", e.synchronized},
                            {"speed_difference_rad_s", e.speed_difference_rad_s},
                            {"tooth_alignment", e.tooth_alignment},
                            {"model_sync_impulse_n_s", e.model_sync_impulse_n_s}};
    if (e.synchronized) {
      event["sync_start_s"] = e.sync_start_s;
      event["sync_end_s"] = e.sync_end_s;
      event["sync_peak_n"] = e.sync_peak_n;
      event["sync_impulse_n_s"] = e.sync_impulse_n_s;
    }
    events.push_back(std::move(event));
  }
  return {{"model", truth.model}, {"gearbox", truth.gearbox}, {"rest_plane", truth.rest_plane},
          {"planes", planes},     {"gears", gears},           {"engagements", events}};
}

}  // namespace gearshift::session
