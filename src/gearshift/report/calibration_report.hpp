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

nlohmann::json build_calibration_report_data(const calibration::Calibration& calibration,
                                             const std::string& path);

}  // namespace gearshift::report
