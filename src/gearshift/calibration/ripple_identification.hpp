// Identification of the motors' torque ripple and cogging on a Bench
// (thesis 4.2.2.4; forward and reverse constant-velocity sweeps, as
// docs/ripple-compensation.md describes): `gearshift calibrate ripple`.
// Non-real-time: runs its own stiff joint-space position loop
// (calibration/sweep.hpp, with its safety supervisor) through the Device
// interface (no operator, no hand), may allocate, and returns the harmonic
// map the real-time control::RippleCompensator uses.
//
// Method, per axis (both axes sweep at the same time; they are independent
// but for gravity, which the fit absorbs):
//  1. A constant external bias torque acts on each joint (a test fixture:
//     a weight over a pulley on the bench; here a KnobLoad whose knob force
//     maps to exactly that joint torque). A PID loop with its three closed
//     loop poles at -2 pi loop_bandwidth_hz tracks slow constant-velocity
//     sweeps over most of the joint range, forward then reverse.
//  2. The torque command acting at each sample (the one written
//     command_delay_cycles earlier) is recorded against the measured angle.
//     Forward and reverse passes are resampled on a common angle grid and
//     averaged: the Coulomb (and viscous) friction, equal and opposite in
//     the two directions, cancels.
//  3. Steps 1-2 run at two different bias torques. With the plant model
//     u (1 + r(phi)) + c(phi) = J a - L(theta) [- friction]   (motor eq. (1)
//     of control/ripple_compensation.hpp), the averaged command obeys
//       u = -L_j(theta) - c(phi) - u r(phi) + J a,
//     linear in the unknowns: the cogging c and ripple r harmonics at the
//     given orders (shared), a smooth load L_j per bias level (bias +
//     gravity: a polynomial in the joint angle) and the inertia J (the
//     residual acceleration of the tracking error). Cogging is additive and
//     ripple scales with u, so two bias levels separate them; one level
//     could not (u r would look like a constant-amplitude cogging term).
//     Least squares (Householder QR on unit-scaled columns) gives them all.
// The map is indexed by the rotor angle phi = 2 pi (raw counts mod counts
// per motor revolution) / counts, which the fit computes as
// ratio * theta + offset with the offset measured from the first reading.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "gearshift/calibration/bench.hpp"
#include "gearshift/calibration/sweep.hpp"
#include "gearshift/control/ripple_compensation.hpp"
#include "gearshift/sim/lever_model.hpp"

namespace gearshift::calibration {

struct RippleSweepOptions {
  // Candidate harmonic orders (cycles per motor revolution), fitted for both
  // cogging and ripple on both axes. Empty = per axis, the distinct orders of
  // the lever model's ripple and cogging (distinct_harmonic_orders()).
  std::vector<double> orders;
  double rate_hz{0.0};  // control rate of the sweep loop; 0 = the model's default rate
  // Centred part of each joint's range that the sweeps cover.
  double range_fraction{0.7};
  // Time at constant velocity of one pass (each pass also has two velocity
  // ramps of ramp_s). Sets the sweep speed: with the defaults, about
  // 0.14 rad/s at the joint (1.4 rad/s at a 10:1 motor).
  double pass_duration_s{3.0};
  double ramp_s{0.15};
  double settle_s{0.1};     // discarded after each ramp (integrator transient)
  double bias_ramp_s{0.2};  // smooth change of the bias torque between levels
  // The two bias torques the fixture applies to each joint, as fractions of
  // the joint's rated torque (transmission_ratio * rated motor torque).
  std::array<double, 2> bias_fraction_of_rated{-0.5, 0.5};
  double loop_bandwidth_hz{15.0};  // closed-loop poles of the sweep PID
  int polynomial_degree{4};        // smooth load L(theta) per bias level
  bool fit_inertia{true};          // include J a in the fit
  // A reading that jumps this many counts away from the loop's prediction is
  // an encoder glitch: the loop uses the prediction and the fit drops it.
  double glitch_threshold_counts{100.0};
  int acceleration_half_window{10};  // samples either side of the central second difference
  // Measured torque coefficients (applied / commanded), divided out of every
  // command (calibrate torque); 1: the preset's torque constant is right.
  std::array<double, device::kAxisCount> torque_coefficient{1.0, 1.0};
};

struct AxisRippleFit {
  std::vector<double> orders;  // fitted orders, ascending
  std::size_t grid_points{0};  // averaged samples per bias level
  double sweep_min_rad{0.0};   // joint angles covered at constant velocity
  double sweep_max_rad{0.0};
  double sweep_speed_rad_s{0.0};
  std::array<double, 2> bias_torque_nm{};  // applied at the joint
  double residual_rms_nm{0.0};             // least-squares residual of the averaged command
  double inertia_kg_m2{0.0};               // fitted J (0 when not fitted)
  // Half the forward-minus-reverse command, averaged over the sweep: the
  // friction the sweeps met, Coulomb + viscous at the sweep speed (the part
  // the averaging cancels; a by-product for friction compensation).
  double friction_nm{0.0};
  std::size_t glitches{0};  // readings rejected as encoder glitches
};

struct RippleIdentification {
  control::RippleMap map;  // indexed by the rotor angle
  // phi - ratio * theta as measured during the run (what
  // RippleCompensator::align() finds from any reading of the same device).
  std::array<double, device::kAxisCount> rotor_offset_rad{};
  std::array<AxisRippleFit, device::kAxisCount> fits{};
};

// Runs the sweeps on `bench` (enables the device, hangs the bias weights as
// its fixture, removes them and disables the device at the end, zero torque
// first; the lever keeps the final state) and fits the map. Aborts as
// run_schedule does (Aborted: the knob grabbed, the motion out of its
// envelope, a device fault, `stop`). With `compensator`, the loop's torque passes
// through it before it is written and the fit sees the loop's own command:
// the result is then the ripple and cogging that remain after compensation
// (how the residual is judged). Throws InputError("ripple identification", ...) on
// invalid options (orders not positive whole numbers or more than
// control::kMaxRippleHarmonics, equal bias levels, ...).
RippleIdentification identify_ripple(Bench& bench, const RippleSweepOptions& options = {},
                                     const control::RippleCompensator* compensator = nullptr,
                                     const SafetySettings& safety = {},
                                     const std::atomic<bool>* stop = nullptr);

// RMS over a rotor revolution of the periodic torque a map describes at a
// torque level: cogging(phi) + torque x ripple(phi), on a grid.
double periodic_rms(const control::AxisRippleMap& map, double torque_nm);

// The distinct orders of an axis model's ripple and cogging, ascending.
std::vector<double> distinct_harmonic_orders(const sim::AxisModel& axis);

// The map the model implies, in the compensator's terms: cogging as joint
// torque (motor cogging x ratio), indexed by the rotor angle of the
// simulated encoder (phases shifted by the encoder's initial_count). The
// reference for the map error of an identification.
control::RippleMap ripple_map_from_model(const sim::LeverModel& model);

// Rotor offsets phi - ratio * theta of the simulated encoder (the ones align()
// measures), from initial_count.
std::array<double, device::kAxisCount> rotor_offsets_from_model(const sim::LeverModel& model);

}  // namespace gearshift::calibration
