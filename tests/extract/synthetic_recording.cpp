#include "synthetic_recording.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "gearshift/core/random.hpp"
#include "gearshift/gearbox/curve.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/io/recording.hpp"

namespace gearshift::extract::testing {
namespace {

using gearbox::Curve;
using gearbox::GearboxProfile;
using gearbox::GearProfile;

struct Clean {
  double selection_m;
  double engagement_m;
  double force_selection_n;
  double force_engagement_n;
};

double min_jerk(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
}

// Noise-free samples on a fixed time grid, built segment by segment.
class Timeline {
 public:
  explicit Timeline(double rate_hz) : dt_(1.0 / rate_hz) {}

  // Emits the samples with time in [now, now + duration); `at(local_t)` gives
  // the clean sample at local time local_t in [0, duration).
  template <typename Fn>
  void segment(double duration_s, Fn at) {
    const double end = start_ + duration_s;
    while (time(next_) < end - 1e-12) {
      samples_.push_back(at(time(next_) - start_));
      times_.push_back(time(next_));
      ++next_;
    }
    start_ = end;
  }
  double now() const { return start_; }
  double time(std::size_t k) const { return static_cast<double>(k) * dt_; }
  const std::vector<Clean>& samples() const { return samples_; }
  const std::vector<double>& times() const { return times_; }

 private:
  double dt_;
  double start_{0.0};
  std::size_t next_{0};
  std::vector<Clean> samples_;
  std::vector<double> times_;
};

// Numerical derivative of a path (for the damping terms).
template <typename Path>
double rate_of(Path path, double t) {
  constexpr double kStep = 1e-5;
  return (path(t + kStep) - path(t - kStep)) / (2.0 * kStep);
}

// Truth gear: the profile's gear with its engaged position moved; the
// profile's curves are stretched below the engaged position and shifted
// beyond it.
struct TruthGear {
  const GearProfile* gear;
  double engaged_m;
  double plane_m;
  Curve quasi_static_push;  // push with the synchronization plateau removed
  double blocker_m;
  double sync_force_n;

  double to_profile_s(double s) const {
    return s <= engaged_m ? s * gear->engaged_m / engaged_m : s - engaged_m + gear->engaged_m;
  }
  double push_n(double s) const { return quasi_static_push(to_profile_s(s)); }
  double pull_n(double s) const { return gear->pull(to_profile_s(s)); }
};

double max_over(const Curve& curve, double from, double to) {
  double best = curve(from);
  for (int i = 1; i <= 200; ++i) {
    best = std::max(best, curve(from + (to - from) * i / 200.0));
  }
  return best;
}

TruthGear make_truth_gear(const GearboxProfile& profile, const GearProfile& gear, double engaged_m,
                          double plane_m) {
  // The plateau knots lie between just after sync_start and a little after
  // sync_end (docs/gearbox-format.md: plateau 16-16.8 mm, drop at 18 mm).
  const double cut_from = gear.sync_start_m + 0.0005;
  const double cut_to = gear.sync_end_m + 0.0015;
  std::vector<double> x;
  std::vector<double> y;
  for (std::size_t i = 0; i < gear.push.x().size(); ++i) {
    const double xi = gear.push.x()[i];
    if (xi > cut_from && xi < cut_to) {
      continue;
    }
    x.push_back(xi);
    y.push_back(gear.push.y()[i]);
  }
  TruthGear truth{&gear,
                  engaged_m,
                  plane_m,
                  Curve(std::move(x), std::move(y), profile.interpolation, "synthetic"),
                  cut_from * engaged_m / gear.engaged_m,
                  max_over(gear.push, gear.sync_start_m, gear.sync_end_m)};
  return truth;
}

double profile_selection_force_n(const GearboxProfile& profile, double selection_m) {
  const gearbox::SelectionProfiles& s = profile.selection;
  const bool reverse =
      !s.reverse.empty() && (selection_m - s.reverse_boundary_m) * s.reverse_side > 0.0;
  return reverse ? s.reverse(selection_m) : s.crossgate(selection_m);
}

}  // namespace

double truth_selection_force_n(const GearboxProfile& profile, const SyntheticTruth& truth,
                               double selection_m) {
  // Shift by the offset of the nearest truth plane, so each crossgate detent
  // stays centred on its (moved) plane.
  std::size_t nearest = 0;
  for (std::size_t p = 1; p < truth.plane_selection_m.size(); ++p) {
    if (std::abs(truth.plane_selection_m[p] - selection_m) <
        std::abs(truth.plane_selection_m[nearest] - selection_m)) {
      nearest = p;
    }
  }
  const double offset = truth.plane_selection_m.empty() ? 0.0
                                                        : truth.plane_selection_m[nearest] -
                                                              profile.planes[nearest].selection_m;
  return profile_selection_force_n(profile, selection_m - offset);
}

SyntheticRecording make_synthetic_recording(const GearboxProfile& profile,
                                            const SyntheticOptions& options) {
  SyntheticRecording out;
  Random random(options.seed);
  Timeline line(options.rate_hz);
  const double selection_damping = profile.selection.damping_n_s_per_m;
  // The knob's blocker contact compliance during synchronization (assumption: stiff, 300 N/mm).
  constexpr double kBlockerStiffnessNPerM = 3.0e5;

  for (std::size_t p = 0; p < profile.planes.size(); ++p) {
    const double offset = options.plane_offsets_m.empty()
                              ? 0.0
                              : options.plane_offsets_m[p % options.plane_offsets_m.size()];
    out.truth.plane_selection_m.push_back(profile.planes[p].selection_m + offset);
  }
  std::vector<TruthGear> gears;
  for (std::size_t g = 0; g < profile.gears.size(); ++g) {
    const double offset = options.engaged_offsets_m.empty()
                              ? 0.0
                              : options.engaged_offsets_m[g % options.engaged_offsets_m.size()];
    const GearProfile& gear = profile.gears[g];
    out.truth.engaged_m.push_back(gear.engaged_m + offset);
    gears.push_back(make_truth_gear(profile, gear, gear.engaged_m + offset,
                                    out.truth.plane_selection_m[gear.plane]));
  }

  double selection_now = 0.0;
  const auto selection_force_n = [&out](const GearboxProfile& box, double x) {
    return truth_selection_force_n(box, out.truth, x);
  };
  const auto hold = [&](double duration_s, double selection_m, double engagement_m,
                        double force_engagement_n = 0.0) {
    const bool lane = std::abs(engagement_m) < profile.grid.neutral_lane_half_width_m;
    const double f_sel = lane ? selection_force_n(profile, selection_m) : 0.0;
    line.segment(duration_s, [=](double) {
      return Clean{selection_m, engagement_m, f_sel, force_engagement_n};
    });
  };
  const auto move_selection = [&](double to_m, double speed_m_s) {
    const double from = selection_now;
    const double distance = std::abs(to_m - from);
    if (distance < 1e-4) {
      selection_now = to_m;
      return;
    }
    const double duration = std::max(0.2, 1.875 * distance / speed_m_s);
    const auto path = [=](double t) { return from + (to_m - from) * min_jerk(t / duration); };
    line.segment(duration, [&, path](double t) {
      const double x = path(t);
      return Clean{x, 0.0, selection_force_n(profile, x) + selection_damping * rate_of(path, t),
                   0.0};
    });
    selection_now = to_m;
  };
  // A motion along s of gear `g` in its gate; force = branch(s) + damping * ds/dt.
  const auto move_s = [&](const TruthGear& g, double duration_s, double selection_m, auto path,
                          bool pushing) {
    const double d = g.gear->direction;
    const double c = g.gear->damping_n_s_per_m;
    line.segment(duration_s, [=, &g](double t) {
      const double s = path(t);
      const double branch = pushing ? g.push_n(s) : g.pull_n(s);
      return Clean{selection_m, d * s, 0.0, d * (branch + c * rate_of(path, t))};
    });
  };

  std::vector<std::size_t> order;
  for (std::size_t g = 0; g < profile.gears.size(); ++g) {
    if (options.gears.empty() || std::find(options.gears.begin(), options.gears.end(),
                                           profile.gears[g].name) != options.gears.end()) {
      order.push_back(g);
    }
  }

  std::size_t engagement_index = 0;
  const auto engage = [&](std::size_t g, bool dynamic) {
    const TruthGear& gear = gears[g];
    const double d = gear.gear->direction;
    const bool aborted = std::find(options.aborted.begin(), options.aborted.end(),
                                   engagement_index) != options.aborted.end();
    ++engagement_index;
    SyntheticEvent event;
    event.gear = gear.gear->name;
    event.dynamic = dynamic;
    event.aborted = aborted;
    hold(0.3, selection_now, 0.0);
    const double gate = gear.plane_m + options.aim_sigma_m * random.normal();
    move_selection(gate, 0.12);
    hold(0.15, gate, 0.0);
    event.start_s = line.now();
    const double engaged = gear.engaged_m;
    double reached = engaged;
    if (!dynamic && !aborted) {
      const double duration = 0.5;
      move_s(
          gear, duration, gate, [=](double t) { return engaged * min_jerk(t / duration); }, true);
    } else {
      // Approach arriving at speed, hold at the blocker while the force
      // ramps to the peak, then the sleeve moves on at once.
      const double blocker = gear.blocker_m;
      const double approach = 0.3;
      move_s(
          gear, approach, gate,
          [=](double t) {
            const double u = std::clamp(t / approach, 0.0, 1.0);
            return blocker * u * u * u;
          },
          true);
      const double hold_s = 0.1 + 0.2 * random.uniform();
      const double peak = gear.sync_force_n * (aborted ? 0.5 : random.uniform(0.9, 1.1));
      const double start_force = gear.push_n(blocker);
      // The hand's force rises like a first-order response while the lever
      // is blocked (assumption), highest at the release.
      const double tau = hold_s / 3.0;
      const auto force_at = [=](double t) {
        const double u = std::min(t, hold_s);
        return start_force +
               (peak - start_force) * (1.0 - std::exp(-u / tau)) / (1.0 - std::exp(-hold_s / tau));
      };
      const std::size_t first = line.samples().size();
      line.segment(hold_s, [=](double t) {
        const double force = force_at(t);
        return Clean{gate, d * (blocker + (force - start_force) / kBlockerStiffnessNPerM), 0.0,
                     d * force};
      });
      const std::size_t last = line.samples().size();  // exclusive
      event.sync_start_s = line.times()[first];
      event.sync_end_s = line.times()[last - 1];
      double impulse = 0.0;
      double max_force = -1e300;
      for (std::size_t k = first; k < last; ++k) {
        const double force = d * line.samples()[k].force_engagement_n;
        max_force = std::max(max_force, force);
        if (k > first) {
          impulse += 0.5 * (force + d * line.samples()[k - 1].force_engagement_n) *
                     (line.times()[k] - line.times()[k - 1]);
        }
      }
      event.sync_peak_n = max_force;
      event.sync_impulse_n_s = impulse;
      const double held = blocker + (force_at(hold_s) - start_force) / kBlockerStiffnessNPerM;
      if (aborted) {
        reached = held;
      } else {
        const double release = 0.2;
        move_s(
            gear, release, gate,
            [=](double t) {
              const double u = std::clamp(t / release, 0.0, 1.0);
              return held + (engaged - held) * (1.0 - (1.0 - u) * (1.0 - u) * (1.0 - u));
            },
            true);
      }
    }
    if (!aborted) {
      hold(0.3, gate, d * engaged);
    }
    const double back = 0.4;
    move_s(
        gear, back, gate, [=](double t) { return reached * (1.0 - min_jerk(t / back)); }, false);
    event.end_s = line.now();
    hold(0.2, gate, 0.0);
    selection_now = gate;
    move_selection(0.0, 0.12);
    out.truth.events.push_back(event);
  };

  for (std::size_t rep = 0; rep < options.static_repetitions; ++rep) {
    for (const std::size_t g : order) {
      engage(g, false);
    }
  }
  for (std::size_t rep = 0; rep < options.dynamic_repetitions; ++rep) {
    for (const std::size_t g : order) {
      engage(g, true);
    }
  }
  if (options.crossgate) {
    hold(0.3, 0.0, 0.0);
    move_selection(profile.grid.selection_min_m + 0.0005, 0.04);
    hold(0.2, selection_now, 0.0);
    move_selection(profile.grid.selection_max_m - 0.0005, 0.04);
    hold(0.2, selection_now, 0.0);
    move_selection(0.0, 0.04);
  }
  hold(0.3, 0.0, 0.0);

  io::Recording& rec = out.recording;
  rec.origin = "synthetic-" + profile.name + ".csv";
  rec.add_meta("gearbox", profile.name);
  rec.add_meta("synthetic", "kinematic test generator (tests/extract/synthetic_recording.cpp)");
  for (std::size_t k = 0; k < line.samples().size(); ++k) {
    const Clean& c = line.samples()[k];
    rec.push_back(line.times()[k], c.selection_m + options.position_noise_m * random.normal(),
                  c.engagement_m + options.position_noise_m * random.normal(),
                  c.force_selection_n + options.force_noise_n * random.normal(),
                  c.force_engagement_n + options.force_noise_n * random.normal());
  }
  return out;
}

}  // namespace gearshift::extract::testing
