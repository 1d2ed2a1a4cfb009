#include "gearshift/io/partial_file.hpp"

#include <cerrno>
#include <filesystem>
#include <system_error>

#include <fcntl.h>
#include <unistd.h>

namespace gearshift::io {

std::FILE* create_partial_file(const std::string& partial_path) {
  const std::filesystem::path parent = std::filesystem::path(partial_path).parent_path();
  if (!parent.empty()) {
    std::error_code ignored;  // open() below fails with its own errno if this did not work
    std::filesystem::create_directories(parent, ignored);
  }
  if (::unlink(partial_path.c_str()) != 0 && errno != ENOENT) {
    return nullptr;
  }
  const int fd =
      ::open(partial_path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (fd < 0) {
    return nullptr;
  }
  std::FILE* file = ::fdopen(fd, "wb");
  if (file == nullptr) {
    const int error = errno;
    ::close(fd);
    ::unlink(partial_path.c_str());
    errno = error;
  }
  return file;
}

}  // namespace gearshift::io
