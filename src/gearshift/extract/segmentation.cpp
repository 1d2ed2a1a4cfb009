// Segmentation of recordings into engagements, phases and crossgate
// registrations (thesis 6.2). See segmentation.hpp.
#include "gearshift/extract/segmentation.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <optional>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/statistics.hpp"
#include "gearshift/io/recording.hpp"

namespace gearshift::extract {
namespace {

// Median of values[from, to), each multiplied by `sign`.
double median_over(const std::vector<double>& values, std::size_t from, std::size_t to,
                   double sign = 1.0) {
  std::vector<double> part;
  part.reserve(to > from ? to - from : 0);
  for (std::size_t i = from; i < to; ++i) {
    part.push_back(sign * values[i]);
  }
  return median(std::move(part));
}

double median_interval_s(const std::vector<double>& time_s) {
  if (time_s.size() < 2) {
    return 1.0;
  }
  std::vector<double> steps(time_s.size() - 1);
  for (std::size_t i = 0; i + 1 < time_s.size(); ++i) {
    steps[i] = time_s[i + 1] - time_s[i];
  }
  return median(std::move(steps));
}

std::size_t half_window_samples(const std::vector<double>& time_s, double half_window_s) {
  const double dt = median_interval_s(time_s);
  return static_cast<std::size_t>(std::max(0.0, std::round(half_window_s / dt)));
}

// The knob is back at the neutral rest once still within this share of the
// lane. Friction of ~3 N against a centred neutral detent of ~5 N/mm holds it
// up to ~0.6 mm off centre (assumption, C635-like values), but a box whose neutral detent is a
// ridge at the lane's edge has nothing that centres the knob: it rests where
// friction leaves it, 2.4 mm off centre in the RD6 recordings (lane 8 mm).
constexpr double kRestBandFraction = 0.5;
// Samples in a row beyond the level that mark a departure from a plateau.
constexpr std::size_t kDepartureSamples = 3;
// A bounce off the blocker ring right after the touch: at most this far
// back and this long before the knob settles on the ring (assumption: the
// rebound of a knob with presliding linkage friction is ~0.7 mm and ~25 ms,
// docs/recorder.md).
constexpr double kMaxReboundM = 0.0015;
constexpr double kReboundLookbackS = 0.06;
// The engaged hold lies in the deepest quarter of the excursion (assumption:
// end-stop overshoot <= 3 mm of a 45-55 mm stroke).
constexpr double kEngagedFractionOfDeepest = 0.75;
// A synchronization plateau lies clearly before the engaged position.
constexpr double kSyncMaxFractionOfDeepest = 0.85;

struct ExcursionRun {
  std::size_t lane_exit;
  std::size_t run_end;  // first sample after the run
  int direction;
};

// Refines the edges of a synchronization plateau within samples [from, to).
// On the blocker the knob's position follows the force through the contact's
// compliance, s = s0 + c * F; c is regressed over the coarse plateau, and the
// plateau runs on while s - c * F stays at its level, until
// kDepartureSamples samples in a row lie more than `edge_m` from it (a run, so
// that single noisy samples neither end it early nor hide the departure).
Plateau refine_sync_edges(const Plateau& coarse, const std::vector<double>& time_s,
                          const std::vector<double>& raw_s, const std::vector<double>& force_n,
                          std::size_t from, std::size_t to, double edge_m) {
  const auto count = static_cast<double>(coarse.end - coarse.begin);
  double mean_f = 0.0;
  double mean_s = 0.0;
  for (std::size_t i = coarse.begin; i < coarse.end; ++i) {
    mean_f += force_n[i] / count;
    mean_s += raw_s[i] / count;
  }
  double sff = 0.0;
  double sfs = 0.0;
  for (std::size_t i = coarse.begin; i < coarse.end; ++i) {
    sff += (force_n[i] - mean_f) * (force_n[i] - mean_f);
    sfs += (force_n[i] - mean_f) * (raw_s[i] - mean_s);
  }
  // A contact only yields under load: a negative compliance is noise.
  const double compliance = sff > 0.0 ? std::max(0.0, sfs / sff) : 0.0;
  std::vector<double> corrected(to);
  for (std::size_t i = from; i < to; ++i) {
    corrected[i] = raw_s[i] - compliance * force_n[i];
  }
  const double level = median_over(corrected, coarse.begin, coarse.end);
  const auto off = [&](std::size_t i) { return std::abs(corrected[i] - level) > edge_m; };

  std::size_t first = coarse.begin;
  while (first > from) {
    bool departed = true;
    for (std::size_t k = 1; k <= kDepartureSamples && departed; ++k) {
      departed = first >= from + k && off(first - k);
    }
    if (departed) {
      break;
    }
    --first;
  }
  while (first + 1 < coarse.end && off(first)) {
    ++first;
  }
  // A knob that hits the ring fast can bounce back a little before it
  // settles on it: the hold began at the first touch, not after the bounce.
  // Back from the start, while the knob stays within kMaxReboundM of the
  // level and kReboundLookbackS of the start, the earliest sample at the
  // level is the touch (without a bounce there is none before the start).
  std::size_t touch = first;
  for (std::size_t i = first; i > from; --i) {
    const std::size_t j = i - 1;
    if (corrected[j] < level - kMaxReboundM || time_s[first] - time_s[j] > kReboundLookbackS) {
      break;
    }
    if (corrected[j] >= level - edge_m) {
      touch = j;
    }
  }
  first = touch;
  std::size_t end = coarse.end;  // exclusive
  while (end < to) {
    bool departed = true;
    for (std::size_t k = 0; k < kDepartureSamples && departed; ++k) {
      departed = end + k < to && off(end + k);
    }
    if (departed) {
      break;
    }
    ++end;
  }
  while (end > first + 1 && off(end - 1)) {
    --end;
  }
  Plateau refined = coarse;
  refined.begin = first;
  refined.end = end;
  refined.start_s = time_s[first];
  refined.end_s = time_s[end - 1];
  refined.position_m = median_over(raw_s, refined.begin, refined.end);
  return refined;
}

}  // namespace

std::string_view to_string(Phase phase) noexcept {
  switch (phase) {
    case Phase::Neutral:
      return "neutral";
    case Phase::FreeTravel:
      return "free travel";
    case Phase::Sync:
      return "synchronization";
    case Phase::FreeFly:
      return "free fly";
    case Phase::Engaged:
      return "engaged";
    case Phase::Return:
      return "return";
  }
  return "?";
}

std::vector<double> moving_average(const std::vector<double>& time_s,
                                   const std::vector<double>& values, double half_window_s) {
  const std::size_t n = values.size();
  const std::size_t k = half_window_samples(time_s, half_window_s);
  std::vector<double> prefix(n + 1, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    prefix[i + 1] = prefix[i] + values[i];
  }
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t from = i >= k ? i - k : 0;
    const std::size_t to = std::min(n, i + k + 1);
    out[i] = (prefix[to] - prefix[from]) / static_cast<double>(to - from);
  }
  return out;
}

std::vector<double> central_difference(const std::vector<double>& time_s,
                                       const std::vector<double>& values, double half_window_s) {
  const std::size_t n = values.size();
  const std::size_t k = std::max<std::size_t>(1, half_window_samples(time_s, half_window_s));
  std::vector<double> out(n, 0.0);
  if (n < 2) {
    return out;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t from = i >= k ? i - k : 0;
    const std::size_t to = std::min(n - 1, i + k);
    out[i] = (values[to] - values[from]) / (time_s[to] - time_s[from]);
  }
  return out;
}

std::vector<Plateau> find_plateaus(const std::vector<double>& time_s,
                                   const std::vector<double>& position_m,
                                   const std::vector<double>& velocity_m_s, double max_speed,
                                   double min_duration_s, std::size_t from, std::size_t to) {
  std::vector<Plateau> plateaus;
  to = std::min(to, time_s.size());
  std::size_t i = from;
  while (i < to) {
    if (!(std::abs(velocity_m_s[i]) < max_speed)) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < to && std::abs(velocity_m_s[j]) < max_speed) {
      ++j;
    }
    if (time_s[j - 1] - time_s[i] >= min_duration_s) {
      Plateau plateau;
      plateau.begin = i;
      plateau.end = j;
      plateau.start_s = time_s[i];
      plateau.end_s = time_s[j - 1];
      plateau.position_m = median_over(position_m, i, j);
      plateaus.push_back(plateau);
    }
    i = j;
  }
  return plateaus;
}

Segmentation segment_recording(const io::Recording& recording, const SegmentationOptions& options) {
  recording.check();
  const auto require_positive = [&recording](double value, std::string_view name) {
    if (!(value > 0.0)) {
      throw InputError(recording.origin,
                       fmt::format("segmentation option {}: expected > 0, got {}", name, value));
    }
  };
  require_positive(options.lane_half_width_m, "lane_half_width_m");
  require_positive(options.smoothing_s, "smoothing_s");
  require_positive(options.plateau_speed_m_per_s, "plateau_speed_m_per_s");
  require_positive(options.sync_speed_m_per_s, "sync_speed_m_per_s");
  require_positive(options.min_plateau_s, "min_plateau_s");
  require_positive(options.plateau_edge_m, "plateau_edge_m");

  const std::vector<double>& t = recording.time_s;
  const std::vector<double>& e = recording.engagement_m;
  const std::size_t n = recording.size();
  const double half = 0.5 * options.smoothing_s;
  const double lane = options.lane_half_width_m;

  Segmentation seg;
  seg.selection_smooth_m = moving_average(t, recording.selection_m, half);
  seg.engagement_smooth_m = moving_average(t, e, half);
  seg.selection_velocity_m_s = central_difference(t, seg.selection_smooth_m, half);
  seg.engagement_velocity_m_s = central_difference(t, seg.engagement_smooth_m, half);
  const std::vector<double>& es = seg.engagement_smooth_m;
  const std::vector<double>& ve = seg.engagement_velocity_m_s;

  // Runs beyond the lane; a run ends once back below 3/4 of the lane so
  // jitter at the lane edge does not split it.
  std::vector<ExcursionRun> runs;
  for (std::size_t i = 0; i < n;) {
    if (!(std::abs(es[i]) > lane)) {
      ++i;
      continue;
    }
    const int d = es[i] > 0.0 ? 1 : -1;
    std::size_t j = i;
    double deepest = 0.0;
    while (j < n && d * es[j] > 0.75 * lane) {
      deepest = std::max(deepest, d * es[j]);
      ++j;
    }
    if (deepest >= lane + options.min_depth_beyond_lane_m) {
      runs.push_back({i, j, d});
    }
    i = j;
  }

  std::size_t previous_end = 0;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const ExcursionRun& run = runs[r];
    const int d = run.direction;
    const double sign = d;
    const auto s_at = [&](std::size_t i) { return sign * es[i]; };
    // Back at the neutral rest: past zero, or still near it (Coulomb
    // friction can hold the knob off the detent's centre).
    const auto at_rest = [&](std::size_t i) {
      return s_at(i) <= 0.0 || (s_at(i) < kRestBandFraction * lane &&
                                std::abs(ve[i]) < options.plateau_speed_m_per_s);
    };
    Excursion x;
    x.direction = d;
    x.lane_exit = run.lane_exit;
    std::size_t begin = run.lane_exit;
    while (begin > previous_end && !at_rest(begin - 1)) {
      --begin;
    }
    x.starts_at_rest = begin > 0 && at_rest(begin - 1);
    if (begin > previous_end && at_rest(begin - 1)) {
      --begin;  // include the last sample at rest
    }
    x.begin = begin;
    const std::size_t next_exit = r + 1 < runs.size() ? runs[r + 1].lane_exit : n;
    std::size_t end = run.run_end;
    while (end < next_exit && !at_rest(end)) {
      ++end;
    }
    x.ends_at_rest = end < n && at_rest(end);
    if (end < next_exit) {
      ++end;  // include the first sample back at rest
    }
    x.end = end;
    previous_end = end;

    x.deepest = run.lane_exit;
    for (std::size_t i = run.lane_exit; i < run.run_end; ++i) {
      if (s_at(i) > s_at(x.deepest)) {
        x.deepest = i;
      }
    }
    x.deepest_m = s_at(x.deepest);
    x.lane_entry = x.end;
    for (std::size_t i = x.deepest; i < x.end; ++i) {
      if (s_at(i) <= lane) {
        x.lane_entry = i;
        break;
      }
    }
    x.selection_m = median_over(recording.selection_m, x.lane_exit, x.lane_entry);

    const std::vector<Plateau> plateaus = find_plateaus(
        t, e, ve, options.plateau_speed_m_per_s, options.min_plateau_s, x.lane_exit, x.lane_entry);
    for (const Plateau& p : plateaus) {
      const double s = sign * p.position_m;
      if (s < kEngagedFractionOfDeepest * x.deepest_m) {
        continue;
      }
      // The deepest stable point: an operator may pause on the way in (braking
      // against the in-gear detent's pull-in) for longer than it holds the
      // gear, and that pause is not the engaged position.
      if (!x.engaged || s > sign * x.engaged->position_m) {
        x.engaged = p;
      }
    }
    if (x.engaged) {
      x.engaged->position_m *= sign;  // stored as s
    }
    x.push_end = x.engaged ? std::min(x.engaged->begin, x.deepest) : x.deepest;
    x.pull_begin = x.engaged ? x.engaged->end : x.deepest + 1;
    x.pull_begin = std::min(x.pull_begin, x.end);

    // Synchronization: a stable point during the push, clearly before the
    // engaged position, on which the force along s rises well above the
    // rest of the push.
    const double push_median_n =
        median_over(recording.force_engagement_n, x.begin, std::max(x.begin + 1, x.push_end), sign);
    std::optional<Plateau> sync;
    const std::vector<Plateau> slow = find_plateaus(t, e, ve, options.sync_speed_m_per_s,
                                                    options.min_plateau_s, x.lane_exit, x.push_end);
    for (const Plateau& p : slow) {
      const double s = sign * p.position_m;
      if (p.end > x.push_end || s < lane || s > kSyncMaxFractionOfDeepest * x.deepest_m) {
        continue;
      }
      // The force ramps up on the plateau: its upper decile, not its median,
      // tells a synchronization from a pause.
      std::vector<double> force;
      for (std::size_t i = p.begin; i < p.end; ++i) {
        force.push_back(sign * recording.force_engagement_n[i]);
      }
      const auto decile = force.begin() + static_cast<std::ptrdiff_t>(0.9 * (force.size() - 1));
      std::nth_element(force.begin(), decile, force.end());
      if (*decile - push_median_n < options.min_sync_force_rise_n) {
        continue;
      }
      // ... and the knob hardly moves while it does: the blocker is stiff.
      std::vector<double> travel;
      for (std::size_t i = p.begin; i < p.end; ++i) {
        travel.push_back(sign * e[i]);
      }
      std::sort(travel.begin(), travel.end());
      const double spread = travel[static_cast<std::size_t>(0.95 * (travel.size() - 1))] -
                            travel[static_cast<std::size_t>(0.05 * (travel.size() - 1))];
      if (spread > options.max_sync_travel_m) {
        continue;
      }
      if (!sync || p.duration_s() > sync->duration_s()) {
        sync = p;
      }
    }
    if (sync) {
      std::vector<double> s_raw(x.push_end);
      std::vector<double> f_along(x.push_end);
      for (std::size_t i = x.lane_exit; i < x.push_end; ++i) {
        s_raw[i] = sign * e[i];
        f_along[i] = sign * recording.force_engagement_n[i];
      }
      x.sync = refine_sync_edges(*sync, t, s_raw, f_along, x.lane_exit, x.push_end,
                                 options.plateau_edge_m);
    }

    const auto add_phase = [&x](Phase phase, std::size_t from, std::size_t to) {
      if (to > from) {
        x.phases.push_back({phase, from, to});
      }
    };
    add_phase(Phase::Neutral, x.begin, x.lane_exit);
    if (x.sync) {
      add_phase(Phase::FreeTravel, x.lane_exit, x.sync->begin);
      add_phase(Phase::Sync, x.sync->begin, x.sync->end);
      add_phase(Phase::FreeFly, x.sync->end, x.push_end);
    } else {
      add_phase(Phase::FreeTravel, x.lane_exit, x.push_end);
    }
    if (x.engaged) {
      add_phase(Phase::Engaged, x.push_end, x.pull_begin);
      add_phase(Phase::Return, x.pull_begin, x.end);
    } else {
      add_phase(Phase::Return, x.push_end, x.end);
    }
    seg.excursions.push_back(std::move(x));
  }

  // Crossgate registrations and neutral stable points, outside excursions.
  std::vector<bool> in_excursion(n, false);
  for (const Excursion& x : seg.excursions) {
    std::fill(in_excursion.begin() + static_cast<std::ptrdiff_t>(x.begin),
              in_excursion.begin() + static_cast<std::ptrdiff_t>(x.end), true);
  }
  std::vector<double> speed(n);
  for (std::size_t i = 0; i < n; ++i) {
    speed[i] = in_excursion[i] ? 1e9 : std::hypot(seg.selection_velocity_m_s[i], ve[i]);
    if (!in_excursion[i] && std::abs(es[i]) < lane &&
        std::abs(seg.selection_velocity_m_s[i]) >= options.plateau_speed_m_per_s) {
      seg.crossgate_samples.push_back(i);
    }
  }
  seg.neutral_plateaus = find_plateaus(t, recording.selection_m, speed,
                                       options.plateau_speed_m_per_s, options.min_plateau_s, 0, n);
  return seg;
}

}  // namespace gearshift::extract
