#include "gearshift/io/gearbox_choices.hpp"

#include <algorithm>
#include <filesystem>
#include <optional>
#include <system_error>
#include <utility>

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/io/input_file.hpp"
#include "gearshift/io/toml_input.hpp"

namespace gearshift::io {
namespace {

namespace fs = std::filesystem;

constexpr std::string_view kExtension = ".toml";
constexpr std::size_t kMaxNamesListed = 20;
// Directory entries looked at for the list of choices at most.
constexpr std::size_t kMaxEntriesScanned = 1000;
// Longest part of a requested name echoed in a message.
constexpr std::size_t kMaxNameShown = 200;

bool ends_with_extension(const std::string& name) {
  return name.size() > kExtension.size() &&
         name.compare(name.size() - kExtension.size(), kExtension.size(), kExtension) == 0;
}

// A bare file name: no directory part, nothing that climbs out, nothing a
// message could not show.
bool is_bare_file_name(const std::string& name) {
  if (name.empty() || name == "." || name.find("..") != std::string::npos) {
    return false;
  }
  return std::none_of(name.begin(), name.end(), [](char c) {
    const auto byte = static_cast<unsigned char>(c);
    return c == '/' || c == '\\' || byte < 0x20 || byte == 0x7f;
  });
}

bool is_shipped(const std::string& name) {
  const std::vector<std::string> names = embedded_gearbox_names();
  return std::find(names.begin(), names.end(), name) != names.end();
}

// `path` lies inside `directory` (both canonical).
bool is_inside(const fs::path& path, const fs::path& directory) {
  const auto [dir_end, path_it] =
      std::mismatch(directory.begin(), directory.end(), path.begin(), path.end());
  return dir_end == directory.end() && path_it != path.end();
}

// The canonical path of `entry` and its status when it is a regular file
// inside `directory` (through any symlinks); nullopt otherwise, whatever
// else it is or wherever it leads.
std::optional<std::pair<fs::path, struct stat>> regular_file_inside(const fs::path& entry,
                                                                    const fs::path& directory) {
  std::error_code error;
  fs::path resolved = fs::canonical(entry, error);
  if (error || !is_inside(resolved, directory)) {
    return std::nullopt;
  }
  struct stat status {};
  if (::stat(resolved.c_str(), &status) != 0 || !S_ISREG(status.st_mode)) {
    return std::nullopt;
  }
  return std::make_pair(std::move(resolved), status);
}

// The file's whole text, read from a descriptor that is the regular file
// that was checked (same device and inode); nullopt when it is not.
std::optional<std::string> read_checked(const fs::path& path, const struct stat& checked,
                                        const std::string& name) {
  // O_NONBLOCK: were the file swapped for a FIFO since the check, opening
  // it still returns at once (and fstat below refuses it).
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) {
    return std::nullopt;
  }
  struct stat opened {};
  if (::fstat(fd, &opened) != 0 || !S_ISREG(opened.st_mode) || opened.st_dev != checked.st_dev ||
      opened.st_ino != checked.st_ino) {
    (void)::close(fd);
    return std::nullopt;
  }
  try {
    // Errors name the request's file name, never the directory's path.
    std::string text = read_open_file(fd, "'" + name + "'", kMaxTomlFileBytes, "gearbox profile");
    (void)::close(fd);
    return text;
  } catch (const InputError& error) {
    (void)::close(fd);
    throw InputError("gearbox", error.what());
  }
}

}  // namespace

GearboxChoices::GearboxChoices(const std::string& directory, const std::string& option) {
  if (directory.empty()) {
    return;
  }
  std::error_code error;
  const fs::path canonical = fs::canonical(directory, error);
  if (error) {
    throw InputError(option,
                     fmt::format("'{}': no such directory", toml_input::one_line(directory)));
  }
  if (!fs::is_directory(canonical, error)) {
    throw InputError(option, fmt::format("'{}': not a directory", toml_input::one_line(directory)));
  }
  directory_ = canonical.string();
}

std::vector<std::string> GearboxChoices::file_names(std::size_t max_names) const {
  std::vector<std::string> names;
  if (directory_.empty()) {
    return names;
  }
  std::error_code error;
  std::size_t scanned = 0;
  for (fs::directory_iterator it(directory_, error), end;
       !error && it != end && scanned < kMaxEntriesScanned; it.increment(error), ++scanned) {
    const std::string name = it->path().filename().string();
    if (ends_with_extension(name) && is_bare_file_name(name) &&
        regular_file_inside(it->path(), directory_)) {
      names.push_back(name);
    }
  }
  std::sort(names.begin(), names.end());
  if (names.size() > max_names) {
    names.resize(max_names);
  }
  return names;
}

std::string GearboxChoices::choices() const {
  std::string text = fmt::format("one of {}", fmt::join(embedded_gearbox_names(), ", "));
  if (directory_.empty()) {
    return text + " (files only from a directory given with serve --gearbox-dir)";
  }
  const std::vector<std::string> files = file_names(kMaxNamesListed + 1);
  if (files.empty()) {
    return text + " or a .toml file of the gearbox directory (it has none)";
  }
  const bool cut = files.size() > kMaxNamesListed;
  return fmt::format("{} or a file of the gearbox directory: {}{}", text,
                     fmt::join(files.begin(),
                               files.begin() + static_cast<std::ptrdiff_t>(
                                                   std::min(files.size(), kMaxNamesListed)),
                               ", "),
                     cut ? ", ..." : "");
}

gearbox::GearboxProfile GearboxChoices::load(const std::string& name) const {
  if (is_shipped(name)) {
    return load_gearbox_profile(name, "gearbox");
  }
  const std::string shown = toml_input::one_line(name.substr(0, kMaxNameShown));
  if (!is_bare_file_name(name)) {
    throw InputError("gearbox", fmt::format("'{}' is not a gearbox name (expected {}; a file "
                                            "by its name alone, without a directory)",
                                            shown, choices()));
  }
  if (directory_.empty() || !ends_with_extension(name)) {
    throw InputError("gearbox", fmt::format("unknown '{}' (expected {})", shown, choices()));
  }
  const fs::path entry = fs::path(directory_) / name;
  struct stat entry_status {};
  if (::lstat(entry.c_str(), &entry_status) != 0) {
    throw InputError("gearbox", fmt::format("no file '{}' in the gearbox directory (expected {})",
                                            shown, choices()));
  }
  // One answer for whatever the entry is when it is not a regular file of
  // the directory: a FIFO, a device, a directory, a symlink that leads out
  // (whether or not its target exists) or nowhere.
  const std::string not_regular = fmt::format(
      "'{}' is not a regular file of the gearbox directory (expected {})", shown, choices());
  const auto file = regular_file_inside(entry, directory_);
  if (!file) {
    throw InputError("gearbox", not_regular);
  }
  const std::optional<std::string> text = read_checked(file->first, file->second, shown);
  if (!text) {
    throw InputError("gearbox", not_regular);
  }
  return parse_gearbox_profile(*text, name);
}

}  // namespace gearshift::io
