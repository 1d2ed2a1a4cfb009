// Loading device presets (docs/device-format.md). A preset is either the name
// of an embedded one ("thesis-akd") or a path to a TOML file. Every problem
// is reported as an InputError naming the file, the line, the key path and
// what was expected, e.g.
//   "data/devices/x.toml:71: axis.engagement.transmission.ratio: expected a
//    number in [1, 100] motor rad per joint rad, got 1e+308"
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "gearshift/core/value_range.hpp"
#include "gearshift/sim/lever_model.hpp"

namespace gearshift::io {

inline constexpr std::string_view kDefaultDevicePreset = "thesis-akd";

// Parse TOML text; `origin` names the source in errors.
sim::LeverModel parse_device_preset(std::string_view toml_text, const std::string& origin);
// Name of an embedded preset, or a file path (anything containing '/' or
// ending in ".toml").
// An unknown name is an InputError whose where is `option`.
sim::LeverModel load_device_preset(const std::string& name_or_path,
                                   const std::string& option = "--device");
std::vector<std::string> embedded_preset_names();

// The plausible range of every numeric key (docs/device-format.md), by key
// path relative to its table ("transmission.ratio").
RangeTable device_preset_ranges();

}  // namespace gearshift::io
