// The dashboard's page and assets (web/dashboard/), compiled into the binary.
#pragma once

#include <vector>

#include "gearshift/core/embedded_file.hpp"

namespace gearshift::serve {

const std::vector<EmbeddedFile>& web_assets();

}  // namespace gearshift::serve
