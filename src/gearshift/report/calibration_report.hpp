// The data of a calibration's report (`gearshift report --calibration`,
// docs/report.md and docs/calibration.md): each procedure's figures with
// their uncertainties and the curves the plotting script draws (holding
// torque over the angle, friction over the speed, the Bode plot, the
// cogging map over a rotor revolution). write_report() draws it.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "gearshift/calibration/calibration.hpp"

namespace gearshift::report {

// Each procedure's figures with their uncertainties and its curves, by
// procedure ("torque", "gravity", ...; only those the calibration has): what
// `calibrate --json` prints and the report plots.
nlohmann::json calibration_json(const calibration::Calibration& calibration);

nlohmann::json build_calibration_report_data(const calibration::Calibration& calibration,
                                             const std::string& path);

}  // namespace gearshift::report
