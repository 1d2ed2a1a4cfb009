// The source tree (data/ and the shipped files), as ctest gives it in
// GEARSHIFT_SOURCE_DIR; the current directory when a test binary runs alone.
#pragma once

#include <cstdlib>
#include <string>

namespace gearshift::testing_support {

inline std::string source_dir() {
  const char* dir = std::getenv("GEARSHIFT_SOURCE_DIR");
  return dir != nullptr ? dir : ".";
}

}  // namespace gearshift::testing_support
