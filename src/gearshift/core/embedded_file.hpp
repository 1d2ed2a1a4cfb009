// A text file compiled into the binary (cmake/EmbedFiles.cmake): the
// dashboard's page and the report's plotting script travel with the CLI.
#pragma once

#include <string_view>
#include <vector>

namespace gearshift {

struct EmbeddedFile {
  std::string_view path;  // relative to the folder it was embedded from
  std::string_view content;
};

}  // namespace gearshift
