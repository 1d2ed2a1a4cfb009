// The output envelope, applied every cycle in this order (modelled on the
// output stages of libfranka and OpenFFBoard; docs/safety.md):
//   1. reject non-finite values anywhere in the command path (fault);
//   2. clamp the knob force: the soft part of the rendering (profile curves,
//      damping) to (1 - stiff_headroom) of the budget, the total with the stiff
//      part (walls, end stops) to the whole budget, so a wall can always push
//      back harder than the profile; then the joint torques to the drives' peak
//      (a request far beyond it is a fault: a runaway, not a wall);
//   3. a velocity limiter that only ever takes force away (the share that
//      accelerates the knob along its motion fades out above a speed), and a
//      workspace limit (no force pushes the knob further out of the box);
//      the watchdogs beside them: knob speed above the safe maximum, the knob
//      beyond the box's margin (faults);
//   4. a torque slew-rate limit per joint;
//   5. a soft start: after arm(), forces stay off until the knob is near the
//      safe (neutral) position or the requested force is small, then ramp in
//      over ramp_in_s.
// A fault output is zero torque; the loop latches it. Stateful (slew, soft
// start), real-time safe: noexcept, no allocation.
#pragma once

#include <array>

#include "gearshift/control/fault.hpp"
#include "gearshift/control/ripple_compensation.hpp"
#include "gearshift/core/vec.hpp"
#include "gearshift/device/device.hpp"
#include "gearshift/kinematics/spherical_lever.hpp"

namespace gearshift::control {

// A box in knob coordinates {selection, engagement}.
struct WorkspaceLimits {
  bool enabled{false};
  Vec2 min_m{};
  Vec2 max_m{};
  // Beyond the box by more than this, the knob is somewhere the device
  // should never take it: fault.
  double fault_margin_m{0.01};
};

struct SafetyLimits {
  double max_knob_force_n{150.0};  // per knob axis, after rendering
  // Share of max_knob_force_n kept for the stiff part (walls, end stops):
  // the rest of the rendering is clamped to (1 - stiff_headroom) of it
  // (OpenFFBoard keeps 20 % for end stops, Firmware/FFBoard/Inc/Axis.h).
  double stiff_headroom{0.2};
  std::array<double, device::kAxisCount> max_joint_torque_nm{};  // per joint
  // A joint torque requested by the soft part of the rendering above this
  // multiple of its limit is a fault (TorqueLimit), not a clamp (assumption: a
  // profile asks for at most the budget; a runaway goes far beyond). The stiff
  // part is only clamped: a wall's force grows with the penetration of a hand
  // stronger than the budget.
  double torque_fault_factor{4.0};
  // Torque slew rate per joint; 0 = no limit. The step to zero on a fault is
  // never limited.
  std::array<double, device::kAxisCount> max_torque_rate_nm_per_s{};
  // The velocity limiter starts taking away the force that accelerates the
  // knob along its motion above this speed, and has taken all of it at
  // velocity_limit_m_s + velocity_band_m_s (knob speeds in shifting are
  // 0.3-1.5 m/s, assumption).
  double velocity_limit_m_s{2.0};
  double velocity_band_m_s{0.5};
  // Watchdog: knob speed above this is a fault (VelocityLimit); 0 = off.
  double max_knob_velocity_m_s{3.0};
  WorkspaceLimits workspace{};
  double ramp_in_s{0.5};  // soft start after enable or reset
  // The soft start waits until the requested force is at most this ...
  double soft_start_max_force_n{3.0};
  // ... or the knob is within this of the safe position (CHAI3D's wait for a
  // small force, libnifalcon's wait to leave the wall).
  double soft_start_radius_m{0.008};
  Vec2 safe_position_m{};  // neutral
};

struct EnvelopeInput {
  double time_s{0.0};
  double period_s{0.001};
  kinematics::JointAngles angles{};
  Vec2 joint_velocity_rad_s{};
  Vec2 knob_position_m{};
  Vec2 knob_velocity_m_s{};
  Vec2 soft_force_n{};       // the rendering outside its stiff part (after stability)
  Vec2 stiff_force_n{};      // walls and end stops (after stability)
  Vec2 gravity_torque_nm{};  // compensation torque the motors must add
};

struct EnvelopeOutput {
  device::TorqueCommand command{};
  Vec2 knob_force_n{};  // the knob force that the command represents
  double ramp_scale{0.0};
  bool force_clamped{false};
  bool torque_clamped{false};
  bool motion_limited{false};  // the velocity limiter or the workspace limit took force away
  bool slew_limited{false};
  bool waiting_to_start{false};        // armed, but the soft start has not begun
  FaultCause fault{FaultCause::None};  // set when this cycle tripped
};

class SafetyEnvelope {
 public:
  SafetyEnvelope(const kinematics::SphericalLever& lever, const SafetyLimits& limits) noexcept
      : lever_(lever), limits_(limits) {}

  // Restart the soft start (after enable or reset); the slew limiter starts
  // from zero torque.
  void arm(double time_s) noexcept;
  void disarm() noexcept;
  // The loop wrote zero this cycle without asking the envelope (a missed
  // reading): the slew limit then ramps up again from zero.
  void note_zero_written() noexcept { previous_torque_nm_ = {}; }

  EnvelopeOutput apply(const EnvelopeInput& input) noexcept;

  // Torque ripple and cogging compensation (may be null: none), applied to
  // the joint torques before their clamp, so the clamp bounds the final
  // command; it ramps in with the soft start. Must outlive the envelope.
  void set_ripple_compensator(const RippleCompensator* ripple) noexcept { ripple_ = ripple; }
  // The drives' torque coefficients (applied / commanded, finite and
  // positive; others are taken as 1): commands are divided by them before
  // the joint clamp, which bounds what is commanded.
  void set_torque_coefficients(std::array<double, device::kAxisCount> coefficients) noexcept;

  // New limits, taken at a cycle boundary (the loop's parameter swap).
  void set_limits(const SafetyLimits& limits) noexcept { limits_ = limits; }
  const SafetyLimits& limits() const noexcept { return limits_; }

 private:
  const kinematics::SphericalLever& lever_;
  SafetyLimits limits_;
  const RippleCompensator* ripple_{nullptr};
  std::array<double, device::kAxisCount> torque_coefficient_{1.0, 1.0};
  bool armed_{false};
  bool ramp_started_{false};
  double ramp_start_s_{0.0};
  Vec2 previous_torque_nm_{};
};

}  // namespace gearshift::control
