// Device presets (data/devices/*.toml), gearbox profiles
// (data/gearboxes/*.toml) and the recorder's gearbox models
// (data/models/*.toml) compiled into the binary.
#pragma once

#include <string_view>
#include <vector>

namespace gearshift::io {

struct EmbeddedPreset {
  std::string_view name;    // file stem, e.g. "thesis-akd" or "c635"
  std::string_view origin;  // path in the source tree, for error messages
  std::string_view toml;
};

const std::vector<EmbeddedPreset>& embedded_presets();         // devices
const std::vector<EmbeddedPreset>& embedded_gearboxes();       // gearbox profiles
const std::vector<EmbeddedPreset>& embedded_gearbox_models();  // physics models (recorder)

}  // namespace gearshift::io
