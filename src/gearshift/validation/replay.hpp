// Validation of a gearbox profile against a recording (docs/validation.md):
// replay the recorded maneuver on the simulated lever rendering the profile,
// then compare rendered with recorded force per gear and per phase, and the
// shift-quality metrics side by side.
//
// Replay: the closed loop of a normal session (device preset, GearboxRenderer,
// control loop, stability layer on the stiff part, safety envelope, ripple
// compensation) with, instead of the maneuver operator, a stiff replay grip
// whose set-point is the RECORDED knob path (smoothed, with its velocity) and
// whose feed-forward is the recorded operator force: where the profile
// matches the recording the knob follows the path with almost no spring
// force, and where it does not the grip's spring makes up the difference, so
// the force measured at the knob is what the rendered gearbox resists with
// along the recorded path. Off-line (allocates in setup; the load itself is
// real-time safe).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "gearshift/core/progress.hpp"
#include "gearshift/core/vec.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/io/recording.hpp"
#include "gearshift/render/gearbox_renderer.hpp"
#include "gearshift/sim/hand.hpp"
#include "gearshift/sim/knob_load.hpp"
#include "gearshift/validation/shift_quality.hpp"

namespace gearshift::validation {

// The replay grip: a stiff position servo, as a test robot replaying a path
// with a load cell at the knob, not a human hand (assumptions, see
// docs/validation.md): 100 N/mm, stiffer than every profile slope outside the
// synchronizer ramp, so the knob goes where the recording went; 400 N s/m,
// so that a profile ramp of up to K = 2 b / T = 800 N/mm stays passive at
// 1 kHz (Colgate & Schenkel: b > K T / 2; c635's pre-sync ramp is 156 N/mm, and a
// human grip's 5-30 N s/m lets the knob chatter on it); no attached mass, so
// the load force IS the force at the knob; up to 300 N, so that the safety
// envelope (about 136 N on thesis-akd), not the grip, is the limit.
const sim::GripPreset& replay_grip();

struct ReplayOptions {
  std::string device;  // preset name or TOML path; empty = thesis-akd
  std::optional<double> rate_hz;
  std::string stability{"tdpa"};            // method on the stiff part (walls, end stops)
  std::string ripple_compensation{"auto"};  // as a session: "identify" with a gearbox
  std::string estimator{"bd"};
  std::uint64_t seed{1};
  std::optional<sim::GripPreset> grip;  // default replay_grip()
  // Smoothing of the recorded path (position and its velocity) and of the
  // recorded force used as feed-forward (local quadratic, +- half windows):
  // sensor noise must neither shake the stiff grip nor be copied into the
  // rendered force. At 500 Hz, +- 5 ms holds 5 samples: the 0.05 mm noise
  // left on the set-point put 0.87 N of noise into the rendered force
  // (c635-static); +- 10 ms leaves 0.28 N (measured, docs/validation.md).
  double path_smoothing_s{0.010};
  double force_smoothing_s{0.010};
  bool force_feedforward{true};
  // The knob is held at the first recorded point this long before the
  // recording starts: the envelope's force ramp-in (0.3 s) and the settling
  // happen before the first compared sample.
  double preroll_s{0.5};
};

// The set-point the replay grip follows, at the recording's sample times.
struct ReplayPath {
  std::vector<double> time_s;
  std::vector<Vec2> position_m;
  std::vector<Vec2> velocity_m_s;
  std::vector<Vec2> force_n;  // feed-forward (zero without force_feedforward)
};
ReplayPath make_replay_path(const io::Recording& recording, const ReplayOptions& options);

// The replay grip as a knob load: sim::Hand with the path as set-point.
// `time_offset_s` maps plant time to recording time (t_rec = t + offset).
// Before the first sample it holds the first point (zero velocity), after
// the last the last point. Real-time safe: noexcept, no allocation.
class RecordedPathFollower final : public sim::KnobLoad {
 public:
  RecordedPathFollower(const sim::GripPreset& grip, const ReplayPath& path,
                       double time_offset_s) noexcept
      : hand_(grip), path_(path), time_offset_s_(time_offset_s) {}
  Vec2 knob_force_n(const sim::KnobKinematics& knob) noexcept override;
  double attached_mass_kg() const noexcept override { return hand_.grip().mass_kg; }
  // The set-point at recording time t_rec_s.
  sim::HandTarget target_at(double t_rec_s) const noexcept;

 private:
  sim::Hand hand_;
  const ReplayPath& path_;
  double time_offset_s_;
  mutable std::size_t cursor_{0};
};

struct ReplayResult {
  // The rendered recording: knob position and operator force on the knob at
  // the recording's sample times (same time base, same metadata plus
  // "replay" lines).
  io::Recording rendered;
  std::string device;
  std::string stability;
  std::string grip;
  double control_rate_hz{0.0};
  std::uint64_t seed{0};
  std::string fault{"none"};
  render::GearboxViolations violations{};
  std::vector<std::string> gears_reached;  // in the order the renderer engaged them
  // Knob position against the smoothed recorded path, at the sample times.
  double rms_tracking_error_m{0.0};
  double max_tracking_error_m{0.0};
};

// Throws InputError for a device or option that is not valid, a profile
// that does not fit the device, or a recording that leaves the device's
// workspace (naming the line). Deterministic for a seed. `progress` hears
// how much of the recording has been replayed (every 1 %); `stop` (may be
// null) is polled every control cycle and a stop throws gearshift::Stopped.
ReplayResult replay_recording(const gearbox::GearboxProfile& profile,
                              const io::Recording& recording, const ReplayOptions& options = {},
                              const ProgressCallback& progress = {},
                              const std::atomic<bool>* stop = nullptr);

// ---------------------------------------------------------------------------
// Comparison

// RMS of rendered - recorded force over a set of samples, the recorded
// sensor noise removed: sqrt(max(0, mean(e^2) - sigma^2)), sigma estimated
// from the recording (noise_standard_deviation), since the noise is not part
// of the feel and the replay renders none; raw_rms_n keeps it.
struct ForceError {
  std::size_t samples{0};
  double rms_n{0.0};
  double raw_rms_n{0.0};
  double rms_percent{0.0};  // rms_n as % of the group's peak recorded force
};

// The same error seen along the travel: per bin of s (kTravelBinM, per
// phase and stroke) the mean of rendered - recorded force, that is the
// difference of the two force-travel characteristics along the recorded
// path; the RMS over the bins is weighted by their samples. What averages
// out at one position (sensor noise, the jitter of a knob stuck in static
// friction against a stiff grip) does not count; everything systematic does.
inline constexpr double kTravelBinM = 0.0005;

// What no profile evaluated along the recorded path can reproduce: the
// recorded force's variation while the knob stood still. A standstill is a
// run of consecutive samples of one gear, at least kStandstillMinS long, in
// which the recorded position (both axes, smoothed over
// +-kStandstillSmoothingS as the replay's path is) stays inside a square of
// side kStandstillRangeM. A profile gives one force at one position, so over
// a run it follows at most the least-squares line of force on s; the
// residual of that line, summed over the runs and divided by ALL the gear's
// samples, is a lower bound for the gear's RMS error (the recorded noise is
// removed as for the error). The replay's grip is stiff, not rigid: on a
// part as stiff as the grip (the blocker line) the knob gives way and the
// error there can be about half (docs/validation.md). In a static
// engagement it is the operator's force wandering while the linkage sticks
// in Coulomb friction or the knob rests on the blocker ring. Assumptions:
// 0.1 mm is about four times the noise left on the smoothed position at
// 0.05 mm sensor noise (~0.02 mm), and 20 ms holds 10 samples at 500 Hz.
inline constexpr double kStandstillRangeM = 0.0001;
inline constexpr double kStandstillMinS = 0.020;
inline constexpr double kStandstillSmoothingS = 0.010;

struct PhaseComparison {
  Phase phase{Phase::NeutralDetent};
  Stroke stroke{Stroke::Push};
  ForceError error;
  ForceError travel_error;
};

// What a driver can tell apart: differences of a gearshift load below 3.2 %
// go unnoticed (Weber fraction 0.029-0.036 over 0.5-5 kg reference loads,
// mean 0.032; Giacomin & Mackenzie 2001, Int. J. Ind. Ergonomics 27:187-195).
inline constexpr double kDiscriminationThresholdPercent = 3.2;

// One shift-quality metric of a gear, recorded and rendered, and their
// difference as a percentage of the recorded value (none without both, or
// with a recorded value of zero).
struct MetricComparison {
  std::string key;   // "sync_peak_n", as in the JSON of GearMetrics
  std::string name;  // "sync peak [N]"
  std::optional<double> recorded;
  std::optional<double> rendered;
  std::optional<double> error_percent;
};

// The metrics of GearMetrics side by side, in the order of the text report.
std::vector<MetricComparison> compare_metrics(const GearMetrics& recorded,
                                              const GearMetrics& rendered);

struct GearComparison {
  std::string gear;
  int engagements{0};
  // Largest |force along s| of the gear's samples, recorded force smoothed
  // over +-kPeakSmoothingS so that the noise does not inflate it.
  double peak_force_n{0.0};
  ForceError error;         // all samples of the gear, along engagement
  ForceError travel_error;  // along the gear's travel (kTravelBinM)
  // The same per branch: the push (toward the gear) and the pull (back);
  // what a driver feels is each force-travel curve.
  std::array<ForceError, 2> branch_travel_error{};
  ForceError standstill;  // lower bound of `error` (kStandstillRangeM)
  // The same samples across the gate (selection axis), as % of the gear's
  // peak along s; not part of `error`, which is the gear's profile along s.
  ForceError across_gate;
  std::vector<PhaseComparison> phases;  // phases with samples, push then pull
  GearMetrics recorded;
  GearMetrics rendered;
  std::vector<MetricComparison> metrics;  // compare_metrics(recorded, rendered)
};

struct CrossgateComparison {
  double peak_force_n{0.0};  // largest |selection force| in the lane, recorded
  ForceError error;          // along selection
  ForceError travel_error;   // per bin of selection and direction of travel
  CrossgateMetrics recorded;
  CrossgateMetrics rendered;
};

struct ValidationReport {
  std::string profile;
  std::string recording;  // origin
  std::size_t samples{0};
  std::array<double, 2> force_noise_n{};  // estimated recorded noise {selection, engagement}
  std::vector<GearComparison> gears;      // profile order, gears with engagements
  CrossgateComparison crossgate;
  // Largest rms_percent over the gears; empty without any engagement.
  std::optional<double> worst_rms_percent;
  // The same for the travel error.
  std::optional<double> worst_travel_rms_percent;
  // What a driver feels, against kDiscriminationThresholdPercent: the worst
  // branch along the travel over the gears, and the worst metric.
  std::optional<double> worst_branch_travel_percent;
  std::string worst_branch;  // "gear 1 push"
  std::optional<double> worst_metric_percent;
  std::string worst_metric;  // "gear 1 sync peak [N]"
  std::size_t metrics_compared{0};
  std::size_t metrics_within_threshold{0};
};

// When a recording plainly comes from another gearbox than the profile's:
// a gear whose force along the travel is off by more than its own peak
// force (kOtherGearTravelPercent: C635's gear 6 read from C514's R, 501 %;
// C514's gear 1 on C635's recording, 260 %), or at least half the recorded
// gears off by more than kOtherGearboxTravelPercent (C510 on C635's: 4 of 5
// gears at 50-57 %). Assumptions, against what a recording of the
// profile's own kind of gearbox gives: 11-15 % (the shipped profiles on the
// dynamic recordings), 16-24 % (C514 on its model's static recording) and
// 24-59 % (C635 on its model's, whose synchronizer is a third as strong).
inline constexpr double kOtherGearTravelPercent = 100.0;
inline constexpr double kOtherGearboxTravelPercent = 50.0;

// One line saying the recording looks like another gearbox's (naming the
// gears past the bounds above and their errors along the travel), or empty.
std::string another_gearbox_warning(const ValidationReport& report);

// `rendered` must have the recording's sample times (replay_recording's
// output); throws InputError otherwise. Gears, phases and strokes come from
// the RECORDED positions.
ValidationReport compare_recordings(const gearbox::GearboxProfile& profile,
                                    const io::Recording& recorded, const io::Recording& rendered);

struct Validation {
  ReplayResult replay;
  ValidationReport report;
};
// The replay (with `progress` and `stop` as above), then the comparison.
Validation validate_profile(const gearbox::GearboxProfile& profile, const io::Recording& recording,
                            const ReplayOptions& options = {},
                            const ProgressCallback& progress = {},
                            const std::atomic<bool>* stop = nullptr);

nlohmann::json to_json(const ValidationReport& report);
// The replay's figures (device, rate, method, grip, seed, fault, violations,
// gears reached, tracking error), as `validate --json` prints them.
nlohmann::json to_json(const ReplayResult& replay);
// The report with its replay under "replay": `validate --json`'s object
// (the CLI adds its limits).
nlohmann::json to_json(const Validation& validation);
// The warnings `validate` prints after its report, one line each: a replay
// that ended in a latched fault, a recording that looks like another
// gearbox's (another_gearbox_warning), and one with no engagement.
std::vector<std::string> validation_warnings(const Validation& validation,
                                             const gearbox::GearboxProfile& profile);
nlohmann::json to_json(const GearMetrics& metrics);
nlohmann::json to_json(const CrossgateMetrics& metrics);

}  // namespace gearshift::validation
