#include "gearshift/sim/hand.hpp"

#include <string>

#include "gearshift/core/input_error.hpp"

namespace gearshift::sim {
namespace {

// Translational hand/arm impedance at the knob, light to co-contracted.
// About 0.5 kg, 5-10 N s/m, stiffness from ~100 N/m (light fingertip) to a
// few thousand N/m (co-contracted), hand force up to ~150 N (assumptions).
// Measured: whole arm M = 0.554 kg, B = 6.45 N s/m, K = 135 N/m (HapticMaster,
// Sci. Rep. srep18004); stiffness and damping rise with grip force (Hasser &
// Cutkosky). A sweep set around those spans 0.05-1.5 kg, 1-40 N s/m,
// 50-4000 N/m (assumption). The four presets below are assumptions chosen
// inside that bracket, not one paper's numbers.
std::vector<GripPreset> make_presets() {
  return {
      {"fingertip", "light one-finger touch: the easiest hand to destabilize (worst case)", 0.1,
       100.0, 2.0, 150.0},
      {"relaxed", "relaxed whole-hand grip, close to the measured whole-arm endpoint", 0.5, 300.0,
       5.0, 150.0},
      {"firm", "firm grip during a deliberate shift", 0.8, 1000.0, 12.0, 150.0},
      {"co-contracted", "tense, co-contracted arm: the stiffest hand", 1.2, 3000.0, 30.0, 150.0},
  };
}

}  // namespace

const std::vector<GripPreset>& grip_presets() {
  static const std::vector<GripPreset> presets = make_presets();
  return presets;
}

const GripPreset& grip_preset(std::string_view name) {
  const std::vector<GripPreset>& presets = grip_presets();
  for (const GripPreset& preset : presets) {
    if (preset.name == name) {
      return preset;
    }
  }
  std::string valid;
  for (const GripPreset& preset : presets) {
    if (!valid.empty()) {
      valid += ", ";
    }
    valid += preset.name;
  }
  throw InputError("--grip", "unknown grip '" + std::string(name) + "': expected one of " + valid);
}

Vec2 Hand::force_n(const HandTarget& target, Vec2 knob_position_m,
                   Vec2 knob_velocity_m_s) const noexcept {
  // F = F_ff + K (x_d - x) + B (v_d - v) (docs/maneuvers.md), then a vector
  // saturation: the arm's strength limits the magnitude, not each axis, so
  // the push keeps its direction when it saturates.
  const Vec2 force = target.feedforward_force_n +
                     grip_.stiffness_n_per_m * (target.position_m - knob_position_m) +
                     grip_.damping_n_s_per_m * (target.velocity_m_s - knob_velocity_m_s);
  const double magnitude = norm(force);
  if (magnitude > grip_.max_force_n) {
    return force * (grip_.max_force_n / magnitude);
  }
  return force;
}

}  // namespace gearshift::sim
