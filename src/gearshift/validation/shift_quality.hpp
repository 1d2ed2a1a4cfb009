// Shift quality of a recording judged against a gearbox profile's windows
// (docs/validation.md): the recording is cut into
// engagements (one excursion of the knob from the neutral lane into a gate and
// back), each sample gets a gear, a phase of the engagement and a stroke
// (push toward the gear or pull back), and the shift-quality metrics are
// computed per gear: synchronizer peak and impulse, second bump and its ratio
// to the sync peak, effort integral, neutral and in-gear detents, hysteresis,
// free play in gear, and the crossgate forces in the neutral lane.
//
// Off-line analysis (allocates, never called from the tick). Positions are in
// the recording's frame, which the profile shares (knob displacement from the
// neutral rest point; docs/recording-format.md, docs/gearbox-format.md).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/io/recording.hpp"

namespace gearshift::validation {

// Zero-phase smoothing of samples y(t) at any (strictly increasing) sample
// times: a least-squares quadratic over the samples within +-half_window_s of
// each one (a Savitzky-Golay filter that tolerates uneven sampling). Fewer
// than three samples in a window fall back to a line, one sample to itself.
struct SmoothedSignal {
  std::vector<double> value;
  std::vector<double> derivative;  // d value / dt of the local fit
};
SmoothedSignal smooth_local_quadratic(const std::vector<double>& time_s,
                                      const std::vector<double>& y, double half_window_s);

enum class Phase {
  NeutralDetent,    // s below the neutral lane's half width
  FreeTravel,       // up to the pre-sync ramp
  Sync,             // pre-sync ramp, blocking and unblocking
  FreeFly,          // after unblocking, before the dog teeth meet
  SecondBump,       // dog teeth: around the push curve's bump
  FinalEngagement,  // pull-in by the in-gear detent, up to the engage threshold
  Engaged,          // engaged, in-gear detent and end stop
};
inline constexpr std::size_t kPhaseCount = 7;
const char* to_string(Phase phase) noexcept;

enum class Stroke { Push, Pull };
const char* to_string(Stroke stroke) noexcept;

// Pre-sync starts this far before sync_start_m; the phase ends this far after
// sync_end_m so that it holds the unblocking drop (assumption, shipped
// profiles: ramp from 14 mm, plateau 16-16.8 mm, drop by 19 mm).
inline constexpr double kPreSyncMarginM = 0.001;
inline constexpr double kUnblockMarginM = 0.002;
// Half width of the second-bump phase around the bump (assumption: the
// shipped bumps rise and fall within 1 mm; a second bump lasts 10-20 ms at
// the knob).
inline constexpr double kSecondBumpHalfWidthM = 0.0015;
// An engagement starts and ends where the knob is back within this margin of
// its closest approach to neutral between two excursions (assumption: well
// above the smoothed position noise, ~0.02 mm for 0.05 mm sensor noise, and
// well below the neutral detent's crest at 2-3 mm).
inline constexpr double kRestMarginM = 0.00025;
// Smoothing of forces before peaks are read (sensor noise would bias a
// maximum upward) and of positions before strokes and ranges are read.
inline constexpr double kPeakSmoothingS = 0.005;

// Where each phase lies along a gear's coordinate s, from the profile.
struct PhaseWindows {
  double lane_m{0.0};              // neutral detent below
  double sync_from_m{0.0};         // sync phase [sync_from_m, sync_to_m)
  double sync_to_m{0.0};           // free fly from here
  bool has_second_bump{false};     // the push curve has an interior maximum after sync
  double second_bump_m{0.0};       // where it is
  double bump_from_m{0.0};         // second-bump phase [bump_from_m, bump_to_m)
  double bump_to_m{0.0};           // final engagement from here
  double engaged_from_m{0.0};      // engaged phase from here (the engage threshold)
  double sync_window_from_m{0.0};  // the profile's synchronizer window, for the metrics
  double sync_window_to_m{0.0};
};
PhaseWindows phase_windows(const gearbox::GearProfile& gear, const gearbox::VirtualGrid& grid);
Phase phase_at(const PhaseWindows& windows, double s_m) noexcept;

// One excursion of the knob into a gate and back: samples [begin, end), the
// gear's coordinate rising to its largest value at `deepest` (push stroke
// before, pull stroke from there on).
struct Engagement {
  std::size_t gear{0};  // index into GearboxProfile::gears
  std::size_t begin{0};
  std::size_t deepest{0};
  std::size_t end{0};
  bool reached_engaged{false};  // s passed the gear's engage threshold
};

// Each sample's place: in an engagement (gear, phase, stroke) or in the
// neutral lane between engagements (gear < 0: crossgate / neutral).
struct SampleLabel {
  int gear{-1};
  int engagement{-1};  // index into Segmentation::engagements
  Phase phase{Phase::NeutralDetent};
  Stroke stroke{Stroke::Push};
  double s_m{0.0};  // the gear's coordinate (direction * engagement), 0 in the lane
};

struct Segmentation {
  std::vector<Engagement> engagements;
  std::vector<SampleLabel> labels;  // one per sample
};

// An excursion is a maximal run of samples outside the neutral lane on one
// side (|engagement| >= grid.neutral_lane_half_width_m), grown toward
// neutral on both ends while the knob is on the same side and more than
// kRestMarginM further from neutral than its closest approach in the gap to
// the neighbouring excursion. Gear assignment from the profile: the plane
// nearest to the selection where the excursion goes deepest, and the sign of
// the engagement; an excursion into a plane side without a gear stays
// unassigned (neutral).
Segmentation segment_recording(const io::Recording& recording,
                               const gearbox::GearboxProfile& profile);

// Per gear, each a mean over the gear's engagements that reached the phase
// (empty when none did). Forces along +s (the gear's coordinate).
struct GearMetrics {
  std::string gear;
  int engagements{0};
  std::optional<double> sync_peak_n;            // max force while s is in the sync window
  std::optional<double> sync_impulse_n_s;       // integral F dt while s is in the sync window
  std::optional<double> second_bump_peak_n;     // max force in the second-bump phase, push
  std::optional<double> second_bump_ratio;      // second bump / sync peak (good: <= 1/3)
  std::optional<double> effort_j;               // integral F ds over the push stroke
  std::optional<double> neutral_detent_peak_n;  // max force in the neutral detent, push
  std::optional<double> in_gear_detent_peak_n;  // largest pull-out force (magnitude), pull
  std::optional<double> hysteresis_n;  // mean push minus mean pull force over the free travel
  std::optional<double> free_play_m;   // range of selection while engaged
};

struct CrossgateMetrics {
  std::size_t samples{0};
  // Peak operator selection force in the neutral lane toward +selection
  // (largest positive) and toward -selection (magnitude of the most negative).
  std::optional<double> peak_toward_positive_n;
  std::optional<double> peak_toward_negative_n;
};

struct ShiftQuality {
  std::vector<GearMetrics> gears;  // profile order, only gears with engagements
  CrossgateMetrics crossgate;
};

ShiftQuality compute_shift_quality(const io::Recording& recording,
                                   const gearbox::GearboxProfile& profile);
// The same with a segmentation computed before (from this recording's positions).
ShiftQuality compute_shift_quality(const io::Recording& recording,
                                   const gearbox::GearboxProfile& profile,
                                   const Segmentation& segmentation);

}  // namespace gearshift::validation
