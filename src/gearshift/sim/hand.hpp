// The operator's hand at the knob: a mass rigidly gripping the knob, coupled
// through the arm's stiffness and damping to a planned set-point, plus a
// feed-forward push, with the total force saturated (docs/maneuvers.md).
//   F = sat_Fmax( F_ff + K (x_d - x) + B (v_d - v) )
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "gearshift/core/vec.hpp"

namespace gearshift::sim {

struct GripPreset {
  std::string name;
  std::string description;
  double mass_kg{0.5};
  double stiffness_n_per_m{300.0};
  double damping_n_s_per_m{5.0};
  double max_force_n{150.0};
};

// Presets from a light fingertip to a co-contracted grip. Values bracket the
// published measurements listed in hand.cpp and docs/maneuvers.md
// (assumptions, not one paper's numbers).
const std::vector<GripPreset>& grip_presets();
// Throws InputError("--grip", ...) listing the valid names when unknown.
const GripPreset& grip_preset(std::string_view name);

struct HandTarget {
  Vec2 position_m{};
  Vec2 velocity_m_s{};
  Vec2 feedforward_force_n{};
};

class Hand {
 public:
  explicit Hand(const GripPreset& grip) noexcept : grip_(grip) {}
  const GripPreset& grip() const noexcept { return grip_; }
  // Force on the knob; the magnitude never exceeds grip.max_force_n.
  Vec2 force_n(const HandTarget& target, Vec2 knob_position_m,
               Vec2 knob_velocity_m_s) const noexcept;

 private:
  GripPreset grip_;
};

}  // namespace gearshift::sim
