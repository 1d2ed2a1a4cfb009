#include "gearshift/validation/shift_quality.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "gearshift/core/statistics.hpp"

namespace gearshift::validation {
namespace {

// Least-squares polynomial of degree <= 2 in tau (scaled time) through the
// points; returns {value, derivative} at tau = 0.
struct LocalFit {
  double value{0.0};
  double slope{0.0};  // per unit tau
};

LocalFit fit_at_centre(const double* tau, const double* y, std::size_t n) {
  if (n == 1) {
    return {y[0], 0.0};
  }
  // Moments of tau and of y * tau^k.
  double s0 = 0.0;
  double s1 = 0.0;
  double s2 = 0.0;
  double s3 = 0.0;
  double s4 = 0.0;
  double t0 = 0.0;
  double t1 = 0.0;
  double t2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double u = tau[i];
    const double u2 = u * u;
    s0 += 1.0;
    s1 += u;
    s2 += u2;
    s3 += u2 * u;
    s4 += u2 * u2;
    t0 += y[i];
    t1 += y[i] * u;
    t2 += y[i] * u2;
  }
  if (n >= 3) {
    // Normal equations [s0 s1 s2; s1 s2 s3; s2 s3 s4] [a b c] = [t0 t1 t2],
    // by Cramer's rule (3x3, well scaled: |tau| <= 1).
    const double det =
        s0 * (s2 * s4 - s3 * s3) - s1 * (s1 * s4 - s3 * s2) + s2 * (s1 * s3 - s2 * s2);
    const double scale = s0 * s2 * s4;
    if (std::abs(det) > 1e-12 * std::max(scale, 1e-300)) {
      const double a =
          (t0 * (s2 * s4 - s3 * s3) - s1 * (t1 * s4 - s3 * t2) + s2 * (t1 * s3 - s2 * t2)) / det;
      const double b =
          (s0 * (t1 * s4 - t2 * s3) - t0 * (s1 * s4 - s3 * s2) + s2 * (s1 * t2 - t1 * s2)) / det;
      return {a, b};
    }
  }
  // A line: [s0 s1; s1 s2] [a b] = [t0 t1].
  const double det = s0 * s2 - s1 * s1;
  if (std::abs(det) > 1e-12 * std::max(s0 * s2, 1e-300)) {
    return {(t0 * s2 - s1 * t1) / det, (s0 * t1 - s1 * t0) / det};
  }
  return {t0 / s0, 0.0};
}

// Trapezoid over consecutive samples [i, i+1] that both pass `inside`.
template <typename Inside>
double trapezoid(const std::vector<double>& x, const std::vector<double>& y, std::size_t begin,
                 std::size_t end, Inside inside) {
  double sum = 0.0;
  for (std::size_t i = begin; i + 1 < end; ++i) {
    if (inside(i) && inside(i + 1)) {
      sum += 0.5 * (y[i] + y[i + 1]) * (x[i + 1] - x[i]);
    }
  }
  return sum;
}

// Running mean of optional per-engagement values.
struct Mean {
  double sum{0.0};
  int count{0};
  void add(std::optional<double> value) {
    if (value) {
      sum += *value;
      ++count;
    }
  }
  std::optional<double> value() const {
    return count > 0 ? std::optional<double>(sum / count) : std::nullopt;
  }
};

}  // namespace

SmoothedSignal smooth_local_quadratic(const std::vector<double>& time_s,
                                      const std::vector<double>& y, double half_window_s) {
  const std::size_t n = std::min(time_s.size(), y.size());
  SmoothedSignal out;
  out.value.resize(n);
  out.derivative.resize(n);
  const double h = half_window_s > 0.0 ? half_window_s : 0.0;
  std::vector<double> tau;
  std::vector<double> values;
  std::size_t first = 0;
  std::size_t last = 0;  // one past the window
  for (std::size_t i = 0; i < n; ++i) {
    while (time_s[first] < time_s[i] - h) {
      ++first;
    }
    if (last < i + 1) {
      last = i + 1;
    }
    while (last < n && time_s[last] <= time_s[i] + h) {
      ++last;
    }
    tau.clear();
    values.clear();
    // Scaled time keeps the normal equations well conditioned.
    const double scale = h > 0.0 ? h : 1.0;
    for (std::size_t j = first; j < last; ++j) {
      tau.push_back((time_s[j] - time_s[i]) / scale);
      values.push_back(y[j]);
    }
    const LocalFit fit = fit_at_centre(tau.data(), values.data(), tau.size());
    out.value[i] = fit.value;
    out.derivative[i] = fit.slope / scale;
  }
  return out;
}

const char* to_string(Phase phase) noexcept {
  switch (phase) {
    case Phase::NeutralDetent:
      return "neutral-detent";
    case Phase::FreeTravel:
      return "free-travel";
    case Phase::Sync:
      return "sync";
    case Phase::FreeFly:
      return "free-fly";
    case Phase::SecondBump:
      return "second-bump";
    case Phase::FinalEngagement:
      return "final-engagement";
    case Phase::Engaged:
      return "engaged";
  }
  return "?";
}

const char* to_string(Stroke stroke) noexcept { return stroke == Stroke::Push ? "push" : "pull"; }

PhaseWindows phase_windows(const gearbox::GearProfile& gear, const gearbox::VirtualGrid& grid) {
  PhaseWindows w;
  w.lane_m = grid.neutral_lane_half_width_m;
  w.engaged_from_m = std::max(gear.engage_threshold_m, w.lane_m);
  w.sync_from_m = std::clamp(gear.sync_start_m - kPreSyncMarginM, w.lane_m, w.engaged_from_m);
  w.sync_to_m = std::clamp(gear.sync_end_m + kUnblockMarginM, w.sync_from_m, w.engaged_from_m);
  w.sync_window_from_m = gear.sync_start_m;
  w.sync_window_to_m = gear.sync_end_m;
  // The dog-teeth bump: the push curve's largest value between the end of the
  // sync phase and the engage threshold, if it lies inside (a maximum at an
  // end is the tail of the unblocking drop or the pull-in, not a bump).
  w.bump_from_m = w.engaged_from_m;
  w.bump_to_m = w.engaged_from_m;
  if (!gear.push.empty() && w.engaged_from_m > w.sync_to_m) {
    constexpr int kSamples = 400;
    const double from = w.sync_to_m;
    const double to = w.engaged_from_m;
    double best = -std::numeric_limits<double>::infinity();
    double best_s = from;
    for (int i = 0; i <= kSamples; ++i) {
      const double s = from + (to - from) * i / kSamples;
      const double value = gear.push(s);
      if (value > best) {
        best = value;
        best_s = s;
      }
    }
    const double edge = std::max(gear.push(from), gear.push(to));
    if (best_s > from && best_s < to && best > edge) {
      w.has_second_bump = true;
      w.second_bump_m = best_s;
      w.bump_from_m = std::max(from, best_s - kSecondBumpHalfWidthM);
      w.bump_to_m = std::min(to, best_s + kSecondBumpHalfWidthM);
    }
  }
  return w;
}

Phase phase_at(const PhaseWindows& w, double s_m) noexcept {
  if (s_m < w.lane_m) {
    return Phase::NeutralDetent;
  }
  if (s_m < w.sync_from_m) {
    return Phase::FreeTravel;
  }
  if (s_m < w.sync_to_m) {
    return Phase::Sync;
  }
  if (s_m >= w.engaged_from_m) {
    return Phase::Engaged;
  }
  if (w.has_second_bump) {
    if (s_m < w.bump_from_m) {
      return Phase::FreeFly;
    }
    if (s_m < w.bump_to_m) {
      return Phase::SecondBump;
    }
  }
  return w.has_second_bump ? Phase::FinalEngagement : Phase::FreeFly;
}

namespace {

// The plane whose selection is nearest.
std::size_t nearest_plane(const gearbox::GearboxProfile& profile, double selection_m) {
  std::size_t best = 0;
  double best_distance = std::numeric_limits<double>::infinity();
  for (std::size_t p = 0; p < profile.planes.size(); ++p) {
    const double distance = std::abs(profile.planes[p].selection_m - selection_m);
    if (distance < best_distance) {
      best_distance = distance;
      best = p;
    }
  }
  return best;
}

}  // namespace

Segmentation segment_recording(const io::Recording& recording,
                               const gearbox::GearboxProfile& profile) {
  const std::size_t n = recording.size();
  Segmentation out;
  out.labels.assign(n, SampleLabel{});
  if (n == 0 || profile.planes.empty()) {
    return out;
  }
  // Positions lightly smoothed so that sensor noise neither splits an
  // excursion nor moves its deepest point.
  const std::vector<double> engagement =
      smooth_local_quadratic(recording.time_s, recording.engagement_m, kPeakSmoothingS).value;
  const std::vector<double> selection =
      smooth_local_quadratic(recording.time_s, recording.selection_m, kPeakSmoothingS).value;
  const double lane_m = profile.grid.neutral_lane_half_width_m;
  // Cores: maximal runs outside the lane on one side.
  struct Core {
    std::size_t begin;
    std::size_t end;
    int direction;
  };
  std::vector<Core> cores;
  for (std::size_t k = 0; k < n;) {
    if (std::abs(engagement[k]) < lane_m) {
      ++k;
      continue;
    }
    const int direction = engagement[k] > 0.0 ? +1 : -1;
    std::size_t end = k + 1;
    while (end < n && direction * engagement[end] >= lane_m) {
      ++end;
    }
    cores.push_back({k, end, direction});
    k = end;
  }
  // Each core grows toward neutral until the knob is back at rest: the
  // same side, and further from neutral than the gap's closest approach by
  // more than kRestMarginM (the selection moves and holds at rest stay in
  // the lane).
  const auto rest_level = [&](std::size_t from, std::size_t to) {
    double level = std::numeric_limits<double>::infinity();
    for (std::size_t k = from; k < to; ++k) {
      level = std::min(level, std::abs(engagement[k]));
    }
    return std::isfinite(level) ? level : 0.0;
  };
  std::size_t previous_end = 0;
  for (std::size_t c = 0; c < cores.size(); ++c) {
    const Core& core = cores[c];
    const std::size_t next_begin = c + 1 < cores.size() ? cores[c + 1].begin : n;
    const double before = rest_level(previous_end, core.begin) + kRestMarginM;
    const double after = rest_level(core.end, next_begin) + kRestMarginM;
    std::size_t begin = core.begin;
    while (begin > previous_end && core.direction * engagement[begin - 1] > before) {
      --begin;
    }
    std::size_t end = core.end;
    while (end < next_begin && core.direction * engagement[end] > after) {
      ++end;
    }
    previous_end = end;
    std::size_t deepest = core.begin;
    for (std::size_t k = core.begin; k < core.end; ++k) {
      if (std::abs(engagement[k]) > std::abs(engagement[deepest])) {
        deepest = k;
      }
    }
    const gearbox::GearProfile* gear =
        profile.gear_in(nearest_plane(profile, selection[deepest]), core.direction);
    if (gear == nullptr) {
      continue;
    }
    const auto gear_index = static_cast<std::size_t>(gear - profile.gears.data());
    const PhaseWindows windows = phase_windows(*gear, profile.grid);
    Engagement e;
    e.gear = gear_index;
    e.begin = begin;
    e.deepest = deepest;
    e.end = end;
    e.reached_engaged = std::abs(engagement[deepest]) >= gear->engage_threshold_m;
    const int index = static_cast<int>(out.engagements.size());
    out.engagements.push_back(e);
    for (std::size_t k = begin; k < end; ++k) {
      SampleLabel& label = out.labels[k];
      label.gear = static_cast<int>(gear_index);
      label.engagement = index;
      label.s_m = core.direction * engagement[k];
      label.phase = phase_at(windows, label.s_m);
      label.stroke = k < deepest ? Stroke::Push : Stroke::Pull;
    }
  }
  return out;
}

ShiftQuality compute_shift_quality(const io::Recording& recording,
                                   const gearbox::GearboxProfile& profile) {
  return compute_shift_quality(recording, profile, segment_recording(recording, profile));
}

ShiftQuality compute_shift_quality(const io::Recording& recording,
                                   const gearbox::GearboxProfile& profile,
                                   const Segmentation& segmentation) {
  const std::size_t n = recording.size();
  const std::vector<double>& t = recording.time_s;
  const std::vector<double> smooth_engagement_force =
      smooth_local_quadratic(t, recording.force_engagement_n, kPeakSmoothingS).value;
  const std::vector<double> smooth_selection_force =
      smooth_local_quadratic(t, recording.force_selection_n, kPeakSmoothingS).value;
  const std::vector<double> smooth_selection =
      smooth_local_quadratic(t, recording.selection_m, kPeakSmoothingS).value;

  ShiftQuality out;
  for (std::size_t g = 0; g < profile.gears.size(); ++g) {
    const gearbox::GearProfile& gear = profile.gears[g];
    const PhaseWindows windows = phase_windows(gear, profile.grid);
    const double d = gear.direction;
    std::vector<double> s(n, 0.0);
    std::vector<double> force(n, 0.0);
    std::vector<double> smooth_force(n, 0.0);
    GearMetrics metrics;
    metrics.gear = gear.name;
    Mean sync_peak;
    Mean sync_impulse;
    Mean bump;
    Mean effort;
    Mean neutral_detent;
    Mean in_gear_detent;
    Mean hysteresis;
    Mean free_play;
    for (const Engagement& e : segmentation.engagements) {
      if (e.gear != g || e.end > n) {
        continue;
      }
      ++metrics.engagements;
      for (std::size_t k = e.begin; k < e.end; ++k) {
        s[k] = segmentation.labels[k].s_m;
        force[k] = d * recording.force_engagement_n[k];
        smooth_force[k] = d * smooth_engagement_force[k];
      }
      const auto push = [&](std::size_t k) { return k < e.deepest; };
      const auto in_sync_window = [&](std::size_t k) {
        return push(k) && s[k] >= windows.sync_window_from_m && s[k] <= windows.sync_window_to_m;
      };
      const auto max_where = [&](auto inside) -> std::optional<double> {
        std::optional<double> best;
        for (std::size_t k = e.begin; k < e.end; ++k) {
          if (inside(k) && (!best || smooth_force[k] > *best)) {
            best = smooth_force[k];
          }
        }
        return best;
      };
      const std::optional<double> peak = max_where(in_sync_window);
      sync_peak.add(peak);
      if (peak) {
        sync_impulse.add(trapezoid(t, force, e.begin, e.end, in_sync_window));
      }
      if (windows.has_second_bump) {
        bump.add(max_where([&](std::size_t k) {
          return push(k) && segmentation.labels[k].phase == Phase::SecondBump;
        }));
      }
      // Effort: the work of the operator along s over the push stroke.
      effort.add(trapezoid(s, force, e.begin, e.deepest + 1, [](std::size_t) { return true; }));
      neutral_detent.add(max_where([&](std::size_t k) {
        return push(k) && segmentation.labels[k].phase == Phase::NeutralDetent;
      }));
      // The in-gear detent holds the gear: the largest pull (negative force)
      // on the way out, from the disengage threshold up.
      std::optional<double> pull_out;
      for (std::size_t k = e.deepest; k < e.end; ++k) {
        if (s[k] >= gear.disengage_threshold_m && (!pull_out || -smooth_force[k] > *pull_out)) {
          pull_out = -smooth_force[k];
        }
      }
      if (pull_out) {
        in_gear_detent.add(std::max(0.0, *pull_out));
      }
      Mean push_travel;
      Mean pull_travel;
      for (std::size_t k = e.begin; k < e.end; ++k) {
        if (segmentation.labels[k].phase == Phase::FreeTravel) {
          (push(k) ? push_travel : pull_travel).add(force[k]);
        }
      }
      if (push_travel.value() && pull_travel.value()) {
        hysteresis.add(*push_travel.value() - *pull_travel.value());
      }
      if (e.reached_engaged) {
        double low = std::numeric_limits<double>::infinity();
        double high = -std::numeric_limits<double>::infinity();
        for (std::size_t k = e.begin; k < e.end; ++k) {
          if (s[k] >= windows.engaged_from_m) {
            low = std::min(low, smooth_selection[k]);
            high = std::max(high, smooth_selection[k]);
          }
        }
        if (high >= low) {
          free_play.add(high - low);
        }
      }
    }
    if (metrics.engagements == 0) {
      continue;
    }
    metrics.sync_peak_n = sync_peak.value();
    metrics.sync_impulse_n_s = sync_impulse.value();
    metrics.second_bump_peak_n = bump.value();
    if (metrics.second_bump_peak_n && metrics.sync_peak_n && *metrics.sync_peak_n > 0.0) {
      metrics.second_bump_ratio = *metrics.second_bump_peak_n / *metrics.sync_peak_n;
    }
    metrics.effort_j = effort.value();
    metrics.neutral_detent_peak_n = neutral_detent.value();
    metrics.in_gear_detent_peak_n = in_gear_detent.value();
    metrics.hysteresis_n = hysteresis.value();
    metrics.free_play_m = free_play.value();
    out.gears.push_back(std::move(metrics));
  }

  // Crossgate: the neutral lane between engagements.
  const double lane_m = profile.grid.neutral_lane_half_width_m;
  for (std::size_t k = 0; k < n && k < segmentation.labels.size(); ++k) {
    if (segmentation.labels[k].gear >= 0 || std::abs(recording.engagement_m[k]) >= lane_m) {
      continue;
    }
    CrossgateMetrics& c = out.crossgate;
    ++c.samples;
    const double f = smooth_selection_force[k];
    if (f > 0.0 && (!c.peak_toward_positive_n || f > *c.peak_toward_positive_n)) {
      c.peak_toward_positive_n = f;
    }
    if (f < 0.0 && (!c.peak_toward_negative_n || -f > *c.peak_toward_negative_n)) {
      c.peak_toward_negative_n = -f;
    }
  }
  return out;
}

}  // namespace gearshift::validation
