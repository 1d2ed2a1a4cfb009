// The text of a shipped file (data/devices, data/gearboxes, data/models) as
// compiled into the binary, for tests that change one value of a copy.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/io/embedded_presets.hpp"

namespace gearshift::testing_support {

inline std::string shipped_text(const std::vector<io::EmbeddedPreset>& files,
                                std::string_view name) {
  for (const io::EmbeddedPreset& file : files) {
    if (file.name == name) {
      return std::string(file.toml);
    }
  }
  ADD_FAILURE() << "no shipped file " << name;
  return {};
}

}  // namespace gearshift::testing_support
