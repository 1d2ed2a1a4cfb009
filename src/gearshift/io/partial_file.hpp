// Creating the PATH.partial a whole-file write goes through before its
// rename to PATH. Whatever is left at that name (an earlier run's file, a
// symbolic link someone put there) is removed first, and the file is then
// created new (O_CREAT | O_EXCL, which never follows a link), so that the
// write cannot land in a file elsewhere through a link, as root least of all.
// Missing directories above it are created first (an output like
// out/run/profile.toml needs no mkdir; io::CommandFiles checks beforehand
// that they can be).
#pragma once

#include <cstdio>
#include <string>

namespace gearshift::io {

// The stream of a new, empty file at `partial_path` ("wb"), or nullptr with
// errno set.
std::FILE* create_partial_file(const std::string& partial_path);

}  // namespace gearshift::io
