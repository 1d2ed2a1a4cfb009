// Coulomb and viscous friction per joint (thesis 4.2.3, viscous friction of
// the device): `gearshift calibrate friction`. Each joint passes back and
// forth over its usable range at several constant speeds while the other
// holds; at each angle, half the forward command minus the reverse one is
// the friction at that speed (the weight, cogging and ripple are the same
// in both directions and cancel). Its mean over the angle at each speed,
// fitted by F(v) = f_c + b v, gives the Coulomb friction f_c and the viscous
// damping b with their standard errors.
#pragma once

#include <atomic>
#include <vector>

#include "gearshift/calibration/bench.hpp"
#include "gearshift/calibration/calibration.hpp"
#include "gearshift/calibration/sweep.hpp"

namespace gearshift::calibration {

struct FrictionOptions {
  // Joint speeds of the passes (at least two distinct), rad/s.
  std::vector<double> speeds_rad_s{0.05, 0.1, 0.2, 0.35, 0.5};
  int round_trips{3};  // per speed
  LoopSettings loop{};
};

FrictionResult calibrate_friction(Bench& bench, const FrictionOptions& options,
                                  const Corrections& corrections, const SafetySettings& safety,
                                  const std::atomic<bool>* stop);

}  // namespace gearshift::calibration
