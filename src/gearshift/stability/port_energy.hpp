// Worst-case port-energy test and Z-width of a stability method
// (Colgate & Brown 1994 define the Z-width; docs/stability.md).
//
// An ideal position source (the "human") moves the knob along x(t) while a
// 1-D bilateral virtual wall F_VE = -K q - B v_hat is rendered: q is the
// sampled (optionally quantized) position, v_hat its backward difference. The
// method under test turns F_VE into the command (AxisMethod::apply); the drive
// holds it (ZOH) d samples later, and the device has viscous damping b and
// Coulomb friction f_c. The energy the source must supply is
//   E = integral (b v^2 + f_c |v|) dt - sum F_held dx
// (the inertia term cancels over whole periods; sign convention of
// axis_method.hpp: F_held dx is the display's work on the operator). The port
// is passive at (K, B) if E >= 0 for every excitation frequency of the grid.
//
// Two excitations through the same samples x_n = x_c + A sin(w n T):
//  - Passivity criterion: piecewise-linear motion (constant velocity within
//    each sample). It dissipates the least that any path through those samples
//    can (b dx^2/T per sample, Cauchy-Schwarz), so it is the worst case and
//    reproduces Colgate's 2 (b - |B|)/T.
//  - Stability criterion: the smooth sinusoid itself, with the exact damping
//    and friction integrals. Its limit is smooth_excitation_stiffness_limit()
//    (passivity_check.hpp): Gil et al.'s 2 (b + B)/T for B <= b/6 and for
//    every B once the band is limited to low frequencies (max_fraction_of_
//    nyquist), where a device with a hand closes its loop.
//
// Everything here runs on the non-real-time side (it allocates and throws),
// except that AxisMethod::apply is called in a loop with no allocation.
// Deterministic: no randomness, fixed evaluation order.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "gearshift/stability/axis_method.hpp"

namespace gearshift::stability {

using AxisMethodFactory = std::function<std::unique_ptr<AxisMethod>()>;

enum class ZWidthCriterion {
  Passivity,  // piecewise-linear excitation: worst-case passivity (Colgate)
  Stability,  // smooth sinusoid: the stability line of Gil et al.
};

const char* criterion_name(ZWidthCriterion criterion) noexcept;  // "passivity" / "stability"
// Parses "passivity" or "stability"; InputError(where, ...) otherwise.
ZWidthCriterion parse_criterion(std::string_view text, const std::string& where);

struct PortEnergyConfig {
  double device_damping_n_s_per_m{0.0};  // b
  double rate_hz{1000.0};
  double coulomb_friction_n{0.0};  // f_c of the device
  double resolution_m{0.0};        // Delta: q = Delta floor(x / Delta); 0: no quantization
  int delay_cycles{0};             // d: the command computed at sample n is held over [n+d, n+d+1)
  // Excitation amplitude A and centre x_c. Irrelevant for a linear port; with
  // friction or quantization the result depends on them. Assumption: 1 mm is a
  // typical vibration amplitude at the knob. With quantization, a centre on a
  // count boundary (0) and A < Delta give the quantization-mode dither.
  double amplitude_m{1.0e-3};
  double center_m{0.0};
  // Frequencies are w T = 2 pi m / N for integers m, N = samples_per_window,
  // so every run is a whole number of periods; the grid is geometric in m
  // from 1 to max_fraction_of_nyquist * N/2 (always included).
  int samples_per_window{1000};
  int windows{2};  // run length = windows * N samples, from reset
  int frequency_count{40};
  double max_fraction_of_nyquist{0.98};
  // E >= -energy_relative_tolerance * (gross energy through the port). Summing
  // 10^4 terms in double precision errs by far less than 1e-12 of the gross
  // flow; 1e-9 stays above round-off and moves K_max by ~1e-9 relative.
  double energy_relative_tolerance{1.0e-9};
  // Also accept E >= -work_allowance_samples * (largest |F_held dx| of one
  // sample). Observer-based methods (TDPA) learn a sample's work only after it
  // is done, so their guarantee is passivity up to one sample's work (the
  // tests judge them so, docs/stability.md): set 1 for them. Keep 0 for the Colgate
  // reproduction: a plain wall's deficit grows like L theta^2 per unit of K
  // while one sample's work grows like theta, so an allowance moves a DC-binding
  // limit (B < 0, delay) by about 4/(L theta) at the lowest frequency.
  double work_allowance_samples{0.0};
};

struct PortEnergyResult {
  double frequency_hz{0.0};            // the grid frequency actually run
  double source_energy_j{0.0};         // E (>= 0: the source had to supply it)
  double damping_dissipation_j{0.0};   // integral b v^2 dt
  double friction_dissipation_j{0.0};  // integral f_c |v| dt
  double display_work_j{0.0};          // sum F_held dx
  double gross_energy_j{0.0};          // dissipation + sum |F_held dx|
  double max_sample_work_j{0.0};       // largest |F_held dx| of one sample
  double energy_ratio{0.0};            // E / gross (0 if gross is 0)
  bool passive{false};
};

struct PassivityVerdict {
  bool passive{false};
  // The frequency with the smallest E / gross among those run (is_passive
  // stops at the first active frequency, so for an active port it is that one).
  double worst_frequency_hz{0.0};
  double worst_energy_ratio{0.0};
  int frequencies_run{0};
};

struct StiffnessLimit {
  // Largest K found passive (to the relative tolerance); the search ceiling if
  // bounded is false; 0 if feasible is false.
  double stiffness_n_per_m{0.0};
  bool bounded{true};   // false: every K up to the ceiling passed
  bool feasible{true};  // false: not even K = 0 passes (e.g. B > b)
  int evaluations{0};
};

struct ZWidthOptions {
  // The issue's `zwidth` reports the stability line unless --criterion passivity.
  ZWidthCriterion criterion{ZWidthCriterion::Stability};
  std::vector<double> damping_values_n_s_per_m;  // empty: default_damping_grid(b)
  double stiffness_ceiling_n_per_m{0.0};         // 0: default_stiffness_ceiling_n_per_m()
  double relative_tolerance{1.0e-4};
};

struct ZWidthPoint {
  double damping_n_s_per_m{0.0};
  double max_stiffness_n_per_m{0.0};  // see StiffnessLimit
  bool bounded{true};
  bool feasible{true};
  // The analytic line of the criterion: passivity_line for Passivity,
  // stability_line for Stability.
  double analytic_stiffness_n_per_m{0.0};
  double passivity_line_n_per_m{0.0};  // 2 (b - |B|)/T, clamped at 0
  double stability_line_n_per_m{0.0};  // 2 (b + B)/T, clamped at 0
  int evaluations{0};
};

struct GridPoint {
  double stiffness_n_per_m{0.0};
  double damping_n_s_per_m{0.0};
  bool passive{false};
  double worst_frequency_hz{0.0};
  double worst_energy_ratio{0.0};  // min over all frequencies of E / gross
};

class PortEnergyHarness {
 public:
  // Validates the config (InputError naming the field) and precomputes the
  // excitation; calls the factory once for the method's name.
  PortEnergyHarness(const PortEnergyConfig& config, AxisMethodFactory factory);

  const PortEnergyConfig& config() const noexcept { return config_; }
  const std::string& method_name() const noexcept { return method_name_; }
  double sample_period_s() const noexcept { return 1.0 / config_.rate_hz; }
  std::vector<double> frequencies_hz() const;
  // 100 x the largest analytic passive K without a method (max of 2b/T and
  // 2 f_c/Delta); InputError("stiffness_ceiling_n_per_m") if both are 0.
  double default_stiffness_ceiling_n_per_m() const;

  // One run with a fresh method; frequency_hz is rounded to the nearest grid
  // step rate/N and must lie in (0, rate/2).
  PortEnergyResult energy(ZWidthCriterion criterion, double stiffness_n_per_m,
                          double damping_n_s_per_m, double frequency_hz) const;
  // E >= 0 at every frequency of the grid.
  PassivityVerdict is_passive(ZWidthCriterion criterion, double stiffness_n_per_m,
                              double damping_n_s_per_m) const;
  // Bisection over K in [0, ceiling] until (hi - lo) <= relative_tolerance *
  // hi. Assumes the passive set is an interval [0, K_max], as it is for a
  // linear port; for a nonlinear method the result is one boundary point.
  StiffnessLimit max_passive_stiffness(ZWidthCriterion criterion, double damping_n_s_per_m,
                                       double stiffness_ceiling_n_per_m,
                                       double relative_tolerance = 1.0e-4) const;
  std::vector<ZWidthPoint> zwidth(const ZWidthOptions& options) const;
  // Classifies every (K, B) of the product grid (all frequencies run); row
  // order: for each B, every K.
  std::vector<GridPoint> classify_grid(ZWidthCriterion criterion,
                                       const std::vector<double>& stiffness_values_n_per_m,
                                       const std::vector<double>& damping_values_n_s_per_m) const;

 private:
  struct Tone {
    int cycles_per_window{0};  // m
    double frequency_hz{0.0};
    std::vector<double> position_m;           // x_n, n = 0..L
    std::vector<double> measured_position_m;  // q_n
    double piecewise_damping_j{0.0};          // b sum dx^2 / T
    double piecewise_friction_j{0.0};         // f_c sum |dx|
    double smooth_damping_j{0.0};             // exact integral of b v^2
    double smooth_friction_j{0.0};            // exact integral of f_c |v|
  };

  Tone make_tone(int cycles_per_window) const;
  PortEnergyResult run(const Tone& tone, ZWidthCriterion criterion, double stiffness_n_per_m,
                       double damping_n_s_per_m) const;
  // first_tone: the tone to try first (the last one found active), updated.
  PassivityVerdict verdict(ZWidthCriterion criterion, double stiffness_n_per_m,
                           double damping_n_s_per_m, bool stop_at_first_active,
                           int* first_tone) const;
  std::unique_ptr<AxisMethod> make_method() const;

  PortEnergyConfig config_;
  AxisMethodFactory factory_;
  std::string method_name_;
  std::vector<Tone> tones_;
};

// `count` values evenly spaced in [0, max_ratio * b] (B = 0 first). The
// default [0, b] with 16 values covers the whole passive region of a plain
// wall (no K > 0 is passive for |B| >= b) and contains 0.2 b and 0.4 b.
std::vector<double> default_damping_grid(double device_damping_n_s_per_m, int count = 16,
                                         double max_ratio = 1.0);
// `count` values log-spaced in [lo, hi] (lo > 0), both ends included.
std::vector<double> log_spaced(double lo, double hi, int count);

struct ZWidthTable {
  std::string method;
  ZWidthCriterion criterion{ZWidthCriterion::Stability};
  PortEnergyConfig config;
  std::vector<ZWidthPoint> boundary;
  std::vector<GridPoint> grid;
};

// Writes the table as CSV: '#' comment lines (the setup and what each column
// means), one header row, then a row per boundary point and per grid point.
// Written to <path>.partial and renamed, so a file at `path` is complete;
// InputError(path, ...) if it cannot be written.
void write_zwidth_csv(const std::string& path, const ZWidthTable& table);

}  // namespace gearshift::stability
