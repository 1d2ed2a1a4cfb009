// The torque reference check (thesis 4.2.1: a PD loop holding a 50 g mass
// at the knob showed the AKD's torque reference scale): `gearshift
// calibrate torque`. Per axis, a mass hangs on a string over a pulley and
// pulls the knob along that axis; the joint passes slowly back and forth
// over a span about the centre, once without the mass and once with it.
// At each angle the mean of the forward and reverse commands is the torque
// that holds the lever there (friction cancels between the directions); the
// difference with and without the mass is the command that holds the mass,
// whose torque the geometry gives (J^T m g). Their ratio is the torque
// coefficient: the joint torque the drive applies per N*m commanded.
#pragma once

#include <atomic>

#include "gearshift/calibration/bench.hpp"
#include "gearshift/calibration/calibration.hpp"
#include "gearshift/calibration/sweep.hpp"

namespace gearshift::calibration {

struct TorqueOptions {
  double mass_kg{0.05};  // the thesis's 50 g
  // Passes over +-span_fraction of the usable half-range, at this speed.
  double span_fraction{0.5};
  double speed_rad_s{0.1};
  int round_trips{2};  // per fixture state
  LoopSettings loop{};
};

// Throws InputError("calibrate torque", ...) for bad options, Aborted as
// run_schedule does.
TorqueResult calibrate_torque(Bench& bench, const TorqueOptions& options,
                              const Corrections& corrections, const SafetySettings& safety,
                              const std::atomic<bool>* stop);

}  // namespace gearshift::calibration
