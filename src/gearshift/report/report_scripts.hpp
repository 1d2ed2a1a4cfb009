// The report's plotting scripts (src/gearshift/report/python/), compiled into the binary.
#pragma once

#include <vector>

#include "gearshift/core/embedded_file.hpp"

namespace gearshift::report {

const std::vector<EmbeddedFile>& report_scripts();

}  // namespace gearshift::report
