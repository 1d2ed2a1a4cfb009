// Where each gear sits in the knob plane, for the operator's path planner.
// Until gearbox profiles exist this is a generic H; gearbox rendering will
// build one from its profile.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "gearshift/core/vec.hpp"

namespace gearshift::sim {

struct GearSlot {
  std::string name;          // "1".."6", "R"
  double selection_m{0.0};   // plane (gate) position across the lane
  double engagement_m{0.0};  // engaged position along the gate (sign = direction)
};

struct ShiftPattern {
  std::string name;
  std::vector<GearSlot> gears;
  double neutral_selection_m{0.0};  // rest plane (3-4 on most boxes)

  const GearSlot* find(std::string_view gear) const noexcept;
};

// 6 + R, planes R | 1-2 | 3-4 | 5-6 at 20 mm pitch, rest on 3-4, engaged at
// +-50 mm, R forward in the leftmost plane (typical values, assumptions).
const ShiftPattern& default_shift_pattern();

}  // namespace gearshift::sim
