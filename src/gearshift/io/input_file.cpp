#include "gearshift/io/input_file.hpp"

#include <algorithm>
#include <cerrno>
#include <system_error>

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include "gearshift/core/input_error.hpp"

namespace gearshift::io {
namespace {

// Closes the descriptor on every way out.
class FileDescriptor {
 public:
  explicit FileDescriptor(int fd) noexcept : fd_(fd) {}
  FileDescriptor(const FileDescriptor&) = delete;
  FileDescriptor& operator=(const FileDescriptor&) = delete;
  ~FileDescriptor() {
    if (fd_ >= 0) {
      ::close(fd_);
    }
  }
  int get() const noexcept { return fd_; }

 private:
  int fd_;
};

std::string read_error_reason(int error_number) {
  if (error_number == ENOENT || error_number == ENOTDIR) {
    return "no such file";
  }
  return std::error_code(error_number, std::generic_category()).message();
}

[[noreturn]] void too_large(const std::string& path, std::uintmax_t max_bytes,
                            std::string_view kind) {
  throw InputError(path,
                   fmt::format("cannot read file (larger than {} bytes, the most a {} may hold)",
                               max_bytes, kind));
}

}  // namespace

std::string read_input_file(const std::string& path, std::uintmax_t max_bytes,
                            std::string_view kind) {
  int fd = -1;
  do {
    fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  } while (fd < 0 && errno == EINTR);
  if (fd < 0) {
    throw InputError(path, "cannot read file (" + read_error_reason(errno) + ")");
  }
  const FileDescriptor file(fd);
  struct stat info {};
  if (::fstat(file.get(), &info) != 0) {
    throw InputError(path, "cannot read file (" + read_error_reason(errno) + ")");
  }
  if (!S_ISREG(info.st_mode)) {
    const std::string_view type = describe_file_type(info.st_mode);
    throw InputError(path, fmt::format("cannot read file (it is {}{})", type,
                                       S_ISDIR(info.st_mode) ? "" : ", not a regular file"));
  }
  return read_open_file(file.get(), path, max_bytes, kind);
}

std::string read_open_file(int fd, const std::string& origin, std::uintmax_t max_bytes,
                           std::string_view kind) {
  const std::string& path = origin;
  struct stat info {};
  if (::fstat(fd, &info) != 0) {
    throw InputError(path, "cannot read file (" + read_error_reason(errno) + ")");
  }
  if (info.st_size > 0 && static_cast<std::uintmax_t>(info.st_size) > max_bytes) {
    too_large(path, max_bytes, kind);
  }
  // Sized by what the file says it holds (at least a page, since /proc says
  // 0), grown while it holds more, and read one byte past the bound at most.
  const std::uintmax_t limit = max_bytes + 1;
  constexpr std::uintmax_t kMinBuffer = 4096;
  std::uintmax_t capacity = std::min<std::uintmax_t>(
      limit, std::max<std::uintmax_t>(kMinBuffer, static_cast<std::uintmax_t>(info.st_size) + 1));
  std::string text(static_cast<std::size_t>(capacity), '\0');
  std::size_t used = 0;
  while (true) {
    if (used == text.size()) {
      if (text.size() >= limit) {
        too_large(path, max_bytes, kind);
      }
      capacity = std::min<std::uintmax_t>(limit, 2 * capacity);
      text.resize(static_cast<std::size_t>(capacity));
    }
    const ssize_t got = ::read(fd, text.data() + used, text.size() - used);
    if (got < 0) {
      if (errno == EINTR) {
        continue;
      }
      throw InputError(path, "cannot read file (" + read_error_reason(errno) + ")");
    }
    if (got == 0) {
      break;
    }
    used += static_cast<std::size_t>(got);
  }
  text.resize(used);
  return text;
}

std::string_view describe_file_type(mode_t mode) noexcept {
  if (S_ISREG(mode)) {
    return "a regular file";
  }
  if (S_ISDIR(mode)) {
    return "a directory";
  }
  if (S_ISFIFO(mode)) {
    return "a FIFO";
  }
  if (S_ISCHR(mode)) {
    return "a character device";
  }
  if (S_ISBLK(mode)) {
    return "a block device";
  }
  if (S_ISSOCK(mode)) {
    return "a socket";
  }
  return "an unknown kind of file";
}

}  // namespace gearshift::io
