#include "gearshift/stability/stability_filter.hpp"

#include <cstring>
#include <string>

namespace gearshift::stability {

AxisStabilityFilter::AxisStabilityFilter(std::unique_ptr<AxisMethod> selection,
                                         std::unique_ptr<AxisMethod> engagement)
    : methods_{std::move(selection), std::move(engagement)} {
  if (!methods_[0]) {
    methods_[0] = std::make_unique<NoMethod>();
  }
  if (!methods_[1]) {
    methods_[1] = std::make_unique<NoMethod>();
  }
  const std::string a = methods_[0]->name();
  const std::string b = methods_[1]->name();
  const std::string name = a == b ? a : a + "/" + b;
  std::strncpy(name_.data(), name.c_str(), name_.size() - 1);
}

void AxisStabilityFilter::reset(Vec2 knob_position_m) noexcept {
  methods_[0]->reset(knob_position_m.x);
  methods_[1]->reset(knob_position_m.y);
}

Vec2 AxisStabilityFilter::apply(const StabilityInput& input) noexcept {
  const AxisSample selection{input.knob.position_m.x,
                             input.knob.velocity_m_s.x,
                             input.rendered_force_n.x,
                             input.held_force_n.x,
                             input.dt_s,
                             input.context};
  const AxisSample engagement{input.knob.position_m.y,
                              input.knob.velocity_m_s.y,
                              input.rendered_force_n.y,
                              input.held_force_n.y,
                              input.dt_s,
                              input.context};
  return {methods_[0]->apply(selection), methods_[1]->apply(engagement)};
}

}  // namespace gearshift::stability
