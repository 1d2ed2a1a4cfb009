#include "gearshift/validation/replay.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "gearshift/control/telemetry.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/core/statistics.hpp"
#include "gearshift/core/stopped.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/session/simulation_session.hpp"

namespace gearshift::validation {

const sim::GripPreset& replay_grip() {
  static const sim::GripPreset grip{
      "replay", "stiff position servo replaying a recorded path (test robot with a knob load cell)",
      0.0,       // no attached mass: the load force is the force at the knob
      100000.0,  // 100 N/mm
      400.0,     // N s/m
      300.0};    // above the envelope's 150 N, so the envelope stays the limit
  return grip;
}

namespace {

std::string sample_where(const io::Recording& recording, std::size_t i) {
  if (i < recording.line_of_row.size()) {
    return recording.origin + ":" + std::to_string(recording.line_of_row[i]);
  }
  return recording.origin + ": sample " + std::to_string(i);
}

void check_options(const ReplayOptions& options) {
  const auto check = [](double value, double max, const char* what) {
    if (!std::isfinite(value) || value < 0.0 || value > max) {
      throw InputError(what, "expected a duration in [0, " + std::to_string(max) + "] s");
    }
  };
  check(options.path_smoothing_s, 0.1, "path_smoothing_s");
  check(options.force_smoothing_s, 0.1, "force_smoothing_s");
  check(options.preroll_s, 10.0, "preroll_s");
}

// Linear interpolation of per-cycle values at time t (times ascending).
template <typename T>
T interpolate(const std::vector<double>& times, const std::vector<T>& values, double t,
              std::size_t& cursor) {
  if (t <= times.front()) {
    return values.front();
  }
  if (t >= times.back()) {
    return values.back();
  }
  while (cursor + 1 < times.size() && times[cursor + 1] < t) {
    ++cursor;
  }
  const double span = times[cursor + 1] - times[cursor];
  const double a = span > 0.0 ? (t - times[cursor]) / span : 0.0;
  return values[cursor] * (1.0 - a) + values[cursor + 1] * a;
}

}  // namespace

ReplayPath make_replay_path(const io::Recording& recording, const ReplayOptions& options) {
  ReplayPath path;
  const std::size_t n = recording.size();
  path.time_s = recording.time_s;
  const SmoothedSignal x =
      smooth_local_quadratic(recording.time_s, recording.selection_m, options.path_smoothing_s);
  const SmoothedSignal y =
      smooth_local_quadratic(recording.time_s, recording.engagement_m, options.path_smoothing_s);
  const SmoothedSignal fx = smooth_local_quadratic(recording.time_s, recording.force_selection_n,
                                                   options.force_smoothing_s);
  const SmoothedSignal fy = smooth_local_quadratic(recording.time_s, recording.force_engagement_n,
                                                   options.force_smoothing_s);
  path.position_m.resize(n);
  path.velocity_m_s.resize(n);
  path.force_n.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    path.position_m[i] = {x.value[i], y.value[i]};
    path.velocity_m_s[i] = {x.derivative[i], y.derivative[i]};
    path.force_n[i] = options.force_feedforward ? Vec2{fx.value[i], fy.value[i]} : Vec2{};
  }
  return path;
}

sim::HandTarget RecordedPathFollower::target_at(double t_rec_s) const noexcept {
  const std::vector<double>& t = path_.time_s;
  if (t.empty()) {
    return {};
  }
  if (t_rec_s <= t.front()) {
    return {path_.position_m.front(), Vec2{}, path_.force_n.front()};
  }
  if (t_rec_s >= t.back()) {
    return {path_.position_m.back(), Vec2{}, path_.force_n.back()};
  }
  if (cursor_ + 1 >= t.size() || t[cursor_] > t_rec_s) {
    // Time went back (not in a normal run): find the segment again.
    const auto it = std::upper_bound(t.begin(), t.end(), t_rec_s);
    cursor_ = static_cast<std::size_t>(it - t.begin()) - 1;
  }
  while (cursor_ + 2 < t.size() && t[cursor_ + 1] <= t_rec_s) {
    ++cursor_;
  }
  const std::size_t i = cursor_;
  const double span = t[i + 1] - t[i];
  const double a = span > 0.0 ? (t_rec_s - t[i]) / span : 0.0;
  const auto mix = [a](Vec2 p, Vec2 q) { return p * (1.0 - a) + q * a; };
  return {mix(path_.position_m[i], path_.position_m[i + 1]),
          mix(path_.velocity_m_s[i], path_.velocity_m_s[i + 1]),
          mix(path_.force_n[i], path_.force_n[i + 1])};
}

Vec2 RecordedPathFollower::knob_force_n(const sim::KnobKinematics& knob) noexcept {
  return hand_.force_n(target_at(knob.time_s + time_offset_s_), knob.position_m, knob.velocity_m_s);
}

ReplayResult replay_recording(const gearbox::GearboxProfile& profile,
                              const io::Recording& recording, const ReplayOptions& options,
                              const ProgressCallback& progress, const std::atomic<bool>* stop) {
  recording.check();
  check_options(options);
  if (recording.size() < 2) {
    throw InputError(recording.origin, "expected at least two samples to replay");
  }
  const std::string device =
      options.device.empty() ? std::string(io::kDefaultDevicePreset) : options.device;
  const sim::LeverModel model = io::load_device_preset(device);
  const double rate_hz = session::resolve_control_rate(model, options.rate_hz);
  session::check_gearbox_fits_device(profile, model);
  const Vec2 extent = session::knob_reach_m(model);
  for (std::size_t i = 0; i < recording.size(); ++i) {
    if (std::abs(recording.selection_m[i]) > extent.x ||
        std::abs(recording.engagement_m[i]) > extent.y) {
      char text[160];
      std::snprintf(text, sizeof text,
                    "knob at (%.4f, %.4f) m lies outside the workspace of device '%s' "
                    "(|selection| <= %.4f m, |engagement| <= %.4f m)",
                    recording.selection_m[i], recording.engagement_m[i], model.name.c_str(),
                    extent.x, extent.y);
      throw InputError(sample_where(recording, i), text);
    }
  }

  session::SimulationOptions session{};
  session.device = device;
  session.rate_hz = rate_hz;
  session.seed = options.seed;
  session.stability = options.stability;
  session.ripple_compensation = options.ripple_compensation;
  session.estimator = options.estimator;
  // The rig's own operator is built but never attached: the replay grip
  // replaces it as the knob's load.
  session.maneuver = {"hold:0.1"};
  session::SimulationRig rig(model, session, rate_hz, &profile);

  const sim::GripPreset grip = options.grip.value_or(replay_grip());
  const ReplayPath path = make_replay_path(recording, options);
  const double t0 = recording.time_s.front();
  const double offset_s = t0 - options.preroll_s;  // recording time = plant time + offset
  RecordedPathFollower follower(grip, path, offset_s);
  rig.plant().attach_load(&follower);
  // Start at rest at the recording's first (smoothed) point.
  const Vec2 start_m = path.position_m.front();
  rig.plant().set_state(rig.plant().kinematics().joint_angles_from_knob(start_m), Vec2{});
  rig.gearbox_renderer()->reset(start_m);

  const double period_s = rig.period_s();
  const double span_s = recording.time_s.back() - t0 + options.preroll_s;
  const auto cycles = static_cast<std::uint64_t>(std::ceil(span_s / period_s)) + 1;
  std::vector<double> cycle_time_s;
  std::vector<Vec2> cycle_position_m;
  std::vector<Vec2> cycle_force_n;
  cycle_time_s.reserve(cycles + 1);
  cycle_position_m.reserve(cycles + 1);
  cycle_force_n.reserve(cycles + 1);
  cycle_time_s.push_back(offset_s + rig.plant().time_s());
  cycle_position_m.push_back(rig.plant().truth().knob_position_m);
  cycle_force_n.push_back(rig.plant().truth().load_force_n);

  ReplayResult result;
  result.device = model.name;
  result.stability = rig.stability().name();
  result.grip = grip.name;
  result.control_rate_hz = rate_hz;
  result.seed = options.seed;
  int last_engaged = gearbox::kNoGear;
  control::TelemetrySample discard{};
  rig.loop().enable(0.0);
  const std::uint64_t progress_step = std::max<std::uint64_t>(1, cycles / 100);
  for (std::uint64_t k = 0; k < cycles; ++k) {
    throw_if_stopped(stop);
    if (progress && k % progress_step == 0) {
      progress(static_cast<double>(k) / static_cast<double>(cycles), "replaying");
    }
    rig.cycle(static_cast<double>(k) * period_s);
    // Nobody logs: keep the ring empty so the tick never counts drops.
    while (rig.telemetry().try_pop(discard)) {
    }
    const sim::PlantTruth& truth = rig.plant().truth();
    cycle_time_s.push_back(offset_s + truth.time_s);
    cycle_position_m.push_back(truth.knob_position_m);
    cycle_force_n.push_back(truth.load_force_n);
    const int engaged = rig.gearbox_renderer()->state().engaged_gear;
    if (engaged != gearbox::kNoGear && engaged != last_engaged) {
      result.gears_reached.push_back(profile.gears[static_cast<std::size_t>(engaged)].name);
    }
    last_engaged = engaged;
  }
  rig.loop().disable();
  result.fault = control::to_string(rig.loop().fault());
  result.violations = rig.gearbox_renderer()->violations();

  io::Recording& out = result.rendered;
  out.origin = recording.origin + " (rendered on " + profile.name + ")";
  out.metadata = recording.metadata;
  out.add_meta("replay", "profile " + profile.name + " on device " + model.name + ", stability " +
                             result.stability + ", grip " + grip.name + ", seed " +
                             std::to_string(options.seed));
  std::size_t cursor = 0;
  double sum_sq = 0.0;
  for (std::size_t i = 0; i < recording.size(); ++i) {
    const double t = recording.time_s[i];
    const Vec2 p = interpolate(cycle_time_s, cycle_position_m, t, cursor);
    std::size_t force_cursor = cursor;
    const Vec2 f = interpolate(cycle_time_s, cycle_force_n, t, force_cursor);
    out.push_back(t, p.x, p.y, f.x, f.y);
    const double error = norm(p - path.position_m[i]);
    sum_sq += error * error;
    result.max_tracking_error_m = std::max(result.max_tracking_error_m, error);
  }
  result.rms_tracking_error_m = std::sqrt(sum_sq / static_cast<double>(recording.size()));
  return result;
}

// ---------------------------------------------------------------------------
// Comparison

namespace {

// A group's RMS from its sum of squared errors over `samples`: raw, and with
// `noise_sq` (what the recorded noise alone puts into that sum) removed.
ForceError force_error(std::size_t samples, double sum_sq, double noise_sq, double peak_n) {
  ForceError e;
  e.samples = samples;
  if (samples == 0) {
    return e;
  }
  const auto n = static_cast<double>(samples);
  e.raw_rms_n = std::sqrt(sum_sq / n);
  e.rms_n = std::sqrt(std::max(0.0, (sum_sq - noise_sq) / n));
  e.rms_percent = peak_n > 0.0 ? 100.0 * e.rms_n / peak_n : 0.0;
  return e;
}

// Accumulates squared errors of one group.
struct ErrorSum {
  std::size_t samples{0};
  double sum_sq{0.0};
  void add(double error) {
    ++samples;
    sum_sq += error * error;
  }
  ForceError finish(double noise_n, double peak_n) const {
    return force_error(samples, sum_sq, static_cast<double>(samples) * noise_n * noise_n, peak_n);
  }
};

// The error's mean per bin of the travel (kTravelBinM) for one phase and
// stroke: the difference of the two force-travel characteristics along the
// recorded path. The RMS over the bins is weighted by their samples, so it is
// the sample RMS without the part of the error that averages out at a given
// position (sensor noise, jitter of a stuck knob on a stiff grip); the
// recorded noise left in a bin's mean (sigma^2 / n, so sigma^2 once per bin
// in the weighted sum) is removed bin by bin.
struct TravelSum {
  struct Bin {
    double sum{0.0};
    std::size_t samples{0};
  };
  std::map<long, Bin> bins;
  void add(double position_m, double error) {
    Bin& bin = bins[std::lround(std::floor(position_m / kTravelBinM))];
    bin.sum += error;
    ++bin.samples;
  }
  // What force_error needs, summable over groups whose bins are disjoint.
  struct Totals {
    std::size_t samples{0};
    std::size_t bins{0};
    double weighted_sq{0.0};  // sum over the bins of samples * mean^2
    Totals& operator+=(const Totals& other) {
      samples += other.samples;
      bins += other.bins;
      weighted_sq += other.weighted_sq;
      return *this;
    }
    ForceError finish(double noise_n, double peak_n) const {
      return force_error(samples, weighted_sq, static_cast<double>(bins) * noise_n * noise_n,
                         peak_n);
    }
  };
  Totals totals() const {
    Totals t;
    for (const auto& [index, bin] : bins) {
      t.samples += bin.samples;
      ++t.bins;
      t.weighted_sq += bin.sum * bin.sum / static_cast<double>(bin.samples);
    }
    return t;
  }
};

// Residual sum of squares of the least-squares line of f on s over
// [begin, end): all of f's variation when s does not move.
double line_residual_sq(const std::vector<double>& s, const std::vector<double>& f,
                        std::size_t begin, std::size_t end) {
  const auto [ss, ff, sf] = centred_sums(s, f, begin, end);
  // Below a nanometre of spread the slope is not determined.
  const auto n = static_cast<double>(end - begin);
  return ss > n * 1e-18 ? std::max(0.0, ff - sf * sf / ss) : ff;
}

// Accumulates the standstill runs of one gear (kStandstillRangeM).
struct StandstillSum {
  std::size_t samples{0};  // inside runs
  double residual_sq{0.0};
  ForceError finish(std::size_t gear_samples, double noise_n, double peak_n) const {
    return force_error(gear_samples, residual_sq, static_cast<double>(samples) * noise_n * noise_n,
                       peak_n);
  }
};

StandstillSum standstill_of_gear(int gear, const Segmentation& segmentation,
                                 const io::Recording& recorded,
                                 const std::vector<double>& smooth_selection_m,
                                 const std::vector<double>& smooth_engagement_m) {
  StandstillSum sum;
  const std::vector<SampleLabel>& labels = segmentation.labels;
  const std::size_t n = labels.size();
  std::size_t begin = 0;
  while (begin < n) {
    if (labels[begin].gear != gear) {
      ++begin;
      continue;
    }
    double x_lo = smooth_selection_m[begin];
    double x_hi = x_lo;
    double y_lo = smooth_engagement_m[begin];
    double y_hi = y_lo;
    std::size_t end = begin + 1;
    for (; end < n && labels[end].gear == gear; ++end) {
      const double x = smooth_selection_m[end];
      const double y = smooth_engagement_m[end];
      if (std::max(x_hi, x) - std::min(x_lo, x) > kStandstillRangeM ||
          std::max(y_hi, y) - std::min(y_lo, y) > kStandstillRangeM) {
        break;
      }
      x_lo = std::min(x_lo, x);
      x_hi = std::max(x_hi, x);
      y_lo = std::min(y_lo, y);
      y_hi = std::max(y_hi, y);
    }
    if (recorded.time_s[end - 1] - recorded.time_s[begin] >= kStandstillMinS) {
      sum.samples += end - begin;
      sum.residual_sq +=
          line_residual_sq(smooth_engagement_m, recorded.force_engagement_n, begin, end);
    }
    begin = end;
  }
  return sum;
}

void check_same_time_base(const io::Recording& recorded, const io::Recording& rendered) {
  if (rendered.size() != recorded.size()) {
    throw InputError(rendered.origin, "expected " + std::to_string(recorded.size()) +
                                          " samples at the recording's times, got " +
                                          std::to_string(rendered.size()));
  }
  for (std::size_t i = 0; i < recorded.size(); ++i) {
    if (std::abs(rendered.time_s[i] - recorded.time_s[i]) > 1e-9) {
      throw InputError(sample_where(rendered, i), "expected the recording's sample time " +
                                                      std::to_string(recorded.time_s[i]) +
                                                      " s, got " +
                                                      std::to_string(rendered.time_s[i]) + " s");
    }
  }
}

}  // namespace

ValidationReport compare_recordings(const gearbox::GearboxProfile& profile,
                                    const io::Recording& recorded, const io::Recording& rendered) {
  recorded.check();
  rendered.check();
  check_same_time_base(recorded, rendered);
  ValidationReport report;
  report.profile = profile.name;
  report.recording = recorded.origin;
  report.samples = recorded.size();
  const std::size_t n = recorded.size();
  report.force_noise_n = {noise_standard_deviation(recorded.force_selection_n),
                          noise_standard_deviation(recorded.force_engagement_n)};
  const Segmentation segmentation = segment_recording(recorded, profile);
  const ShiftQuality recorded_quality = compute_shift_quality(recorded, profile, segmentation);
  const ShiftQuality rendered_quality = compute_shift_quality(rendered, profile);
  const std::vector<double> smooth_engagement_force =
      smooth_local_quadratic(recorded.time_s, recorded.force_engagement_n, kPeakSmoothingS).value;
  const std::vector<double> smooth_selection_force =
      smooth_local_quadratic(recorded.time_s, recorded.force_selection_n, kPeakSmoothingS).value;
  const SmoothedSignal smooth_selection =
      smooth_local_quadratic(recorded.time_s, recorded.selection_m, kPeakSmoothingS);
  const std::vector<double> still_selection =
      smooth_local_quadratic(recorded.time_s, recorded.selection_m, kStandstillSmoothingS).value;
  const std::vector<double> still_engagement =
      smooth_local_quadratic(recorded.time_s, recorded.engagement_m, kStandstillSmoothingS).value;

  const double noise_y = report.force_noise_n[1];
  for (std::size_t g = 0; g < profile.gears.size(); ++g) {
    GearComparison gear;
    gear.gear = profile.gears[g].name;
    ErrorSum all;
    ErrorSum across;
    std::array<std::array<ErrorSum, 2>, kPhaseCount> phases{};
    std::array<std::array<TravelSum, 2>, kPhaseCount> travel{};
    for (std::size_t k = 0; k < n; ++k) {
      const SampleLabel& label = segmentation.labels[k];
      if (label.gear != static_cast<int>(g)) {
        continue;
      }
      const double error = rendered.force_engagement_n[k] - recorded.force_engagement_n[k];
      all.add(error);
      across.add(rendered.force_selection_n[k] - recorded.force_selection_n[k]);
      const std::size_t stroke = label.stroke == Stroke::Push ? 0 : 1;
      phases[static_cast<std::size_t>(label.phase)][stroke].add(error);
      travel[static_cast<std::size_t>(label.phase)][stroke].add(label.s_m, error);
      gear.peak_force_n = std::max(gear.peak_force_n, std::abs(smooth_engagement_force[k]));
    }
    if (all.samples == 0) {
      continue;
    }
    for (const Engagement& e : segmentation.engagements) {
      gear.engagements += e.gear == g ? 1 : 0;
    }
    gear.error = all.finish(noise_y, gear.peak_force_n);
    gear.across_gate = across.finish(report.force_noise_n[0], gear.peak_force_n);
    TravelSum::Totals whole_travel;
    for (std::size_t stroke = 0; stroke < 2; ++stroke) {
      TravelSum::Totals branch_travel;
      for (std::size_t p = 0; p < kPhaseCount; ++p) {
        if (phases[p][stroke].samples == 0) {
          continue;
        }
        const TravelSum::Totals phase_travel = travel[p][stroke].totals();
        whole_travel += phase_travel;
        branch_travel += phase_travel;
        gear.phases.push_back({static_cast<Phase>(p), stroke == 0 ? Stroke::Push : Stroke::Pull,
                               phases[p][stroke].finish(noise_y, gear.peak_force_n),
                               phase_travel.finish(noise_y, gear.peak_force_n)});
      }
      gear.branch_travel_error[stroke] = branch_travel.finish(noise_y, gear.peak_force_n);
    }
    gear.travel_error = whole_travel.finish(noise_y, gear.peak_force_n);
    gear.standstill = standstill_of_gear(static_cast<int>(g), segmentation, recorded,
                                         still_selection, still_engagement)
                          .finish(all.samples, noise_y, gear.peak_force_n);
    const auto metrics_of = [&](const ShiftQuality& quality) {
      for (const GearMetrics& m : quality.gears) {
        if (m.gear == gear.gear) {
          return m;
        }
      }
      GearMetrics none;
      none.gear = gear.gear;
      return none;
    };
    gear.recorded = metrics_of(recorded_quality);
    gear.rendered = metrics_of(rendered_quality);
    gear.metrics = compare_metrics(gear.recorded, gear.rendered);
    for (std::size_t stroke = 0; stroke < 2; ++stroke) {
      const ForceError& branch = gear.branch_travel_error[stroke];
      if (branch.samples > 0 &&
          branch.rms_percent > report.worst_branch_travel_percent.value_or(-1.0)) {
        report.worst_branch_travel_percent = branch.rms_percent;
        report.worst_branch = "gear " + gear.gear + (stroke == 0 ? " push" : " pull");
      }
    }
    for (const MetricComparison& m : gear.metrics) {
      if (!m.error_percent) {
        continue;
      }
      ++report.metrics_compared;
      report.metrics_within_threshold += *m.error_percent <= kDiscriminationThresholdPercent;
      if (*m.error_percent > report.worst_metric_percent.value_or(-1.0)) {
        report.worst_metric_percent = m.error_percent;
        report.worst_metric = "gear " + gear.gear + " " + m.name;
      }
    }
    report.worst_rms_percent =
        std::max(report.worst_rms_percent.value_or(0.0), gear.error.rms_percent);
    report.worst_travel_rms_percent =
        std::max(report.worst_travel_rms_percent.value_or(0.0), gear.travel_error.rms_percent);
    report.gears.push_back(std::move(gear));
  }

  ErrorSum lane;
  std::array<TravelSum, 2> lane_travel{};  // toward +selection, toward -selection
  const double lane_m = profile.grid.neutral_lane_half_width_m;
  for (std::size_t k = 0; k < n; ++k) {
    if (segmentation.labels[k].gear >= 0 || std::abs(recorded.engagement_m[k]) >= lane_m) {
      continue;
    }
    const double error = rendered.force_selection_n[k] - recorded.force_selection_n[k];
    lane.add(error);
    // Along selection; the direction of travel stands for the stroke.
    lane_travel[smooth_selection.derivative[k] >= 0.0 ? 0 : 1].add(smooth_selection.value[k],
                                                                   error);
    report.crossgate.peak_force_n =
        std::max(report.crossgate.peak_force_n, std::abs(smooth_selection_force[k]));
  }
  report.crossgate.error = lane.finish(report.force_noise_n[0], report.crossgate.peak_force_n);
  TravelSum::Totals lane_totals = lane_travel[0].totals();
  lane_totals += lane_travel[1].totals();
  report.crossgate.travel_error =
      lane_totals.finish(report.force_noise_n[0], report.crossgate.peak_force_n);
  report.crossgate.recorded = recorded_quality.crossgate;
  report.crossgate.rendered = rendered_quality.crossgate;
  return report;
}

std::string another_gearbox_warning(const ValidationReport& report) {
  std::vector<std::string> far;
  bool beyond_its_peak = false;
  for (const GearComparison& g : report.gears) {
    const double percent = g.travel_error.rms_percent;
    if (percent > kOtherGearboxTravelPercent) {
      far.push_back(fmt::format("{} {:.0f} %", g.gear, percent));
      beyond_its_peak = beyond_its_peak || percent > kOtherGearTravelPercent;
    }
  }
  if (!beyond_its_peak && (far.empty() || 2 * far.size() < report.gears.size())) {
    return {};
  }
  return fmt::format(
      "{}: the recording looks like another gearbox than {}: along the travel, gear{} {} of "
      "{} recorded (a recording of the profile's own gearbox stays well under {:.0f} % of each "
      "gear's peak force)",
      report.recording, report.profile, far.size() > 1 ? "s" : "", fmt::join(far, ", "),
      report.gears.size(), kOtherGearboxTravelPercent);
}

Validation validate_profile(const gearbox::GearboxProfile& profile, const io::Recording& recording,
                            const ReplayOptions& options, const ProgressCallback& progress,
                            const std::atomic<bool>* stop) {
  Validation v;
  v.replay = replay_recording(profile, recording, options, progress, stop);
  throw_if_stopped(stop);
  v.report = compare_recordings(profile, recording, v.replay.rendered);
  return v;
}

namespace {

nlohmann::json optional_json(const std::optional<double>& value) {
  return value ? nlohmann::json(*value) : nlohmann::json(nullptr);
}

nlohmann::json error_json(const ForceError& e) {
  return {{"samples", e.samples},
          {"rms_n", e.rms_n},
          {"raw_rms_n", e.raw_rms_n},
          {"rms_percent", e.rms_percent}};
}

}  // namespace

std::vector<MetricComparison> compare_metrics(const GearMetrics& a, const GearMetrics& b) {
  std::vector<MetricComparison> out;
  const auto add = [&out](const char* key, const char* name, const std::optional<double>& recorded,
                          const std::optional<double>& rendered) {
    MetricComparison m{key, name, recorded, rendered, std::nullopt};
    if (recorded && rendered && std::abs(*recorded) > 1e-12) {
      m.error_percent = 100.0 * std::abs(*rendered - *recorded) / std::abs(*recorded);
    }
    out.push_back(std::move(m));
  };
  add("sync_peak_n", "sync peak [N]", a.sync_peak_n, b.sync_peak_n);
  add("sync_impulse_n_s", "sync impulse [N s]", a.sync_impulse_n_s, b.sync_impulse_n_s);
  add("second_bump_peak_n", "second bump [N]", a.second_bump_peak_n, b.second_bump_peak_n);
  add("second_bump_ratio", "second bump / sync peak", a.second_bump_ratio, b.second_bump_ratio);
  add("effort_j", "effort, push [J]", a.effort_j, b.effort_j);
  add("neutral_detent_peak_n", "neutral detent peak [N]", a.neutral_detent_peak_n,
      b.neutral_detent_peak_n);
  add("in_gear_detent_peak_n", "in-gear detent (pull) [N]", a.in_gear_detent_peak_n,
      b.in_gear_detent_peak_n);
  add("hysteresis_n", "hysteresis, free travel [N]", a.hysteresis_n, b.hysteresis_n);
  add("free_play_m", "free play in gear [mm]", a.free_play_m, b.free_play_m);
  return out;
}

nlohmann::json to_json(const GearMetrics& m) {
  return {{"engagements", m.engagements},
          {"sync_peak_n", optional_json(m.sync_peak_n)},
          {"sync_impulse_n_s", optional_json(m.sync_impulse_n_s)},
          {"second_bump_peak_n", optional_json(m.second_bump_peak_n)},
          {"second_bump_ratio", optional_json(m.second_bump_ratio)},
          {"effort_j", optional_json(m.effort_j)},
          {"neutral_detent_peak_n", optional_json(m.neutral_detent_peak_n)},
          {"in_gear_detent_peak_n", optional_json(m.in_gear_detent_peak_n)},
          {"hysteresis_n", optional_json(m.hysteresis_n)},
          {"free_play_m", optional_json(m.free_play_m)}};
}

nlohmann::json to_json(const CrossgateMetrics& m) {
  return {{"samples", m.samples},
          {"peak_toward_positive_n", optional_json(m.peak_toward_positive_n)},
          {"peak_toward_negative_n", optional_json(m.peak_toward_negative_n)}};
}

nlohmann::json to_json(const ValidationReport& r) {
  using nlohmann::json;
  json gears = json::array();
  for (const GearComparison& g : r.gears) {
    json metric_errors = json::object();
    for (const MetricComparison& m : g.metrics) {
      metric_errors[m.key] = optional_json(m.error_percent);
    }
    json phases = json::array();
    for (const PhaseComparison& p : g.phases) {
      json entry = error_json(p.error);
      entry["phase"] = to_string(p.phase);
      entry["stroke"] = to_string(p.stroke);
      entry["travel"] = error_json(p.travel_error);
      phases.push_back(std::move(entry));
    }
    gears.push_back(
        {{"gear", g.gear},
         {"engagements", g.engagements},
         {"samples", g.error.samples},
         {"peak_force_n", g.peak_force_n},
         {"rms_n", g.error.rms_n},
         {"raw_rms_n", g.error.raw_rms_n},
         {"rms_percent", g.error.rms_percent},
         {"travel", error_json(g.travel_error)},
         {"standstill", error_json(g.standstill)},
         {"across_gate", error_json(g.across_gate)},
         {"branches",
          {{"push", error_json(g.branch_travel_error[0])},
           {"pull", error_json(g.branch_travel_error[1])}}},
         {"phases", phases},
         {"metrics", {{"recorded", to_json(g.recorded)}, {"rendered", to_json(g.rendered)}}},
         {"metric_errors_percent", metric_errors}});
  }
  json crossgate = error_json(r.crossgate.error);
  crossgate["peak_force_n"] = r.crossgate.peak_force_n;
  crossgate["travel"] = error_json(r.crossgate.travel_error);
  crossgate["metrics"] = {{"recorded", to_json(r.crossgate.recorded)},
                          {"rendered", to_json(r.crossgate.rendered)}};
  return {
      {"profile", r.profile},
      {"recording", r.recording},
      {"samples", r.samples},
      {"force_noise_n", {{"selection", r.force_noise_n[0]}, {"engagement", r.force_noise_n[1]}}},
      {"gears", gears},
      {"crossgate", crossgate},
      {"worst_rms_percent", optional_json(r.worst_rms_percent)},
      {"worst_travel_rms_percent", optional_json(r.worst_travel_rms_percent)},
      {"discrimination_threshold_percent", kDiscriminationThresholdPercent},
      {"worst_branch_travel_percent", optional_json(r.worst_branch_travel_percent)},
      {"worst_branch", r.worst_branch},
      {"worst_metric_percent", optional_json(r.worst_metric_percent)},
      {"worst_metric", r.worst_metric},
      {"metrics_compared", r.metrics_compared},
      {"metrics_within_threshold", r.metrics_within_threshold}};
}

nlohmann::json to_json(const ReplayResult& replay) {
  return {{"device", replay.device},
          {"control_rate_hz", replay.control_rate_hz},
          {"stability", replay.stability},
          {"grip", replay.grip},
          {"seed", replay.seed},
          {"fault", replay.fault},
          {"violations", replay.violations.total()},
          {"gears_reached", replay.gears_reached},
          {"rms_tracking_error_m", replay.rms_tracking_error_m},
          {"max_tracking_error_m", replay.max_tracking_error_m}};
}

nlohmann::json to_json(const Validation& validation) {
  nlohmann::json out = to_json(validation.report);
  out["replay"] = to_json(validation.replay);
  return out;
}

std::vector<std::string> validation_warnings(const Validation& validation,
                                             const gearbox::GearboxProfile& profile) {
  std::vector<std::string> warnings;
  if (validation.replay.fault != "none") {
    warnings.push_back(
        fmt::format("the replay ended in a latched fault ({})", validation.replay.fault));
  }
  if (std::string other = another_gearbox_warning(validation.report); !other.empty()) {
    warnings.push_back(std::move(other));
  }
  if (!validation.report.worst_rms_percent) {
    warnings.push_back(fmt::format(
        "{}: no engagement of any gear of {} found (the knob never left the neutral lane in a "
        "plane with a gear)",
        validation.report.recording, profile.name));
  }
  return warnings;
}

}  // namespace gearshift::validation
