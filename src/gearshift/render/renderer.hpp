// A renderer turns the knob's measured state into the force the lever should
// display (thesis 5.6: F = profile(x, direction, state) + walls - damping(v)).
// Runs inside the control tick: noexcept, no allocation, bounded work.
#pragma once

#include "gearshift/core/vec.hpp"

namespace gearshift::render {

// Knob-space vectors are {x: selection, y: engagement}.
struct KnobState {
  double time_s{0.0};
  Vec2 position_m{};
  Vec2 velocity_m_s{};
};

class Renderer {
 public:
  virtual ~Renderer() = default;
  // Force the device should apply to the operator's hand at the knob, newtons.
  virtual Vec2 render(const KnobState& knob) noexcept = 0;
  virtual const char* name() const noexcept = 0;
  // What the last render() was in, for methods that key on it (adaptive
  // damping): the engaged gear's index, 0 for "in contact" with a plain wall,
  // -1 for free motion.
  virtual int context() const noexcept { return -1; }
  // The stiff part of the last render() (walls and end stops), for a
  // stability method that should act on it alone: a renderer that returns
  // true from has_stiff_part() reports it in stiff_force_n(); the rest of its
  // force (profiles, detents, soft damping) is displayed as rendered.
  virtual bool has_stiff_part() const noexcept { return false; }
  virtual Vec2 stiff_force_n() const noexcept { return {}; }
};

}  // namespace gearshift::render
