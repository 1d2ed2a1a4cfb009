// The gearboxes a running session may be switched to by a client (the
// dashboard's POST /api/gearbox, docs/dashboard.md): a shipped name, or the
// file name of a .toml in one directory the user configured
// (`serve --gearbox-dir DIR`), never any other path. The name is a bare
// file name (no '/', '\\' or ".."); the file it names must be a regular
// file that resolves (through symlinks) inside the directory, and it is
// checked before anything opens it (a FIFO is never opened) and read to at
// most 1 MiB. Every refusal names only what was asked for and the accepted
// choices, never what lies, or does not, outside the directory.
#pragma once

#include <string>
#include <vector>

#include "gearshift/gearbox/gearbox_profile.hpp"

namespace gearshift::io {

class GearboxChoices {
 public:
  // The shipped gearboxes only.
  GearboxChoices() = default;
  // The shipped ones and the .toml files of `directory` (empty: none).
  // Throws InputError(option, ...) when `directory` is not a directory.
  explicit GearboxChoices(const std::string& directory,
                          const std::string& option = "--gearbox-dir");

  // Loads the profile `name` names. Throws InputError("gearbox", ...) when
  // it names none (the one-line reason lists the choices) or the file is
  // not a valid profile (the message names the file as `name`).
  gearbox::GearboxProfile load(const std::string& name) const;

  // The .toml file names of the directory, sorted (at most `max_names`).
  std::vector<std::string> file_names(std::size_t max_names = 50) const;
  bool has_directory() const noexcept { return !directory_.empty(); }

 private:
  std::string choices() const;

  std::string directory_;  // canonical; empty: shipped names only
};

}  // namespace gearshift::io
