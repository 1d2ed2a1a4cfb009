#include "gearshift/report/report_data.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <ctime>
#include <map>
#include <utility>

#include <fmt/format.h>

#include "gearshift/control/fault.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/gearbox/state_machines.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/io/gearbox_writer.hpp"
#include "gearshift/session/simulation_session.hpp"
#include "gearshift/session/stability_experiments.hpp"
#include "gearshift/stability/method_factory.hpp"
#include "gearshift/stability/port_energy.hpp"
#include "gearshift/validation/replay.hpp"
#include "gearshift/validation/shift_quality.hpp"

namespace gearshift::report {
namespace {

using nlohmann::json;

// The series are rounded before they go into the JSON (the figures need no
// more, and the file stays a few MB for a 90 s recording): positions to
// 0.1 um, forces to 0.1 mN, times to 1 us. Each scale is an integer power of
// ten, so round(v * scale) / scale is the double nearest the short decimal
// and prints short.
constexpr double kPositionScale = 1e7;
constexpr double kForceScale = 1e4;
constexpr double kTimeScale = 1e6;
// At most this many points per time series and per knob path (min/max
// envelope decimation keeps the peaks), and per source in the per-gear
// force figures (stride decimation).
constexpr std::size_t kMaxSeriesPoints = 20000;
constexpr std::size_t kMaxGearPoints = 60000;
// Profile curves are drawn through their knots and this many evenly spaced
// points (a monotone cubic curve is not straight between knots).
constexpr int kCurveSamples = 400;
// The port-energy boundary of the Z-width figure: smooth sinusoids up to
// this fraction of Nyquist (as `gearshift stability zwidth`'s default band),
// bisected to this relative tolerance.
constexpr double kPortEnergyBand = 0.1;
constexpr double kPortEnergyTolerance = 1e-4;

double rounded(double value, double scale) { return std::round(value * scale) / scale; }

json rounded_array(const std::vector<double>& values, double scale,
                   const std::vector<std::size_t>* indices = nullptr) {
  json out = json::array();
  if (indices == nullptr) {
    for (const double v : values) {
      out.push_back(rounded(v, scale));
    }
  } else {
    for (const std::size_t k : *indices) {
      out.push_back(rounded(values[k], scale));
    }
  }
  return out;
}

std::string utc_now() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  return fmt::format("{:04}-{:02}-{:02}T{:02}:{:02}:{:02}Z", utc.tm_year + 1900, utc.tm_mon + 1,
                     utc.tm_mday, utc.tm_hour, utc.tm_min, utc.tm_sec);
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Indices that keep, per bucket of consecutive samples, the smallest and the
// largest value of every column, in time order: a decimated plot still shows
// every peak. All indices if n <= max_points.
std::vector<std::size_t> envelope_indices(std::size_t n,
                                          const std::vector<const std::vector<double>*>& columns,
                                          std::size_t max_points) {
  std::vector<std::size_t> out;
  if (n <= max_points || columns.empty()) {
    out.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      out[k] = k;
    }
    return out;
  }
  const std::size_t buckets = std::max<std::size_t>(1, max_points / (2 * columns.size()));
  const std::size_t bucket_size = (n + buckets - 1) / buckets;
  std::vector<std::size_t> bucket;
  for (std::size_t begin = 0; begin < n; begin += bucket_size) {
    const std::size_t end = std::min(n, begin + bucket_size);
    bucket.clear();
    bucket.push_back(begin);
    bucket.push_back(end - 1);
    for (const std::vector<double>* column : columns) {
      const auto first = column->begin() + static_cast<std::ptrdiff_t>(begin);
      const auto last = column->begin() + static_cast<std::ptrdiff_t>(end);
      const auto [low, high] = std::minmax_element(first, last);
      bucket.push_back(static_cast<std::size_t>(low - column->begin()));
      bucket.push_back(static_cast<std::size_t>(high - column->begin()));
    }
    std::sort(bucket.begin(), bucket.end());
    bucket.erase(std::unique(bucket.begin(), bucket.end()), bucket.end());
    out.insert(out.end(), bucket.begin(), bucket.end());
  }
  return out;
}

std::vector<std::size_t> stride_indices(std::size_t n, std::size_t max_points) {
  const std::size_t stride = n <= max_points ? 1 : (n + max_points - 1) / max_points;
  std::vector<std::size_t> out;
  out.reserve(n / stride + 1);
  for (std::size_t k = 0; k < n; k += stride) {
    out.push_back(k);
  }
  if (n > 0 && out.back() != n - 1) {
    out.push_back(n - 1);
  }
  return out;
}

gearbox::GearboxProfile load_profile_named(const std::string& name) {
  try {
    return io::load_gearbox_profile(name);
  } catch (const InputError&) {
    // Recordings write the box's display name ("C635"); the embedded
    // profiles are lower case.
    std::string lower = name;
    std::transform(lower.begin(), lower.end(), lower.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (lower == name) {
      throw;
    }
    return io::load_gearbox_profile(lower);
  }
}

json curve_json(const gearbox::Curve& curve, double s_max_m) {
  std::vector<double> s = curve.x();
  const double from = 0.0;
  const double to = std::max(s_max_m, curve.max_x());
  for (int i = 0; i <= kCurveSamples; ++i) {
    s.push_back(from + (to - from) * i / kCurveSamples);
  }
  std::sort(s.begin(), s.end());
  s.erase(std::unique(s.begin(), s.end()), s.end());
  std::vector<double> force;
  force.reserve(s.size());
  for (const double x : s) {
    force.push_back(curve(x));
  }
  return {{"s_m", rounded_array(s, kPositionScale)},
          {"force_n", rounded_array(force, kForceScale)}};
}

// One source's strokes of one gear: the samples of each engagement from its
// start to the deepest point (push) and from there back (pull), sharing the
// deepest sample so that the two lines meet. s and F along the gear.
struct GearStrokes {
  json strokes = json::array();
  CurveSamples push;
  CurveSamples pull;
  int engagements{0};
};

GearStrokes gear_strokes(const io::Recording& recording,
                         const validation::Segmentation& segmentation, std::size_t gear_index,
                         int direction) {
  GearStrokes out;
  std::size_t total = 0;
  for (const validation::Engagement& e : segmentation.engagements) {
    if (e.gear == gear_index) {
      total += e.end - e.begin + 1;
    }
  }
  const std::size_t stride =
      total <= kMaxGearPoints ? 1 : (total + kMaxGearPoints - 1) / kMaxGearPoints;
  int index = 0;
  for (const validation::Engagement& e : segmentation.engagements) {
    if (e.gear != gear_index) {
      continue;
    }
    ++out.engagements;
    const auto add_stroke = [&](const char* stroke, std::size_t begin, std::size_t end,
                                CurveSamples& all) {
      std::vector<double> s;
      std::vector<double> force;
      for (std::size_t k = begin; k < end; k += stride) {
        s.push_back(direction * recording.engagement_m[k]);
        force.push_back(direction * recording.force_engagement_n[k]);
      }
      if (end > begin && (end - 1 - begin) % stride != 0) {
        s.push_back(direction * recording.engagement_m[end - 1]);
        force.push_back(direction * recording.force_engagement_n[end - 1]);
      }
      all.s_m.insert(all.s_m.end(), s.begin(), s.end());
      all.force_n.insert(all.force_n.end(), force.begin(), force.end());
      out.strokes.push_back({{"engagement", index},
                             {"stroke", stroke},
                             {"time_s", recording.time_s[begin]},
                             {"s_m", rounded_array(s, kPositionScale)},
                             {"force_n", rounded_array(force, kForceScale)}});
    };
    add_stroke("push", e.begin, std::min(e.deepest + 1, e.end), out.push);
    add_stroke("pull", e.deepest, e.end, out.pull);
    ++index;
  }
  return out;
}

const validation::GearMetrics* find_metrics(const validation::ShiftQuality& quality,
                                            const std::string& gear) {
  for (const validation::GearMetrics& m : quality.gears) {
    if (m.gear == gear) {
      return &m;
    }
  }
  return nullptr;
}

json difference_json(const CurveDifference& d) {
  return {{"bins", d.bins},
          {"rms_n", d.rms_n},
          {"peak_n", d.peak_n},
          {"percent_of_peak", d.peak_n > 0.0 ? json(100.0 * d.rms_n / d.peak_n) : json(nullptr)}};
}

json windows_json(const gearbox::GearProfile& gear, const gearbox::VirtualGrid& grid) {
  const validation::PhaseWindows w = validation::phase_windows(gear, grid);
  return {{"lane_m", w.lane_m},
          {"sync_from_m", w.sync_from_m},
          {"sync_to_m", w.sync_to_m},
          {"sync_window_from_m", w.sync_window_from_m},
          {"sync_window_to_m", w.sync_window_to_m},
          {"second_bump_m", w.has_second_bump ? json(w.second_bump_m) : json(nullptr)},
          {"engage_threshold_m", gear.engage_threshold_m},
          {"disengage_threshold_m", gear.disengage_threshold_m},
          {"engaged_m", gear.engaged_m},
          {"end_stop_m", gear.end_stop_m}};
}

json path_json(const std::vector<double>& selection_m, const std::vector<double>& engagement_m) {
  const std::vector<std::size_t> indices = stride_indices(selection_m.size(), kMaxSeriesPoints);
  return {{"selection_m", rounded_array(selection_m, kPositionScale, &indices)},
          {"engagement_m", rounded_array(engagement_m, kPositionScale, &indices)},
          {"points", indices.size()},
          {"samples", selection_m.size()}};
}

json polyline(const std::vector<double>& x, const std::vector<double>& y, const char* kind) {
  return {{"kind", kind},
          {"x_m", rounded_array(x, kPositionScale)},
          {"y_m", rounded_array(y, kPositionScale)}};
}

// Contiguous runs of rows where `inside(k)` holds, as [t_first, t_last].
template <typename Predicate>
json intervals(const std::vector<double>& time_s, Predicate inside) {
  json out = json::array();
  std::size_t k = 0;
  while (k < time_s.size()) {
    if (!inside(k)) {
      ++k;
      continue;
    }
    std::size_t end = k;
    while (end + 1 < time_s.size() && inside(end + 1)) {
      ++end;
    }
    out.push_back(json::array({time_s[k], time_s[end]}));
    k = end + 1;
  }
  return out;
}

json recording_input_json(const io::Recording& recording) {
  json metadata = json::object();
  for (const auto& [key, value] : recording.metadata) {
    if (!key.empty() && !metadata.contains(key)) {
      metadata[key] = value;
    }
  }
  return {{"path", recording.origin},
          {"samples", recording.size()},
          {"duration_s", recording.time_s.back() - recording.time_s.front()},
          {"rate_hz", median_rate_hz(recording.time_s)},
          {"metadata", metadata}};
}

const char* const kFlagNames[] = {
    "load cell valid",           "knob force clamped",      "joint torque clamped",
    "amplifier current-limited", "stability method active", "limiter took force away",
    "no fresh reading",          "renderer swap blending",
};

}  // namespace

std::string file_stem(std::string_view name) {
  std::string out;
  for (const char c : name) {
    const bool safe = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      c == '-' || c == '_';
    out.push_back(safe ? c : '_');
  }
  return out.empty() ? std::string("_") : out;
}

double median_rate_hz(const std::vector<double>& time_s) {
  if (time_s.size() < 2) {
    return 0.0;
  }
  std::vector<double> dt(time_s.size() - 1);
  for (std::size_t k = 1; k < time_s.size(); ++k) {
    dt[k - 1] = time_s[k] - time_s[k - 1];
  }
  const auto middle = dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2);
  std::nth_element(dt.begin(), middle, dt.end());
  return *middle > 0.0 ? 1.0 / *middle : 0.0;
}

ReportInputs load_report_inputs(const ReportOptions& options, const std::atomic<bool>* stop) {
  ReportInputs inputs;
  inputs.log = read_telemetry_log(options.log_path, stop);
  if (!options.recording_path.empty()) {
    inputs.recording = io::read_recording(options.recording_path, stop);
  }
  if (!options.profile.empty()) {
    inputs.profile = io::load_gearbox_profile(options.profile, "--profile");
    inputs.profile_source = "--profile";
  } else {
    std::vector<std::pair<std::string, std::optional<std::string>>> candidates = {
        {inputs.log.origin, inputs.log.meta("gearbox")}};
    if (inputs.recording) {
      candidates.emplace_back(inputs.recording->origin, inputs.recording->meta("gearbox"));
    }
    for (const auto& [file, name] : candidates) {
      if (!name || name->empty()) {
        continue;
      }
      try {
        inputs.profile = load_profile_named(*name);
        inputs.profile_source = "metadata of " + file;
        break;
      } catch (const InputError& e) {
        inputs.notes.push_back(
            fmt::format("{} names the gearbox '{}', which could not be loaded "
                        "({}).",
                        file, *name, e.what()));
      }
    }
    if (!inputs.profile) {
      inputs.notes.push_back(
          "No gearbox profile (give --profile NAME|FILE, or a 'gearbox:' metadata line in the "
          "log or the recording): the per-gear force figures, the gate walls and the "
          "shift-quality metrics are skipped.");
    }
  }
  // The log's provenance names the gearbox it rendered by its content's
  // fingerprint: a profile edited since, or another one, is said so.
  const std::optional<std::string> rendered = inputs.log.meta("gearbox_fingerprint");
  if (inputs.profile && rendered && !rendered->empty()) {
    const std::string loaded = io::gearbox_profile_fingerprint(*inputs.profile);
    if (loaded != *rendered) {
      inputs.notes.push_back(fmt::format(
          "The log was rendered with a gearbox of fingerprint {} ('{}'); the profile this report "
          "uses ({}) has {}: its figures compare the log with a different profile.",
          *rendered, inputs.log.meta("gearbox").value_or(""), inputs.profile_source, loaded));
    }
  }
  if (!options.device.empty()) {
    inputs.device = options.device;
  } else if (const auto device = inputs.log.meta("device"); device && !device->empty()) {
    inputs.device = *device;
  } else {
    inputs.device = std::string(io::kDefaultDevicePreset);
  }
  (void)io::load_device_preset(inputs.device);  // InputError now rather than after the figures
  return inputs;
}

CurveDifference binned_rms_difference(const CurveSamples& a, const CurveSamples& b) {
  struct Bin {
    double sum_a{0.0};
    int count_a{0};
    double sum_b{0.0};
    int count_b{0};
  };
  std::map<long, Bin> bins;
  const auto bin_of = [](double s) { return std::lround(std::floor(s / kRmsBinM)); };
  for (std::size_t k = 0; k < a.s_m.size(); ++k) {
    Bin& bin = bins[bin_of(a.s_m[k])];
    bin.sum_a += a.force_n[k];
    ++bin.count_a;
  }
  for (std::size_t k = 0; k < b.s_m.size(); ++k) {
    Bin& bin = bins[bin_of(b.s_m[k])];
    bin.sum_b += b.force_n[k];
    ++bin.count_b;
  }
  CurveDifference out;
  double sum_squares = 0.0;
  for (const auto& [index, bin] : bins) {
    if (bin.count_a == 0 || bin.count_b == 0) {
      continue;
    }
    const double mean_a = bin.sum_a / bin.count_a;
    const double mean_b = bin.sum_b / bin.count_b;
    sum_squares += (mean_a - mean_b) * (mean_a - mean_b);
    out.peak_n = std::max(out.peak_n, std::abs(mean_b));
    ++out.bins;
  }
  out.rms_n = out.bins > 0 ? std::sqrt(sum_squares / out.bins) : 0.0;
  return out;
}

json gear_section(const ReportInputs& inputs) {
  if (!inputs.profile) {
    return nullptr;
  }
  const gearbox::GearboxProfile& profile = *inputs.profile;
  const io::Recording log = to_recording(inputs.log);
  const validation::Segmentation log_segments = validation::segment_recording(log, profile);
  // What the device rendered, in the operator's sign (the force a hand must
  // apply to balance it): the load cell adds the hand's own dynamics to it,
  // which for the simulated operator's anticipating grip is large.
  io::Recording rendered = log;
  for (std::size_t i = 0; i < rendered.force_engagement_n.size(); ++i) {
    rendered.force_selection_n[i] = -inputs.log.commanded_force_selection_n[i];
    rendered.force_engagement_n[i] = -inputs.log.commanded_force_engagement_n[i];
  }
  const validation::ShiftQuality log_quality =
      validation::compute_shift_quality(log, profile, log_segments);
  std::optional<validation::Segmentation> rec_segments;
  std::optional<validation::ShiftQuality> rec_quality;
  if (inputs.recording) {
    rec_segments = validation::segment_recording(*inputs.recording, profile);
    rec_quality = validation::compute_shift_quality(*inputs.recording, profile, *rec_segments);
  }
  json gears = json::array();
  json not_reached = json::array();
  for (std::size_t g = 0; g < profile.gears.size(); ++g) {
    const gearbox::GearProfile& gear = profile.gears[g];
    const GearStrokes from_log = gear_strokes(log, log_segments, g, gear.direction);
    const GearStrokes from_rendered = gear_strokes(rendered, log_segments, g, gear.direction);
    std::optional<GearStrokes> from_rec;
    if (inputs.recording) {
      from_rec = gear_strokes(*inputs.recording, *rec_segments, g, gear.direction);
    }
    if (from_log.engagements == 0 && (!from_rec || from_rec->engagements == 0)) {
      not_reached.push_back(gear.name);
      continue;
    }
    json entry = {{"gear", gear.name},
                  {"file_stem", file_stem(gear.name)},
                  {"direction", gear.direction},
                  {"plane", profile.planes[gear.plane].name},
                  {"selection_m", profile.planes[gear.plane].selection_m},
                  {"windows", windows_json(gear, profile.grid)}};
    const double s_max = gear.end_stop_m;
    entry["profile_curves"] = {{"push", curve_json(gear.push, s_max)},
                               {"pull", curve_json(gear.pull, s_max)}};
    entry["engagements"] = {{"log", from_log.engagements},
                            {"recording", from_rec ? json(from_rec->engagements) : json(nullptr)}};
    entry["series"] = {{"log", from_log.strokes},
                       {"log_rendered", from_rendered.strokes},
                       {"recording", from_rec ? from_rec->strokes : json(nullptr)}};
    const validation::GearMetrics* log_metrics = find_metrics(log_quality, gear.name);
    const validation::GearMetrics* rec_metrics =
        rec_quality ? find_metrics(*rec_quality, gear.name) : nullptr;
    entry["metrics"] = {
        {"log", log_metrics != nullptr ? validation::to_json(*log_metrics) : json(nullptr)},
        {"recording", rec_metrics != nullptr ? validation::to_json(*rec_metrics) : json(nullptr)}};
    if (from_rec && from_log.engagements > 0 && from_rec->engagements > 0) {
      const CurveDifference push = binned_rms_difference(from_log.push, from_rec->push);
      const CurveDifference pull = binned_rms_difference(from_log.pull, from_rec->pull);
      CurveDifference all;
      all.bins = push.bins + pull.bins;
      all.peak_n = std::max(push.peak_n, pull.peak_n);
      all.rms_n = all.bins > 0 ? std::sqrt((push.bins * push.rms_n * push.rms_n +
                                            pull.bins * pull.rms_n * pull.rms_n) /
                                           all.bins)
                               : 0.0;
      entry["rms_difference"] = {{"bin_m", kRmsBinM},
                                 {"push", difference_json(push)},
                                 {"pull", difference_json(pull)},
                                 {"all", difference_json(all)}};
    } else {
      entry["rms_difference"] = nullptr;
    }
    gears.push_back(std::move(entry));
  }
  json crossgate = {
      {"log", validation::to_json(log_quality.crossgate)},
      {"recording", rec_quality ? validation::to_json(rec_quality->crossgate) : json(nullptr)}};
  return {{"profile", profile.name},
          {"gears", gears},
          {"gears_not_reached", not_reached},
          {"crossgate", crossgate}};
}

json pattern_section(const ReportInputs& inputs) {
  json out = {{"grid", nullptr}};
  out["paths"] = {{"log", path_json(inputs.log.selection_m, inputs.log.engagement_m)},
                  {"recording", inputs.recording ? path_json(inputs.recording->selection_m,
                                                             inputs.recording->engagement_m)
                                                 : json(nullptr)}};
  if (!inputs.profile) {
    return out;
  }
  const gearbox::GearboxProfile& profile = *inputs.profile;
  const gearbox::VirtualGrid& grid = profile.grid;
  const double lane = grid.neutral_lane_half_width_m;
  json planes = json::array();
  for (const gearbox::Plane& plane : profile.planes) {
    planes.push_back({{"name", plane.name}, {"selection_m", plane.selection_m}});
  }
  json gears = json::array();
  json walls = json::array();
  // Each side of the lane: the lane wall at |engagement| = lane from one
  // lateral stop to the other, open where a gate starts.
  for (const int side : {+1, -1}) {
    std::vector<std::pair<double, double>> openings;
    for (const gearbox::GearProfile& gear : profile.gears) {
      if (gear.direction == side) {
        const double x = profile.planes[gear.plane].selection_m;
        const double w = gearbox::gate_free_play(grid, gear, lane).half_width_m;
        openings.emplace_back(x - w, x + w);
      }
    }
    std::sort(openings.begin(), openings.end());
    double from = grid.selection_min_m;
    for (const auto& [open_from, open_to] : openings) {
      if (open_from > from) {
        walls.push_back(polyline({from, open_from}, {side * lane, side * lane}, "lane"));
      }
      from = std::max(from, open_to);
    }
    if (from < grid.selection_max_m) {
      walls.push_back(polyline({from, grid.selection_max_m}, {side * lane, side * lane}, "lane"));
    }
  }
  // Each gate: the funnel from the lane's window down to the backlash at the
  // disengage threshold (gearbox::gate_free_play), then straight to the end
  // stop.
  for (const gearbox::GearProfile& gear : profile.gears) {
    const double x = profile.planes[gear.plane].selection_m;
    const double d = gear.direction;
    const double w_lane = gearbox::gate_free_play(grid, gear, lane).half_width_m;
    const double s_narrow = std::max(lane, gear.disengage_threshold_m);
    const double w_narrow = gearbox::gate_free_play(grid, gear, s_narrow).half_width_m;
    const double s_stop = gear.end_stop_m;
    walls.push_back(
        polyline({x - w_lane, x - w_narrow, x - w_narrow, x + w_narrow, x + w_narrow, x + w_lane},
                 {d * lane, d * s_narrow, d * s_stop, d * s_stop, d * s_narrow, d * lane}, "gate"));
    gears.push_back({{"gear", gear.name},
                     {"selection_m", x},
                     {"engagement_m", d * gear.engaged_m},
                     {"end_stop_m", d * gear.end_stop_m}});
  }
  walls.push_back(polyline({grid.selection_min_m, grid.selection_min_m}, {-lane, lane}, "stop"));
  walls.push_back(polyline({grid.selection_max_m, grid.selection_max_m}, {-lane, lane}, "stop"));
  out["grid"] = {{"planes", planes},
                 {"rest_plane", profile.planes[profile.rest_plane].name},
                 {"gears", gears},
                 {"neutral_lane_half_width_m", lane},
                 {"gate_half_width_m", grid.gate_half_width_m},
                 {"selection_min_m", grid.selection_min_m},
                 {"selection_max_m", grid.selection_max_m},
                 {"walls", walls}};
  return out;
}

json time_section(const ReportInputs& inputs) {
  const TelemetryLog& log = inputs.log;
  const std::vector<std::size_t> indices =
      envelope_indices(log.size(),
                       {&log.selection_m, &log.engagement_m, &log.commanded_force_selection_n,
                        &log.commanded_force_engagement_n, &log.sensor_force_selection_n,
                        &log.sensor_force_engagement_n},
                       kMaxSeriesPoints);
  json faults = json::array();
  for (std::size_t k = 0; k < log.size(); ++k) {
    const int previous = k == 0 ? 0 : log.fault[k - 1];
    if (log.fault[k] != 0 && log.fault[k] != previous) {
      faults.push_back(
          {{"time_s", log.time_s[k]},
           {"code", log.fault[k]},
           {"cause", control::to_string(static_cast<control::FaultCause>(log.fault[k]))},
           {"line", log.line_of_row[k]}});
    }
  }
  json flag_counts = json::array();
  for (std::uint32_t bit = 0; bit < 8; ++bit) {
    std::size_t count = 0;
    for (const std::uint32_t flags : log.flags) {
      count += (flags >> bit) & 1U;
    }
    flag_counts.push_back({{"bit", 1U << bit}, {"name", kFlagNames[bit]}, {"cycles", count}});
  }
  json out = {{"log",
               {{"samples", log.size()},
                {"points", indices.size()},
                {"time_s", rounded_array(log.time_s, kTimeScale, &indices)},
                {"selection_m", rounded_array(log.selection_m, kPositionScale, &indices)},
                {"engagement_m", rounded_array(log.engagement_m, kPositionScale, &indices)},
                {"commanded_force_selection_n",
                 rounded_array(log.commanded_force_selection_n, kForceScale, &indices)},
                {"commanded_force_engagement_n",
                 rounded_array(log.commanded_force_engagement_n, kForceScale, &indices)},
                {"operator_force_selection_n",
                 rounded_array(log.sensor_force_selection_n, kForceScale, &indices)},
                {"operator_force_engagement_n",
                 rounded_array(log.sensor_force_engagement_n, kForceScale, &indices)},
                {"ramp_intervals",
                 intervals(log.time_s, [&](std::size_t k) { return log.ramp_scale[k] < 1.0; })},
                {"fault_intervals",
                 intervals(log.time_s, [&](std::size_t k) { return log.fault[k] != 0; })},
                {"faults", faults},
                {"flag_counts", flag_counts}}},
              {"recording", nullptr}};
  if (inputs.recording) {
    const io::Recording& r = *inputs.recording;
    const std::vector<std::size_t> rec_indices = envelope_indices(
        r.size(), {&r.selection_m, &r.engagement_m, &r.force_selection_n, &r.force_engagement_n},
        kMaxSeriesPoints);
    out["recording"] = {
        {"samples", r.size()},
        {"points", rec_indices.size()},
        {"time_s", rounded_array(r.time_s, kTimeScale, &rec_indices)},
        {"selection_m", rounded_array(r.selection_m, kPositionScale, &rec_indices)},
        {"engagement_m", rounded_array(r.engagement_m, kPositionScale, &rec_indices)},
        {"operator_force_selection_n",
         rounded_array(r.force_selection_n, kForceScale, &rec_indices)},
        {"operator_force_engagement_n",
         rounded_array(r.force_engagement_n, kForceScale, &rec_indices)}};
  }
  return out;
}

std::vector<double> zwidth_dampings(double device_damping_n_s_per_m, const StabilityGrid& grid) {
  std::vector<double> out;
  const int n = grid.zwidth_dampings;
  for (int i = 0; i < n; ++i) {
    const double fraction = n == 1 ? 0.0 : static_cast<double>(i) / (n - 1);
    out.push_back(grid.max_damping_factor * device_damping_n_s_per_m * fraction * fraction);
  }
  return out;
}

json stability_section(const std::string& device, std::optional<double> rate_hz,
                       const StabilityGrid& grid, const std::atomic<bool>* stop) {
  const auto start = std::chrono::steady_clock::now();
  const sim::LeverModel model = io::load_device_preset(device);
  json notes = json::array();
  double rate = 0.0;
  try {
    rate = session::resolve_control_rate(model, rate_hz);
  } catch (const InputError&) {
    rate = session::resolve_control_rate(model, std::nullopt);
    notes.push_back(
        fmt::format("The log's rate ({:.0f} Hz) is not one {} supports: the "
                    "experiments run at its default {:.0f} Hz.",
                    rate_hz.value_or(0.0), model.name, rate));
  }
  const auto contexts = session::stability_axis_contexts(model.capabilities(), rate);
  const double b = contexts[1].device_damping_n_s_per_m;
  const double colgate = session::colgate_stiffness_n_per_m(device, rate);
  json out = {{"device", model.name},
              {"rate_hz", rate},
              {"grip", grid.grip},
              {"device_damping_n_s_per_m", b},
              {"colgate_stiffness_n_per_m", colgate},
              {"notes", notes}};

  session::WallExperimentOptions base;
  base.device = device;
  base.rate_hz = rate;
  base.grip = grid.grip;
  base.stiffness_n_per_m = grid.comparison_stiffness_factor * colgate;
  base.stop = stop;  // every wall run polls it: a stop throws gearshift::Stopped
  const auto comparison_start = std::chrono::steady_clock::now();
  json rows = json::array();
  for (const session::CompareRow& row :
       session::run_comparison(base, grid.fixed_damping_n_s_per_m)) {
    json j = session::to_json(row.result);
    j["label"] = row.label;
    j["spec"] = row.spec;
    rows.push_back(std::move(j));
  }
  out["comparison"] = {{"stiffness_n_per_m", base.stiffness_n_per_m},
                       {"stiffness_factor", grid.comparison_stiffness_factor},
                       {"damping_n_s_per_m", base.damping_n_s_per_m},
                       {"fixed_damping_n_s_per_m", grid.fixed_damping_n_s_per_m},
                       {"push_force_n", base.push_force_n},
                       {"hold_s", base.hold_s},
                       {"rows", rows},
                       {"elapsed_s", seconds_since(comparison_start)}};

  if (grid.zwidth_dampings <= 0) {
    out["zwidth"] = nullptr;
    out["elapsed_s"] = seconds_since(start);
    return out;
  }
  const auto zwidth_start = std::chrono::steady_clock::now();
  const std::vector<double> dampings = zwidth_dampings(b, grid);
  json methods = json::array();
  int runs = 0;
  for (const std::string& method : grid.zwidth_methods) {
    json points = json::array();
    for (const double damping : dampings) {
      session::WallExperimentOptions o = base;
      o.method = method;
      o.damping_n_s_per_m = damping;
      const session::StiffnessSearch search = session::max_stable_wall_stiffness(
          o, grid.search_low_n_per_m, grid.search_high_n_per_m, grid.search_tolerance);
      runs += search.runs;
      points.push_back({{"damping_n_s_per_m", damping},
                        {"max_stable_stiffness_n_per_m", search.max_stable_stiffness_n_per_m},
                        {"bounded", search.bounded},
                        {"runs", search.runs}});
    }
    methods.push_back({{"method", method}, {"points", points}});
  }
  // The port-energy test (an ideal position source, no hand, no method, no
  // delay) next to the analytic lines it reproduces (docs/stability.md).
  stability::PortEnergyConfig config;
  config.device_damping_n_s_per_m = b;
  config.rate_hz = rate;
  config.max_fraction_of_nyquist = kPortEnergyBand;
  stability::AxisContext axis;
  axis.rate_hz = rate;
  axis.device_damping_n_s_per_m = b;
  const stability::MethodSpec none = stability::parse_method_spec("none", "report");
  json port_energy = json::array();
  for (const stability::ZWidthCriterion criterion :
       {stability::ZWidthCriterion::Stability, stability::ZWidthCriterion::Passivity}) {
    stability::PortEnergyConfig c = config;
    if (criterion == stability::ZWidthCriterion::Passivity) {
      c.max_fraction_of_nyquist = 0.98;
    }
    const stability::PortEnergyHarness harness(
        c, [none, axis]() { return stability::make_axis_method(none, axis); });
    stability::ZWidthOptions options;
    options.criterion = criterion;
    options.damping_values_n_s_per_m = dampings;
    options.relative_tolerance = kPortEnergyTolerance;
    json points = json::array();
    for (const stability::ZWidthPoint& p : harness.zwidth(options)) {
      points.push_back({{"damping_n_s_per_m", p.damping_n_s_per_m},
                        {"max_stiffness_n_per_m", p.max_stiffness_n_per_m},
                        {"feasible", p.feasible},
                        {"bounded", p.bounded},
                        {"analytic_stiffness_n_per_m", p.analytic_stiffness_n_per_m}});
    }
    port_energy.push_back({{"criterion", stability::criterion_name(criterion)},
                           {"band_fraction_of_nyquist", c.max_fraction_of_nyquist},
                           {"points", points}});
  }
  json colgate_line = json::array();
  json stability_line = json::array();
  for (const double damping : dampings) {
    colgate_line.push_back(
        {{"damping_n_s_per_m", damping},
         {"stiffness_n_per_m", std::max(0.0, 2.0 * (b - std::abs(damping)) * rate)}});
    stability_line.push_back({{"damping_n_s_per_m", damping},
                              {"stiffness_n_per_m", std::max(0.0, 2.0 * (b + damping) * rate)}});
  }
  out["zwidth"] = {{"dampings_n_s_per_m", dampings},
                   {"max_damping_factor", grid.max_damping_factor},
                   {"search_low_n_per_m", grid.search_low_n_per_m},
                   {"search_high_n_per_m", grid.search_high_n_per_m},
                   {"search_tolerance", grid.search_tolerance},
                   {"methods", methods},
                   {"runs", runs},
                   {"colgate_line", colgate_line},
                   {"stability_line", stability_line},
                   {"port_energy", port_energy},
                   {"elapsed_s", seconds_since(zwidth_start)}};
  out["elapsed_s"] = seconds_since(start);
  return out;
}

json build_report_data(const ReportInputs& inputs, const ReportOptions& options,
                       const std::atomic<bool>* stop) {
  const auto start = std::chrono::steady_clock::now();
  const TelemetryLog& log = inputs.log;
  const double log_rate = median_rate_hz(log.time_s);
  json log_metadata = json::object();
  for (const auto& [key, value] : log.metadata) {
    if (!key.empty() && !log_metadata.contains(key)) {
      log_metadata[key] = value;
    }
  }
  const sim::LeverModel model = io::load_device_preset(inputs.device);
  json data = {
      {"report",
       {{"format", kReportFormat},
        {"version", kReportFormatVersion},
        {"gearshift_version", kGearshiftVersion},
        {"generated_utc", options.generated_utc.empty() ? utc_now() : options.generated_utc},
        {"output_dir", options.output_dir}}},
      {"inputs",
       {{"log",
         {{"path", log.origin},
          {"samples", log.size()},
          {"duration_s", log.time_s.back() - log.time_s.front()},
          {"rate_hz", log_rate},
          {"metadata", log_metadata}}},
        {"recording", inputs.recording ? recording_input_json(*inputs.recording) : json(nullptr)},
        {"profile", inputs.profile ? json({{"name", inputs.profile->name},
                                           {"description", inputs.profile->description},
                                           {"origin", inputs.profile->origin},
                                           {"source", inputs.profile_source}})
                                   : json(nullptr)},
        {"device", {{"name", model.name}, {"description", model.description}}}}}};
  json notes = inputs.notes;
  if (!inputs.recording) {
    notes.push_back("No recording (--recording REC.csv): only the log is shown.");
  }
  json figures = json::array();
  const auto section_start = std::chrono::steady_clock::now();
  data["gears"] = gear_section(inputs);
  if (data["gears"].is_object()) {
    for (const json& gear : data["gears"]["gears"]) {
      const std::string name = gear["gear"].get<std::string>();
      figures.push_back(
          {{"kind", "gear-force"},
           {"file", "force-gear-" + gear["file_stem"].get<std::string>() + ".png"},
           {"gear", name},
           {"title", "Gear " + name + ": operator force vs position along the gate"}});
    }
    if (data["gears"]["gears"].empty()) {
      notes.push_back(
          fmt::format("No engagement of any gear of {} was found in the inputs (the "
                      "knob never left the neutral lane in a plane with a gear).",
                      inputs.profile->name));
    }
  }
  data["pattern"] = pattern_section(inputs);
  figures.push_back({{"kind", "pattern"},
                     {"file", "pattern.png"},
                     {"title", "Knob path over the shift pattern"}});
  data["time"] = time_section(inputs);
  figures.push_back({{"kind", "time"},
                     {"file", "time-log.png"},
                     {"source", "log"},
                     {"title", "Log: position and force over time"}});
  if (inputs.recording) {
    figures.push_back({{"kind", "time"},
                       {"file", "time-recording.png"},
                       {"source", "recording"},
                       {"title", "Recording: position and force over time"}});
  }
  const double analysis_s = seconds_since(section_start);
  if (options.stability.enabled) {
    data["stability"] = stability_section(
        inputs.device, log_rate > 0.0 ? std::optional<double>(std::round(log_rate)) : std::nullopt,
        options.stability, stop);
    if (data["stability"]["zwidth"].is_object()) {
      figures.push_back({{"kind", "zwidth"},
                         {"file", "zwidth.png"},
                         {"title", "Z-width: largest stable wall stiffness vs wall damping"}});
    }
  } else {
    data["stability"] = nullptr;
    notes.push_back("Stability experiments not run (--no-stability).");
  }
  data["notes"] = notes;
  data["figures"] = figures;
  data["timing"] = {{"analysis_s", analysis_s}, {"data_s", seconds_since(start)}};
  return data;
}

}  // namespace gearshift::report
