// Time Domain Passivity Approach for one axis (Hannaford & Ryu, IEEE TRA
// 18(1), 2002), with the observer placed where the energy leaks: the force
// the drive actually held times the measured displacement (an observer of
// the ideal sampled port misses the hold's leak). docs/stability.md derives it.
//
//   passivity observer   E(n) = E(n-1) - F_held(n-1) dx(n) + (b_c / T) dx(n)^2
//   reference (optional) R(n) = R(n-1) - (F_VE(n) + F_VE(n-1))/2 dx(n)
//   observed             W(n) = min(E(n), E(n) - R(n))   (E(n) with the zero
//                        reference; the minimum keeps an active VE, R < 0,
//                        from passing as passive)
//   controller           alpha(n) = -W(n) / (T max(v^2, v_min^2)) if W(n) < 0
//                        F(n) = F_VE(n) - min(alpha, alpha_max) v(n)
//
// b_c is a credit for the device's own viscous damping: a motion that covers
// dx within one sample dissipates at least b dx^2 / T in it (Cauchy-Schwarz;
// the worst case behind Colgate's bound). With the VE reference the observer
// compares the sampled display with the continuous-time VE along the measured
// path, so the energy a spring stores cannot hide a limit cycle (the
// "energy accumulation" pitfall, 1.3 item 3); W is capped above so dissipation
// cannot be banked for later.
#pragma once

#include "gearshift/stability/axis_method.hpp"

namespace gearshift::stability {

enum class EnergyReference { Zero, VirtualEnvironment };

struct TdpaParams {
  double damping_credit_n_s_per_m{0.0};  // b_c; 0 is the conservative choice
  double max_damping_n_s_per_m{50.0};    // alpha_max (Sai2 caps alpha, 1.3 item 2)
  double velocity_floor_m_s{1.0e-3};     // v_min: no impulsive alpha at tiny v
  double energy_cap_j{1.0e-3};           // upper bound of W (forget banked dissipation)
  // Slew of the controller's force per sample: max(step_n, step_fraction
  // times the recent peak |F_VE|, which decays with peak_memory_s). Without it
  // the damper's force flips sign with v at every reversal, a chatter of
  // 2 alpha |dv|; relative to the peak,
  // not the present force, so the controller can still act as a contact ends.
  double max_force_step_n{0.05};
  double max_force_step_fraction{0.1};
  double peak_memory_s{0.2};
  EnergyReference reference{EnergyReference::VirtualEnvironment};
  // Reset the observer once F_VE has been zero (out of contact) for
  // reset_after_free_s: passivity per contact. Without it a debt from one
  // wall is paid back as damping in free space long after (measured: 1 N of
  // drag across a gearbox's lane); resetting at once let a knob buzz across
  // a gate's free play (each brief contact leaked afresh).
  bool reset_out_of_contact{true};
  double reset_after_free_s{0.05};
};

class Tdpa final : public AxisMethod {
 public:
  explicit Tdpa(const TdpaParams& params) noexcept : params_(params) {}
  void reset(double position_m) noexcept override;
  double apply(const AxisSample& sample) noexcept override;
  const char* name() const noexcept override { return "tdpa"; }
  AxisMethodState state() const noexcept override;

  // Energy absorbed by the display port so far (held force x measured
  // displacement, plus the damping credit). Never negative for a passive VE.
  double port_energy_j() const noexcept { return port_energy_j_; }
  // W(n), what the controller keeps non-negative.
  double observed_energy_j() const noexcept { return observed_j_; }
  const TdpaParams& params() const noexcept { return params_; }

 private:
  TdpaParams params_;
  double previous_position_m_{0.0};
  double previous_rendered_n_{0.0};
  double port_energy_j_{0.0};
  double reference_energy_j_{0.0};
  double observed_j_{0.0};
  double damping_n_s_per_m_{0.0};
  double controller_force_n_{0.0};
  double peak_rendered_n_{0.0};
  double free_s_{0.0};  // time F_VE has been zero
  bool primed_{false};
};

}  // namespace gearshift::stability
