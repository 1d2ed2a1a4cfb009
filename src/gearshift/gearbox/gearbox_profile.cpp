// Look-ups on a loaded gearbox profile. Linear scans: a gearbox has at most a
// handful of gears, and these run off the tick or once per state change.
#include "gearshift/gearbox/gearbox_profile.hpp"

#include <cstddef>
#include <string_view>

namespace gearshift::gearbox {

const GearProfile* GearboxProfile::find_gear(std::string_view gear_name) const noexcept {
  for (const GearProfile& gear : gears) {
    if (gear.name == gear_name) {
      return &gear;
    }
  }
  return nullptr;
}

int GearboxProfile::format_version() const noexcept {
  if (grid.lane_detent != LaneDetent::Gate) {
    return 2;
  }
  for (const GearProfile& gear : gears) {
    if (!gear.across.empty()) {
      return 2;
    }
  }
  return 1;
}

const GearProfile* GearboxProfile::gear_in(std::size_t plane, int direction) const noexcept {
  for (const GearProfile& gear : gears) {
    if (gear.plane == plane && gear.direction == direction) {
      return &gear;
    }
  }
  return nullptr;
}

}  // namespace gearshift::gearbox
