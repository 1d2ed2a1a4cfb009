#include "gearshift/session/simulation_session.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <initializer_list>
#include <map>
#include <mutex>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "gearshift/calibration/bench.hpp"
#include "gearshift/calibration/calibration_file.hpp"
#include "gearshift/calibration/ripple_identification.hpp"
#include "gearshift/control/drivers.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/device/fault_injector.hpp"
#include "gearshift/estimation/estimator_factory.hpp"
#include "gearshift/io/csv_logger.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/io/fault_dump.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/io/gearbox_writer.hpp"
#include "gearshift/kinematics/spherical_lever.hpp"
#include "gearshift/session/session_tracker.hpp"
#include "gearshift/sim/hand.hpp"
#include "gearshift/sim/shift_pattern.hpp"
#include "gearshift/stability/passivity_check.hpp"

namespace gearshift::session {
namespace {

constexpr double kMaxDurationS = 3600.0;
// Knob force budget: below what the weaker preset can give along either
// axis, leaving headroom for end stops (OpenFFBoard keeps 20 %).
constexpr double kForceHeadroom = 0.8;
constexpr double kMaxKnobForceN = 150.0;
constexpr double kRampInS = 0.3;
// The torque slew limit lets a joint go from zero to its peak in this time
// (assumption: two cycles at 1 kHz; a 60 N/mm wall hit at 1 m/s asks for less).
constexpr double kTorqueRiseS = 0.002;
// The workspace limit keeps motor force from pushing the knob into the
// device's mechanical stops: the box ends this far inside them.
constexpr double kWorkspaceInsetM = 0.002;

control::ControlConfig make_control_config(const sim::LeverModel& model,
                                           const device::DeviceCapabilities& caps, double rate_hz) {
  control::ControlConfig config{};
  config.rate_hz = rate_hz;
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    config.limits.max_joint_torque_nm[i] = caps.axes[i].peak_joint_torque_nm();
  }
  config.limits.max_knob_force_n = knob_force_budget_n(caps);
  config.limits.ramp_in_s = kRampInS;
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    config.limits.max_torque_rate_nm_per_s[i] = caps.axes[i].peak_joint_torque_nm() / kTorqueRiseS;
  }
  const kinematics::SphericalLever lever(caps.geometry);
  const sim::JointLimitParams& sel = model.axes[0].limits;
  const sim::JointLimitParams& eng = model.axes[1].limits;
  control::WorkspaceLimits& box = config.limits.workspace;
  const double sel_a = lever.knob_coordinates({sel.min_rad, 0.0}).x;
  const double sel_b = lever.knob_coordinates({sel.max_rad, 0.0}).x;
  const double eng_a = lever.knob_coordinates({0.0, eng.min_rad}).y;
  const double eng_b = lever.knob_coordinates({0.0, eng.max_rad}).y;
  box.enabled = true;
  box.min_m = {std::min(sel_a, sel_b) + kWorkspaceInsetM,
               std::min(eng_a, eng_b) + kWorkspaceInsetM};
  box.max_m = {std::max(sel_a, sel_b) - kWorkspaceInsetM,
               std::max(eng_a, eng_b) - kWorkspaceInsetM};
  config.gravity = {true, model.gravity.lever_mass_kg, model.gravity.com_distance_m};
  return config;
}

}  // namespace

// The method spec an axis runs: its own option (--selection-method,
// --engagement-method) when given, else --method for both; "auto" is tdpa
// with a gearbox and none without (SimulationOptions::stability).
std::string axis_method_spec(const SimulationOptions& options, const std::string& axis_spec,
                             bool renders_gearbox) {
  const std::string& spec = axis_spec.empty() ? options.stability : axis_spec;
  if (spec == "auto") {
    return renders_gearbox ? "tdpa" : "none";
  }
  return spec;
}

double knob_force_budget_n(const device::DeviceCapabilities& caps) {
  const double radius = caps.geometry.radius_m();
  double budget_n = kMaxKnobForceN;
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    budget_n = std::min(budget_n, kForceHeadroom * caps.axes[i].peak_joint_torque_nm() / radius);
  }
  return budget_n;
}

double profile_peak_force_n(const gearbox::GearboxProfile& profile) {
  double peak_n =
      std::max(profile.selection.crossgate.peak_abs(), profile.selection.reverse.peak_abs());
  for (const gearbox::GearProfile& gear : profile.gears) {
    peak_n = std::max({peak_n, gear.push.peak_abs(), gear.pull.peak_abs()});
  }
  return peak_n;
}

std::vector<ForceShortfall> force_shortfalls(const gearbox::GearboxProfile& profile,
                                             const sim::LeverModel& model) {
  const double budget_n = knob_force_budget_n(model.capabilities());
  std::vector<ForceShortfall> out;
  const auto check =
      [&](std::string part,
          std::initializer_list<std::pair<const char*, const gearbox::Curve*>> curves) {
        ForceShortfall worst{std::move(part), "", 0.0};
        for (const auto& [where, curve] : curves) {
          if (!curve->empty() && curve->peak_abs() > worst.peak_n) {
            worst.where = where;
            worst.peak_n = curve->peak_abs();
          }
        }
        if (worst.peak_n > budget_n) {
          out.push_back(std::move(worst));
        }
      };
  for (const gearbox::GearProfile& gear : profile.gears) {
    check("gear " + gear.name,
          {{"push", &gear.push}, {"pull", &gear.pull}, {"across the gate", &gear.across}});
  }
  check("crossgate", {{"across the lane", &profile.selection.crossgate}});
  check("reverse inhibitor", {{"across the lane", &profile.selection.reverse}});
  return out;
}

std::string force_budget_warning(const gearbox::GearboxProfile& profile,
                                 const sim::LeverModel& model) {
  const std::vector<ForceShortfall> shortfalls = force_shortfalls(profile, model);
  if (shortfalls.empty()) {
    return {};
  }
  std::string parts;
  for (const ForceShortfall& s : shortfalls) {
    parts += fmt::format("{}{} ({:.1f} N)", parts.empty() ? "" : ", ", s.part, s.peak_n);
  }
  return fmt::format(
      "device {} gives at most {:.1f} N per knob axis, below the peak force of {}: forces "
      "above it are clipped, and a hand can push through the walls",
      model.name, knob_force_budget_n(model.capabilities()), parts);
}

bool wall_gave_way_below_limits(const render::GearboxRenderer& gearbox,
                                const control::TelemetrySample& sample) noexcept {
  const bool at_limit =
      (sample.flags & (control::kFlagForceClamped | control::kFlagTorqueClamped)) != 0;
  return !at_limit &&
         gearbox.last().deepest_penetration_m > gearbox.profile().grid.allowed_penetration_m;
}

SessionChecks judge_session(double requested_force_n, double delivered_force_n,
                            double profile_peak_force_n,
                            const render::GearboxViolations* violations,
                            std::uint32_t wall_penetration_below_limit, double max_ramp_scale) {
  SessionChecks checks;
  checks.requested_force_n = requested_force_n;
  checks.delivered_force_n = delivered_force_n;
  checks.reference_force_n = profile_peak_force_n > 0.0
                                 ? std::min(requested_force_n, profile_peak_force_n)
                                 : requested_force_n;
  // A non-finite figure (NaN compares false) fails too.
  checks.rendered_force = !(requested_force_n >= kSubstantialForceN) ||
                          delivered_force_n >= kMinDeliveredFraction * checks.reference_force_n;
  if (!std::isfinite(requested_force_n) || !std::isfinite(delivered_force_n)) {
    checks.rendered_force = false;
  }
  if (violations != nullptr) {
    checks.has_gearbox = true;
    checks.two_gears = violations->two_gears;
    checks.gate_crossing_engaged = violations->gate_crossing_engaged;
    checks.wall_penetration_below_limit = wall_penetration_below_limit;
    checks.interlock = checks.two_gears == 0 && checks.gate_crossing_engaged == 0 &&
                       wall_penetration_below_limit == 0;
    checks.max_ramp_scale = max_ramp_scale;
    checks.ramped_in = max_ramp_scale >= 1.0;
  }
  return checks;
}

std::string failed_check_message(const SessionChecks& c) {
  char line[320];
  if (!c.rendered_force) {
    std::snprintf(line, sizeof line,
                  "check rendered_force failed: the device was commanded at most %.3g N where the "
                  "session asked for %.3g N (expected at least %.0f %% of %.3g N)",
                  c.delivered_force_n, c.requested_force_n, 100.0 * kMinDeliveredFraction,
                  c.reference_force_n);
    return line;
  }
  if (!c.ramped_in) {
    std::snprintf(line, sizeof line,
                  "check rendered_force failed: the session ended before the soft start had "
                  "ramped its forces in (it reached %.0f %%): nothing of the profile was rendered",
                  100.0 * c.max_ramp_scale);
    return line;
  }
  if (!c.interlock) {
    std::snprintf(line, sizeof line,
                  "check interlock failed: two gears engaged in %u ticks, gate crossed while "
                  "engaged %u times, a wall penetrated beyond the allowed depth in %u ticks while "
                  "the device was below its force limits (expected 0 each)",
                  c.two_gears, c.gate_crossing_engaged, c.wall_penetration_below_limit);
    return line;
  }
  return {};
}

double resolve_control_rate(const sim::LeverModel& model, std::optional<double> rate_hz) {
  const device::DeviceCapabilities caps = model.capabilities();
  const double rate = rate_hz.value_or(model.default_rate_hz);
  if (!std::isfinite(rate) || rate <= 0.0) {
    throw InputError("--rate", "expected a positive rate in Hz");
  }
  if (!caps.supports_cycle_time(1.0 / rate)) {
    std::string supported;
    for (auto it = caps.supported_cycle_times_s.rbegin(); it != caps.supported_cycle_times_s.rend();
         ++it) {
      if (!supported.empty()) {
        supported += ", ";
      }
      char buffer[32];
      std::snprintf(buffer, sizeof buffer, "%g", 1.0 / *it);
      supported += buffer;
    }
    char given[32];
    std::snprintf(given, sizeof given, "%g", rate);
    throw InputError("--rate", std::string(given) + " Hz is not supported by device '" +
                                   model.name + "': expected one of " + supported + " Hz");
  }
  return rate;
}

namespace {

// Runs after every tick: advances the physics, keeps per-step statistics and,
// in simulated time, waits for logger space so no sample is ever dropped
// (which keeps logs deterministic). In wall-clock mode it never waits.
class SessionHook final : public control::CycleHook {
 public:
  // `path` must have its capacity reserved: the hook never allocates, since
  // in wall-clock mode it runs on the control thread.
  SessionHook(SimulationRig& rig, std::vector<StepSummary>& steps, std::vector<Vec2>& path,
              std::uint64_t path_stride, bool wait_for_logger, std::size_t gear_count)
      : tracker(gear_count),
        rig_(rig),
        steps_(steps),
        path_(path),
        path_stride_(path_stride),
        wait_for_logger_(wait_for_logger) {}

  void after_cycle(std::uint64_t cycle, double time_s) noexcept override {
    const control::LoopCounters& counters = rig_.loop().counters();
    if (cycle % path_stride_ == 0 && path_.size() < path_.capacity()) {
      path_.push_back(counters.last_knob_position_m);
    }
    const sim::SimulatedOperator& op = rig_.simulated_operator();
    const int step = op.plan().step_at(op.plan_time_s());
    if (op.finished() && finished_at_s_ < 0.0) {
      finished_at_s_ = time_s;
    }
    done_ = paced_ && finished_at_s_ >= 0.0 && time_s >= finished_at_s_ + kSettleTimeS;
    const double commanded = norm(counters.last_commanded_force_n);
    rig_.plant().advance(rig_.period_s());
    const double hand = norm(rig_.plant().truth().load_force_n);
    max_operator_force_n = std::max(max_operator_force_n, hand);
    if (step >= 0 && static_cast<std::size_t>(step) < steps_.size()) {
      StepSummary& summary = steps_[static_cast<std::size_t>(step)];
      summary.peak_commanded_force_n = std::max(summary.peak_commanded_force_n, commanded);
      summary.peak_operator_force_n = std::max(summary.peak_operator_force_n, hand);
      summary.final_knob_position_m = counters.last_knob_position_m;
    }
    tracker.after_tick(rig_.loop(), rig_.gearbox_renderer());
    if (wait_for_logger_) {
      control::TelemetryRing& ring = rig_.telemetry();
      while (ring.size() + 1 >= control::TelemetryRing::capacity()) {
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
    }
  }

  bool finished() const noexcept override { return done_; }
  void set_paced(bool paced) noexcept { paced_ = paced; }

  double max_operator_force_n{0.0};
  SessionTracker tracker;

 private:
  bool paced_{false};
  bool done_{false};
  double finished_at_s_{-1.0};
  SimulationRig& rig_;
  std::vector<StepSummary>& steps_;
  std::vector<Vec2>& path_;
  std::uint64_t path_stride_;
  bool wait_for_logger_;
};

// The operator's expectation of the gearbox: the same force structure run on
// the planned path. (The selection springs act in the gates as in the lane,
// so a plan that has entered a gate while the knob still lags in the lane
// expects the bias the hand feels.)
//
// An operator that paces itself to the knob (sim::Pacing, --wait-for-knob)
// goes by the lever instead: its internal model is indexed by where the knob
// is (a state-dependent internal model: force-field adaptation studies, e.g.
// Conditt, Gandolfo & Mussa-Ivaldi 1997, find the learned model a function of
// the arm's state, not a replay of one planned path), at the planned
// velocity (the viscous resistance of moving as planned), with the walls and
// end stops left out (limits to steer along, not forces to push against:
// countering them would push through them). Indexed by the plan, the
// expectation is wrong whenever the knob lags, and a light grip cannot
// correct it through its impedance (a fingertip's 100 N/m gives 1 N per 10 mm
// of lag): a knob still engaged while the plan is back in the lane gets too
// little pull through the in-gear detent; a knob stalled before the second bump
// while the plan is already in the pull-in region gets pulled back from it.
class GearboxExpectation final : public sim::ForceExpectation {
 public:
  GearboxExpectation(const gearbox::GearboxProfile& profile, bool follows_the_knob) noexcept
      : renderer_(profile), follows_the_knob_(follows_the_knob) {}
  Vec2 expected_device_force_n(const sim::HandTarget& planned, double time_s,
                               const sim::KnobKinematics& measured) noexcept override {
    if (follows_the_knob_) {
      const Vec2 force_n = renderer_.render({time_s, measured.position_m, planned.velocity_m_s});
      return force_n - renderer_.last().wall_force_n;
    }
    return renderer_.render({time_s, planned.position_m, planned.velocity_m_s});
  }

 private:
  render::GearboxRenderer renderer_;
  bool follows_the_knob_;
};

}  // namespace

const std::vector<std::string>& default_maneuver() {
  static const std::vector<std::string> maneuver = {
      "sequence:N,1,2,3,4,5,6,N",  // through every gate of the generic H
      "move:0.03,0",               // toward the wall beyond the 5-6 plane
      "press:selection:40:0.6",    // press into it with 40 N, hold, release
      "move:0,0",                  // back to neutral
      "sweep:engagement:0.03:0.8:2",
  };
  return maneuver;
}

std::vector<std::string> default_gearbox_maneuver(const gearbox::GearboxProfile& profile) {
  std::string forward;
  bool has_reverse = false;
  for (const gearbox::GearProfile& gear : profile.gears) {
    if (gear.name == "R") {
      has_reverse = true;
    } else {
      forward += "," + gear.name;
    }
  }
  return {"sequence:N" + forward + ",N" + (has_reverse ? ",R,N" : "")};
}

sim::ShiftPattern shift_pattern_from(const gearbox::GearboxProfile& profile) {
  sim::ShiftPattern pattern;
  pattern.name = profile.name;
  pattern.neutral_selection_m = profile.planes[profile.rest_plane].selection_m;
  for (const gearbox::GearProfile& gear : profile.gears) {
    pattern.gears.push_back(
        {gear.name, profile.planes[gear.plane].selection_m, gear.direction * gear.engaged_m});
  }
  return pattern;
}

std::array<AxisAssumptions, device::kAxisCount> device_assumptions(
    const device::DeviceCapabilities& preset, const calibration::Calibration* calibration,
    double rate_hz) {
  const calibration::DeviceCorrections corrections =
      calibration != nullptr ? calibration::corrections_from(*calibration)
                             : calibration::DeviceCorrections{};
  const device::DeviceCapabilities caps = calibration::corrected_capabilities(preset, corrections);
  const std::array<stability::AxisContext, 2> contexts = stability_axis_contexts(caps, rate_hz);
  const double radius_m = caps.geometry.radius_m();
  std::array<AxisAssumptions, device::kAxisCount> out{};
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    AxisAssumptions& a = out[i];
    a.torque_coefficient = corrections.torque_coefficient[i];
    a.damping_n_s_per_m = contexts[i].device_damping_n_s_per_m;
    a.coulomb_n = caps.axes[i].coulomb_friction_nm / radius_m;
    stability::PassivityQuery query;
    query.device_damping_n_s_per_m = a.damping_n_s_per_m;
    query.rate_hz = rate_hz;
    query.coulomb_friction_n = a.coulomb_n;
    query.resolution_m = contexts[i].resolution_m;
    query.delay_cycles = caps.command_delay_cycles;
    const stability::PassivityReport report = stability::check_passivity(query);
    a.largest_passive_wall_n_per_m = report.binding_max_stiffness_n_per_m;
    a.passive_wall_limit = report.binding_limit_name;
  }
  return out;
}

std::string resolve_ripple_mode(const std::string& mode,
                                const calibration::Calibration* calibration, bool renders_gearbox,
                                bool simulated) {
  const bool has_map = calibration != nullptr && calibration->ripple.has_value();
  if (mode == "calibration" && !has_map) {
    throw InputError("--ripple-compensation",
                     "calibration: expected a --calibration file with a [ripple] map (gearshift "
                     "calibrate ripple)");
  }
  if (mode != "auto") {
    return mode;
  }
  if (has_map) {
    return "calibration";
  }
  return simulated && renders_gearbox ? "identify" : "off";
}

control::RippleCompensator make_ripple_compensator(const sim::LeverModel& model,
                                                   const std::string& mode, double rate_hz) {
  if (mode == "off") {
    return {};
  }
  const device::DeviceCapabilities caps = model.capabilities();
  control::RippleCompensatorConfig config;
  config.lookahead_s = control::recommended_lookahead_s(caps, 1.0 / rate_hz);
  if (mode == "model") {
    return control::RippleCompensator(calibration::ripple_map_from_model(model), caps, config);
  }
  if (mode != "identify") {
    throw InputError(
        "--ripple-compensation",
        "unknown mode '" + mode + "': expected off, identify, model, calibration or auto");
  }
  // Calibrating is the slow part (sweeps of a few seconds of simulated
  // time): once per device and process. Not on any real-time path.
  static std::mutex cache_mutex;
  static std::map<std::string, control::RippleMap> cache;
  const std::lock_guard<std::mutex> lock(cache_mutex);
  auto found = cache.find(model.name);
  if (found == cache.end()) {
    // A separate calibration copy with its own noise seed.
    calibration::SimulatedBench bench(model, 0x5eed);
    found = cache.emplace(model.name, calibration::identify_ripple(bench).map).first;
  }
  return control::RippleCompensator(found->second, caps, config);
}

std::array<stability::AxisContext, 2> stability_axis_contexts(
    const device::DeviceCapabilities& caps, double rate_hz) {
  // Small-angle mapping at the neutral pose: knob x = R theta1, y = R theta2
  // to first order, so joint damping b maps to b / R^2 and a count to R dtheta.
  const double radius_m = caps.geometry.radius_m();
  std::array<stability::AxisContext, 2> out{};
  for (std::size_t i = 0; i < 2; ++i) {
    out[i].rate_hz = rate_hz;
    out[i].command_delay_cycles = caps.command_delay_cycles;
    out[i].device_damping_n_s_per_m =
        caps.axes[i].viscous_damping_nm_s_per_rad / (radius_m * radius_m);
    out[i].resolution_m = caps.axes[i].joint_resolution_rad() * radius_m;
  }
  return out;
}

render::SpringWallParams default_renderer_params() {
  render::SpringWallParams params{};
  params.anchor_m = {0.0, 0.0};
  params.spring_n_per_m = 50.0;
  params.spring_damping_n_s_per_m = 1.0;
  params.wall_enabled = true;
  params.wall_on_engagement_axis = false;
  params.wall_position_m = 0.035;
  params.wall_direction = +1.0;
  // 3 N/mm: plain virtual coupling does not go unstable with any grip preset
  // on either device at 1 kHz (the hand's damping carries it past the
  // device-only Colgate limit of ~0.8 N/mm; at 8 N/mm a relaxed grip
  // chatters against the force clamp). Stiffer gearbox walls need the
  // stability layer's methods.
  params.wall_stiffness_n_per_m = 3000.0;
  params.wall_damping_n_s_per_m = 5.0;
  return params;
}

SimulationRig::SimulationRig(const sim::LeverModel& model, const SimulationOptions& options,
                             double rate_hz, const gearbox::GearboxProfile* gearbox,
                             const sim::PlannerSettings& planner)
    : period_s_(1.0 / rate_hz) {
  // A plant other than the preset's: its physics, the drives set up from
  // the preset (what a wrong preset does to a real rig).
  plant_ = std::make_unique<sim::SimulatedLever>(
      options.plant.empty()
          ? model
          : calibration::plant_with_preset_drives(io::load_device_preset(options.plant, "--plant"),
                                                  model, "--plant"),
      options.seed);
  const std::vector<std::string> specs = !options.maneuver.empty() ? options.maneuver
                                         : gearbox != nullptr ? default_gearbox_maneuver(*gearbox)
                                                              : default_maneuver();
  const sim::ShiftPattern pattern =
      gearbox != nullptr ? shift_pattern_from(*gearbox) : sim::default_shift_pattern();
  sim::ManeuverPlan plan = sim::ManeuverPlan::compile(specs, pattern, Vec2{}, planner);
  if (gearbox != nullptr) {
    expectation_ = std::make_unique<GearboxExpectation>(*gearbox, options.wait_for_knob);
  }
  sim::Pacing pacing{};
  pacing.wait_for_knob = options.wait_for_knob;

  operator_ = std::make_unique<sim::SimulatedOperator>(sim::grip_preset(options.grip),
                                                       std::move(plan), expectation_.get(), pacing);
  plant_->attach_load(operator_.get());
  injector_ = std::make_unique<device::FaultInjector>(*plant_);
  control_ = std::make_unique<ControlStack>(*injector_, model, options, rate_hz, gearbox,
                                            plant_->truth().knob_position_m);
}

ControlStack::ControlStack(device::Device& device, const sim::LeverModel& model,
                           const SimulationOptions& options, double rate_hz,
                           const gearbox::GearboxProfile* gearbox, Vec2 initial_knob_m) {
  if (gearbox != nullptr) {
    auto renderer = std::make_unique<render::GearboxRenderer>(*gearbox);
    renderer->reset(initial_knob_m);
    gearbox_renderer_ = renderer.get();
    renderer_ = std::move(renderer);
  } else {
    renderer_ = std::make_unique<render::SpringWallRenderer>(
        options.spring_wall.value_or(default_renderer_params()));
  }
  const calibration::DeviceCorrections corrections =
      options.calibration ? calibration::corrections_from(*options.calibration)
                          : calibration::DeviceCorrections{};
  if (options.calibration) {
    calibration::require_device(
        *options.calibration, model.name,
        options.calibration_path.empty() ? "--calibration" : options.calibration_path);
  }
  // The measured damping and friction replace the preset's in what the
  // stability methods and the passivity bounds assume.
  const device::DeviceCapabilities caps =
      calibration::corrected_capabilities(device.capabilities(), corrections);
  const std::array<stability::AxisContext, 2> contexts = stability_axis_contexts(caps, rate_hz);
  const auto method_for = [&](const std::string& axis_spec, const char* option) {
    return parse_axis_method_spec(options, axis_spec, option, gearbox != nullptr);
  };

  stability_ = stability::make_stability_filter(
      method_for(options.selection_stability, "--selection-method"),
      method_for(options.engagement_stability, "--engagement-method"), contexts[0], contexts[1]);
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    estimation::EstimatorConfig config = estimation::parse_estimator_spec(
        options.estimator, "--estimator", caps.axes[i].joint_resolution_rad());
    // Physical maxima of a hand-driven gear lever when the spec leaves them
    // open (assumptions: a fast shift moves the knob at ~1 m/s, 4.3 rad/s at
    // the joint; 20 rad/s and 2000 rad/s^2 leave a wide margin and still
    // reject a spike of hundreds of counts).
    if (!std::isfinite(config.max_velocity)) {
      config.max_velocity = 20.0;
    }
    if (!std::isfinite(config.max_acceleration)) {
      config.max_acceleration = 2000.0;
    }
    estimators_[i] = estimation::make_velocity_estimator(config);
  }
  telemetry_ = std::make_unique<control::TelemetryRing>();
  control::ControlConfig config = make_control_config(model, caps, rate_hz);
  config.watchdog.communication_timeout_s = options.communication_timeout_s;
  if (corrections.gravity_mass_times_com_kg_m) {
    // Only the product acts (kinematics::gravity_joint_torque is linear in it).
    config.gravity = {true, *corrections.gravity_mass_times_com_kg_m, 1.0};
  }
  config.torque_coefficient = corrections.torque_coefficient;
  const std::string ripple = resolve_ripple_mode(
      options.ripple_compensation, options.calibration.get(), gearbox != nullptr, true);
  if (ripple == "calibration") {
    control::RippleCompensatorConfig ripple_config;
    ripple_config.lookahead_s = control::recommended_lookahead_s(caps, 1.0 / rate_hz);
    config.ripple = control::RippleCompensator(*corrections.ripple, caps, ripple_config);
  } else {
    config.ripple = make_ripple_compensator(model, ripple, rate_hz);
  }
  loop_ = std::make_unique<control::ControlLoop>(
      device, *renderer_, *stability_,
      std::array<estimation::VelocityEstimator*, device::kAxisCount>{estimators_[0].get(),
                                                                     estimators_[1].get()},
      config, telemetry_.get());
}

ControlStack::~ControlStack() = default;

stability::MethodSpec parse_axis_method_spec(const SimulationOptions& options,
                                             const std::string& axis_spec, const char* option,
                                             bool renders_gearbox) {
  // The session also takes "auto" (resolved by axis_method_spec), which the
  // method grammar does not know: an unknown name's one line lists it too.
  return stability::parse_method_spec(axis_method_spec(options, axis_spec, renders_gearbox),
                                      axis_spec.empty() ? "--method" : option,
                                      "auto (tdpa with a gearbox, none without)");
}

void check_control_options(const SimulationOptions& options, const device::DeviceCapabilities& caps,
                           bool renders_gearbox) {
  parse_axis_method_spec(options, options.selection_stability, "--selection-method",
                         renders_gearbox);
  parse_axis_method_spec(options, options.engagement_stability, "--engagement-method",
                         renders_gearbox);
  for (const device::AxisCapabilities& axis : caps.axes) {
    estimation::parse_estimator_spec(options.estimator, "--estimator", axis.joint_resolution_rad());
  }
  if (options.calibration) {
    calibration::require_device(
        *options.calibration, caps.name,
        options.calibration_path.empty() ? "--calibration" : options.calibration_path);
  }
  resolve_ripple_mode(options.ripple_compensation, options.calibration.get(), renders_gearbox,
                      true);
}

SimulationRig::~SimulationRig() = default;

std::unique_ptr<sim::ForceExpectation> make_gearbox_expectation(
    const gearbox::GearboxProfile& profile, bool follows_the_knob) {
  return std::make_unique<GearboxExpectation>(profile, follows_the_knob);
}

std::array<Vec2, 2> knob_workspace(const sim::LeverModel& model) {
  const kinematics::SphericalLever lever(model.geometry);
  const sim::JointLimitParams& sel = model.axes[0].limits;
  const sim::JointLimitParams& eng = model.axes[1].limits;
  const double sel_a = lever.knob_coordinates({sel.min_rad, 0.0}).x;
  const double sel_b = lever.knob_coordinates({sel.max_rad, 0.0}).x;
  const double eng_a = lever.knob_coordinates({0.0, eng.min_rad}).y;
  const double eng_b = lever.knob_coordinates({0.0, eng.max_rad}).y;
  return {Vec2{std::min(sel_a, sel_b), std::max(sel_a, sel_b)},
          Vec2{std::min(eng_a, eng_b), std::max(eng_a, eng_b)}};
}

Vec2 knob_reach_m(const sim::LeverModel& model) {
  const std::array<Vec2, 2> range = knob_workspace(model);
  return {std::min(std::abs(range[0].x), std::abs(range[0].y)),
          std::min(std::abs(range[1].x), std::abs(range[1].y))};
}

void check_gearbox_fits_device(const gearbox::GearboxProfile& profile,
                               const sim::LeverModel& model) {
  // The pattern must fit on both sides of neutral: the nearer limit counts.
  const Vec2 reach = knob_reach_m(model);
  io::check_gearbox_fits_workspace(profile, reach.x, reach.y);
}

void check_stall_limit(double limit_s, double rate_hz) {
  constexpr double kMaxStallLimitS = 10.0;
  const double shortest_s = 2.0 / rate_hz;
  if (limit_s == 0.0) {
    return;
  }
  if (!std::isfinite(limit_s) || limit_s < shortest_s || limit_s > kMaxStallLimitS) {
    throw InputError("--stall-limit",
                     fmt::format("expected 0 (never) or a time in [{:g}, {:g}] s (two periods at "
                                 "{:g} Hz up to {:g} s), got {:g}",
                                 shortest_s, kMaxStallLimitS, rate_hz, kMaxStallLimitS, limit_s));
  }
}

void check_communication_timeout(double timeout_s, double rate_hz) {
  constexpr double kMaxTimeoutS = 1.0;
  const double shortest_s = 2.0 / rate_hz;
  if (!std::isfinite(timeout_s) || timeout_s < shortest_s || timeout_s > kMaxTimeoutS) {
    throw InputError("--communication-timeout",
                     fmt::format("expected a time in [{:g}, {:g}] s (two periods at {:g} Hz up "
                                 "to {:g} s), got {:g}",
                                 shortest_s, kMaxTimeoutS, rate_hz, kMaxTimeoutS, timeout_s));
  }
}

namespace {

std::string describe_spring_wall(const render::SpringWallParams& p) {
  std::string text = fmt::format("spring-wall scene (no gearbox): spring {:g} N/m, {:g} N s/m",
                                 p.spring_n_per_m, p.spring_damping_n_s_per_m);
  if (p.wall_enabled) {
    text +=
        fmt::format("; wall {:g} N/m, {:g} N s/m at {:g} mm along the {} axis",
                    p.wall_stiffness_n_per_m, p.wall_damping_n_s_per_m, p.wall_position_m * 1000.0,
                    p.wall_on_engagement_axis ? "engagement" : "selection");
  }
  return text;
}

}  // namespace

io::LogMetadata log_provenance(const SimulationOptions& options, const sim::LeverModel& model,
                               double rate_hz, const gearbox::GearboxProfile* profile,
                               const std::vector<std::string>* maneuver) {
  io::LogMetadata lines;
  lines.emplace_back("gearshift", GEARSHIFT_VERSION);
  if (!options.command_line.empty()) {
    lines.emplace_back("command", options.command_line);
  }
  lines.emplace_back("device", model.name);
  lines.emplace_back("device_description", model.description);
  if (profile != nullptr) {
    // A file as an absolute path, so that `gearshift report` finds it from
    // any directory; a shipped profile by its name. The loader names a
    // profile it read from a file by the path it was given.
    const bool from_file = profile->origin == options.gearbox;
    lines.emplace_back("gearbox", from_file ? std::filesystem::absolute(options.gearbox).string()
                                            : options.gearbox);
    lines.emplace_back("gearbox_name", profile->name);
    lines.emplace_back("gearbox_fingerprint", io::gearbox_profile_fingerprint(*profile));
  } else {
    lines.emplace_back(
        "renderer", describe_spring_wall(options.spring_wall.value_or(default_renderer_params())));
  }
  const bool renders_gearbox = profile != nullptr;
  lines.emplace_back("selection_method",
                     axis_method_spec(options, options.selection_stability, renders_gearbox));
  lines.emplace_back("engagement_method",
                     axis_method_spec(options, options.engagement_stability, renders_gearbox));
  lines.emplace_back("estimator", options.estimator);
  lines.emplace_back("ripple_compensation", options.ripple_compensation);
  if (options.calibration) {
    lines.emplace_back("calibration",
                       options.calibration_path.empty()
                           ? std::string("(in memory)")
                           : std::filesystem::absolute(options.calibration_path).string());
    lines.emplace_back("calibration_date", options.calibration->date);
  }
  if (!options.plant.empty()) {
    lines.emplace_back("plant", options.plant);
  }
  lines.emplace_back("rate_hz", fmt::format("{:g}", rate_hz));
  lines.emplace_back("clock", options.realtime ? "wall clock (real time)" : "simulated");
  if (maneuver != nullptr) {
    lines.emplace_back("grip", options.grip);
    lines.emplace_back("seed", std::to_string(options.seed));
    std::string steps;
    for (const std::string& step : *maneuver) {
      steps += (steps.empty() ? "" : "; ") + step;
    }
    lines.emplace_back("maneuver", steps);
  }
  return lines;
}

SimulationResult run_simulation(const SimulationOptions& options, const std::atomic<bool>* stop) {
  const sim::LeverModel model = io::load_device_preset(
      options.device.empty() ? std::string(io::kDefaultDevicePreset) : options.device);
  const device::DeviceCapabilities caps = model.capabilities();
  const double rate_hz = resolve_control_rate(model, options.rate_hz);
  if (options.duration_s && (!std::isfinite(*options.duration_s) || *options.duration_s <= 0.0 ||
                             *options.duration_s > kMaxDurationS)) {
    throw InputError("--duration", "expected a duration in (0, 3600] seconds");
  }
  realtime::RealtimeSettings realtime_settings{};
  realtime_settings.priority = options.realtime_priority;
  realtime_settings.cpu = options.realtime_cpu;
  if (options.realtime) {
    realtime::validate(realtime_settings);  // before anything is written
    check_stall_limit(options.stall_limit_s, rate_hz);
  }

  std::optional<gearbox::GearboxProfile> profile;
  if (!options.gearbox.empty()) {
    profile = io::load_gearbox_profile(options.gearbox, "--gearbox");
    check_gearbox_fits_device(*profile, model);
  }

  sim::PlannerSettings planner{};
  if (options.shift_speed_m_s) {
    if (!std::isfinite(*options.shift_speed_m_s) || *options.shift_speed_m_s < 0.01 ||
        *options.shift_speed_m_s > 3.0) {
      throw InputError("--shift-speed", "expected a peak speed in [0.01, 3] m/s");
    }
    planner.peak_speed_m_s = *options.shift_speed_m_s;
  }
  SimulationRig rig(model, options, rate_hz, profile ? &*profile : nullptr, planner);
  const sim::ManeuverPlan& plan = rig.simulated_operator().plan();
  // A pacing operator may need longer than its plan: run until it is done
  // (the hook ends the run), at most kMaxPacedStretch times the plan.
  const double duration_s = options.duration_s.value_or(
      options.wait_for_knob ? kMaxPacedStretch * plan.duration_s() + kSettleTimeS
                            : plan.duration_s() + kSettleTimeS);
  const auto cycles = static_cast<std::uint64_t>(std::llround(duration_s * rate_hz));

  SimulationResult result{};
  result.device = model.name;
  result.device_description = model.description;
  result.assumed = device_assumptions(model.capabilities(), options.calibration.get(), rate_hz);
  result.calibration_path = options.calibration_path;
  result.plant = options.plant;
  result.grip = options.grip;
  result.selection_stability =
      axis_method_spec(options, options.selection_stability, profile.has_value());
  result.engagement_stability =
      axis_method_spec(options, options.engagement_stability, profile.has_value());
  result.maneuver = !options.maneuver.empty() ? options.maneuver
                    : profile                 ? default_gearbox_maneuver(*profile)
                                              : default_maneuver();
  result.gearbox = profile ? profile->name : std::string();
  result.seed = options.seed;
  result.realtime = options.realtime;
  result.control_rate_hz = rate_hz;
  result.physics_substeps = model.physics_substeps;
  result.log_path = options.log_path;
  for (const sim::ManeuverStep& step : plan.steps()) {
    result.steps.push_back({step.text, step.start_s, step.end_s, step.target_m, {}, 0.0, 0.0});
  }

  std::unique_ptr<io::CsvTelemetryLogger> logger;
  if (!options.log_path.empty()) {
    logger = std::make_unique<io::CsvTelemetryLogger>(
        options.log_path, rig.telemetry(),
        log_provenance(options, model, rate_hz, profile ? &*profile : nullptr, &result.maneuver));
  }

  const auto path_stride =
      std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(kPathSampleS * rate_hz)));
  result.knob_path_m.reserve(cycles / path_stride + 1);
  SessionHook hook(rig, result.steps, result.knob_path_m, path_stride,
                   !options.realtime && logger != nullptr, profile ? profile->gears.size() : 0);
  hook.set_paced(options.wait_for_knob && !options.duration_s);
  rig.loop().enable(0.0);
  control::RunStats stats{};
  if (options.realtime) {
    control::SteadyClock clock;
    control::DriverSettings driver_settings{};
    driver_settings.stall_limit_s = options.stall_limit_s;
    control::WallClockDriver driver(rig.loop(), clock, &hook, driver_settings);
    // The driver runs on a thread made real-time; what it could not get is
    // said once, from this thread, while the loop runs.
    result.realtime_report = realtime::run_on_realtime_thread(
        realtime_settings, [&] { stats = driver.run(cycles, stop); },
        [](const realtime::RealtimeReport& report) {
          for (const std::string& message : report.messages) {
            std::fprintf(stderr, "gearshift: warning: %s\n", message.c_str());
          }
        });
    result.timing = stats.timing;
  } else {
    stats = control::run_simulated_time(rig.loop(), cycles, &hook, stop);
  }
  // Torque to zero on every exit path (a stop request was latched by the
  // driver as it saw it), then flush the log.
  rig.loop().disable();
  if (logger) {
    if (!logger->stop()) {
      throw InputError("--log", "could not write '" + options.log_path + "'");
    }
    result.samples_logged = logger->samples_written();
  }
  // On a fault (a stop request included): the last cycles, for the post-mortem.
  if (rig.loop().fault() != control::FaultCause::None && !options.fault_dump_path.empty()) {
    io::write_fault_dump(options.fault_dump_path, rig.loop().fault(), rig.loop().fault_history(),
                         {{"device", model.name},
                          {"gearbox", profile ? profile->name : std::string("none")},
                          {"seed", std::to_string(options.seed)},
                          {"control_rate_hz", std::to_string(rate_hz)}});
    result.fault_dump_path = options.fault_dump_path;
  }

  const control::LoopCounters& counters = rig.loop().counters();
  result.ticks = counters.ticks;
  result.sim_time_s = rig.plant().time_s();
  result.wall_time_s = stats.wall_time_s;
  result.realtime_factor = stats.wall_time_s > 0.0 ? result.sim_time_s / stats.wall_time_s : 0.0;
  result.overruns = stats.overruns;
  result.missed_deadlines = stats.missed_deadlines;
  // Without a log nothing drains the telemetry ring: its overflow is no loss.
  result.telemetry_dropped = logger ? counters.telemetry_dropped : 0;
  result.max_knob_force_n = counters.max_commanded_force_n;
  result.max_operator_force_n = hook.max_operator_force_n;
  result.final_knob_position_m = counters.last_knob_position_m;
  result.fault = control::to_string(rig.loop().fault());
  result.stopped_early = stats.stopped_early;
  if (profile) {
    for (const int gear : hook.tracker.engaged_sequence()) {
      result.gears_reached.push_back(profile->gears[static_cast<std::size_t>(gear)].name);
    }
    for (std::size_t g = 0; g < profile->gears.size(); ++g) {
      result.peak_engagement_force_n.push_back(
          {profile->gears[g].name, hook.tracker.peak_engagement_force_n()[g]});
    }
    result.violations = rig.gearbox_renderer()->violations();
  }
  result.checks = judge_session(
      hook.tracker.max_requested_force_n(), result.max_knob_force_n,
      profile ? profile_peak_force_n(*profile) : 0.0, profile ? &result.violations : nullptr,
      hook.tracker.wall_penetration_below_limit(), hook.tracker.max_ramp_scale());
  result.checks.wall_penetration_after_missed_readings =
      hook.tracker.wall_penetration_after_missed_readings();
  return result;
}

namespace {

nlohmann::json knob_json(Vec2 knob) { return {{"selection", knob.x}, {"engagement", knob.y}}; }

nlohmann::json histogram_json(const control::HistogramSummary& h) {
  return {{"samples", h.count}, {"min_us", h.min_us},    {"mean_us", h.mean_us},
          {"p50_us", h.p50_us}, {"p99_us", h.p99_us},    {"p999_us", h.p999_us},
          {"max_us", h.max_us}, {"overflow", h.overflow}};
}

}  // namespace

nlohmann::json to_json(const control::CycleTimingSummary& t) {
  return {{"wakeup_latency", histogram_json(t.wakeup_latency)},
          {"tick_duration", histogram_json(t.tick_duration)},
          {"period", histogram_json(t.period)},
          {"longest_overrun_run", t.longest_overrun_run},
          {"stalls", t.stalls},
          {"longest_stall_s", t.longest_stall_s}};
}

nlohmann::json to_json(const realtime::RealtimeReport& r) {
  return {{"obtained",
           {{"sched_fifo", r.sched_fifo},
            {"priority", r.priority},
            {"memory_locked", r.memory_locked},
            {"cpu", r.cpu},
            {"prefaulted_stack_bytes", r.prefaulted_stack_bytes}}},
          {"complete", r.complete()},
          {"messages", r.messages},
          {"kernel", r.kernel},
          {"preempt_rt", r.preempt_rt_kernel}};
}

nlohmann::json to_json(const SimulationResult& r) {
  using nlohmann::json;
  json peaks = json::object();
  for (const GearPeak& peak : r.peak_engagement_force_n) {
    peaks[peak.gear] = peak.peak_engagement_force_n;
  }
  json steps = json::array();
  for (const StepSummary& s : r.steps) {
    steps.push_back({{"step", s.text},
                     {"start_s", s.start_s},
                     {"end_s", s.end_s},
                     {"target_m", knob_json(s.target_m)},
                     {"final_knob_position_m", knob_json(s.final_knob_position_m)},
                     {"peak_commanded_force_n", s.peak_commanded_force_n},
                     {"peak_operator_force_n", s.peak_operator_force_n}});
  }
  nlohmann::json assumed = nlohmann::json::object();
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const AxisAssumptions& a = r.assumed[i];
    assumed[i == 0 ? "selection" : "engagement"] = {
        {"torque_coefficient", a.torque_coefficient},
        {"damping_n_s_per_m", a.damping_n_s_per_m},
        {"coulomb_n", a.coulomb_n},
        {"largest_passive_wall_n_per_m", a.largest_passive_wall_n_per_m},
        {"passive_wall_limit", a.passive_wall_limit}};
  }
  assumed["calibration"] =
      r.calibration_path.empty() ? nlohmann::json() : nlohmann::json(r.calibration_path);
  assumed["plant"] = r.plant.empty() ? nlohmann::json() : nlohmann::json(r.plant);
  return {
      {"device", r.device},
      {"device_assumed", assumed},
      {"grip", r.grip},
      {"stability", {{"selection", r.selection_stability}, {"engagement", r.engagement_stability}}},
      {"maneuver", r.maneuver},
      {"seed", r.seed},
      {"clock", r.realtime ? "wall" : "simulated"},
      {"ticks", r.ticks},
      {"control_rate_hz", r.control_rate_hz},
      {"physics_substeps", r.physics_substeps},
      {"sim_time_s", r.sim_time_s},
      {"wall_time_s", r.wall_time_s},
      {"realtime_factor", r.realtime_factor},
      {"overruns", r.overruns},
      {"missed_deadlines", r.missed_deadlines},
      {"timing", r.realtime ? to_json(r.timing) : json(nullptr)},
      {"realtime", r.realtime ? to_json(r.realtime_report) : json(nullptr)},
      {"telemetry_dropped", r.telemetry_dropped},
      {"samples_logged", r.samples_logged},
      {"max_knob_force_n", r.max_knob_force_n},
      {"max_operator_force_n", r.max_operator_force_n},
      {"final_knob_position_m", knob_json(r.final_knob_position_m)},
      {"fault", r.fault},
      {"stopped_early", r.stopped_early},
      {"log", r.log_path.empty() ? json(nullptr) : json(r.log_path)},
      {"fault_dump", r.fault_dump_path.empty() ? json(nullptr) : json(r.fault_dump_path)},
      {"gearbox", r.gearbox.empty() ? json(nullptr) : json(r.gearbox)},
      {"gears_reached", r.gears_reached},
      {"peak_engagement_force_n", peaks},
      {"violations", r.violations.total()},
      {"violation_counts", violation_counts_json(r.violations)},
      {"checks", to_json(r.checks)},
      {"steps", steps}};
}

nlohmann::json violation_counts_json(const render::GearboxViolations& v) {
  return {{"two_gears", v.two_gears},
          {"gate_crossing_engaged", v.gate_crossing_engaged},
          {"wall_penetration", v.wall_penetration}};
}

nlohmann::json to_json(const SessionChecks& c) {
  using nlohmann::json;
  json checks = {{"passed", c.passed()},
                 {"rendered_force",
                  {{"passed", c.rendered_force && c.ramped_in},
                   {"requested_n", c.requested_force_n},
                   {"delivered_n", c.delivered_force_n},
                   {"reference_n", c.reference_force_n},
                   {"min_fraction", kMinDeliveredFraction},
                   {"ramped_in", c.ramped_in},
                   {"max_ramp_scale", c.max_ramp_scale}}}};
  checks["interlock"] = c.has_gearbox
                            ? json{{"passed", c.interlock},
                                   {"two_gears", c.two_gears},
                                   {"gate_crossing_engaged", c.gate_crossing_engaged},
                                   {"wall_penetration_below_limit", c.wall_penetration_below_limit},
                                   {"wall_penetration_after_missed_readings",
                                    c.wall_penetration_after_missed_readings}}
                            : json(nullptr);
  return checks;
}

}  // namespace gearshift::session
