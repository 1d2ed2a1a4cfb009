// Segmenting a recording (io/recording.hpp) into maneuvers (thesis 6.2.1.2,
// 6.2.2.2): engagements are excursions out of the neutral lane along the
// engagement axis, each split into its phases by stable points (plateaus of
// position over time); crossgate registrations are the motion along the
// selection axis inside the neutral lane, outside any engagement.
//
// Nothing here knows the shift pattern beyond the lane width: which gear an
// excursion belongs to (plane and direction) is decided in extraction.hpp.
// Off the tick (allocates); every function is deterministic.
#pragma once

#include <cstddef>
#include <optional>
#include <string_view>
#include <vector>

#include "gearshift/io/recording.hpp"

namespace gearshift::extract {

struct SegmentationOptions {
  // |engagement| below this is the neutral lane (the pattern's
  // grid.neutral_lane_half_width_m).
  double lane_half_width_m{0.006};
  // An excursion counts as an engagement attempt once |engagement| exceeds
  // the lane by this much (assumption: an attempt reaches the synchronizer
  // at ~15 mm; a bounce off the neutral detent stays below ~10 mm).
  double min_depth_beyond_lane_m{0.006};
  // Centred moving average before differentiating (assumption: 10 ms keeps
  // the 0.05 mm position noise at ~2 mm/s in the velocity at 1 kHz).
  double smoothing_s{0.010};
  // A stable point: |smoothed velocity| below this for at least
  // min_plateau_s (assumption: the knob creeps at < 10 mm/s against the
  // blocker; a motion between points runs at >= 50 mm/s).
  double plateau_speed_m_per_s{0.010};
  double min_plateau_s{0.030};
  // The synchronization plateau is looked for with a looser speed: the knob
  // creeps into the compliant blocker while the force ramps up (assumption:
  // < 30 mm/s, against >= 100 mm/s of free travel).
  double sync_speed_m_per_s{0.030};
  // Edges of the synchronization plateau are placed where the position,
  // corrected for the blocker's compliance (position regressed on force over
  // the plateau), leaves the plateau level by more than this for 3 samples in
  // a row (assumption: 3 sigma of the 0.05 mm noise, margin for a contact
  // that is not quite linear; 3 in a row by chance ~1e-8). The correction also makes the release
  // show at once: the force drops while the knob has not moved yet.
  double plateau_edge_m{0.00015};
  // A plateau during the push counts as synchronization only if the force
  // along s on it (its upper decile) exceeds the push phase's median by this much (assumption:
  // the sync plateau is 25-150 N against ~4 N of free travel,
  // and a static engagement's strut and friction stay below ~20 N).
  double min_sync_force_rise_n{20.0};
  // ... and only if the knob travels less than this on it (5 to 95 %):
  // the blocker contact is stiff (assumption: >= 100 N/mm under <= 150 N),
  // while a slow static push moves on through its strut bump.
  double max_sync_travel_m{0.0015};
};

// A stable point: samples [begin, end) where the knob is nearly still.
struct Plateau {
  std::size_t begin{0};
  std::size_t end{0};
  double start_s{0.0};
  double end_s{0.0};       // time of the last sample inside
  double position_m{0.0};  // median of the raw position over the plateau
  double duration_s() const noexcept { return end_s - start_s; }
};

// Phases of an engagement along s (thesis 3.3, 5.3). A static engagement (engine
// off) has no Sync and no FreeFly: FreeTravel runs up to Engaged.
enum class Phase { Neutral, FreeTravel, Sync, FreeFly, Engaged, Return };
std::string_view to_string(Phase phase) noexcept;

struct PhaseSpan {
  Phase phase{Phase::Neutral};
  std::size_t begin{0};  // samples [begin, end)
  std::size_t end{0};
};

// One excursion out of the neutral lane along engagement (an engagement
// attempt), samples [begin, end): from the last sample at the neutral rest
// before it (engagement crossing zero) to the first one back.
struct Excursion {
  std::size_t begin{0};
  std::size_t end{0};
  std::size_t lane_exit{0};   // first sample beyond the lane
  std::size_t lane_entry{0};  // first sample back inside the lane (end if never)
  int direction{+1};          // sign of engagement toward the gear
  std::size_t deepest{0};     // sample of the largest s (smoothed)
  double deepest_m{0.0};      // that s
  double selection_m{0.0};    // median selection while beyond the lane (in the gate)
  bool starts_at_rest{true};  // false if the recording begins inside it
  bool ends_at_rest{true};    // false if the recording ends inside it
  // Plateaus of the excursion; their position_m is the gear coordinate s.
  std::optional<Plateau> sync;     // synchronization plateau (dynamic engagement)
  std::optional<Plateau> engaged;  // the engaged hold (deepest long stable point)
  // Push branch: samples [begin, push_end) moving toward the gear; pull
  // branch: [pull_begin, end) moving back. The hold between is neither.
  std::size_t push_end{0};
  std::size_t pull_begin{0};
  std::vector<PhaseSpan> phases;  // in time order, covering [begin, end)
};

struct Segmentation {
  std::vector<Excursion> excursions;  // in time order
  // Crossgate registrations: samples inside the neutral lane, outside every
  // excursion, moving along selection (|smoothed velocity| above the
  // plateau speed).
  std::vector<std::size_t> crossgate_samples;
  // Stable points in the neutral lane (both axes still), e.g. the rest point.
  std::vector<Plateau> neutral_plateaus;
  // Smoothed signals, one per sample (reused by extraction).
  std::vector<double> selection_smooth_m;
  std::vector<double> engagement_smooth_m;
  std::vector<double> selection_velocity_m_s;
  std::vector<double> engagement_velocity_m_s;
};

// Centred moving average over +-half_window_s (by sample count from the
// median sample interval; shrinks at the ends).
std::vector<double> moving_average(const std::vector<double>& time_s,
                                   const std::vector<double>& values, double half_window_s);
// Central difference over +-half_window_s (one-sided at the ends).
std::vector<double> central_difference(const std::vector<double>& time_s,
                                       const std::vector<double>& values, double half_window_s);

// Stable points of `position_m` within samples [from, to): maximal runs where
// |velocity_m_s| < max_speed lasting at least min_duration_s.
std::vector<Plateau> find_plateaus(const std::vector<double>& time_s,
                                   const std::vector<double>& position_m,
                                   const std::vector<double>& velocity_m_s, double max_speed,
                                   double min_duration_s, std::size_t from, std::size_t to);

// Throws InputError(recording.origin, ...) for an inconsistent recording
// (see io::Recording::check) or non-positive options.
Segmentation segment_recording(const io::Recording& recording, const SegmentationOptions& options);

}  // namespace gearshift::extract
