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

// TOML text of `profile` (the oldest format version that holds it,
// GearboxProfile::format_version()). Does not validate; a profile
// that the loader would reject gives text that the loader rejects.
std::string format_gearbox_profile(const gearbox::GearboxProfile& profile);

// Formats `profile`, parses the text back (so an invalid profile throws the
// loader's InputError, with `path` and the key path, and nothing is written)
// and writes it through <path>.partial and a rename. Throws InputError(path,
// ...) if the file cannot be written.
void write_gearbox_profile(const std::string& path, const gearbox::GearboxProfile& profile);

// A fingerprint of the profile's content: "fnv1a64:" and 16 hex digits, the
// 64-bit FNV-1a hash (Fowler, Noll and Vo; IETF draft-eastlake-fnv) of
// format_gearbox_profile's text. Two profiles that render alike have the same
// fingerprint whatever their file's comments or layout; it tells a log's
// gearbox from an edited one, and is not a cryptographic hash.
std::string gearbox_profile_fingerprint(const gearbox::GearboxProfile& profile);

}  // namespace gearshift::io
