// A fresh directory for one test under GoogleTest's temporary directory,
// named after the process and the test, removed when the test ends.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>

#include <gtest/gtest.h>
#include <unistd.h>

namespace gearshift::testing_support {

class ScratchDirectory {
 public:
  explicit ScratchDirectory(std::string_view prefix)
      : path_(std::filesystem::path(testing::TempDir()) /
              (std::string(prefix) + "_" + std::to_string(::getpid()) + "_" +
               testing::UnitTest::GetInstance()->current_test_info()->name())) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ScratchDirectory(const ScratchDirectory&) = delete;
  ScratchDirectory& operator=(const ScratchDirectory&) = delete;
  ~ScratchDirectory() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }

  const std::filesystem::path& path() const noexcept { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace gearshift::testing_support
