// Loading gearbox profiles (docs/gearbox-format.md): the name of an embedded
// one ("c635") or a path to a TOML file. Every problem is an InputError whose
// one-line message names the file, the line, the key path and what was
// expected, e.g.
//   "data/gearboxes/x.toml:73: gears[2].push.x_m: expected strictly increasing
//    knots, got 0.012 after 0.015"
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "gearshift/core/value_range.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"

namespace gearshift::io {

inline constexpr std::string_view kDefaultGearbox = "c635";

gearbox::GearboxProfile parse_gearbox_profile(std::string_view toml_text,
                                              const std::string& origin);
// A path (contains '/' or ends in ".toml") is read as given; a bare NAME is
// one of the profiles compiled in from data/gearboxes. An unknown name is an
// InputError whose where is `option` (the CLI option or field that gave it).
gearbox::GearboxProfile load_gearbox_profile(const std::string& name_or_path,
                                             const std::string& option = "gearbox");
std::vector<std::string> embedded_gearbox_names();

// The plausible range of every numeric key (docs/gearbox-format.md), by key
// path without array indices ("gears.end_stop_m", "force_n" for every curve).
RangeTable gearbox_profile_ranges();

// Checks that every stroke of the profile lies inside what a device can
// reach (its knob workspace along each axis, in metres); throws InputError
// naming the key that does not fit.
void check_gearbox_fits_workspace(const gearbox::GearboxProfile& profile, double max_selection_m,
                                  double max_engagement_m);

}  // namespace gearshift::io
