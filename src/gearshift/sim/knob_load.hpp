// Something physical coupled to the knob of the simulated lever: the
// simulated operator's hand, a test fixture, a spring. The plant asks for its
// force at every physics sub-step.
#pragma once

#include "gearshift/core/vec.hpp"

namespace gearshift::sim {

// True (unquantized) state of the knob, {x: selection, y: engagement}.
struct KnobKinematics {
  double time_s{0.0};
  Vec2 position_m{};
  Vec2 velocity_m_s{};
};

class KnobLoad {
 public:
  virtual ~KnobLoad() = default;
  // Force the load applies to the knob, {selection, engagement}, newtons.
  // Called at the physics rate: noexcept, no allocation.
  virtual Vec2 knob_force_n(const KnobKinematics& knob) noexcept = 0;
  // Mass rigidly attached to the knob (a gripping hand), kilograms.
  virtual double attached_mass_kg() const noexcept = 0;
};

}  // namespace gearshift::sim
