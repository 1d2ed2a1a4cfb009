// Analytic passivity and stability limits of a sampled virtual wall
// F = -K x - B v_hat (v_hat a backward difference) rendered through a
// zero-order hold on a device with viscous damping b (thesis 3.1.2;
// docs/stability.md). Pure arithmetic, non-real-time side (it validates and
// throws); the numerical counterpart is port_energy.hpp.
#pragma once

namespace gearshift::stability {

struct PassivityQuery {
  double device_damping_n_s_per_m{0.0};  // b: the device's physical viscous damping
  double rate_hz{1000.0};                // control rate 1/T
  double stiffness_n_per_m{0.0};         // K of the virtual wall
  // B of the virtual wall. The only input that may be negative: Colgate's
  // condition is written with |B| because a negative B (an active damper) is
  // a case the criterion covers (binding at DC instead of Nyquist).
  double damping_n_s_per_m{0.0};
  double coulomb_friction_n = 0;  // f_c of the device
  double resolution_m = 0;        // encoder resolution Delta at this coordinate; 0: exact
  int delay_cycles = 0;           // d: extra output delay in samples
};

enum class PassivityLimit {
  Colgate,               // b > K T/2 + |B|
  QuantizationFriction,  // K < 2 f_c / Delta
  DelayRuleOfThumb,      // b > K (T/2 + d T) + |B|
};

const char* passivity_limit_name(PassivityLimit limit) noexcept;

struct PassivityReport {
  double sample_period_s{0.0};

  // Colgate & Schenkel 1997 (J. Robotic Systems 14(1)): b > K T/2 + |B|;
  // the largest passive K is 2 (b - |B|)/T, clamped at 0 (|B| >= b: no K >= 0
  // is passive).
  bool colgate_holds{false};
  double colgate_max_stiffness_n_per_m{0.0};

  // Gil, Avello, Rubio, Florez 2004 (IEEE TCST 12(4)): the
  // linear stability limit K < 2 (b + B)/T, clamped at 0. A stability line,
  // not a passivity one, so it never becomes the binding limit below.
  bool stability_holds{false};
  double stability_max_stiffness_n_per_m{0.0};

  // Abbott & Okamura 2005 (IEEE T-RO 21(5)): K < 2 f_c/Delta;
  // +infinity when resolution_m is 0 (no quantization). K = 0 always holds.
  bool quantization_holds{false};
  double quantization_max_stiffness_n_per_m{0.0};

  // Rule of thumb, not an exact boundary (assumption;
  // Hulin et al. 2014 give the exact one): a delay of d samples adds about
  // K d T to the damping needed, b > K (T/2 + d T) + |B|, so K_max =
  // (b - |B|)/(T (1/2 + d)), clamped at 0. Equal to Colgate's line when d = 0.
  bool delay_holds{false};
  double delay_max_stiffness_n_per_m{0.0};
  bool delay_line_is_rule_of_thumb{true};

  // The smallest of the passivity limits (Colgate, quantization, delay); on a
  // tie Colgate's exact criterion is named.
  PassivityLimit binding_limit{PassivityLimit::Colgate};
  const char* binding_limit_name{""};
  double binding_max_stiffness_n_per_m{0.0};
  bool passive{false};  // colgate_holds && quantization_holds && delay_holds
};

// Throws InputError(field name, ...) for a non-finite input, a negative one
// (except damping_n_s_per_m), a zero rate or a negative delay.
PassivityReport check_passivity(const PassivityQuery& query);

// The exact limit of the port-energy test with a smooth sinusoid A sin(w t)
// (port_energy.hpp, criterion Stability) over 0 < w T <= theta_max, for
// NoMethod and no delay, quantization or friction. Per sample and frequency
// theta = w T the device dissipates b A^2 theta^2/(2T) while the wall's
// sampled work is A^2 (1 - cos theta)(K - 2 B cos theta / T)/2 (derivation in
// port_energy.cpp), so
//   K_max = min over theta of [b theta^2 / (1 - cos theta) + 2 B cos theta] / T.
// It equals Gil et al.'s 2 (b + B)/T for B <= b/6 (the minimum is at DC) and
// falls below it for larger B, where the minimum moves to mid frequencies.
// max_fraction_of_nyquist: theta_max / pi, in (0, 1].
double smooth_excitation_stiffness_limit(double device_damping_n_s_per_m, double rate_hz,
                                         double damping_n_s_per_m, double max_fraction_of_nyquist);

}  // namespace gearshift::stability
