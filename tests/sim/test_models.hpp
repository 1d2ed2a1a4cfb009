// A lever model built in code for the simulator tests, independent of the
// data/devices presets. The numbers are realistic for a small brushless servo
// behind a 10:1 cable capstan, but they are assumptions chosen for the tests,
// not one datasheet's figures:
//   - motor: Kt 0.5 N*m/A, rotor 2.2e-5 kg*m^2 (0.22 kg*cm^2), 1.2 N*m
//     continuous: the order of a Kollmorgen AKM2x-class servo (assumption);
//   - amplifier: 9 A peak / 3 A continuous, 2 kHz closed current loop
//     (assumption: typical of a digital servo drive); torque reference
//     resolution of one per mille of rated torque, as CiA 402 object 0x6071
//     gives it;
//   - encoder: 2^20 counts per motor revolution;
//   - lever 0.20 m + knob 0.03 m, 0.35 kg with its centre of mass 8 cm above
//     the pivot (assumption).
#pragma once

#include "gearshift/sim/lever_model.hpp"

namespace gearshift::sim::testing {

inline AxisModel test_axis(const char* name, double limit_rad) {
  AxisModel axis;
  axis.name = name;
  axis.motor.model = "test brushless servo (assumption, AKM2x-class figures)";
  axis.motor.torque_constant_nm_per_a = 0.5;
  axis.motor.rotor_inertia_kg_m2 = 2.2e-5;
  axis.motor.rated_torque_nm = 1.2;
  // Ripple at 6 and 12 cycles per motor revolution (a 3-phase motor's
  // commutation harmonics, assumption), cogging at the slot counts.
  axis.motor.ripple = {{6.0, 0.02, 0.3}, {12.0, 0.01, -1.2}};
  axis.motor.cogging = {{24.0, 0.004, 0.5}, {48.0, 0.0015, 2.0}};
  axis.amplifier.model = "test servo drive (assumption)";
  axis.amplifier.peak_current_a = 9.0;
  axis.amplifier.continuous_current_a = 3.0;
  axis.amplifier.bandwidth_hz = 2000.0;
  axis.amplifier.command_lsb_nm = 0.001 * axis.motor.rated_torque_nm;
  axis.transmission.ratio = 10.0;
  axis.transmission.pulley_inertia_kg_m2 = 2.0e-6;
  // Lever of 0.35 kg over 0.23 m, about m L^2 / 3 (assumption).
  axis.lever_inertia_kg_m2 = 6.0e-3;
  axis.friction.viscous_nm_s_per_rad = 0.002;
  axis.friction.coulomb_nm = 0.08;
  axis.friction.static_nm = 0.12;
  axis.friction.stick_velocity_rad_s = 1e-4;
  axis.encoder.model = "test absolute encoder, 2^20 counts/rev";
  axis.encoder.counts_per_motor_rev = 1048576.0;
  axis.encoder.noise_counts_rms = 0.0;
  axis.encoder.spike_probability = 0.0;
  axis.encoder.spike_amplitude_counts = 0.0;
  axis.encoder.initial_count = 0;
  axis.limits.min_rad = -limit_rad;
  axis.limits.max_rad = limit_rad;
  axis.limits.stop_stiffness_nm_per_rad = 300.0;
  axis.limits.stop_damping_nm_s_per_rad = 0.5;
  return axis;
}

inline LeverModel test_lever_model() {
  LeverModel model;
  model.name = "test-lever";
  model.description = "brushless 2-DOF lever built in code for the simulator tests";
  model.sources = {"tests/sim/test_models.hpp (assumptions)"};
  model.geometry = {0.20, 0.03};
  model.gravity = {0.35, 0.08};
  model.supported_cycle_times_s = {0.00025, 0.0005, 0.001};
  model.default_rate_hz = 1000.0;
  model.command_delay_cycles = 0;
  model.physics_substeps = 20;
  model.has_knob_force_sensor = true;
  model.axes = {test_axis("selection", 0.30), test_axis("engagement", 0.35)};
  return model;
}

}  // namespace gearshift::sim::testing
