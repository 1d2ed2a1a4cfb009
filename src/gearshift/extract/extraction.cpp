// Extraction of a gearbox profile from recordings (thesis 6.2;
// docs/extraction.md). See extraction.hpp for what is measured and what comes
// from the pattern.
#include "gearshift/extract/extraction.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/statistics.hpp"
#include "gearshift/core/stopped.hpp"
#include "gearshift/extract/segmentation.hpp"
#include "gearshift/fit/piecewise_linear_fit.hpp"
#include "gearshift/gearbox/curve.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/io/gearbox_writer.hpp"
#include "gearshift/io/recording.hpp"

namespace gearshift::extract {
namespace {

using gearbox::Curve;
using gearbox::GearboxProfile;
using gearbox::GearProfile;

constexpr std::string_view kReverseGear = "R";
// A repetition whose engaged hold lies this much short of the gear's median
// did not engage fully (assumption: repetitions of one gear agree within
// ~1 mm, and the detent bottom lies 4 mm before the end stop).
constexpr double kShortEngagementM = 0.003;
// Knots closer than this are merged (far below any feature of a profile).
constexpr double kMinKnotGapM = 1e-6;
// Width the synchronization plateau gets in a push branch at least
// (docs/gearbox-format.md: the shipped plateaus are 0.8 mm wide).
constexpr double kMinPlateauWidthM = 0.0008;
// The sync window of the state machine reaches this far beyond the plateau
// (assumption: the shipped window 15-17 mm around a 16-16.8 mm plateau).
constexpr double kSyncWindowMarginM = 0.001;
// A gap wider than this in the crossgate registrations leaves a gate's
// position to its engagements (assumption: 4 bins of 0.25 mm).
constexpr double kMaxCrossgateGapM = 0.001;
// Least span of crossgate registrations to fit a selection curve
// (assumption: half a gate pitch of 20 mm).
constexpr double kMinCrossgateSpanM = 0.01;
// A synchronization plateau whose peak stays below this share of the gear's
// highest is a static engagement's hold at the blocker, not a dynamic
// synchronization (assumption: dynamic repetitions of one gear vary less
// than 2:1; the recorder's static holds reach ~1/3 of its sync peaks).
constexpr double kStaticHoldFraction = 0.5;
// Across a gate: samples from this far past the lane's edge (where the gate
// has taken the knob over), at least this many over at least this span, fitted
// with segments of at least 2 mm, at most 6 (assumption: the springs of a box
// let go over a few millimetres, then the force is flat).
constexpr double kAcrossFromLaneM = 0.001;
constexpr std::size_t kMinAcrossSamples = 20;
constexpr double kMinAcrossSpanM = 0.005;
constexpr double kAcrossMinSegmentM = 0.002;
constexpr std::size_t kAcrossMaxSegments = 6;
// A gate whose crossgate centre and engagements disagree by more than this
// is reported (what extraction is held to for a gate's position:
// docs/extraction.md).
constexpr double kGateDisagreementM = 0.0005;
// Bins with fewer samples are left out of a fit.
constexpr std::size_t kMinSamplesPerBin = 2;
// The force of a synchronization plateau is fitted over time with at most
// this many segments, each at least this long (assumption: the plateau is
// 50-500 ms).
constexpr std::size_t kSyncMaxSegments = 5;
constexpr double kSyncMinSegmentS = 0.01;
// ... and at least this share of the plateau, so the end value of no segment
// rests on a handful of noisy samples.
constexpr double kSyncMinSegmentFraction = 0.2;

// The blocker's line in a push branch spans at most this much travel; a
// flatter regression is not a blocker (assumption: 100 N/mm compliance puts
// a 150 N sync within 1.5 mm, the segmentation's max_sync_travel_m).
constexpr double kMaxBlockerTravelM = 0.0015;
// The lower end of the blocker line: this quantile of the hold's force (the
// ring contact, after the pre-sync ramp).
constexpr double kBlockerFootQuantile = 0.05;
// Both branches pass through 0 N at s = 0 (neutral, where a gear's curves
// meet its plane partner's); the next knot is at least this far out, so the
// Coulomb step of the linkage's friction at rest becomes a ramp the device
// can render (assumption: 0.25 mm, 5 x the position noise; a 6 N step over
// it is 24 N/mm, below the 60 N/mm of the gate walls).
constexpr double kNeutralRampM = 0.00025;

std::string mm(double metres) { return fmt::format("{:.1f} mm", metres * 1e3); }
std::string mm_precise(double metres) { return fmt::format("{:.2f} mm", metres * 1e3); }

double mean_of(const std::vector<double>& values) {
  double sum = 0.0;
  for (const double v : values) {
    sum += v;
  }
  return values.empty() ? 0.0 : sum / static_cast<double>(values.size());
}

double quantile_of(std::vector<double> values, double q) {
  if (values.empty()) {
    return 0.0;
  }
  std::sort(values.begin(), values.end());
  const auto index =
      static_cast<std::size_t>(std::round(q * static_cast<double>(values.size() - 1)));
  return values[index];
}

// Piecewise-linear map through (from[i], to[i]) (from ascending), continued
// beyond the ends with slope 1 (a shift). Identity when empty.
class AffineMap {
 public:
  void add(double from, double to) { points_.emplace_back(from, to); }
  void finish() { std::sort(points_.begin(), points_.end()); }
  double operator()(double x) const {
    if (points_.empty()) {
      return x;
    }
    if (x <= points_.front().first) {
      return x + points_.front().second - points_.front().first;
    }
    if (x >= points_.back().first) {
      return x + points_.back().second - points_.back().first;
    }
    for (std::size_t i = 1; i < points_.size(); ++i) {
      if (x <= points_[i].first) {
        const auto& [x0, y0] = points_[i - 1];
        const auto& [x1, y1] = points_[i];
        return y0 + (y1 - y0) * (x - x0) / (x1 - x0);
      }
    }
    return x;
  }

 private:
  std::vector<std::pair<double, double>> points_;
};

struct Knots {
  std::vector<double> x;
  std::vector<double> y;
};

// Samples averaged in bins of `width` along x; bins with too few samples are
// dropped. Returns (mean x, mean y) per bin, ascending.
Knots bin_average(const std::vector<double>& x, const std::vector<double>& y, double width) {
  std::map<long long, std::pair<std::pair<double, double>, std::size_t>> bins;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const auto key = static_cast<long long>(std::floor(x[i] / width));
    auto& bin = bins[key];
    bin.first.first += x[i];
    bin.first.second += y[i];
    ++bin.second;
  }
  Knots out;
  for (const auto& [key, bin] : bins) {
    if (bin.second >= kMinSamplesPerBin) {
      out.x.push_back(bin.first.first / static_cast<double>(bin.second));
      out.y.push_back(bin.first.second / static_cast<double>(bin.second));
    }
  }
  return out;
}

// The best free-knot fit (fit::fit_piecewise_linear) of the points (samples
// or bin means).
Knots fit_knots(const Knots& points, double min_segment, std::size_t max_segments,
                std::size_t max_candidates) {
  fit::FitOptions options;
  options.min_segments = 1;
  options.max_segments = max_segments;
  options.max_candidates = max_candidates;
  options.min_segment_length = min_segment;
  const fit::FitResult result = fit::fit_piecewise_linear(points.x, points.y, options);
  const fit::PiecewiseLinearFit& best = result.best();
  return {best.knots_x, best.knots_y};
}

double interpolate(const Knots& knots, double x) {
  if (knots.x.empty()) {
    return 0.0;
  }
  if (x <= knots.x.front()) {
    return knots.y.front();
  }
  if (x >= knots.x.back()) {
    return knots.y.back();
  }
  const auto upper = std::upper_bound(knots.x.begin(), knots.x.end(), x);
  const auto i = static_cast<std::size_t>(upper - knots.x.begin());
  const double t = (x - knots.x[i - 1]) / (knots.x[i] - knots.x[i - 1]);
  return knots.y[i - 1] + t * (knots.y[i] - knots.y[i - 1]);
}

// Sorted, strictly increasing knots (near-duplicates merged, keeping the first).
Knots clean_knots(std::vector<std::pair<double, double>> points) {
  std::sort(points.begin(), points.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  Knots out;
  for (const auto& [x, y] : points) {
    if (!out.x.empty() && x - out.x.back() < kMinKnotGapM) {
      continue;
    }
    out.x.push_back(x);
    out.y.push_back(y);
  }
  return out;
}

// `measured` knots where the data reaches ([lo, hi]), the `fallback` knots
// (already mapped to the measured coordinates) outside it, and knots at
// `from` and `to` so the result covers [from, to].
Knots extend_with(const Knots& measured, const Knots& fallback, double from, double to,
                  double gap) {
  std::vector<std::pair<double, double>> points;
  const double lo = measured.x.empty() ? to : measured.x.front();
  const double hi = measured.x.empty() ? from : measured.x.back();
  for (std::size_t i = 0; i < measured.x.size(); ++i) {
    points.emplace_back(measured.x[i], measured.y[i]);
  }
  for (std::size_t i = 0; i < fallback.x.size(); ++i) {
    if (measured.x.empty() || fallback.x[i] < lo - gap || fallback.x[i] > hi + gap) {
      points.emplace_back(fallback.x[i], fallback.y[i]);
    }
  }
  Knots knots = clean_knots(std::move(points));
  if (knots.x.empty()) {
    knots.x = {from, to};
    knots.y = {0.0, 0.0};
  }
  if (knots.x.front() > from) {
    knots.x.insert(knots.x.begin(), from);
    knots.y.insert(knots.y.begin(), knots.y.front());
  }
  if (knots.x.back() < to) {
    knots.x.push_back(to);
    knots.y.push_back(knots.y.back());
  }
  return knots;
}

// Replaces the knots on [lo - margin, hi + margin] by the straight segment
// (lo, force_lo_n) - (hi, force_hi_n), keeping the curve continuous at the
// margins.
Knots overlay_segment(const Knots& knots, double lo, double force_lo_n, double hi,
                      double force_hi_n, double margin) {
  std::vector<std::pair<double, double>> points;
  for (std::size_t i = 0; i < knots.x.size(); ++i) {
    if (knots.x[i] < lo - margin || knots.x[i] > hi + margin) {
      points.emplace_back(knots.x[i], knots.y[i]);
    }
  }
  points.emplace_back(lo - margin, interpolate(knots, lo - margin));
  points.emplace_back(lo, force_lo_n);
  points.emplace_back(hi, force_hi_n);
  points.emplace_back(hi + margin, interpolate(knots, hi + margin));
  return clean_knots(std::move(points));
}

// The branch through 0 N at s = 0, its next knot at least `ramp` further out
// (the value there kept), so that neutral has no force step.
Knots pin_neutral(const Knots& knots, double ramp) {
  std::vector<std::pair<double, double>> points{{0.0, 0.0}, {ramp, interpolate(knots, ramp)}};
  for (std::size_t i = 0; i < knots.x.size(); ++i) {
    if (knots.x[i] > ramp) {
      points.emplace_back(knots.x[i], knots.y[i]);
    }
  }
  return clean_knots(std::move(points));
}

// The blocker's line, force = force_n + stiffness * (s - position_m).
struct BlockerLine {
  double position_m{0.0};
  double force_n{0.0};
  double stiffness_n_per_m{0.0};
  double position_at(double force) const {
    return position_m + (force - force_n) / stiffness_n_per_m;
  }
};

// Deming regression of force on s over the holds at the blocker, with the
// recordings' noise ratio (least squares when the positions carry no noise,
// as a noise-free simulated recording); nothing when the holds do not
// determine a positive stiffness.
std::optional<BlockerLine> blocker_line(const std::vector<double>& s, const std::vector<double>& f,
                                        double force_noise_n, double position_noise_m) {
  if (s.size() < 10) {
    return std::nullopt;
  }
  const double ratio = position_noise_m > 0.0
                           ? (force_noise_n * force_noise_n) / (position_noise_m * position_noise_m)
                           : std::numeric_limits<double>::infinity();
  const double k = deming_slope(s, f, ratio);
  if (!std::isfinite(k) || !(k > 0.0)) {
    return std::nullopt;
  }
  return BlockerLine{mean(s), mean(f), k};
}

Knots knots_of(const Curve& curve) { return {curve.x(), curve.y()}; }

// Sensor noise of one recording along engagement (noise_standard_deviation).
struct RecordingNoise {
  double force_n{0.0};
  double position_m{0.0};
};

// One excursion of one recording attributed to a gear.
struct Attributed {
  std::size_t recording{0};
  const Excursion* excursion{nullptr};
  std::size_t result_index{0};  // into GearResult::repetitions
  bool use_push{true};
  bool use_pull{true};
};

struct GearWork {
  std::vector<Attributed> excursions;
};

// Force along s and its velocity-corrected value at sample i.
struct BranchSamples {
  std::vector<double> s;
  std::vector<double> force;
};

SyncMeasurement measure_sync(const io::Recording& rec, const Plateau& plateau, int direction) {
  SyncMeasurement sync;
  sync.start_s = plateau.start_s;
  sync.end_s = plateau.end_s;
  sync.position_m = plateau.position_m;
  std::vector<double> t;
  std::vector<double> f;
  for (std::size_t i = plateau.begin; i < plateau.end; ++i) {
    t.push_back(rec.time_s[i] - plateau.start_s);
    f.push_back(direction * rec.force_engagement_n[i]);
  }
  for (std::size_t i = 1; i < t.size(); ++i) {
    sync.impulse_n_s += 0.5 * (f[i] + f[i - 1]) * (t[i] - t[i - 1]);
  }
  // The blocking starts and ends between samples, on average half a sample
  // period outside the first and last samples on the plateau.
  const auto period = [&rec](std::size_t i, std::size_t j) {
    return std::abs(rec.time_s[j] - rec.time_s[i]);
  };
  if (plateau.begin > 0) {
    sync.impulse_n_s += 0.5 * period(plateau.begin - 1, plateau.begin) * f.front();
  }
  if (plateau.end < rec.size()) {
    sync.impulse_n_s += 0.5 * period(plateau.end - 1, plateau.end) * f.back();
  }
  // The peak of the noisy force would be biased upward by ~2-3 sigma; the
  // free-knot fit over time averages the noise out while keeping the ramp.
  fit::FitOptions options;
  options.max_segments = kSyncMaxSegments;
  options.min_segment_length =
      std::max(kSyncMinSegmentS, kSyncMinSegmentFraction * (t.back() - t.front()));
  const fit::FitResult result = fit::fit_piecewise_linear(t, f, options);
  const fit::PiecewiseLinearFit& best = result.best();
  sync.peak_n = *std::max_element(best.knots_y.begin(), best.knots_y.end());
  return sync;
}

// Centre of symmetry of the quasi-static crossgate curve `lane` within
// `search` of `guess`: a crossgate detent is odd about its plane and the bias
// spring is linear across it, so about the plane the curve's even part,
// (F(c + u) + F(c - u)) / 2 for u in [0, window], is constant. Returns the c
// that makes it most nearly so, or nothing if the data do not cover
// [guess - search - window, guess + search + window] without gaps.
std::optional<double> detent_centre(const Knots& lane, double guess, double search, double window) {
  if (lane.x.size() < 4 || !(search > 0.0) || !(window > 0.0)) {
    return std::nullopt;
  }
  // Candidates whose window the data cover; the best must lie inside them
  // (not at a border, where the true centre may lie beyond).
  const double lowest = std::max(guess - search, lane.x.front() + window);
  const double highest = std::min(guess + search, lane.x.back() - window);
  if (!(highest - lowest > 0.25 * search)) {
    return std::nullopt;
  }
  const double from = lowest - window;
  const double to = highest + window;
  for (std::size_t i = 1; i < lane.x.size(); ++i) {
    if (lane.x[i] > from && lane.x[i - 1] < to && lane.x[i] - lane.x[i - 1] > kMaxCrossgateGapM) {
      return std::nullopt;
    }
  }
  const auto cost = [&](double c) {
    constexpr int kSteps = 60;
    double sum = 0.0;
    double sum2 = 0.0;
    for (int k = 0; k <= kSteps; ++k) {
      const double u = window * k / kSteps;
      const double even = 0.5 * (interpolate(lane, c + u) + interpolate(lane, c - u));
      sum += even;
      sum2 += even * even;
    }
    const double n = kSteps + 1;
    return sum2 / n - (sum / n) * (sum / n);
  };
  constexpr int kCandidates = 200;
  const double step = (highest - lowest) / kCandidates;
  int best = 0;
  double best_cost = std::numeric_limits<double>::infinity();
  std::vector<double> costs(kCandidates + 1);
  for (int k = 0; k <= kCandidates; ++k) {
    costs[static_cast<std::size_t>(k)] = cost(lowest + step * k);
    if (costs[static_cast<std::size_t>(k)] < best_cost) {
      best_cost = costs[static_cast<std::size_t>(k)];
      best = k;
    }
  }
  if (best == 0 || best == kCandidates) {
    return std::nullopt;
  }
  // Parabola through the best candidate and its neighbours.
  double centre = lowest + step * best;
  const double left = costs[static_cast<std::size_t>(best) - 1];
  const double right = costs[static_cast<std::size_t>(best) + 1];
  const double curvature = left - 2.0 * best_cost + right;
  if (curvature > 0.0) {
    centre += 0.5 * step * (left - right) / curvature;
  }
  return centre;
}

std::size_t nearest_plane(const GearboxProfile& pattern, double selection_m) {
  std::size_t best = 0;
  for (std::size_t p = 1; p < pattern.planes.size(); ++p) {
    if (std::abs(pattern.planes[p].selection_m - selection_m) <
        std::abs(pattern.planes[best].selection_m - selection_m)) {
      best = p;
    }
  }
  return best;
}

// How far from its plane an excursion may lie and still be that plane's:
// half the way to the plane's nearest neighbour. Between two planes the
// nearer one is always within it; beyond an outer plane, a gate the
// pattern does not have (a pattern of another layout: the recording's R
// where the pattern has none) is not merged into the outer plane's gears.
// Infinite for a pattern of one plane.
double plane_reach_m(const GearboxProfile& pattern, std::size_t plane) {
  double nearest_m = std::numeric_limits<double>::infinity();
  for (std::size_t p = 0; p < pattern.planes.size(); ++p) {
    if (p != plane) {
      nearest_m = std::min(
          nearest_m, std::abs(pattern.planes[p].selection_m - pattern.planes[plane].selection_m));
    }
  }
  return 0.5 * nearest_m;
}

// The pattern's operator force along +selection over the whole lane
// (crossgate on its side of the reverse boundary, reverse beyond).
Knots pattern_selection_knots(const GearboxProfile& pattern) {
  const gearbox::SelectionProfiles& sel = pattern.selection;
  if (pattern.find_gear(kReverseGear) == nullptr || sel.reverse.empty()) {
    return knots_of(sel.crossgate);
  }
  std::vector<std::pair<double, double>> points;
  const auto beyond = [&sel](double x) {
    return (x - sel.reverse_boundary_m) * sel.reverse_side > 0.0;
  };
  for (std::size_t i = 0; i < sel.crossgate.x().size(); ++i) {
    if (!beyond(sel.crossgate.x()[i])) {
      points.emplace_back(sel.crossgate.x()[i], sel.crossgate.y()[i]);
    }
  }
  for (std::size_t i = 0; i < sel.reverse.x().size(); ++i) {
    if (beyond(sel.reverse.x()[i])) {
      points.emplace_back(sel.reverse.x()[i], sel.reverse.y()[i]);
    }
  }
  points.emplace_back(sel.reverse_boundary_m, sel.crossgate(sel.reverse_boundary_m));
  return clean_knots(std::move(points));
}

Curve make_curve(const Knots& knots, const GearboxProfile& pattern, const std::string& key) {
  return Curve(knots.x, knots.y, pattern.interpolation, key);
}

// One profile holds one kind of shift (docs/pipeline.md: static, engine off,
// or dynamic, engine on). A repetition is dynamic when its ring held the push
// near the gear's highest synchronization peak. It is static when its ring
// held far below that, or not at all in a recording without a single dynamic
// repetition (a static shift may pass the ring without a hold, so within a
// static recording that alone says nothing). Both kinds in one gear: a
// warning naming the recordings of each kind, since the branches then average
// both and the synchronization comes from the dynamic ones only.
std::optional<std::string> mixed_kinds_warning(const std::vector<GearResult>& gears) {
  // Recordings in the order they first appear (the warning names them so).
  const auto contains = [](const std::vector<std::string>& list, const std::string& name) {
    return std::find(list.begin(), list.end(), name) != list.end();
  };
  const auto add_once = [&contains](std::vector<std::string>& list, const std::string& name) {
    if (!contains(list, name)) {
      list.push_back(name);
    }
  };
  std::vector<std::string> with_dynamic;
  for (const GearResult& gear : gears) {
    for (const RepetitionResult& rep : gear.repetitions) {
      if (rep.used && rep.dynamic) {
        add_once(with_dynamic, rep.recording);
      }
    }
  }
  std::vector<std::string> dynamic_in;
  std::vector<std::string> static_in;
  std::vector<std::string> gears_with_both;
  for (const GearResult& gear : gears) {
    bool has_dynamic = false;
    bool has_static = false;
    for (const RepetitionResult& rep : gear.repetitions) {
      if (!rep.used) {
        continue;
      }
      if (rep.dynamic) {
        has_dynamic = true;
        add_once(dynamic_in, rep.recording);
      } else if (rep.sync || !contains(with_dynamic, rep.recording)) {
        has_static = true;
        add_once(static_in, rep.recording);
      }
    }
    if (has_dynamic && has_static) {
      gears_with_both.push_back(gear.name);
    }
  }
  if (gears_with_both.empty()) {
    return std::nullopt;
  }
  return fmt::format(
      "static and dynamic shifts mixed: gear(s) {} held at the blocker near their sync peak "
      "(dynamic) in {} and far below it or not at all (static) in {}; a profile holds one kind, "
      "so its branches average both: extract each kind on its own",
      fmt::join(gears_with_both, " "), fmt::join(dynamic_in, ", "), fmt::join(static_in, ", "));
}

}  // namespace

std::string_view to_string(PlaneSource source) noexcept {
  switch (source) {
    case PlaneSource::Crossgate:
      return "crossgate";
    case PlaneSource::Engagements:
      return "engagements";
    case PlaneSource::Pattern:
      return "pattern";
  }
  return "?";
}

ExtractionResult extract_profile(const std::vector<io::Recording>& recordings,
                                 const GearboxProfile& pattern, const ExtractionOptions& options,
                                 const ProgressCallback& progress, const std::atomic<bool>* stop) {
  if (recordings.empty()) {
    throw InputError("extract", "no recordings (expected at least one recording file)");
  }
  const auto report = [&progress, stop](double fraction, std::string_view stage) {
    throw_if_stopped(stop);
    if (progress) {
      progress(fraction, stage);
    }
  };
  SegmentationOptions seg_options = options.segmentation;
  if (options.lane_from_pattern) {
    seg_options.lane_half_width_m = pattern.grid.neutral_lane_half_width_m;
  }

  ExtractionResult result;
  result.gears.resize(pattern.gears.size());
  for (std::size_t g = 0; g < pattern.gears.size(); ++g) {
    result.gears[g].name = pattern.gears[g].name;
    result.gears[g].plane = pattern.planes[pattern.gears[g].plane].name;
    result.gears[g].direction = pattern.gears[g].direction;
  }
  std::vector<GearWork> work(pattern.gears.size());
  std::vector<Segmentation> segmentations;
  segmentations.reserve(recordings.size());
  std::vector<RecordingNoise> noise;  // per recording, along engagement
  noise.reserve(recordings.size());
  std::vector<std::vector<double>> plane_selections(pattern.planes.size());

  // Segmentation and attribution of every excursion to a gear.
  const double segment_share = 0.4;
  for (std::size_t r = 0; r < recordings.size(); ++r) {
    const io::Recording& rec = recordings[r];
    report(segment_share * static_cast<double>(r) / static_cast<double>(recordings.size()),
           "segmenting " + rec.origin);
    segmentations.push_back(segment_recording(rec, seg_options));
    noise.push_back({noise_standard_deviation(rec.force_engagement_n),
                     noise_standard_deviation(rec.engagement_m)});
    result.samples += rec.size();
    std::vector<std::size_t> repetition_count(pattern.gears.size(), 0);
    for (const Excursion& x : segmentations.back().excursions) {
      const std::size_t plane = nearest_plane(pattern, x.selection_m);
      const GearProfile* gear = pattern.gear_in(plane, x.direction);
      const double t0 = rec.time_s[x.begin];
      const double t1 = rec.time_s[x.end - 1];
      const double off_m = std::abs(x.selection_m - pattern.planes[plane].selection_m);
      if (off_m > plane_reach_m(pattern, plane)) {
        result.warnings.push_back(fmt::format(
            "{}: excursion at t = {:.2f}-{:.2f} s toward {}engagement at selection {}: {} from "
            "the nearest plane \"{}\" of pattern {}, more than half the way to its neighbour: "
            "the pattern has no gate there (is it the recorded gearbox's?); left out",
            rec.origin, t0, t1, x.direction > 0 ? "+" : "-", mm(x.selection_m), mm(off_m),
            pattern.planes[plane].name, pattern.name));
        continue;
      }
      if (gear == nullptr) {
        result.warnings.push_back(fmt::format(
            "{}: excursion at t = {:.2f}-{:.2f} s in plane \"{}\" toward {}engagement: the "
            "pattern has no gear there; left out",
            rec.origin, t0, t1, pattern.planes[plane].name, x.direction > 0 ? "+" : "-"));
        continue;
      }
      plane_selections[plane].push_back(x.selection_m);
      const auto g = static_cast<std::size_t>(gear - pattern.gears.data());
      RepetitionResult rep;
      rep.recording = rec.origin;
      rep.repetition = ++repetition_count[g];
      rep.start_s = t0;
      rep.end_s = t1;
      rep.selection_m = x.selection_m;
      rep.deepest_m = x.deepest_m;
      rep.phases = x.phases;
      if (x.engaged) {
        rep.engaged_m = x.engaged->position_m;
      }
      Attributed attributed{r, &x, result.gears[g].repetitions.size(), true, true};
      const std::string who = fmt::format("{}: gear {}, repetition {} (t = {:.2f}-{:.2f} s)",
                                          rec.origin, gear->name, rep.repetition, t0, t1);
      if (!x.starts_at_rest) {
        result.warnings.push_back(who +
                                  ": starts inside the engagement (no neutral phase); "
                                  "left out");
        rep.used = false;
      } else if (!x.engaged) {
        result.warnings.push_back(
            fmt::format("{}: never reaches the engaged position (no engaged hold; deepest {}); "
                        "left out",
                        who, mm(x.deepest_m)));
        rep.used = false;
      } else if (!x.ends_at_rest) {
        result.warnings.push_back(who +
                                  ": never returns to neutral (no return phase); its "
                                  "pull branch is left out");
        attributed.use_pull = false;
      }
      result.gears[g].repetitions.push_back(rep);
      if (rep.used) {
        work[g].excursions.push_back(attributed);
      }
    }
  }

  // Repetitions that hold well short of the others did not engage.
  for (std::size_t g = 0; g < pattern.gears.size(); ++g) {
    GearResult& gear = result.gears[g];
    std::vector<double> engaged;
    for (const Attributed& a : work[g].excursions) {
      engaged.push_back(a.excursion->engaged->position_m);
    }
    const double median_engaged_m = median(engaged);
    std::vector<Attributed> kept;
    for (const Attributed& a : work[g].excursions) {
      RepetitionResult& rep = gear.repetitions[a.result_index];
      if (a.excursion->engaged->position_m < median_engaged_m - kShortEngagementM) {
        result.warnings.push_back(fmt::format(
            "{}: gear {}, repetition {} (t = {:.2f}-{:.2f} s): never reaches the engaged "
            "position (holds at {}, the gear's other repetitions at {}); left out",
            rep.recording, gear.name, rep.repetition, rep.start_s, rep.end_s,
            mm(a.excursion->engaged->position_m), mm(median_engaged_m)));
        rep.used = false;
      } else {
        kept.push_back(a);
      }
    }
    work[g].excursions = std::move(kept);
    gear.used_repetitions = work[g].excursions.size();
    if (gear.used_repetitions == 0) {
      const std::string what = fmt::format(
          "gear {} (plane \"{}\", {}engagement) of pattern {} has no complete repetition in "
          "the recordings",
          gear.name, gear.plane, gear.direction > 0 ? "+" : "-", pattern.name);
      if (!options.allow_missing_gears) {
        throw InputError("extract",
                         what +
                             " (expected every gear of the pattern; --allow-missing takes the "
                             "pattern's values for it)");
      }
      result.warnings.push_back(what + "; its values are the pattern's");
      gear.from_pattern = true;
    }
  }

  // Crossgate registrations: lane samples moving slowly along selection,
  // less the damping the renderer adds back.
  std::vector<double> lane_x;
  std::vector<double> lane_f;
  std::vector<double> lane_v;
  for (std::size_t r = 0; r < recordings.size(); ++r) {
    const io::Recording& rec = recordings[r];
    const Segmentation& seg = segmentations[r];
    for (const std::size_t i : seg.crossgate_samples) {
      const double v = seg.selection_velocity_m_s[i];
      if (std::abs(v) > options.crossgate_max_speed_m_s) {
        continue;
      }
      lane_x.push_back(rec.selection_m[i]);
      lane_f.push_back(rec.force_selection_n[i] - pattern.selection.damping_n_s_per_m * v);
      lane_v.push_back(v);
    }
  }
  result.crossgate_samples = lane_x.size();

  // Each sweep direction carries friction and damping of opposite sign; the
  // mean of the two directions per bin is the quasi-static curve.
  Knots lane_binned;
  // The bins both sweep directions passed: where a sweep turns around, a bin
  // can hold one direction only, with the friction left in it, and a detent
  // centre that takes such bins moves (C635's 5-6 by 0.44 mm with 3 N).
  Knots lane_balanced;
  {
    std::vector<double> x_up;
    std::vector<double> f_up;
    std::vector<double> x_down;
    std::vector<double> f_down;
    for (std::size_t i = 0; i < lane_x.size(); ++i) {
      (lane_v[i] > 0.0 ? x_up : x_down).push_back(lane_x[i]);
      (lane_v[i] > 0.0 ? f_up : f_down).push_back(lane_f[i]);
    }
    const Knots up = bin_average(x_up, f_up, options.selection_bin_m);
    const Knots down = bin_average(x_down, f_down, options.selection_bin_m);
    std::map<long long, std::vector<std::pair<double, double>>> bins;
    const auto key_of = [&options](double x) {
      return static_cast<long long>(std::floor(x / options.selection_bin_m));
    };
    for (std::size_t i = 0; i < up.x.size(); ++i) {
      bins[key_of(up.x[i])].emplace_back(up.x[i], up.y[i]);
    }
    for (std::size_t i = 0; i < down.x.size(); ++i) {
      bins[key_of(down.x[i])].emplace_back(down.x[i], down.y[i]);
    }
    for (const auto& [key, entries] : bins) {
      double x = 0.0;
      double f = 0.0;
      for (const auto& [ex, ef] : entries) {
        x += ex;
        f += ef;
      }
      lane_binned.x.push_back(x / static_cast<double>(entries.size()));
      lane_binned.y.push_back(f / static_cast<double>(entries.size()));
      // One mean per direction: both passed this bin, so the friction cancels.
      if (entries.size() == 2) {
        lane_balanced.x.push_back(lane_binned.x.back());
        lane_balanced.y.push_back(lane_binned.y.back());
      }
    }
  }

  // Gate positions: where the crossgate curve is centrally symmetric near
  // the gate (its detent is odd about the plane), else the mean selection in
  // the gate over the plane's engagements.
  AffineMap selection_map;
  result.planes.resize(pattern.planes.size());
  for (std::size_t p = 0; p < pattern.planes.size(); ++p) {
    PlaneResult& plane = result.planes[p];
    plane.name = pattern.planes[p].name;
    plane.engagements = plane_selections[p].size();
    if (!plane_selections[p].empty()) {
      plane.selection_m = mean_of(plane_selections[p]);
      plane.source = PlaneSource::Engagements;
      selection_map.add(pattern.planes[p].selection_m, plane.selection_m);
    }
  }
  selection_map.finish();
  for (std::size_t p = 0; p < pattern.planes.size(); ++p) {
    PlaneResult& plane = result.planes[p];
    const double guess = plane.source == PlaneSource::Engagements
                             ? plane.selection_m
                             : selection_map(pattern.planes[p].selection_m);
    const std::optional<double> centre =
        detent_centre(lane_balanced, guess, options.gate_search_m, options.detent_window_m);
    if (centre) {
      if (plane.source == PlaneSource::Engagements) {
        plane.engagements_selection_m = plane.selection_m;
        const double apart = std::abs(*centre - plane.selection_m);
        if (apart > kGateDisagreementM) {
          result.warnings.push_back(fmt::format(
              "plane {}: the crossgate sweep puts the gate at {} and the engagements at {}, {} "
              "apart (the sweep's is used; more than {} apart, one of them is off)",
              plane.name, mm_precise(*centre), mm_precise(plane.selection_m), mm_precise(apart),
              mm_precise(kGateDisagreementM)));
        }
      }
      plane.selection_m = *centre;
      plane.source = PlaneSource::Crossgate;
    } else if (plane.source == PlaneSource::Pattern) {
      plane.selection_m = guess;
    }
  }
  selection_map = AffineMap();
  for (std::size_t p = 0; p < pattern.planes.size(); ++p) {
    if (result.planes[p].source != PlaneSource::Pattern) {
      selection_map.add(pattern.planes[p].selection_m, result.planes[p].selection_m);
    }
  }
  selection_map.finish();

  GearboxProfile profile = pattern;
  profile.origin.clear();
  profile.name = pattern.name + " (extracted)";
  profile.description =
      fmt::format("Extracted by gearshift extract from {} recording(s) with pattern {}",
                  recordings.size(), pattern.name);
  profile.notes.clear();
  for (const io::Recording& rec : recordings) {
    profile.notes.push_back("recording: " + rec.origin);
  }
  profile.notes.push_back(
      "measured: plane positions, engaged positions, push/pull branches, selection curves, "
      "synchronization plateau (see docs/extraction.md)");
  profile.notes.push_back(
      "from the pattern " + pattern.name +
      ": grid (lane, gate widths, walls, hysteresis), end-stop stiffness and damping, damping, "
      "backlash, and every value the recordings do not reach");
  for (std::size_t p = 0; p < pattern.planes.size(); ++p) {
    profile.planes[p].selection_m = result.planes[p].selection_m;
  }

  // Per gear: engaged position, synchronization, branches, and the samples
  // across its gate (fitted once the lane's curve is known, below).
  std::vector<Knots> across_samples(pattern.gears.size());
  const double fit_share = 0.5;
  for (std::size_t g = 0; g < pattern.gears.size(); ++g) {
    const GearProfile& base = pattern.gears[g];
    GearResult& gear = result.gears[g];
    GearProfile& out = profile.gears[g];
    report(segment_share +
               fit_share * static_cast<double>(g) / static_cast<double>(pattern.gears.size()),
           "fitting gear " + base.name);
    if (gear.from_pattern) {
      gear.engaged_m = base.engaged_m;
      gear.push_knots = base.push.x().size();
      gear.pull_knots = base.pull.x().size();
      continue;
    }
    std::vector<double> engaged;
    std::vector<double> peaks;
    std::vector<double> impulses;
    std::vector<double> plateau_lo;
    std::vector<double> plateau_hi;
    BranchSamples push;
    BranchSamples pull;
    std::vector<double> blocker_s;  // every hold at the blocker, static or dynamic
    std::vector<double> blocker_f;
    double blocker_force_noise_n = 0.0;  // sample-weighted mean of the recordings' noise
    double blocker_position_noise_m = 0.0;
    // Synchronization plateaus; a static engagement can hold at the blocker
    // too (the ring indexes only under some force), far below the gear's
    // dynamic synchronization: such a hold stays out of the sync means but
    // still measures the blocker's stiffness.
    double highest_peak = 0.0;
    for (const Attributed& a : work[g].excursions) {
      RepetitionResult& rep = gear.repetitions[a.result_index];
      if (a.excursion->sync) {
        rep.sync =
            measure_sync(recordings[a.recording], *a.excursion->sync, a.excursion->direction);
        highest_peak = std::max(highest_peak, rep.sync->peak_n);
      }
    }
    for (const Attributed& a : work[g].excursions) {
      RepetitionResult& rep = gear.repetitions[a.result_index];
      rep.dynamic = rep.sync && rep.sync->peak_n >= kStaticHoldFraction * highest_peak;
    }
    for (const Attributed& a : work[g].excursions) {
      const io::Recording& rec = recordings[a.recording];
      const Segmentation& seg = segmentations[a.recording];
      const Excursion& x = *a.excursion;
      const double d = x.direction;
      engaged.push_back(x.engaged->position_m);
      const RepetitionResult& rep = gear.repetitions[a.result_index];
      const bool dynamic = rep.dynamic;
      if (dynamic) {
        peaks.push_back(rep.sync->peak_n);
        impulses.push_back(rep.sync->impulse_n_s);
        std::vector<double> s_on_plateau;
        for (std::size_t i = x.sync->begin; i < x.sync->end; ++i) {
          s_on_plateau.push_back(d * rec.engagement_m[i]);
        }
        plateau_lo.push_back(quantile_of(s_on_plateau, 0.05));
        plateau_hi.push_back(quantile_of(s_on_plateau, 0.95));
      }
      // Force along s less the damping the renderer adds back (renderer:
      // F = profile(s) + damping * v), so rendering reproduces the recording.
      const auto add = [&](BranchSamples& branch, std::size_t i) {
        const double v = d * seg.engagement_velocity_m_s[i];
        branch.s.push_back(d * rec.engagement_m[i]);
        branch.force.push_back(d * rec.force_engagement_n[i] - base.damping_n_s_per_m * v);
      };
      // Across the gate: the force along selection where the knob is in this
      // gear's gate past the lane's edge, less the selection damping the
      // renderer adds back.
      const double plane_m = result.planes[base.plane].selection_m;
      for (std::size_t i = x.begin; i < x.end; ++i) {
        const double s_i = d * rec.engagement_m[i];
        if (s_i > profile.grid.neutral_lane_half_width_m + kAcrossFromLaneM &&
            std::abs(rec.selection_m[i] - plane_m) <= profile.grid.gate_half_width_m) {
          across_samples[g].x.push_back(s_i);
          across_samples[g].y.push_back(rec.force_selection_n[i] -
                                        pattern.selection.damping_n_s_per_m *
                                            seg.selection_velocity_m_s[i]);
        }
      }
      // A branch holds the samples moving its way: a bounce back toward the
      // gear on the way out (or the reverse) is neither push nor pull.
      const double still = seg_options.plateau_speed_m_per_s;
      if (x.sync) {
        for (std::size_t i = x.sync->begin; i < x.sync->end; ++i) {
          blocker_s.push_back(d * rec.engagement_m[i]);
          blocker_f.push_back(d * rec.force_engagement_n[i]);
        }
        const auto n = static_cast<double>(x.sync->end - x.sync->begin);
        blocker_force_noise_n += n * noise[a.recording].force_n;
        blocker_position_noise_m += n * noise[a.recording].position_m;
      }
      for (std::size_t i = x.begin; i < x.push_end; ++i) {
        if (x.sync && i >= x.sync->begin && i < x.sync->end) {
          continue;  // the hold is overlaid below as the blocker's line
        }
        if (d * seg.engagement_velocity_m_s[i] > -still) {
          add(push, i);
        }
      }
      // The engaged hold is a stable point of both strokes: the knob comes
      // to rest there after a push (or a rebound) as well as before the
      // pull, and the renderer gives the branch of its last travel. So both
      // branches pass through the hold's force, instead of the push branch
      // ending on the braking of a fast free fly.
      for (std::size_t i = x.push_end; i < x.pull_begin; ++i) {
        add(push, i);
        if (a.use_pull) {
          add(pull, i);
        }
      }
      if (a.use_pull) {
        for (std::size_t i = x.pull_begin; i < x.end; ++i) {
          if (d * seg.engagement_velocity_m_s[i] < still) {
            add(pull, i);
          }
        }
      }
    }
    std::optional<BlockerLine> blocker;
    if (!blocker_s.empty()) {
      const auto n = static_cast<double>(blocker_s.size());
      blocker = blocker_line(blocker_s, blocker_f, blocker_force_noise_n / n,
                             blocker_position_noise_m / n);
      if (blocker) {
        gear.blocker_stiffness_n_per_m = blocker->stiffness_n_per_m;
      }
    }
    gear.engaged_m = mean_of(engaged);
    gear.dynamic_repetitions = peaks.size();
    if (!peaks.empty()) {
      gear.sync_peak_n = mean_of(peaks);
      gear.sync_impulse_n_s = mean_of(impulses);
    }

    // Coordinates: the pattern's s stretched below its engaged position and
    // shifted beyond it, so its end-stop knots follow the measured position.
    const double ratio = gear.engaged_m / base.engaged_m;
    const auto map_s = [&](double s) {
      return s <= base.engaged_m ? s * ratio : s - base.engaged_m + gear.engaged_m;
    };
    out.engaged_m = gear.engaged_m;
    out.end_stop_m = map_s(base.end_stop_m);
    out.engage_threshold_m = std::min(base.engage_threshold_m * ratio, out.engaged_m);
    out.disengage_threshold_m = std::max(base.disengage_threshold_m * ratio,
                                         profile.grid.neutral_lane_half_width_m + 0.001);
    out.sync_start_m = base.sync_start_m * ratio;
    out.sync_end_m = base.sync_end_m * ratio;
    // The ring indexes after the measured impulse (gearbox::SyncRelease),
    // not where the fitted branch happens to drop, if it blocked in every
    // repetition (at least two): a ring that releases by impulse blocks every
    // time. A static engagement's hold (engine off) ends when the push
    // reaches the index force, in some repetitions without any hold, and
    // keeps the release of its branch.
    const bool blocked_every_time = peaks.size() >= 2 && peaks.size() == engaged.size();
    out.sync_impulse_n_s = blocked_every_time ? gear.sync_impulse_n_s.value_or(0.0) : 0.0;
    std::optional<std::pair<double, double>> plateau;
    if (!plateau_lo.empty()) {
      double lo = mean_of(plateau_lo);
      double hi = mean_of(plateau_hi);
      if (hi - lo < kMinPlateauWidthM) {
        const double middle = 0.5 * (lo + hi);
        lo = middle - 0.5 * kMinPlateauWidthM;
        hi = middle + 0.5 * kMinPlateauWidthM;
      }
      plateau = std::make_pair(lo, hi);
      const double start = lo - kSyncWindowMarginM;
      const double end = hi + kSyncWindowMarginM;
      if (start > 0.0 && end < out.engage_threshold_m) {
        out.sync_start_m = start;
        out.sync_end_m = end;
      }
    }
    if (!(out.disengage_threshold_m < out.engage_threshold_m) ||
        !(out.sync_end_m < out.engage_threshold_m)) {
      throw InputError("extract",
                       fmt::format("gear {}: the measured engaged position {} leaves no room for "
                                   "the pattern's thresholds (expected it near the pattern's {})",
                                   gear.name, mm(gear.engaged_m), mm(base.engaged_m)));
    }

    const auto fit_branch = [&](const BranchSamples& samples, const Curve& fallback,
                                const std::string& key) {
      Knots mapped = knots_of(fallback);
      for (double& x : mapped.x) {
        x = map_s(x);
      }
      // Least squares over the samples, not over bin means: the validation's
      // error weighs every sample, so a position where the knob spends time
      // (a hold) weighs as much as it does there.
      Knots measured;
      const Knots binned = bin_average(samples.s, samples.force, options.branch_bin_m);
      if (binned.x.size() >= 4) {
        measured = fit_knots(Knots{samples.s, samples.force}, options.branch_min_segment_m,
                             options.branch_max_segments, options.branch_max_candidates);
      }
      Knots knots = pin_neutral(
          extend_with(measured, mapped, 0.0, out.end_stop_m, 0.5 * options.branch_min_segment_m),
          kNeutralRampM);
      if (plateau && key == "push" && gear.sync_peak_n) {
        const double margin = 0.5 * options.branch_min_segment_m;
        const double peak = *gear.sync_peak_n;
        const double foot =
            blocker_f.empty() ? peak : std::min(peak, quantile_of(blocker_f, kBlockerFootQuantile));
        const double lo = blocker ? blocker->position_at(foot) : 0.0;
        const double hi = blocker ? blocker->position_at(peak) : 0.0;
        if (blocker && lo > margin && hi - lo < kMaxBlockerTravelM &&
            hi + margin < out.engage_threshold_m) {
          knots = overlay_segment(knots, lo, foot, hi, peak, margin);
        } else {
          knots = overlay_segment(knots, plateau->first, peak, plateau->second, peak, margin);
        }
      }
      return make_curve(knots, pattern, fmt::format("gears[{}].{}", g, key));
    };
    out.push = fit_branch(push, base.push, "push");
    out.pull = fit_branch(pull, base.pull, "pull");
    gear.push_knots = out.push.x().size();
    gear.pull_knots = out.pull.x().size();
  }

  if (std::optional<std::string> mixed = mixed_kinds_warning(result.gears)) {
    result.warnings.push_back(*mixed);
  }

  // Lane: the pattern's stops mapped to the measured planes, widened to
  // what the knob reached and to hold every gate.
  report(segment_share + fit_share, "fitting selection curves");
  gearbox::VirtualGrid& grid = profile.grid;
  grid.selection_min_m = selection_map(pattern.grid.selection_min_m);
  grid.selection_max_m = selection_map(pattern.grid.selection_max_m);
  if (!lane_x.empty()) {
    grid.selection_min_m =
        std::min(grid.selection_min_m, *std::min_element(lane_x.begin(), lane_x.end()));
    grid.selection_max_m =
        std::max(grid.selection_max_m, *std::max_element(lane_x.begin(), lane_x.end()));
  }
  for (const gearbox::Plane& plane : profile.planes) {
    grid.selection_min_m =
        std::min(grid.selection_min_m, plane.selection_m - grid.gate_half_width_m);
    grid.selection_max_m =
        std::max(grid.selection_max_m, plane.selection_m + grid.gate_half_width_m);
  }

  Knots pattern_lane = pattern_selection_knots(pattern);
  for (double& x : pattern_lane.x) {
    x = selection_map(x);
  }
  Knots measured_lane;
  if (lane_binned.x.size() >= 4 &&
      lane_binned.x.back() - lane_binned.x.front() >= kMinCrossgateSpanM) {
    measured_lane = fit_knots(lane_binned, options.selection_min_segment_m,
                              options.selection_max_segments, options.selection_max_candidates);
    result.crossgate_measured = true;
  } else {
    result.warnings.push_back(fmt::format(
        "no crossgate registrations spanning {} or more in the neutral lane: the selection "
        "curves are the pattern's, moved to the measured planes",
        mm(kMinCrossgateSpanM)));
  }
  const Knots lane = extend_with(measured_lane, pattern_lane, grid.selection_min_m,
                                 grid.selection_max_m, 0.5 * options.selection_min_segment_m);

  // Across each gate (format version 2): what the hand held sideways there,
  // from the lane's curve at the plane at the lane's edge (no step where the
  // gate takes over) to the end stop. A box whose selection springs let go
  // in the gates gives about zero; one whose springs act there, their force.
  for (std::size_t g = 0; g < profile.gears.size(); ++g) {
    GearProfile& out = profile.gears[g];
    const Knots& samples = across_samples[g];
    if (samples.x.size() < kMinAcrossSamples) {
      continue;
    }
    const auto [lo, hi] = std::minmax_element(samples.x.begin(), samples.x.end());
    if (*hi - *lo < kMinAcrossSpanM) {
      continue;
    }
    const double lane_edge = profile.grid.neutral_lane_half_width_m;
    const Knots measured =
        fit_knots(samples, kAcrossMinSegmentM, kAcrossMaxSegments, options.branch_max_candidates);
    std::vector<std::pair<double, double>> points{
        {lane_edge, interpolate(lane, profile.planes[out.plane].selection_m)}};
    for (std::size_t k = 0; k < measured.x.size(); ++k) {
      if (measured.x[k] > lane_edge + kAcrossFromLaneM && measured.x[k] < out.end_stop_m) {
        points.emplace_back(measured.x[k], measured.y[k]);
      }
    }
    points.emplace_back(out.end_stop_m, measured.y.back());
    out.across =
        make_curve(clean_knots(std::move(points)), pattern, fmt::format("gears[{}].across", g));
    ++result.gears_with_across;
  }
  // The neutral detents are met wherever the knob reaches the lane's edge
  // (a ridge along the lane acts between the planes too; a centred notch
  // acts all along the lane as well).
  profile.grid.lane_detent = gearbox::LaneDetent::Lane;

  gearbox::SelectionProfiles& selection = profile.selection;
  const GearProfile* reverse_gear = pattern.find_gear(kReverseGear);
  if (reverse_gear == nullptr) {
    selection.crossgate = make_curve(lane, pattern, "selection.crossgate");
  } else {
    const int side = pattern.selection.reverse_side;
    double boundary = selection_map(pattern.selection.reverse_boundary_m);
    // Keep the boundary out of every gate (loader rule); fall back to the
    // midpoint between R's plane and its neighbour.
    const std::size_t r_plane = reverse_gear->plane;
    const bool clear =
        std::all_of(profile.planes.begin(), profile.planes.end(), [&](const gearbox::Plane& p) {
          return std::abs(p.selection_m - boundary) >= grid.gate_half_width_m;
        });
    if (!clear) {
      const std::size_t neighbour = side < 0 ? r_plane + 1 : r_plane - 1;
      boundary =
          0.5 * (profile.planes[r_plane].selection_m + profile.planes[neighbour].selection_m);
    }
    const double at_boundary = interpolate(lane, boundary);
    std::vector<std::pair<double, double>> crossgate_points{{boundary, at_boundary}};
    std::vector<std::pair<double, double>> reverse_points{{boundary, at_boundary}};
    for (std::size_t i = 0; i < lane.x.size(); ++i) {
      const bool beyond = (lane.x[i] - boundary) * side > 0.0;
      (beyond ? reverse_points : crossgate_points).emplace_back(lane.x[i], lane.y[i]);
    }
    selection.reverse_boundary_m = boundary;
    selection.reverse_side = side;
    selection.crossgate =
        make_curve(clean_knots(std::move(crossgate_points)), pattern, "selection.crossgate");
    selection.reverse =
        make_curve(clean_knots(std::move(reverse_points)), pattern, "selection.reverse");
    result.reverse_knots = selection.reverse.x().size();
  }
  result.crossgate_knots = selection.crossgate.x().size();

  // The profile must load: parse the written form back (same checks as any file).
  report(0.95, "checking the profile");
  result.profile =
      io::parse_gearbox_profile(io::format_gearbox_profile(profile), "extracted profile");
  report(1.0, "done");
  return result;
}

}  // namespace gearshift::extract
