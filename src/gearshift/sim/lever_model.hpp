// Physical description of the simulated lever: everything a device preset
// (data/devices/*.toml, docs/device-format.md) specifies. Plain data, SI units;
// validated by io/device_preset on load and by validate() below.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "gearshift/device/device.hpp"
#include "gearshift/kinematics/spherical_lever.hpp"

namespace gearshift::sim {

// One harmonic of a position-periodic torque, a sin(h theta_motor + phase).
struct Harmonic {
  double cycles_per_motor_rev{1.0};  // h, an integer for a physical motor
  double amplitude{0.0};             // relative (ripple) or N*m (cogging)
  double phase_rad{0.0};
};

struct MotorParams {
  std::string model;                     // free text with the datasheet reference
  double torque_constant_nm_per_a{0.0};  // Kt
  double rotor_inertia_kg_m2{0.0};
  double rated_torque_nm{0.0};  // continuous
  // Current-proportional ripple: tau = Kt i (1 + sum a_k sin(...)), a_k relative.
  std::vector<Harmonic> ripple;
  // Cogging (detent) torque, independent of current, amplitudes in N*m.
  std::vector<Harmonic> cogging;
};

struct AmplifierParams {
  std::string model;
  double peak_current_a{0.0};  // saturation of the current reference
  double continuous_current_a{0.0};
  double bandwidth_hz{0.0};  // first-order closed current loop
  // Resolution of the torque reference (motor shaft), e.g. a 12-bit DAC over
  // +-peak, or the per-mille-of-rated unit of CiA 402 object 0x6071. 0 = exact.
  double command_lsb_nm{0.0};
  // The torque constant the drive converts a torque command into current
  // with (the AKD's MOTOR.KT, from the motor's nameplate or typed in); 0:
  // the motor's own, exact. A drive configured with the wrong one applies
  // Kt / configured_Kt of every command: the torque coefficient that
  // `gearshift calibrate torque` measures (docs/calibration.md).
  double configured_torque_constant_nm_per_a{0.0};
};

struct TransmissionParams {
  double ratio{1.0};                 // motor angle / joint angle
  double pulley_inertia_kg_m2{0.0};  // motor-side pulley, added to the rotor
};

struct FrictionParams {
  double viscous_nm_s_per_rad{0.0};   // at the joint
  double coulomb_nm{0.0};             // sliding friction at the joint
  double static_nm{0.0};              // breakaway torque at the joint (>= coulomb)
  double stick_velocity_rad_s{1e-4};  // Karnopp zero-velocity band
};

struct EncoderParams {
  std::string model;
  double counts_per_motor_rev{0.0};
  double noise_counts_rms{0.0};        // white noise on the count, 0 = none
  double spike_probability{0.0};       // per read, chance of a one-sample glitch
  double spike_amplitude_counts{0.0};  // size of a glitch (sign random)
  std::int64_t initial_count{0};       // register value at theta = 0 (to test wrap)
};

struct JointLimitParams {
  double min_rad{-0.5};
  double max_rad{0.5};
  double stop_stiffness_nm_per_rad{0.0};  // elastic mechanical end stop
  double stop_damping_nm_s_per_rad{0.0};
};

struct AxisModel {
  std::string name;  // "selection" (joint 1) or "engagement" (joint 2)
  MotorParams motor;
  AmplifierParams amplifier;
  TransmissionParams transmission;
  double lever_inertia_kg_m2{0.0};  // joint side: lever, capstan sector, knob
  FrictionParams friction;
  EncoderParams encoder;
  JointLimitParams limits;

  // Total inertia felt at the joint: J_lever + n^2 (J_rotor + J_pulley).
  double joint_inertia_kg_m2() const noexcept;
};

struct GravityParams {
  double lever_mass_kg{0.0};
  double com_distance_m{0.0};  // from the pivot along the lever
};

struct LeverModel {
  std::string name;
  std::string description;
  std::vector<std::string> sources;  // datasheets and papers behind the numbers
  kinematics::LeverGeometry geometry{};
  GravityParams gravity{};
  std::vector<double> supported_cycle_times_s;
  double default_rate_hz{1000.0};
  int command_delay_cycles{0};  // whole control cycles between write and effect
  int physics_substeps{20};     // integration steps per control cycle (>= 20)
  bool has_knob_force_sensor{true};
  std::array<AxisModel, device::kAxisCount> axes{};

  // Throws InputError naming the first inconsistent field (key path as in the
  // TOML preset, e.g. "axis.engagement.friction.static_nm").
  void validate() const;
  device::DeviceCapabilities capabilities() const;
};

// Upper bound on command_delay_cycles, sizes the delay line.
inline constexpr int kMaxCommandDelayCycles = 16;

}  // namespace gearshift::sim
