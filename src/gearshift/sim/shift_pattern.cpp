#include "gearshift/sim/shift_pattern.hpp"

namespace gearshift::sim {

const GearSlot* ShiftPattern::find(std::string_view gear) const noexcept {
  for (const GearSlot& slot : gears) {
    if (slot.name == gear) {
      return &slot;
    }
  }
  return nullptr;
}

namespace {

// Typical values (assumptions): gate pitch 20 mm, rest on the
// 3-4 plane, engaged at +-50 mm (end stop at 50-55 mm). Selection grows to the
// right, engagement is positive forward: odd gears forward, even gears back,
// reverse forward in the leftmost plane.
constexpr double kGatePitchM = 0.020;
constexpr double kEngagedM = 0.050;

ShiftPattern make_default() {
  ShiftPattern pattern;
  pattern.name = "generic-6r";
  pattern.neutral_selection_m = 0.0;
  pattern.gears = {
      {"1", -kGatePitchM, +kEngagedM},
      {"2", -kGatePitchM, -kEngagedM},
      {"3", 0.0, +kEngagedM},
      {"4", 0.0, -kEngagedM},
      {"5", +kGatePitchM, +kEngagedM},
      {"6", +kGatePitchM, -kEngagedM},
      {"R", -2.0 * kGatePitchM, +kEngagedM},
  };
  return pattern;
}

}  // namespace

const ShiftPattern& default_shift_pattern() {
  static const ShiftPattern pattern = make_default();
  return pattern;
}

}  // namespace gearshift::sim
