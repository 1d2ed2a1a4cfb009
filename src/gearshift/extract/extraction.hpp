// Automatic extraction of a gearbox profile from recordings (thesis 6.2;
// docs/extraction.md). The shift pattern (a shipped or given
// gearbox profile) names the gears, their planes and directions and gives
// the default values of everything a recording cannot measure (walls,
// thresholds, stiffnesses, damping); the recordings give:
//   - the gate (plane) positions: the centre of each plane's crossgate
//     detent in the crossgate registrations (where the direction-averaged
//     crossgate curve is centrally symmetric), else the mean selection in
//     the gate over the plane's engagements;
//   - per gear the engaged rest position (the deepest stable point), mean
//     over its complete repetitions;
//   - per gear the push and pull branches, fitted with
//     fit::fit_piecewise_linear to force along s vs s (binned);
//   - the selection crossgate curve and the reverse crossing, fitted to the
//     crossgate registrations (both sweep directions averaged);
//   - from dynamic engagements, the synchronization peak force and impulse
//     over the synchronization plateau, mean over repetitions;
//   - from every hold at the blocker (static and dynamic), the blocker's
//     stiffness: the push branch climbs the blocker along that line to the
//     sync peak, so a force rising at an all but constant position renders
//     as the recording holds it.
// Off the tick (allocates). Deterministic.
#pragma once

#include <atomic>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "gearshift/core/progress.hpp"
#include "gearshift/extract/segmentation.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/io/recording.hpp"

namespace gearshift::extract {

struct ExtractionOptions {
  SegmentationOptions segmentation;
  // Use the pattern's grid.neutral_lane_half_width_m as the lane half width
  // (instead of segmentation.lane_half_width_m).
  bool lane_from_pattern{true};
  // Fitting of the gear branches (force along s vs s) over the samples; a
  // branch needs data in at least 4 bins of this width (assumption: 0.1 mm,
  // 2 x position noise).
  double branch_bin_m{0.0001};
  double branch_min_segment_m{0.0005};  // assumption: ~0.5 mm
  // The shipped push branches have 16 segments, 3 of them the plateau that
  // is overlaid from the synchronization measurement.
  std::size_t branch_max_segments{16};
  // Candidate knots of the dynamic programme (fit::FitOptions); the polish
  // then moves the knots off this grid (0.5 mm apart over a 55 mm stroke).
  std::size_t branch_max_candidates{100};
  // Fitting of the selection curves (operator force along +selection).
  double selection_bin_m{0.00025};
  double selection_min_segment_m{0.0005};
  std::size_t selection_max_segments{24};     // shipped crossgate + reverse: 21
  std::size_t selection_max_candidates{150};  // 0.5 mm apart over a 72 mm lane
  // Crossgate registrations faster than this are left out: the curve is
  // quasi-static (assumption: slow sweeps stay below 0.1 m/s, where the
  // inertia of a 1 kg knob at the sweep's acceleration stays under ~1 N).
  double crossgate_max_speed_m_s{0.1};
  // A gate's position is searched this far around its engagements' mean
  // selection (assumption: the in-gear play is 0.5-3 mm) ...
  double gate_search_m{0.0015};
  // ... as the centre of symmetry of the crossgate curve over +- this
  // (assumption: crossgate detents 2-5 mm wide, well inside a 15-30 mm pitch).
  double detent_window_m{0.004};
  // A gear of the pattern without data: false = InputError, true = warning
  // and the pattern's values for that gear.
  bool allow_missing_gears{false};
};

struct SyncMeasurement {
  double start_s{0.0};      // first sample on the plateau
  double end_s{0.0};        // last sample on the plateau
  double position_m{0.0};   // s of the blocker (median over the plateau)
  double peak_n{0.0};       // max of the fitted force along s over the plateau
  double impulse_n_s{0.0};  // trapezoid of force along s over the plateau
};

struct RepetitionResult {
  std::string recording;      // origin of the recording
  std::size_t repetition{0};  // 1-based, per recording and gear, in time order
  double start_s{0.0};
  double end_s{0.0};
  double selection_m{0.0};  // in the gate
  double deepest_m{0.0};
  std::optional<double> engaged_m;      // the engaged hold's s, if it has one
  std::optional<SyncMeasurement> sync;  // a hold at the blocker, if any
  // The hold is a dynamic synchronization (counted in the gear's sync peak
  // and impulse), not a static engagement's brief hold at the blocker.
  bool dynamic{false};
  std::vector<PhaseSpan> phases;
  bool used{true};  // false: left out (warning says why)
};

struct GearResult {
  std::string name;
  std::string plane;
  int direction{+1};
  std::vector<RepetitionResult> repetitions;
  std::size_t used_repetitions{0};
  bool from_pattern{false};  // no data: the pattern's values (allow_missing_gears)
  double engaged_m{0.0};
  std::size_t dynamic_repetitions{0};
  std::optional<double> sync_peak_n;       // mean over dynamic repetitions
  std::optional<double> sync_impulse_n_s;  // mean over dynamic repetitions
  // Stiffness of the blocker contact (force along s against s over every
  // hold at the blocker, Deming regression), if the holds determine it.
  std::optional<double> blocker_stiffness_n_per_m;
  std::size_t push_knots{0};
  std::size_t pull_knots{0};
};

// Where a gate position comes from, best first.
enum class PlaneSource {
  Crossgate,    // centre of the crossgate detent in the crossgate registrations
  Engagements,  // mean selection in the gate over the plane's engagements
  Pattern,      // no data: the pattern's position, moved with the measured planes
};
std::string_view to_string(PlaneSource source) noexcept;

struct PlaneResult {
  std::string name;
  double selection_m{0.0};
  std::size_t engagements{0};  // engagements in this gate
  PlaneSource source{PlaneSource::Pattern};
  // The engagements' mean selection in the gate, where the crossgate centre
  // was used instead (their disagreement is warned about past 0.5 mm).
  std::optional<double> engagements_selection_m;
};

struct ExtractionResult {
  gearbox::GearboxProfile profile;  // complete; accepted by io::parse_gearbox_profile
  std::vector<PlaneResult> planes;  // in the profile's plane order
  std::vector<GearResult> gears;    // in the profile's gear order
  std::size_t crossgate_samples{0};
  bool crossgate_measured{false};  // false: the pattern's selection curves (mapped)
  std::size_t crossgate_knots{0};
  std::size_t reverse_knots{0};
  std::size_t gears_with_across{0};  // gears whose curve across the gate was measured
  std::size_t samples{0};
  std::vector<std::string> warnings;  // one line each, naming the recording
};

using ProgressCallback = gearshift::ProgressCallback;

// Throws InputError when there are no recordings, a recording cannot be
// segmented, or (unless allow_missing_gears) a gear of the pattern has no
// complete repetition. Never returns a profile the loader would reject.
// `progress` hears of each stage; `stop` (may be null) is polled at each
// one (per recording and per gear, a few tens of milliseconds apart), and a
// stop throws gearshift::Stopped.
ExtractionResult extract_profile(const std::vector<io::Recording>& recordings,
                                 const gearbox::GearboxProfile& pattern,
                                 const ExtractionOptions& options = {},
                                 const ProgressCallback& progress = {},
                                 const std::atomic<bool>* stop = nullptr);

// The result as `gearshift extract --json` prints it (docs/extraction.md):
// the planes, the gears with every repetition, the crossgate and the warnings.
nlohmann::json to_json(const ExtractionResult& result);

}  // namespace gearshift::extract
