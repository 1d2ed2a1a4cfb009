// Writing gearbox profiles (docs/gearbox-format.md): the inverse of
// io/gearbox_loader. format_gearbox_profile gives TOML text that
// parse_gearbox_profile reads back to the same profile (every number is
// written in the shortest form that round-trips exactly); write_gearbox_profile
// checks the text by parsing it back before it writes anything, then writes
// it atomically, so a file that exists is a complete, valid profile.
#pragma once

#include <string>

#include "gearshift/gearbox/gearbox_profile.hpp"

namespace gearshift::io {

// TOML text of `profile` (format version 1). Does not validate; a profile
// that the loader would reject gives text that the loader rejects.
std::string format_gearbox_profile(const gearbox::GearboxProfile& profile);

// Formats `profile`, parses the text back (so an invalid profile throws the
// loader's InputError, with `path` and the key path, and nothing is written)
// and writes it through <path>.partial and a rename. Throws InputError(path,
// ...) if the file cannot be written.
void write_gearbox_profile(const std::string& path, const gearbox::GearboxProfile& profile);

}  // namespace gearshift::io
