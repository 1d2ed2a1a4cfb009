#include "gearshift/stability/tdpa.hpp"

#include <algorithm>
#include <cmath>

namespace gearshift::stability {

void Tdpa::reset(double position_m) noexcept {
  previous_position_m_ = position_m;
  previous_rendered_n_ = 0.0;
  port_energy_j_ = 0.0;
  reference_energy_j_ = 0.0;
  observed_j_ = 0.0;
  damping_n_s_per_m_ = 0.0;
  controller_force_n_ = 0.0;
  peak_rendered_n_ = 0.0;
  free_s_ = 0.0;
  primed_ = true;
}

double Tdpa::apply(const AxisSample& sample) noexcept {
  if (!primed_) {
    reset(sample.position_m);
    previous_rendered_n_ = sample.rendered_force_n;
  }
  const double dt = sample.dt_s > 0.0 ? sample.dt_s : 1.0e-3;
  const double dx = sample.position_m - previous_position_m_;
  free_s_ = sample.rendered_force_n == 0.0 ? free_s_ + dt : 0.0;
  if (params_.reset_out_of_contact && free_s_ >= params_.reset_after_free_s) {
    // Out of contact for a while: start the next contact's books afresh (as
    // the energy-bounding algorithm of Kim & Ryu 2004 does), so a debt left
    // by one contact is not repaid as damping in free space. Not at once:
    // a knob buzzing across a gate's free play leaves and re-enters contact
    // every few samples, and fresh books each time would let every contact
    // leak its sample's worth.
    port_energy_j_ = 0.0;
    reference_energy_j_ = 0.0;
  }

  // Observer: real energy through the port, with the physical-damping credit.
  port_energy_j_ += -sample.held_force_n * dx + params_.damping_credit_n_s_per_m * dx * dx / dt;
  if (params_.reference == EnergyReference::VirtualEnvironment) {
    // Trapezoid: exact for a linear spring along the measured path.
    reference_energy_j_ += -0.5 * (sample.rendered_force_n + previous_rendered_n_) * dx;
  }
  // The deficit to absorb: the port's own energy (passivity) and, with the
  // VE reference, its shortfall against the continuous-time VE (which an
  // active VE can make negative on its own, hence the minimum).
  double tracked = params_.reference == EnergyReference::VirtualEnvironment
                       ? port_energy_j_ - reference_energy_j_
                       : port_energy_j_;
  if (tracked > params_.energy_cap_j) {
    // Forget dissipation beyond the cap so it cannot pay for a later burst.
    port_energy_j_ -= tracked - params_.energy_cap_j;
    tracked = params_.energy_cap_j;
  }
  const double observed = std::min(tracked, port_energy_j_);
  observed_j_ = observed;

  // Controller: a damper that absorbs exactly the observed deficit, bounded.
  double alpha = 0.0;
  if (observed < 0.0) {
    const double v2 = std::max(sample.velocity_m_s * sample.velocity_m_s,
                               params_.velocity_floor_m_s * params_.velocity_floor_m_s);
    alpha = std::min(-observed / (dt * v2), params_.max_damping_n_s_per_m);
  }
  damping_n_s_per_m_ = alpha;
  const double wanted = -alpha * sample.velocity_m_s;
  peak_rendered_n_ = std::max(std::fabs(sample.rendered_force_n),
                              peak_rendered_n_ * std::max(0.0, 1.0 - dt / params_.peak_memory_s));
  const double max_step =
      std::max(params_.max_force_step_n, params_.max_force_step_fraction * peak_rendered_n_);
  const double step = std::clamp(wanted - controller_force_n_, -max_step, max_step);
  controller_force_n_ += step;

  previous_position_m_ = sample.position_m;
  previous_rendered_n_ = sample.rendered_force_n;
  return sample.rendered_force_n + controller_force_n_;
}

AxisMethodState Tdpa::state() const noexcept {
  return {observed_j_, damping_n_s_per_m_, 0.0, controller_force_n_ != 0.0};
}

}  // namespace gearshift::stability
