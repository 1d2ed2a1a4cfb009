// Loading lumped gearbox models (physics/gearbox_model.hpp) from TOML files of
// the format "gearshift-gearbox-model" version 1 (docs/recorder.md). Every
// problem is an InputError whose one-line message names the file, the line,
// the key path and what was expected, e.g.
//   "data/models/x.toml:118: gears[2].blocker_m: expected more than ring_contact_m
//    + engagement.strut_ramp_m (0.016 m), got 0.0155 m"
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "gearshift/core/value_range.hpp"
#include "gearshift/physics/gearbox_model.hpp"

namespace gearshift::io {

inline constexpr std::string_view kGearboxModelFormat = "gearshift-gearbox-model";

physics::GearboxModelParams parse_gearbox_model(std::string_view toml_text,
                                                const std::string& origin);

// A path (contains '/' or ends in ".toml") is read as given; a bare NAME is
// one of the models compiled in from data/models (c635, c514). Throws
// InputError(option, ...) naming the file or listing the embedded names.
physics::GearboxModelParams load_gearbox_model(const std::string& name_or_path,
                                               const std::string& option = "--model");
std::vector<std::string> embedded_gearbox_model_names();

// The plausible range of every numeric key (docs/recorder.md), by key path
// without array indices ("engagement.friction_n", "gears.blocker_m").
RangeTable gearbox_model_ranges();

}  // namespace gearshift::io
