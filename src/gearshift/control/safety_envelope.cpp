#include "gearshift/control/safety_envelope.hpp"

#include <algorithm>
#include <cmath>

#include "gearshift/core/smoothstep.hpp"

namespace gearshift::control {
namespace {

bool clamp_symmetric(double& value, double limit) noexcept {
  if (value > limit) {
    value = limit;
    return true;
  }
  if (value < -limit) {
    value = -limit;
    return true;
  }
  return false;
}

bool clamp_per_axis(Vec2& force, double limit) noexcept {
  const bool x = clamp_symmetric(force.x, limit);
  const bool y = clamp_symmetric(force.y, limit);
  return x || y;
}

bool inputs_finite(const EnvelopeInput& in) noexcept {
  return std::isfinite(in.time_s) && std::isfinite(in.period_s) &&
         std::isfinite(in.angles.theta1_rad) && std::isfinite(in.angles.theta2_rad) &&
         is_finite(in.joint_velocity_rad_s) && is_finite(in.knob_position_m) &&
         is_finite(in.knob_velocity_m_s) && is_finite(in.soft_force_n) &&
         is_finite(in.stiff_force_n) && is_finite(in.gravity_torque_nm);
}

bool outside_by(const WorkspaceLimits& box, Vec2 position_m, double margin_m) noexcept {
  return position_m.x < box.min_m.x - margin_m || position_m.x > box.max_m.x + margin_m ||
         position_m.y < box.min_m.y - margin_m || position_m.y > box.max_m.y + margin_m;
}

// Removes the component of `force` that pushes further out of the box along
// an axis on which the knob is already outside it.
bool limit_to_workspace(const WorkspaceLimits& box, Vec2 position_m, Vec2& force) noexcept {
  bool limited = false;
  const auto limit_axis = [&limited](double position, double lo, double hi, double& f) {
    if ((position > hi && f > 0.0) || (position < lo && f < 0.0)) {
      f = 0.0;
      limited = true;
    }
  };
  limit_axis(position_m.x, box.min_m.x, box.max_m.x, force.x);
  limit_axis(position_m.y, box.min_m.y, box.max_m.y, force.y);
  return limited;
}

}  // namespace

void SafetyEnvelope::arm(double time_s) noexcept {
  armed_ = true;
  ramp_started_ = false;
  ramp_start_s_ = time_s;
  previous_torque_nm_ = {};
}

void SafetyEnvelope::disarm() noexcept {
  armed_ = false;
  ramp_started_ = false;
  previous_torque_nm_ = {};
}

EnvelopeOutput SafetyEnvelope::apply(const EnvelopeInput& in) noexcept {
  EnvelopeOutput out{};
  // 1. Reject non-finite values anywhere in the command path.
  if (!inputs_finite(in)) {
    out.fault = FaultCause::NonFiniteCommand;
    previous_torque_nm_ = {};
    return out;  // zero torque
  }
  if (!armed_) {
    previous_torque_nm_ = {};
    return out;
  }

  // The watchdogs on the measured motion.
  const double speed_m_s = norm(in.knob_velocity_m_s);
  if (limits_.max_knob_velocity_m_s > 0.0 && speed_m_s > limits_.max_knob_velocity_m_s) {
    out.fault = FaultCause::VelocityLimit;
    previous_torque_nm_ = {};
    return out;
  }
  const WorkspaceLimits& box = limits_.workspace;
  if (box.enabled && outside_by(box, in.knob_position_m, box.fault_margin_m)) {
    out.fault = FaultCause::WorkspaceLimit;
    previous_torque_nm_ = {};
    return out;
  }
  // A request far beyond what the drives may give is a runaway, not a wall.
  // Only the soft part counts: a wall's or end stop's force grows with the
  // penetration of a hand stronger than the budget, and is clamped.
  const Vec2 requested_torque =
      lever_.joint_torque_from_knob_force(in.angles, in.soft_force_n) + in.gravity_torque_nm;
  if (std::abs(requested_torque.x) > limits_.torque_fault_factor * limits_.max_joint_torque_nm[0] ||
      std::abs(requested_torque.y) > limits_.torque_fault_factor * limits_.max_joint_torque_nm[1]) {
    out.fault = FaultCause::TorqueLimit;
    previous_torque_nm_ = {};
    return out;
  }

  // 2. Clamp the knob force: the soft part inside its share of the budget,
  // the total inside the whole budget.
  const double budget_n = limits_.max_knob_force_n;
  const double soft_budget_n = (1.0 - std::clamp(limits_.stiff_headroom, 0.0, 1.0)) * budget_n;
  Vec2 soft = in.soft_force_n;
  out.force_clamped = clamp_per_axis(soft, soft_budget_n);
  Vec2 force = soft + in.stiff_force_n;
  out.force_clamped = clamp_per_axis(force, budget_n) || out.force_clamped;

  // 3. The velocity limiter only takes away the force that accelerates the
  // knob along its motion; the workspace limit the force pushing outward.
  if (speed_m_s > limits_.velocity_limit_m_s && speed_m_s > 0.0) {
    const Vec2 along_motion = in.knob_velocity_m_s / speed_m_s;
    const double accelerating_n = dot(force, along_motion);
    if (accelerating_n > 0.0) {
      const double keep = limits_.velocity_band_m_s > 0.0
                              ? std::clamp(1.0 - (speed_m_s - limits_.velocity_limit_m_s) /
                                                     limits_.velocity_band_m_s,
                                           0.0, 1.0)
                              : 0.0;
      force = force - along_motion * ((1.0 - keep) * accelerating_n);
      out.motion_limited = true;
    }
  }
  if (box.enabled) {
    out.motion_limited = limit_to_workspace(box, in.knob_position_m, force) || out.motion_limited;
  }

  // 5 (a scale, applied before the torques so that the slew limit bounds the
  // final command). Forces stay off until the knob is near the safe position
  // or the request is small, then ramp in.
  if (!ramp_started_) {
    const bool small = norm(force) <= limits_.soft_start_max_force_n;
    const bool near_safe =
        norm(in.knob_position_m - limits_.safe_position_m) <= limits_.soft_start_radius_m;
    if (small || near_safe) {
      ramp_started_ = true;
      ramp_start_s_ = in.time_s;
    }
  }
  out.waiting_to_start = !ramp_started_;
  if (ramp_started_) {
    out.ramp_scale =
        limits_.ramp_in_s > 0.0 ? smoothstep((in.time_s - ramp_start_s_) / limits_.ramp_in_s) : 1.0;
  }
  force = force * out.ramp_scale;

  // Map to joint torques (tau = J^T F) and add gravity compensation.
  const Vec2 gravity = in.gravity_torque_nm * out.ramp_scale;
  Vec2 torque = lever_.joint_torque_from_knob_force(in.angles, force) + gravity;
  if (!is_finite(torque)) {
    out.fault = FaultCause::NonFiniteCommand;
    previous_torque_nm_ = {};
    return out;
  }
  // The motors' ripple and cogging, pre-compensated (before the clamp).
  if (ripple_ != nullptr) {
    torque = ripple_->compensate(in.angles, in.joint_velocity_rad_s, torque, out.ramp_scale);
  }
  // The drives apply c of each N*m commanded: command torque / c.
  torque = {torque.x / torque_coefficient_[0], torque.y / torque_coefficient_[1]};
  // 2 (joints). Clamp joint torques to what the drives may deliver.
  out.torque_clamped = clamp_symmetric(torque.x, limits_.max_joint_torque_nm[0]);
  out.torque_clamped =
      clamp_symmetric(torque.y, limits_.max_joint_torque_nm[1]) || out.torque_clamped;

  // 4. Torque slew rate per joint.
  const double dt_s = std::max(in.period_s, 0.0);
  const auto slew = [&](double& value, double previous, double rate) {
    if (rate > 0.0) {
      const double step = rate * dt_s;
      const double limited = std::clamp(value, previous - step, previous + step);
      if (limited != value) {
        value = limited;
        out.slew_limited = true;
      }
    }
  };
  slew(torque.x, previous_torque_nm_.x, limits_.max_torque_rate_nm_per_s[0]);
  slew(torque.y, previous_torque_nm_.y, limits_.max_torque_rate_nm_per_s[1]);
  previous_torque_nm_ = torque;

  out.command.joint_torque_nm = {torque.x, torque.y};
  // Report the knob force actually represented by the (possibly clamped or
  // slew-limited) command.
  if (out.torque_clamped || out.slew_limited) {
    const Vec2 applied{torque.x * torque_coefficient_[0], torque.y * torque_coefficient_[1]};
    const Vec2 delivered =
        ripple_ != nullptr
            ? ripple_->delivered_torque(in.angles, in.joint_velocity_rad_s, applied, out.ramp_scale)
            : applied;
    out.knob_force_n = lever_.knob_force_from_joint_torque(in.angles, delivered - gravity);
  } else {
    out.knob_force_n = force;
  }
  return out;
}

void SafetyEnvelope::set_torque_coefficients(
    std::array<double, device::kAxisCount> coefficients) noexcept {
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const double c = coefficients[i];
    torque_coefficient_[i] = std::isfinite(c) && c > 0.0 ? c : 1.0;
  }
}

}  // namespace gearshift::control
