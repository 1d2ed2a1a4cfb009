// The stability experiments of docs/stability.md as functions: contact with a
// virtual wall in closed loop (the simulated operator presses, holds with a
// small dither across a count boundary, releases), and the comparison of the
// thesis's methods on the same contact (thesis chapter 7, fig. 7.6-7.8).
// The CLI (`gearshift stability wall|compare`) and the acceptance tests share
// them. Simulation only: the measurements use the plant's true position.
#pragma once

#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "gearshift/session/simulation_session.hpp"

namespace gearshift::session {

struct WallExperimentOptions {
  std::string device;           // preset name or TOML path; empty = default
  std::string method{"none"};   // stability method spec for the wall's axis
  std::string estimator{"bd"};  // velocity estimator spec
  double stiffness_n_per_m{3000.0};
  double damping_n_s_per_m{0.0};  // the wall's own virtual damping B
  std::optional<double> rate_hz;  // default: the preset's rate
  std::string grip{"firm"};
  std::uint64_t seed{1};
  double push_force_n{20.0};
  // Speed of the hand's set-point as it reaches the wall's surface: the knob
  // hits the wall at about this speed (a hit-and-hold maneuver).
  double approach_speed_m_s{0.1};
  double hold_s{2.0};  // the first half still, the second dithered
  // Press/release speed scale: the release of the push ramps over this time.
  double force_ramp_s{0.3};
  std::string log_path;      // CSV telemetry, empty = none
  std::string command_line;  // for the log's provenance lines (log_provenance)
  // If not empty, replaces the press/hold/release step with these maneuver
  // steps (sim/maneuver.hpp), run after the knob has reached the surface;
  // `stable` is then judged on nothing and reported false.
  std::vector<std::string> contact_steps;
  // The caller's stop flag (may be null), polled every control cycle of
  // every run made with these options (comparison and searches included);
  // a stop throws gearshift::Stopped.
  const std::atomic<bool>* stop{nullptr};
};

struct WallExperimentResult {
  std::string device;
  std::string method;
  std::string grip;
  double rate_hz{0.0};
  double stiffness_n_per_m{0.0};
  double damping_n_s_per_m{0.0};
  bool stable{false};
  // Net work the display did on the operator, sum F_held . dx_true: > 0 means
  // the display generated energy (active), <= 0 passive.
  double energy_generated_j{0.0};
  double one_sample_work_j{0.0};  // largest |F_held . dx| of one sample
  // Back-and-forth motion (range less net drift) of the true knob position
  // over the last 60 % of the still first half of the hold, in encoder
  // counts (knob-equivalent). `stable`: the last third of that window moves
  // back and forth by at most stability_threshold_counts (10 um, at least 20
  // counts); hold_decay_ratio = last third / first third shows a ring-down.
  double hold_peak_to_peak_counts{0.0};
  double hold_final_peak_to_peak_counts{0.0};
  double hold_decay_ratio{0.0};
  double stability_threshold_counts{0.0};
  // The dithered second half of the hold (quantization mode): motion and the
  // energy the display generated in it.
  double dither_peak_to_peak_counts{0.0};
  double dither_energy_generated_j{0.0};
  double max_force_n{0.0};
  // Mean relative shortfall of the displayed force against the VE's on the
  // release branch (knob moving out), sum(|F_VE| - |F|) / sum |F_VE|; and
  // sum |F_VE - F| / sum |F_VE| on the press branch (knob deeper than ever).
  double release_force_deficit{0.0};
  double press_force_change{0.0};
  // Largest per-sample change of the commanded wall force, over its peak.
  double max_force_step_ratio{0.0};
  double max_penetration_m{0.0};
  std::string fault{"none"};
};

// Throws InputError naming the option on bad values.
WallExperimentResult run_wall_experiment(const WallExperimentOptions& options);

nlohmann::json to_json(const WallExperimentResult& result);

// The device-only Colgate stiffness 2 b / T of the device's engagement axis
// (knob-equivalent b) at the given rate.
double colgate_stiffness_n_per_m(const std::string& device, std::optional<double> rate_hz);

// Adaptive damping for the wall: identified from a plain-coupling run of the
// same contact at the Colgate stiffness by the delta-force/delta-velocity fit
// of the knob sensor force while in contact (stability/adaptive_damping.hpp).
// Returns the method spec "adaptive:g0=B".
std::string identify_wall_adaptive_spec(const WallExperimentOptions& options);

// The largest wall stiffness the method renders stably with these options
// (all else equal), by geometric bisection on [low, high] N/m to a relative
// tolerance; `low` must be stable. Returns `high` if even that is stable
// (bounded = false).
struct StiffnessSearch {
  double max_stable_stiffness_n_per_m{0.0};
  bool bounded{true};
  int runs{0};
};
StiffnessSearch max_stable_wall_stiffness(const WallExperimentOptions& options, double low_n_per_m,
                                          double high_n_per_m, double relative_tolerance = 0.02);

// Adaptive damping for a gearbox, identified per gear like the thesis's
// table 5.5: the simulated operator runs the full shift sequence three times
// at different shift speeds with plain coupling along the gate and TDPA on
// the gate walls (options.gearbox must be set; the method options are
// ignored). While the knob is in a gear's gate its
// samples are binned by position (2 mm) and direction; within a bin the
// profile's force is a line in position, the same on every pass, so the
// least-squares fit of the force against velocity and acceleration about
// each bin's line gives that gear's damping (the profile's own plus the
// device's) and the mass the load cell moves (the hand's and the device's
// at the knob).
struct GearDamping {
  std::string gear;
  int index{-1};  // into the profile's gears: the adaptive method's context
  double damping_n_s_per_m{0.0};
  double mass_kg{0.0};  // the acceleration's column: the mass the hand moves
  double r_squared{0.0};
  std::size_t samples{0};
  double profile_damping_n_s_per_m{0.0};  // what the profile renders, for comparison
};
// `stop` (may be null) is polled every control cycle; a stop throws
// gearshift::Stopped.
std::vector<GearDamping> identify_gear_damping(const SimulationOptions& options,
                                               const std::atomic<bool>* stop = nullptr);
// "adaptive:g0=B0,g1=B1,..." (negative fits clamped at 0).
std::string adaptive_spec(const std::vector<GearDamping>& gears);

struct CompareRow {
  std::string label;
  std::string spec;  // the method spec run, parameters included ("adaptive:g0=0.42")
  WallExperimentResult result;
};

// The thesis's comparison: virtual coupling, fixed damping, adaptive damping,
// TDPA and the modified MBPA on the same wall contact.
std::vector<CompareRow> run_comparison(const WallExperimentOptions& options,
                                       double fixed_damping_n_s_per_m);

}  // namespace gearshift::session
