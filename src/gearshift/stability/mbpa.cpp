#include "gearshift/stability/mbpa.hpp"

#include <algorithm>
#include <cmath>

namespace gearshift::stability {

Mbpa::Mbpa(const MbpaParams& params) noexcept : params_(params) {
  if (!(params_.cell_width_m > 0.0)) {
    params_.cell_width_m = 5.0e-6;
  }
  params_.delay_cycles = std::clamp(params_.delay_cycles, 0, 16);
}

void Mbpa::clear() noexcept {
  std::fill(memory_n_.begin(), memory_n_.begin() + static_cast<std::ptrdiff_t>(deepest_cell_ + 1),
            0.0);
  deepest_cell_ = 0;
  in_contact_ = false;
  budget_j_ = 0.0;
  recent_output_n_.fill(0.0);
  tank_j_ = 0.0;
}

void Mbpa::reset(double position_m) noexcept {
  deepest_cell_ = kCells - 1;
  clear();
  previous_position_m_ = position_m;
  previous_depth_m_ = 0.0;
  bound_n_ = 0.0;
  limited_ = false;
}

std::size_t Mbpa::cell_of(double depth_m) const noexcept {
  if (!(depth_m > 0.0)) {
    return 0;
  }
  const double index = std::floor(depth_m / params_.cell_width_m);
  return index >= static_cast<double>(kCells - 1) ? kCells - 1 : static_cast<std::size_t>(index);
}

double Mbpa::memory_n(double depth_m) const noexcept { return memory_n_[cell_of(depth_m)]; }

double Mbpa::memory_integral(double from_m, double to_m) const noexcept {
  from_m = std::max(from_m, 0.0);
  to_m = std::max(to_m, from_m);
  const double w = params_.cell_width_m;
  const std::size_t first = cell_of(from_m);
  const std::size_t last = cell_of(to_m);
  if (first == last) {
    return memory_n_[first] * (to_m - from_m);
  }
  // Partial first and last cells, whole cells between; at most kCells steps.
  double sum = memory_n_[first] * (static_cast<double>(first + 1) * w - from_m);
  for (std::size_t i = first + 1; i < last; ++i) {
    sum += memory_n_[i] * w;
  }
  sum += memory_n_[last] * (to_m - static_cast<double>(last) * w);
  return sum;
}

double Mbpa::apply(const AxisSample& sample) noexcept {
  const double rendered = sample.rendered_force_n;
  limited_ = false;
  bound_n_ = 0.0;
  if (!(std::fabs(rendered) > params_.contact_threshold_n)) {
    if (in_contact_) {
      clear();
    }
    previous_position_m_ = sample.position_m;
    return rendered;
  }
  // The VE force opposes penetration: a force toward -axis means the knob
  // penetrates toward +axis.
  const double direction = rendered < 0.0 ? 1.0 : -1.0;
  if (!in_contact_ || direction != direction_) {
    if (in_contact_) {
      clear();
    }
    in_contact_ = true;
    direction_ = direction;
    origin_m_ = sample.position_m;  // depth 0 at the first sample in contact
    previous_depth_m_ = 0.0;
    pressing_ = true;
    turning_depth_m_ = 0.0;
    press_front_m_ = 0.0;
    written_through_ = 0;
  }
  const double depth = (sample.position_m - origin_m_) * direction_;
  const double previous_depth = previous_depth_m_;
  previous_position_m_ = sample.position_m;
  previous_depth_m_ = depth;
  // The component of the held force that opposed penetration.
  const double held_opposing = std::max(0.0, -direction_ * sample.held_force_n);
  const double magnitude = std::fabs(rendered);
  tank_j_ += held_opposing * (depth - previous_depth);

  // Press or release, with a dead band so that sensor noise at rest does
  // not flip the branch every sample (and ratchet the memory down).
  if (pressing_) {
    if (depth < turning_depth_m_ - params_.deadband_m) {
      pressing_ = false;
      turning_depth_m_ = depth;
    } else {
      turning_depth_m_ = std::max(turning_depth_m_, depth);
    }
  } else if (depth > turning_depth_m_ + params_.deadband_m) {
    pressing_ = true;
    press_front_m_ = turning_depth_m_;
    written_through_ = cell_of(turning_depth_m_);  // re-press rewrites from here
    turning_depth_m_ = depth;
  } else {
    turning_depth_m_ = std::min(turning_depth_m_, depth);
  }

  if (pressing_) {
    // Press: remember the force the drive held while each cell was crossed.
    // Re-pressing overwrites, which keeps the bound cumulative (2.3).
    // Each cell keeps the force held when the knob first entered it in this
    // press: the lowest of the cell on a rising force, so the memory's
    // integral never exceeds the work the press really took (writing the
    // latest force would overstate it by K w^2 / 2 per cell).
    if (depth > press_front_m_) {
      const std::size_t to = cell_of(depth);
      for (std::size_t i = written_through_; i <= to; ++i) {
        memory_n_[i] = held_opposing;
      }
      written_through_ = std::max(written_through_, to + 1);
      deepest_cell_ = std::max(deepest_cell_, to);
      press_front_m_ = depth;
    }
    // A surplus from the last release is dropped (conservative); a debt is
    // kept, or every re-press would forgive what the release overspent.
    budget_j_ = std::min(budget_j_, 0.0);
    const double output = magnitude;
    return finish(output, magnitude);
  }

  double bound = memory_n_[cell_of(depth)];
  if (params_.modified) {
    // Energy form: credit the memory of the cells released this sample and
    // debit what the drive actually delivered over them.
    // (A move deeper inside the dead band credits the operator's work.)
    const double released = previous_depth - depth;
    budget_j_ += memory_integral(depth, previous_depth) - held_opposing * released;
    const double speed = std::max(0.0, -sample.velocity_m_s * direction_);
    const double dt = sample.dt_s > 0.0 ? sample.dt_s : 1.0e-3;
    // The command computed now is held over [n + d, n + d + 1]; the d
    // commands already sent will be held before it and spend the budget and
    // the memory of the cells they cross first. Below half the dead band per
    // sample the motion is noise, and the step is taken as that much.
    const auto d = static_cast<std::size_t>(params_.delay_cycles);
    const double step_m = std::max(speed * dt, 0.5 * params_.deadband_m);
    double in_flight_j = 0.0;
    for (std::size_t k = 0; k < d; ++k) {
      in_flight_j += recent_output_n_[k] * step_m;
    }
    if (speed > params_.velocity_floor_m_s && speed * dt > 0.5 * params_.deadband_m) {
      const double far = depth - step_m * static_cast<double>(d + 1);
      const double available = std::max(0.0, budget_j_ + memory_integral(far, depth) - in_flight_j);
      bound = std::min(available / step_m, bound);
    } else {
      // Slow or still: the coming interval may end in the next cell down,
      // whose memory is lower.
      bound = std::min(bound, memory_n_[cell_of(depth - params_.cell_width_m)]);
    }
    // The contact's real energy (what the operator put in less what the
    // drive gave back, held force times measured motion) must stay >= 0
    // after the in-flight commands and this one: the hard floor under the
    // memory's shape.
    bound = std::min(bound, std::max(0.0, tank_j_ - in_flight_j) / step_m);
  }
  bound_n_ = bound;
  return finish(std::min(magnitude, bound), magnitude);
}

double Mbpa::finish(double output, double magnitude) noexcept {
  limited_ = output < magnitude;
  std::copy_backward(recent_output_n_.begin(), recent_output_n_.end() - 1, recent_output_n_.end());
  recent_output_n_[0] = output;
  return -direction_ * output;
}

AxisMethodState Mbpa::state() const noexcept { return {budget_j_, 0.0, bound_n_, limited_}; }

}  // namespace gearshift::stability
