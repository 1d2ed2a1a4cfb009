// Gearbox profiles built in code for the state-machine tests. Curves are left
// empty: the state machines never evaluate them. Lookups by name are local so
// the tests do not depend on gearbox_profile.cpp.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>

#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/gearbox/state_machines.hpp"

namespace gearshift::gearbox::test {

// Plane selection positions of the 6+R test layout (metres).
inline constexpr double kPlaneR_m = -0.04;
inline constexpr double kPlane12_m = -0.02;
inline constexpr double kPlane34_m = 0.0;
inline constexpr double kPlane56_m = 0.02;

inline GearProfile make_gear(std::string name, std::size_t plane, int direction) {
  GearProfile gear;
  gear.name = std::move(name);
  gear.plane = plane;
  gear.direction = direction;
  gear.sync_start_m = 0.015;
  gear.sync_end_m = 0.017;
  gear.engage_threshold_m = 0.040;
  gear.disengage_threshold_m = 0.030;
  gear.engaged_m = 0.050;
  gear.backlash_m = 0.0015;
  return gear;
}

// 6+R: planes R -0.04 | 1-2 -0.02 | 3-4 0 | 5-6 +0.02; odd gears and R at
// +engagement, even gears at -engagement; rest plane 3-4.
inline GearboxProfile six_plus_reverse() {
  GearboxProfile profile;
  profile.name = "test-6R";
  profile.planes = {
      {"R", kPlaneR_m}, {"1-2", kPlane12_m}, {"3-4", kPlane34_m}, {"5-6", kPlane56_m}};
  profile.rest_plane = 2;
  profile.gears = {make_gear("1", 1, +1), make_gear("2", 1, -1), make_gear("3", 2, +1),
                   make_gear("4", 2, -1), make_gear("5", 3, +1), make_gear("6", 3, -1),
                   make_gear("R", 0, +1)};
  profile.grid.neutral_lane_half_width_m = 0.006;
  profile.grid.gate_half_width_m = 0.004;
  profile.grid.plane_hysteresis_m = 0.002;
  profile.grid.branch_hysteresis_m = 0.0005;
  return profile;
}

// The same layout with gear 6 removed: plane "5" has a blocked direction
// (toward -engagement).
inline GearboxProfile five_plus_reverse_blocked() {
  GearboxProfile profile = six_plus_reverse();
  profile.name = "test-5R-blocked";
  profile.planes[3].name = "5";
  profile.gears.erase(profile.gears.begin() + 5);  // "6"
  return profile;
}

// Index of the gear called `name`, kNoGear if none ("-" is none).
inline int gear_index(const GearboxProfile& profile, std::string_view name) {
  for (std::size_t i = 0; i < profile.gears.size(); ++i) {
    if (profile.gears[i].name == name) {
      return static_cast<int>(i);
    }
  }
  return kNoGear;
}

inline std::string gear_name(const GearboxProfile& profile, int index) {
  return index == kNoGear ? std::string("-") : profile.gears[static_cast<std::size_t>(index)].name;
}

}  // namespace gearshift::gearbox::test
