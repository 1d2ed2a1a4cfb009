// The guarded reader every input file goes through (io/input_file.hpp), and
// every loader that uses it: only regular files are read, at once (a FIFO
// without a writer must not block), and never past their bound.
#include "gearshift/io/input_file.hpp"

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/io/csv_table.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/io/fault_dump.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/io/gearbox_model_loader.hpp"
#include "gearshift/io/recording.hpp"
#include "scratch_directory.hpp"

namespace gearshift::io::input_file_test {
namespace {

namespace fs = std::filesystem;

class InputFile : public testing::Test {
 protected:
  fs::path write(const std::string& name, const std::string& text) const {
    const fs::path path = dir_ / name;
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }
  fs::path fifo(const std::string& name) const {
    const fs::path path = dir_ / name;
    EXPECT_EQ(::mkfifo(path.c_str(), 0600), 0);
    return path;
  }
  // A file that says it holds `bytes` (sparse: nothing is written).
  fs::path sized(const std::string& name, std::uintmax_t bytes) const {
    const fs::path path = write(name, "");
    fs::resize_file(path, bytes);
    return path;
  }

  const testing_support::ScratchDirectory scratch_{"gearshift_input_file"};
  const fs::path& dir_ = scratch_.path();
};

// The error `load` throws, or "" if it returns. If it has not returned after
// 5 s (a reader blocked on the FIFO, as before the guard), a writer opens the
// FIFO and closes it so that the blocked open and read return, and the test
// fails instead of hanging.
std::string error_within_deadline(const fs::path& fifo_path, const std::function<void()>& load) {
  std::packaged_task<std::string()> task([&load]() -> std::string {
    try {
      load();
    } catch (const std::exception& e) {
      return e.what();
    }
    return "";
  });
  std::future<std::string> result = task.get_future();
  std::thread thread(std::move(task));
  if (result.wait_for(std::chrono::seconds(5)) != std::future_status::ready) {
    ADD_FAILURE() << "still blocked on " << fifo_path << " after 5 s";
    const int writer = ::open(fifo_path.c_str(), O_WRONLY | O_NONBLOCK);
    if (writer >= 0) {
      ::close(writer);
    }
  }
  thread.join();
  return result.get();
}

std::string error_of(const std::function<void()>& load) {
  try {
    load();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST_F(InputFile, ReadsARegularFileWholeAlsoThroughASymbolicLink) {
  const fs::path file = write("profile.toml", "format = \"x\"\n");
  fs::create_symlink(file, dir_ / "link.toml");
  EXPECT_EQ(read_input_file(file.string(), 100, "test file"), "format = \"x\"\n");
  EXPECT_EQ(read_input_file((dir_ / "link.toml").string(), 100, "test file"), "format = \"x\"\n");
}

TEST_F(InputFile, AFifoIsRefusedAtOnceNamingTheFileAndWhatItIs) {
  const fs::path path = fifo("pipe.toml");
  const std::string message = error_within_deadline(
      path, [&path] { (void)read_input_file(path.string(), 1000, "test file"); });
  EXPECT_EQ(message, path.string() + ": cannot read file (it is a FIFO, not a regular file)");
}

TEST_F(InputFile, ACharacterDeviceSuchAsDevZeroIsRefusedUnread) {
  EXPECT_EQ(error_of([] { (void)read_input_file("/dev/zero", 1000, "test file"); }),
            "/dev/zero: cannot read file (it is a character device, not a regular file)");
}

TEST_F(InputFile, ADirectoryIsRefused) {
  EXPECT_EQ(error_of([this] { (void)read_input_file(dir_.string(), 1000, "test file"); }),
            dir_.string() + ": cannot read file (it is a directory)");
}

TEST_F(InputFile, AMissingFileSaysSo) {
  const std::string path = (dir_ / "none.csv").string();
  EXPECT_EQ(error_of([&path] { (void)read_input_file(path, 1000, "test file"); }),
            path + ": cannot read file (no such file)");
}

TEST_F(InputFile, AFileOfTheBoundIsReadAndOneByteMoreIsRefused) {
  const fs::path at_bound = write("at.csv", std::string(1000, 'x'));
  const fs::path over = write("over.csv", std::string(1001, 'x'));
  EXPECT_EQ(read_input_file(at_bound.string(), 1000, "test file").size(), 1000U);
  EXPECT_EQ(
      error_of([&over] { (void)read_input_file(over.string(), 1000, "test file"); }),
      over.string() + ": cannot read file (larger than 1000 bytes, the most a test file may hold)");
}

// /proc files say they hold 0 bytes: the bound holds while reading, not only
// on the size the file reports.
TEST_F(InputFile, TheBoundHoldsForAFileWhoseSizeSaysZero) {
  struct stat info {};
  ASSERT_EQ(::stat("/proc/self/maps", &info), 0);
  ASSERT_EQ(info.st_size, 0);
  EXPECT_FALSE(read_input_file("/proc/self/maps", kMebibyte, "test file").empty());
  const std::string message =
      error_of([] { (void)read_input_file("/proc/self/maps", 10, "test file"); });
  EXPECT_NE(message.find("larger than 10 bytes"), std::string::npos) << message;
}

// Every loader of every kind of input file, with a FIFO, /dev/zero and a
// directory: a one-line error naming the file and what it is.
TEST_F(InputFile, EveryLoaderRefusesAFifoADeviceAndADirectoryAtOnce) {
  const std::vector<std::pair<std::string, std::function<void(const std::string&)>>> loaders = {
      {"device preset", [](const std::string& p) { (void)load_device_preset(p); }},
      {"gearbox profile", [](const std::string& p) { (void)load_gearbox_profile(p); }},
      {"gearbox model", [](const std::string& p) { (void)load_gearbox_model(p); }},
      {"recording", [](const std::string& p) { (void)read_recording(p); }},
      {"numeric CSV", [](const std::string& p) { (void)read_numeric_csv(p); }},
      {"fault dump", [](const std::string& p) { (void)read_fault_dump(p); }},
  };
  const fs::path directory = dir_ / "folder.toml";
  fs::create_directories(directory);
  for (std::size_t i = 0; i < loaders.size(); ++i) {
    const auto& [kind, load] = loaders[i];
    const fs::path path = fifo("pipe-" + std::to_string(i) + ".toml");
    const std::string from_fifo = error_within_deadline(path, [&] { load(path.string()); });
    EXPECT_NE(from_fifo.find(path.string() + ": cannot read file (it is a FIFO"), std::string::npos)
        << kind << ": " << from_fifo;
    const std::string from_device = error_of([&] { load("/dev/zero"); });
    EXPECT_NE(from_device.find("/dev/zero: cannot read file (it is a character device"),
              std::string::npos)
        << kind << ": " << from_device;
    const std::string from_directory = error_of([&] { load(directory.string()); });
    EXPECT_NE(from_directory.find(directory.string() + ": cannot read file (it is a directory)"),
              std::string::npos)
        << kind << ": " << from_directory;
  }
}

TEST_F(InputFile, EachKindHasItsBound) {
  const fs::path profile = sized("huge.toml", kMaxTomlFileBytes + 1);
  std::string message = error_of([&] { (void)load_gearbox_profile(profile.string()); });
  EXPECT_NE(message.find("larger than 1048576 bytes, the most a gearbox profile may hold"),
            std::string::npos)
      << message;
  message = error_of([&] { (void)load_device_preset(profile.string()); });
  EXPECT_NE(message.find("the most a device preset may hold"), std::string::npos) << message;
  const fs::path recording = sized("huge.csv", kMaxRecordingBytes + 1);
  message = error_of([&] { (void)read_recording(recording.string()); });
  EXPECT_NE(message.find("the most a recording may hold"), std::string::npos) << message;
  const fs::path dump = sized("huge.fault.csv", kMaxFaultDumpBytes + 1);
  message = error_of([&] { (void)read_fault_dump(dump.string()); });
  EXPECT_NE(message.find("the most a fault dump may hold"), std::string::npos) << message;
}

}  // namespace
}  // namespace gearshift::io::input_file_test
