// The report's plotting scripts (src/report/python/), compiled into the binary.
#pragma once

#include <vector>

#include "core/embedded_file.hpp"

namespace gearshift::report {

const std::vector<EmbeddedFile>& report_scripts();

}  // namespace gearshift::report
