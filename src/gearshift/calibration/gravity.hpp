// The lever's weight (thesis 4.1.1.3, gravity compensation): `gearshift
// calibrate gravity`. Each joint passes slowly back and forth over its
// usable range while the other holds at its centre; at each angle the mean
// of the forward and reverse commands is the torque that holds the lever
// there (friction cancels; cogging averages out over the range). That
// torque is linear in the lever's mass times its centre-of-mass distance,
// with the geometry's J^T g as the regressor (kinematics/spherical_lever):
// one least-squares figure per axis, and both together.
#pragma once

#include <atomic>

#include "gearshift/calibration/bench.hpp"
#include "gearshift/calibration/calibration.hpp"
#include "gearshift/calibration/sweep.hpp"

namespace gearshift::calibration {

struct GravityOptions {
  double speed_rad_s{0.1};
  int round_trips{2};
  LoopSettings loop{};
};

GravityResult calibrate_gravity(Bench& bench, const GravityOptions& options,
                                const Corrections& corrections, const SafetySettings& safety,
                                const std::atomic<bool>* stop);

}  // namespace gearshift::calibration
