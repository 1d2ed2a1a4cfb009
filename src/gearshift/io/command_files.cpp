#include "gearshift/io/command_files.hpp"

#include <filesystem>
#include <system_error>
#include <utility>

#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/io/input_file.hpp"
#include "gearshift/io/toml_input.hpp"

namespace gearshift::io {
namespace {

namespace fs = std::filesystem;

// Where a path leads: the file it names now (following symbolic links), if
// any, and its absolute weakly canonical form for paths not created yet.
struct FileIdentity {
  bool exists{false};
  dev_t device{};
  ino_t inode{};
  mode_t mode{};
  fs::path canonical;
};

FileIdentity identify(const fs::path& path) {
  FileIdentity id;
  struct stat info {};
  if (::stat(path.c_str(), &info) == 0) {
    id.exists = true;
    id.device = info.st_dev;
    id.inode = info.st_ino;
    id.mode = info.st_mode;
  }
  std::error_code error;
  id.canonical = fs::weakly_canonical(path, error);
  if (error) {
    id.canonical = fs::absolute(path, error).lexically_normal();
  }
  return id;
}

bool same_file(const FileIdentity& a, const FileIdentity& b) {
  if (a.exists && b.exists) {
    return a.device == b.device && a.inode == b.inode;
  }
  return !a.exists && !b.exists && a.canonical == b.canonical;
}

// A directory entry of its own (a dangling symbolic link included).
bool entry_exists(const std::string& path) {
  struct stat info {};
  return ::lstat(path.c_str(), &info) == 0;
}

bool name_matches(const std::string& name, const std::string& pattern) {
  if (pattern.size() > 1 && pattern.front() == '*') {
    const std::string_view suffix = std::string_view(pattern).substr(1);
    return name.size() > suffix.size() && std::string_view(name).ends_with(suffix);
  }
  return name == pattern;
}

}  // namespace

void CommandFiles::input(const std::string& path) {
  if (!path.empty()) {
    inputs_.push_back(path);
  }
}

void CommandFiles::named_input(const std::string& name_or_path) {
  if (toml_input::names_a_file(name_or_path)) {
    input(name_or_path);
  }
}

void CommandFiles::output_file(const std::string& path, const std::string& option) {
  if (!path.empty()) {
    outputs_.push_back({path, option, false, {}});
  }
}

void CommandFiles::output_directory(const std::string& path, const std::string& option,
                                    std::vector<std::string> own_files) {
  outputs_.push_back({path, option, true, std::move(own_files)});
}

void CommandFiles::check(bool force) const {
  for (std::size_t i = 0; i < outputs_.size(); ++i) {
    if (outputs_[i].directory) {
      check_directory(outputs_[i], force);
    } else {
      check_file(outputs_[i], i, force);
    }
  }
}

void CommandFiles::refuse_if_input(const std::string& path, const Output& output) const {
  const FileIdentity written = identify(path);
  for (const std::string& input : inputs_) {
    if (!same_file(identify(input), written)) {
      continue;
    }
    if (path == output.path) {
      throw InputError(output.option,
                       fmt::format("'{}' is an input of this command: choose another output",
                                   toml_input::one_line(path)));
    }
    throw InputError(output.option,
                     fmt::format("'{}', written first and then renamed to '{}', is an input of "
                                 "this command: choose another output",
                                 toml_input::one_line(path), toml_input::one_line(output.path)));
  }
}

void CommandFiles::check_file(const Output& output, std::size_t index, bool force) const {
  const std::string shown = toml_input::one_line(output.path);
  check_parent_can_be_made(output);
  // The file itself and the PATH.partial written first.
  refuse_if_input(output.path, output);
  refuse_if_input(output.path + ".partial", output);
  const FileIdentity id = identify(output.path);
  if (id.exists && !S_ISREG(id.mode)) {
    throw InputError(output.option, fmt::format("'{}' is {}: expected a regular file to write",
                                                shown, describe_file_type(id.mode)));
  }
  for (std::size_t j = 0; j < index; ++j) {
    const Output& earlier = outputs_[j];
    if (!earlier.directory && same_file(identify(earlier.path), id)) {
      throw InputError(output.option,
                       fmt::format("'{}' is the same file as the output of {}: choose another "
                                   "output",
                                   shown, earlier.option));
    }
  }
  if (!force && entry_exists(output.path)) {
    throw InputError(output.option,
                     fmt::format("'{}' exists: pass {} to replace it", shown, force_option_));
  }
}

void CommandFiles::check_parent_can_be_made(const Output& output) const {
  // The writers create missing directories (io/partial_file.hpp): a path
  // whose nearest existing ancestor is no writable directory fails now, not
  // after the command's work.
  fs::path ancestor = fs::path(output.path).parent_path();
  std::error_code error;
  while (!ancestor.empty() && !fs::exists(ancestor, error)) {
    ancestor = ancestor.parent_path();
  }
  if (ancestor.empty()) {
    ancestor = ".";
  }
  const FileIdentity id = identify(ancestor.string());
  const std::string shown = toml_input::one_line(output.path);
  if (!S_ISDIR(id.mode)) {
    throw InputError(output.option, fmt::format("cannot write '{}': '{}' is {}, not a directory",
                                                shown, toml_input::one_line(ancestor.string()),
                                                describe_file_type(id.mode)));
  }
  if (::access(ancestor.c_str(), W_OK | X_OK) != 0) {
    throw InputError(output.option, fmt::format("cannot write '{}': directory '{}' is not writable",
                                                shown, toml_input::one_line(ancestor.string())));
  }
}

void CommandFiles::check_directory(const Output& output, bool force) const {
  const std::string shown = toml_input::one_line(output.path);
  if (output.path.empty()) {
    throw InputError(output.option, "expected a directory to write, e.g. -o out/report");
  }
  const FileIdentity dir = identify(output.path);
  if (!dir.exists) {
    if (entry_exists(output.path)) {
      throw InputError(output.option,
                       fmt::format("'{}' is a dangling symbolic link: choose another output "
                                   "directory",
                                   shown));
    }
    return;
  }
  if (!S_ISDIR(dir.mode)) {
    throw InputError(output.option,
                     fmt::format("'{}' is {}, not a directory: choose another output directory",
                                 shown, describe_file_type(dir.mode)));
  }
  // An input in the directory under a name this command writes would be
  // replaced.
  for (const std::string& input : inputs_) {
    const fs::path path(input);
    const std::string name = path.filename().string();
    const fs::path parent = path.has_parent_path() ? path.parent_path() : fs::path(".");
    if (!same_file(identify(parent), dir)) {
      continue;
    }
    for (const std::string& pattern : output.own_files) {
      if (name_matches(name, pattern)) {
        throw InputError(output.option,
                         fmt::format("'{}' is an input of this command and a file it writes in "
                                     "'{}': choose another output directory",
                                     toml_input::one_line(input), shown));
      }
    }
  }
  std::error_code error;
  const bool empty = fs::is_empty(output.path, error);
  if (error) {
    throw InputError(output.option,
                     fmt::format("cannot read directory '{}': {}", shown, error.message()));
  }
  if (!force && !empty) {
    throw InputError(output.option,
                     fmt::format("'{}' exists and is not empty: pass {} to replace this "
                                 "command's files in it (nothing else there is touched)",
                                 shown, force_option_));
  }
}

}  // namespace gearshift::io
