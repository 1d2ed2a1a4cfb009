// The calibration file (docs/calibration.md): what `gearshift calibrate`
// writes and `simulate`, `run` and `serve` load with --calibration. TOML,
// format = "gearshift-calibration", version 1: the date, the device and the
// settings of each procedure, each figure with its uncertainty, the curves
// the report plots, the ripple map. Every error is one line naming the file,
// the line and the key; every number is read inside its plausible range.
#pragma once

#include <string>
#include <string_view>

#include "gearshift/calibration/calibration.hpp"

namespace gearshift::calibration {

Calibration parse_calibration(std::string_view toml_text, const std::string& origin);
// Reads `path` (InputError naming `option` when it cannot be read).
Calibration load_calibration(const std::string& path, const std::string& option = "--calibration");

std::string format_calibration(const Calibration& calibration);
// Formats, checks that the text reads back, and writes through
// PATH.partial and a rename: a file that exists is complete.
void write_calibration(const std::string& path, const Calibration& calibration);

// InputError naming `option` unless `calibration` was measured on the
// device preset `device_name`.
void require_device(const Calibration& calibration, const std::string& device_name,
                    const std::string& origin);

}  // namespace gearshift::calibration
