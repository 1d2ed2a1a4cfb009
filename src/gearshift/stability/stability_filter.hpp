// The stability stage between rendering and the safety envelope: one
// AxisMethod per knob axis (selection, engagement), each chosen per run
// (docs/stability.md). Runs inside the tick: noexcept, no allocation.
#pragma once

#include <array>
#include <memory>

#include "gearshift/core/vec.hpp"
#include "gearshift/render/renderer.hpp"
#include "gearshift/stability/axis_method.hpp"

namespace gearshift::stability {

struct StabilityInput {
  render::KnobState knob{};  // measured position, estimated velocity
  Vec2 rendered_force_n{};   // F_VE
  // The knob force the drives held over the interval that just ended (the
  // envelope's output, delayed by the device's command latency).
  Vec2 held_force_n{};
  double dt_s{0.001};
  int context{-1};  // renderer context: engaged gear index, -1 none
};

class StabilityFilter {
 public:
  virtual ~StabilityFilter() = default;
  virtual void reset(Vec2 knob_position_m) noexcept = 0;
  // Returns the knob force to display for the coming interval.
  virtual Vec2 apply(const StabilityInput& input) noexcept = 0;
  virtual const char* name() const noexcept = 0;
};

class NoStabilityFilter final : public StabilityFilter {
 public:
  void reset(Vec2 /*knob_position_m*/) noexcept override {}
  Vec2 apply(const StabilityInput& input) noexcept override { return input.rendered_force_n; }
  const char* name() const noexcept override { return "none"; }
};

// Knob axis order {selection, engagement}, as Vec2's {x, y}.
class AxisStabilityFilter final : public StabilityFilter {
 public:
  AxisStabilityFilter(std::unique_ptr<AxisMethod> selection,
                      std::unique_ptr<AxisMethod> engagement);
  void reset(Vec2 knob_position_m) noexcept override;
  Vec2 apply(const StabilityInput& input) noexcept override;
  // "tdpa", or "none/tdpa" when the axes differ (selection first).
  const char* name() const noexcept override { return name_.data(); }
  const AxisMethod& method(std::size_t axis) const noexcept { return *methods_[axis]; }
  AxisMethod& method(std::size_t axis) noexcept { return *methods_[axis]; }

 private:
  std::array<std::unique_ptr<AxisMethod>, 2> methods_;
  std::array<char, 32> name_{};
};

}  // namespace gearshift::stability
