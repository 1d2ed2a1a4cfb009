#include "gearshift/session/stability_experiments.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/stopped.hpp"
#include "gearshift/io/csv_logger.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/session/simulation_session.hpp"
#include "gearshift/sim/hand.hpp"
#include "gearshift/stability/adaptive_damping.hpp"
#include "gearshift/stability/damping_identification.hpp"
#include "gearshift/stability/method_factory.hpp"

namespace gearshift::session {

namespace {

// Geometry of the contact (engagement axis, knob coordinates): the wall's
// surface, where the approach stops short of it, and where the knob goes
// back to afterwards. Inside the device's +-69 mm engagement workspace.
constexpr double kWallPositionM = 0.020;
constexpr double kApproachM = 0.017;
constexpr double kRetreatM = 0.012;
// Fraction of the hold judged for stability: the last 60 %, after the press
// transient has had 40 % of the hold to settle.
constexpr double kJudgedHoldFraction = 0.6;
// Dither amplitude in counts of position: enough to cross a count boundary
// (Abbott & Okamura 2005's quantization mode: a dither shows it, a steady
// push does not).
constexpr double kDitherCounts = 2.0;

// A stable contact holds still: at the end of the still hold the true knob
// position moves back and forth by at most 10 um, below what a hand feels at
// the 20-100 Hz of a wall's limit cycle (assumption: vibrotactile detection
// thresholds there are of order 10-30 um), and at least 20 counts so that
// an encoder coarser than the thesis-akd's 0.12 um is not judged finer
// than it can see. A limit cycle at a wall moves by hundreds of um.
constexpr double kStillHoldLimitM = 10.0e-6;
constexpr double kStillHoldMinimumCounts = 20.0;

void validate(const WallExperimentOptions& o) {
  stability::parse_method_spec(o.method, "--method");  // names the option, not the axis
  if (!std::isfinite(o.stiffness_n_per_m) || o.stiffness_n_per_m <= 0.0 ||
      o.stiffness_n_per_m > 1.0e7) {
    throw InputError("--stiffness", "expected a wall stiffness in (0, 1e7] N/m");
  }
  if (!std::isfinite(o.damping_n_s_per_m) || o.damping_n_s_per_m < 0.0 ||
      o.damping_n_s_per_m > 1.0e4) {
    throw InputError("--damping", "expected a wall damping in [0, 1e4] N s/m");
  }
  if (!std::isfinite(o.push_force_n) || o.push_force_n <= 0.0 || o.push_force_n > 150.0) {
    throw InputError("--force", "expected a push in (0, 150] N");
  }
  if (!std::isfinite(o.hold_s) || o.hold_s < 0.2 || o.hold_s > 60.0) {
    throw InputError("--hold", "expected a hold time in [0.2, 60] s");
  }
  if (!std::isfinite(o.approach_speed_m_s) || o.approach_speed_m_s < 0.001 ||
      o.approach_speed_m_s > 1.0) {
    throw InputError("--approach-speed", "expected an approach speed in [0.001, 1] m/s");
  }
  if (!std::isfinite(o.force_ramp_s) || o.force_ramp_s < 0.005 || o.force_ramp_s > 10.0) {
    throw InputError("--ramp", "expected a force ramp time in [0.005, 10] s");
  }
}

}  // namespace

double colgate_stiffness_n_per_m(const std::string& device, std::optional<double> rate_hz) {
  const sim::LeverModel model =
      io::load_device_preset(device.empty() ? std::string(io::kDefaultDevicePreset) : device);
  const double rate = resolve_control_rate(model, rate_hz);
  const auto contexts = stability_axis_contexts(model.capabilities(), rate);
  return 2.0 * contexts[1].device_damping_n_s_per_m * rate;
}

namespace {

struct ContactSample {
  double position_m;
  double velocity_m_s;
  double force_n;  // display-sign force from the knob sensor
};

// Press and release statistics from the telemetry stream (either drained
// here or seen on the logger thread, never both).
struct BranchStatistics {
  double threshold_n{0.0};
  double release_rendered{0.0};
  double release_shortfall{0.0};
  double press_rendered{0.0};
  double press_change{0.0};
  double deepest_m{-INFINITY};
  std::vector<ContactSample>* contact{nullptr};

  void operator()(const control::TelemetrySample& sample) {
    const double rendered = std::abs(sample.rendered_force_n.y);
    if (contact != nullptr && rendered > 0.0 && (sample.flags & control::kFlagSensorValid) != 0) {
      // The sensor reads the operator's push; the display's force is its
      // reaction, so the display-sign force is its negative.
      contact->push_back(
          {sample.knob_position_m.y, sample.knob_velocity_m_s.y, -sample.sensor_force_n.y});
    }
    if (rendered <= threshold_n || sample.ramp_scale < 1.0) {
      return;
    }
    const double displayed = std::abs(sample.commanded_force_n.y);
    const double velocity = sample.knob_velocity_m_s.y;
    const double position = sample.knob_position_m.y;
    if (velocity < 0.0) {
      release_rendered += rendered;
      release_shortfall += rendered - displayed;
    } else if (velocity > 0.0 && position > deepest_m) {
      // The press branch: the knob deeper than ever before in this run.
      press_rendered += rendered;
      press_change += std::abs(rendered - displayed);
    }
    deepest_m = std::max(deepest_m, position);
  }
};

WallExperimentResult run_wall(const WallExperimentOptions& options, bool dither,
                              std::vector<ContactSample>* contact) {
  validate(options);
  const sim::LeverModel model = io::load_device_preset(
      options.device.empty() ? std::string(io::kDefaultDevicePreset) : options.device);
  const double rate_hz = resolve_control_rate(model, options.rate_hz);
  const device::DeviceCapabilities caps = model.capabilities();
  const auto contexts = stability_axis_contexts(caps, rate_hz);
  const double resolution_m = contexts[1].resolution_m;
  const sim::GripPreset& grip = sim::grip_preset(options.grip);

  // The knob dithers by ~kDitherCounts when the push varies by this much
  // once it slides; it first has to break the joint's static friction
  // (mapped to the knob), so the dither is at least 1.5 times that.
  const double static_friction_n = model.axes[1].friction.static_nm / caps.geometry.radius_m();
  const double dither_n = dither
                              ? std::max(kDitherCounts * resolution_m *
                                             (options.stiffness_n_per_m + grip.stiffness_n_per_m),
                                         1.5 * static_friction_n)
                              : 0.0;
  SimulationOptions sim_options;
  sim_options.device = options.device;
  sim_options.rate_hz = rate_hz;
  sim_options.grip = options.grip;
  sim_options.seed = options.seed;
  sim_options.command_line = options.command_line;
  sim_options.stability = "none";
  sim_options.engagement_stability = options.method;
  sim_options.estimator = options.estimator;
  sim_options.maneuver = {
      fmt::format("move:0,{}:0.2", kApproachM),
      fmt::format("move:0,{}:{}", kWallPositionM, options.approach_speed_m_s),
      fmt::format("press:engagement:{}:{}:{}", options.push_force_n, options.hold_s, dither_n),
      fmt::format("move:0,{}:0.05", kRetreatM),
      "hold:0.2",
  };
  if (!options.contact_steps.empty()) {
    sim_options.maneuver.erase(sim_options.maneuver.begin() + 2);
    sim_options.maneuver.insert(sim_options.maneuver.begin() + 2, options.contact_steps.begin(),
                                options.contact_steps.end());
  }
  render::SpringWallParams wall{};
  wall.spring_n_per_m = 0.0;
  wall.spring_damping_n_s_per_m = 0.0;
  wall.wall_enabled = true;
  wall.wall_on_engagement_axis = true;
  wall.wall_position_m = kWallPositionM;
  wall.wall_direction = +1.0;
  wall.wall_stiffness_n_per_m = options.stiffness_n_per_m;
  wall.wall_damping_n_s_per_m = options.damping_n_s_per_m;
  sim_options.spring_wall = wall;

  sim::PlannerSettings settings{};
  settings.force_ramp_s = options.force_ramp_s;
  SimulationRig rig(model, sim_options, rate_hz, nullptr, settings);
  const sim::ManeuverPlan& plan = rig.simulated_operator().plan();

  // The judged window: the tail of the still half of the press step's hold
  // (its first hold segment); the dithered half follows.
  double judge_from_s = 0.0;
  double judge_to_s = 0.0;
  double dither_from_s = 0.0;
  double dither_to_s = 0.0;
  for (const sim::Segment& segment : plan.segments()) {
    if (segment.step_index != 2 || segment.kind != sim::SegmentKind::Hold) {
      continue;
    }
    if (judge_to_s == 0.0) {
      judge_to_s = segment.end_s;
      judge_from_s = segment.end_s - kJudgedHoldFraction * (segment.end_s - segment.start_s);
    } else if (segment.dither_hz > 0.0) {
      dither_from_s = segment.start_s;
      dither_to_s = segment.end_s;
    }
  }

  BranchStatistics branches;
  branches.threshold_n = 0.05 * options.push_force_n;
  branches.contact = contact;
  std::unique_ptr<io::CsvTelemetryLogger> logger;
  if (!options.log_path.empty()) {
    logger = std::make_unique<io::CsvTelemetryLogger>(
        options.log_path, rig.telemetry(),
        log_provenance(sim_options, model, rate_hz, nullptr, &sim_options.maneuver),
        [&branches](const control::TelemetrySample& sample) { branches(sample); });
  }

  WallExperimentResult result;
  result.device = model.name;
  result.method = rig.stability().method(1).name();
  result.grip = options.grip;
  result.rate_hz = rate_hz;
  result.stiffness_n_per_m = options.stiffness_n_per_m;
  result.damping_n_s_per_m = options.damping_n_s_per_m;

  const double period_s = rig.period_s();
  const auto cycles = static_cast<std::uint64_t>(std::llround(plan.duration_s() * rate_hz));
  const auto delay = static_cast<std::size_t>(caps.command_delay_cycles);
  std::array<Vec2, control::kCommandHistorySlots> history{};  // newest first
  std::vector<double> hold_positions;
  hold_positions.reserve(static_cast<std::size_t>((judge_to_s - judge_from_s) * rate_hz) + 2);
  double previous_command = 0.0;
  double max_step = 0.0;
  double dither_min_m = INFINITY;
  double dither_max_m = -INFINITY;
  double dither_energy_j = 0.0;
  rig.loop().enable(0.0);
  control::TelemetrySample sample{};
  bool stopped = false;
  for (std::uint64_t n = 0; n < cycles; ++n) {
    if (stop_requested(options.stop)) {
      stopped = true;
      break;
    }
    const double t = static_cast<double>(n) * period_s;
    rig.loop().tick(t);
    if (logger == nullptr) {
      while (rig.telemetry().try_pop(sample)) {
        branches(sample);
      }
    }
    // The drives hold the command written d cycles ago over this interval.
    const Vec2 command = rig.loop().counters().last_commanded_force_n;
    std::copy_backward(history.begin(), history.end() - 1, history.end());
    history[0] = command;
    const Vec2 before = rig.plant().truth().knob_position_m;
    rig.plant().advance(period_s);
    const Vec2 after = rig.plant().truth().knob_position_m;
    const double work = dot(history[delay], after - before);
    result.energy_generated_j += work;
    result.one_sample_work_j = std::max(result.one_sample_work_j, std::abs(work));
    result.max_force_n = std::max(result.max_force_n, std::abs(command.y));
    max_step = std::max(max_step, std::abs(command.y - previous_command));
    previous_command = command.y;
    result.max_penetration_m = std::max(result.max_penetration_m, after.y - kWallPositionM);
    if (t >= judge_from_s && t < judge_to_s) {
      hold_positions.push_back(after.y);
    }
    if (t >= dither_from_s && t < dither_to_s) {
      dither_min_m = std::min(dither_min_m, after.y);
      dither_max_m = std::max(dither_max_m, after.y);
      dither_energy_j += work;
    }
    if (rig.loop().fault() != control::FaultCause::None) {
      break;
    }
  }
  rig.loop().disable();
  if (stopped) {
    if (logger) {
      logger->discard();  // a run cut short leaves no log
    }
    throw Stopped();
  }
  if (logger && !logger->stop()) {
    throw InputError("--log", "could not write " + options.log_path);
  }
  result.fault = control::to_string(rig.loop().fault());
  // Back-and-forth motion over a stretch of the judged window: its range
  // less its net drift, so a slow creep (the knob settling deeper by
  // stick-slip) does not count as an oscillation.
  const auto span_counts = [&](std::size_t from, std::size_t to) {
    if (to <= from + 1) {
      return 0.0;
    }
    const auto [low, high] =
        std::minmax_element(hold_positions.begin() + from, hold_positions.begin() + to);
    const double drift = std::abs(hold_positions[to - 1] - hold_positions[from]);
    return (*high - *low - drift) / resolution_m;
  };
  const std::size_t count = hold_positions.size();
  result.hold_peak_to_peak_counts = span_counts(0, count);
  const double first_third = span_counts(0, count / 3);
  const double last_third = span_counts(count - count / 3, count);
  result.hold_final_peak_to_peak_counts = last_third;
  result.hold_decay_ratio = first_third > 0.0 ? last_third / first_third : 0.0;
  result.dither_peak_to_peak_counts =
      dither_max_m >= dither_min_m ? (dither_max_m - dither_min_m) / resolution_m : 0.0;
  result.dither_energy_generated_j = dither_energy_j;
  // Still hold: a stable contact comes to rest by the end of it (a lightly
  // damped grip rings for a while after the press first); a growing or
  // sustained oscillation (a limit cycle) does not.
  result.stability_threshold_counts =
      std::max(kStillHoldMinimumCounts, kStillHoldLimitM / resolution_m);
  result.stable = result.fault == "none" && options.contact_steps.empty() && count > 0 &&
                  last_third <= result.stability_threshold_counts;
  result.release_force_deficit = branches.release_rendered > 0.0
                                     ? branches.release_shortfall / branches.release_rendered
                                     : 0.0;
  result.press_force_change =
      branches.press_rendered > 0.0 ? branches.press_change / branches.press_rendered : 0.0;
  result.max_force_step_ratio = result.max_force_n > 0.0 ? max_step / result.max_force_n : 0.0;
  return result;
}

}  // namespace

WallExperimentResult run_wall_experiment(const WallExperimentOptions& options) {
  return run_wall(options, true, nullptr);
}

nlohmann::json to_json(const WallExperimentResult& r) {
  return {{"device", r.device},
          {"method", r.method},
          {"grip", r.grip},
          {"rate_hz", r.rate_hz},
          {"stiffness_n_per_m", r.stiffness_n_per_m},
          {"damping_n_s_per_m", r.damping_n_s_per_m},
          {"stable", r.stable},
          {"energy_generated_j", r.energy_generated_j},
          {"one_sample_work_j", r.one_sample_work_j},
          {"hold_peak_to_peak_counts", r.hold_peak_to_peak_counts},
          {"dither_peak_to_peak_counts", r.dither_peak_to_peak_counts},
          {"dither_energy_generated_j", r.dither_energy_generated_j},
          {"hold_final_peak_to_peak_counts", r.hold_final_peak_to_peak_counts},
          {"hold_decay_ratio", r.hold_decay_ratio},
          {"stability_threshold_counts", r.stability_threshold_counts},
          {"max_force_n", r.max_force_n},
          {"release_force_deficit", r.release_force_deficit},
          {"press_force_change", r.press_force_change},
          {"max_force_step_ratio", r.max_force_step_ratio},
          {"max_penetration_m", r.max_penetration_m},
          {"fault", r.fault}};
}

std::string identify_wall_adaptive_spec(const WallExperimentOptions& options) {
  // The reference contact: plain coupling at the device's Colgate stiffness,
  // which every grip holds still, without the dither.
  WallExperimentOptions reference = options;
  reference.method = "none";
  reference.log_path.clear();
  reference.stiffness_n_per_m = colgate_stiffness_n_per_m(options.device, options.rate_hz);
  std::vector<ContactSample> contact;
  contact.reserve(1 << 16);
  run_wall(reference, false, &contact);
  std::vector<double> position;
  std::vector<double> velocity;
  std::vector<double> force;
  for (const ContactSample& c : contact) {
    position.push_back(c.position_m);
    velocity.push_back(c.velocity_m_s);
    force.push_back(c.force_n);
  }
  const stability::DampingFit fit = stability::fit_damping(position, velocity, force);
  return fmt::format("adaptive:g0={}", std::max(0.0, fit.damping_n_s_per_m));
}

StiffnessSearch max_stable_wall_stiffness(const WallExperimentOptions& options, double low_n_per_m,
                                          double high_n_per_m, double relative_tolerance) {
  if (!(low_n_per_m > 0.0) || !(high_n_per_m > low_n_per_m) || !(relative_tolerance > 0.0)) {
    throw InputError("--stiffness", "expected 0 < low < high for the stiffness search");
  }
  StiffnessSearch search;
  const auto stable_at = [&](double k) {
    WallExperimentOptions o = options;
    o.stiffness_n_per_m = k;
    o.log_path.clear();
    ++search.runs;
    return run_wall_experiment(o).stable;
  };
  if (stable_at(high_n_per_m)) {
    search.max_stable_stiffness_n_per_m = high_n_per_m;
    search.bounded = false;
    return search;
  }
  double low = low_n_per_m;
  double high = high_n_per_m;
  while (high / low > 1.0 + relative_tolerance) {
    const double middle = std::sqrt(low * high);
    (stable_at(middle) ? low : high) = middle;
  }
  search.max_stable_stiffness_n_per_m = low;
  return search;
}

std::vector<GearDamping> identify_gear_damping(const SimulationOptions& options,
                                               const std::atomic<bool>* stop) {
  if (options.gearbox.empty()) {
    throw InputError("--gearbox", "expected a gearbox to identify its per-gear damping");
  }
  const sim::LeverModel model = io::load_device_preset(
      options.device.empty() ? std::string(io::kDefaultDevicePreset) : options.device);
  const gearbox::GearboxProfile profile = io::load_gearbox_profile(options.gearbox, "--gearbox");
  const double rate_hz = resolve_control_rate(model, options.rate_hz);
  const std::size_t gears = profile.gears.size();
  // Samples per gear, binned by direction of travel and position along the
  // gate (stability/damping_identification.hpp).
  stability::GearDampingRegression regression(gears);
  // The acceleration is the central difference of the velocity estimate over
  // +-kHalfSpan cycles, so each sample is binned kHalfSpan cycles late.
  constexpr std::size_t kHalfSpan = 2;
  struct Pending {
    bool usable{false};
    int gear{-1};
    double s_m{0.0};
    double v_m_s{0.0};
    double f_n{0.0};
  };
  // Three passes at different shift speeds (assumption: a driver's shifts
  // span about 0.3-0.6 m/s peak).
  for (const double speed_m_s : {0.3, 0.45, 0.6}) {
    SimulationOptions o = options;
    // The plain damping along the gate: no method on the engagement axis.
    // Across the gates the walls keep TDPA: the selection bias leans the
    // knob on them, and a plain sampled wall under a preload bounces (a
    // ball on a floor) and shakes the shift that is being measured.
    o.selection_stability = "tdpa";
    o.engagement_stability = "none";
    o.log_path.clear();
    sim::PlannerSettings planner{};
    planner.peak_speed_m_s = speed_m_s;
    SimulationRig rig(model, o, rate_hz, &profile, planner);
    const auto cycles = static_cast<std::uint64_t>(
        std::llround(rig.simulated_operator().plan().duration_s() * rate_hz));
    rig.loop().enable(0.0);
    control::TelemetrySample sample{};
    std::array<Pending, 2 * kHalfSpan + 1> window{};  // oldest first
    for (std::uint64_t n = 0; n < cycles; ++n) {
      throw_if_stopped(stop);
      rig.loop().tick(static_cast<double>(n) * rig.period_s());
      const int gear = rig.gearbox_renderer()->state().gear;
      // A knob on a gate's wall gets the slanted funnel's reaction along the
      // gate (more of it on a faster pass, which lags further sideways, and
      // the selection bias presses it there): not the profile's damping.
      const bool on_gate_wall = rig.gearbox_renderer()->state().gate_wall_contact;
      while (rig.telemetry().try_pop(sample)) {
        const double v = sample.knob_velocity_m_s.y;
        std::rotate(window.begin(), window.begin() + 1, window.end());
        // The operator's force on the knob, as the load cell reads it.
        window.back() = {gear >= 0 && static_cast<std::size_t>(gear) < gears && !on_gate_wall &&
                             (sample.flags & control::kFlagSensorValid) != 0,
                         gear, sample.knob_position_m.y, v, sample.sensor_force_n.y};
        const Pending& middle = window[kHalfSpan];
        if (!middle.usable || !window.front().usable || !window.back().usable) {
          continue;
        }
        const double a = (window.back().v_m_s - window.front().v_m_s) /
                         (2.0 * static_cast<double>(kHalfSpan) * rig.period_s());
        regression.add(static_cast<std::size_t>(middle.gear), middle.s_m, middle.v_m_s, a,
                       middle.f_n);
      }
      rig.plant().advance(rig.period_s());
    }
  }
  std::vector<GearDamping> out;
  for (std::size_t g = 0; g < gears; ++g) {
    const stability::GearDampingFit fit = regression.fit(g);
    GearDamping result;
    result.gear = profile.gears[g].name;
    result.index = static_cast<int>(g);
    result.damping_n_s_per_m = fit.damping_n_s_per_m;
    result.mass_kg = fit.mass_kg;
    result.r_squared = fit.r_squared;
    result.samples = fit.samples;
    result.profile_damping_n_s_per_m = profile.gears[g].damping_n_s_per_m;
    out.push_back(result);
  }
  return out;
}

std::string adaptive_spec(const std::vector<GearDamping>& gears) {
  std::string spec = "adaptive";
  char separator = ':';
  for (const GearDamping& g : gears) {
    spec += fmt::format("{}g{}={}", separator, g.index, std::max(0.0, g.damping_n_s_per_m));
    separator = ',';
  }
  return spec;
}

std::vector<CompareRow> run_comparison(const WallExperimentOptions& options,
                                       double fixed_damping_n_s_per_m) {
  std::vector<CompareRow> rows;
  const std::vector<std::pair<std::string, std::string>> methods = {
      {"virtual coupling", "none"},
      {"fixed damping", fmt::format("fixed:b={}", fixed_damping_n_s_per_m)},
      {"adaptive damping", identify_wall_adaptive_spec(options)},
      {"TDPA", "tdpa"},
      {"modified MBPA", "mmbpa"},
  };
  for (const auto& [label, spec] : methods) {
    WallExperimentOptions o = options;
    o.method = spec;
    rows.push_back({label, spec, run_wall_experiment(o)});
  }
  return rows;
}

}  // namespace gearshift::session
