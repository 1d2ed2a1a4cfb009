// The procedures of `gearshift calibrate` by name, and the order `all` runs
// them in, each with what the ones before it (or an earlier calibration)
// measured: torque first (the coefficient every later command is divided
// by; its difference with and without the mass cancels the cogging), then
// ripple (the map the later loops feed forward), gravity, friction and
// bode.
#pragma once

#include <atomic>
#include <string>
#include <string_view>
#include <vector>

#include "gearshift/calibration/bench.hpp"
#include "gearshift/calibration/bode.hpp"
#include "gearshift/calibration/calibration.hpp"
#include "gearshift/calibration/friction.hpp"
#include "gearshift/calibration/gravity.hpp"
#include "gearshift/calibration/ripple_identification.hpp"
#include "gearshift/calibration/sweep.hpp"
#include "gearshift/calibration/torque_coefficient.hpp"

namespace gearshift::calibration {

enum class Procedure : std::uint8_t { Torque, Ripple, Gravity, Friction, Bode };
const char* to_string(Procedure procedure) noexcept;
// "ripple", "torque", "gravity", "friction", "bode" or "all" (every one, in
// order); InputError naming `option` otherwise.
std::vector<Procedure> parse_procedures(std::string_view name, const std::string& option);

struct ProcedureSettings {
  double rate_hz{0.0};  // 0: the preset's default
  TorqueOptions torque{};
  RippleSweepOptions ripple{};
  GravityOptions gravity{};
  FrictionOptions friction{};
  BodeOptions bode{};
  SafetySettings safety{};
};

// Runs `procedures` on `bench` in the order above. The result holds what
// `prior` (may be null: an earlier calibration of the same device) holds,
// with the procedures run here replacing theirs; header fields (date,
// device, ...) are the caller's. Throws Aborted (the device is left at zero
// torque, disabled) or InputError.
Calibration run_procedures(Bench& bench, const std::vector<Procedure>& procedures,
                           const ProcedureSettings& settings, const Calibration* prior,
                           const std::atomic<bool>* stop);

}  // namespace gearshift::calibration
