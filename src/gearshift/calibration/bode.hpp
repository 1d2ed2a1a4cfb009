// The joint's dynamics (thesis 4.1.1.2 and 4.2.2: the Bode plots of both
// simulators, from which inertia and damping were read): `gearshift
// calibrate bode`. Per joint, a multisine torque of small amplitude rides
// on slow constant-velocity passes (forward and reverse, the other joint
// holding), so that the joint never stops and its Coulomb friction stays a
// constant the fit absorbs, instead of the nonlinearity it is at a
// reversal. Each pass is fitted by least squares with the tones, a
// quadratic drift and the harmonics of the motors' cogging and ripple at
// the measured rotor angle (position-periodic torques, the preset's
// orders) as regressors, in the command and in the angle's departure from
// its ramp; their ratio at each tone, over all passes, is the measured
// frequency response theta / tau. With the device's known delay and torque
// loop taken out, the inverse response is -J w^2 + k + j b w: the inertia
// J, the stiffness k (the lever's weight makes it negative) and the damping
// b, by linear least squares weighted for relative error.
#pragma once

#include <atomic>
#include <complex>
#include <vector>

#include "gearshift/calibration/bench.hpp"
#include "gearshift/calibration/calibration.hpp"
#include "gearshift/calibration/sweep.hpp"

namespace gearshift::calibration {

struct BodeOptions {
  // Tones (Hz); those above 0.4 x the control rate, or near a cogging or
  // ripple frequency of the pass, are left out.
  std::vector<double> frequencies_hz{1, 2, 2.5, 3, 7, 10, 15, 20, 30, 50, 70, 100};
  double carrier_speed_rad_s{0.15};
  // The tones' velocity amplitudes sum to this fraction of the carrier
  // speed: the joint never reverses.
  double velocity_budget_fraction{0.6};
  // The share of the budget the tones up to 3 Hz get, where the damping
  // shows (above, the inertia dominates the response).
  double low_frequency_share{0.8};
  int round_trips{10};
  LoopSettings loop{};
};

// The response a model J, b, k has at `frequency_hz` through the device:
// theta / tau in rad / (N*m), the command held over each period (a delay
// of half a period and a sinc), delay_cycles whole cycles late, through a
// first-order torque loop of torque_bandwidth_hz (0: ideal).
std::complex<double> joint_response(double frequency_hz, double inertia_kg_m2,
                                    double damping_nm_s_per_rad, double stiffness_nm_per_rad,
                                    int delay_cycles, double period_s, double torque_bandwidth_hz);

BodeResult calibrate_bode(Bench& bench, const BodeOptions& options, const Corrections& corrections,
                          const SafetySettings& safety, const std::atomic<bool>* stop);

}  // namespace gearshift::calibration
