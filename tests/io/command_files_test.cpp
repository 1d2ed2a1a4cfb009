// The check of a command's inputs and outputs before it runs
// (io/command_files.hpp): no output is an input, even with --force; an
// output that exists needs --force; no two outputs are one file.
#include "gearshift/io/command_files.hpp"

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include "gearshift/core/input_error.hpp"
#include "scratch_directory.hpp"

namespace gearshift::io::command_files_test {
namespace {

namespace fs = std::filesystem;

class CommandFilesTest : public testing::Test {
 protected:
  std::string file(const std::string& name, const std::string& text = "data") const {
    const fs::path path = dir_ / name;
    std::ofstream(path) << text;
    return path.string();
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  const testing_support::ScratchDirectory scratch_{"gearshift_command_files"};
  const fs::path& dir_ = scratch_.path();
};

// The error check(force) throws, or "".
std::string refusal(const CommandFiles& files, bool force) {
  try {
    files.check(force);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST_F(CommandFilesTest, AnOutputThatIsAnInputIsRefusedEvenWithForce) {
  const std::string recording = file("rec.csv");
  fs::create_hard_link(recording, dir_ / "hard.csv");
  fs::create_symlink(recording, dir_ / "soft.csv");
  // The same path, another spelling of it, a hard link, a symbolic link.
  for (const std::string& output :
       {recording, (dir_ / "." / "rec.csv").string(), path("hard.csv"), path("soft.csv")}) {
    CommandFiles files;
    files.input(recording);
    files.output_file(output, "-o");
    EXPECT_EQ(refusal(files, true),
              "-o: '" + output + "' is an input of this command: choose another output");
  }
}

TEST_F(CommandFilesTest, AnOutputWhosePartialFileIsAnInputIsRefused) {
  const std::string partial = file("profile.toml.partial");
  CommandFiles files;
  files.input(partial);
  files.output_file(path("profile.toml"), "-o");
  const std::string message = refusal(files, true);
  EXPECT_NE(message.find("'" + partial + "', written first and then renamed to"), std::string::npos)
      << message;
}

TEST_F(CommandFilesTest, AnExistingOutputIsReplacedOnlyWithForce) {
  const std::string existing = file("old.csv");
  CommandFiles files;
  files.output_file(existing, "--log");
  files.output_file(path("new.csv"), "--rendered");
  EXPECT_EQ(refusal(files, false), "--log: '" + existing + "' exists: pass --force to replace it");
  EXPECT_EQ(refusal(files, true), "");
}

TEST_F(CommandFilesTest, TwoOutputsThatAreOneFileAreRefusedWhetherOrNotItExists) {
  CommandFiles files;
  files.output_file(path("run.csv"), "--log");
  files.output_file((dir_ / "." / "run.csv").string(), "--fault-dump");
  const std::string message = refusal(files, true);
  EXPECT_NE(message.find("--fault-dump: "), std::string::npos) << message;
  EXPECT_NE(message.find("is the same file as the output of --log"), std::string::npos) << message;
}

TEST_F(CommandFilesTest, AnOutputThatIsNotARegularFileIsRefusedEvenWithForce) {
  ASSERT_EQ(::mkfifo(path("pipe").c_str(), 0600), 0);
  fs::create_directories(dir_ / "folder");
  for (const auto& [output, type] :
       {std::pair{std::string("/dev/null"), "a character device"},
        std::pair{path("pipe"), "a FIFO"}, std::pair{path("folder"), "a directory"}}) {
    CommandFiles files;
    files.output_file(output, "--rendered");
    EXPECT_EQ(refusal(files, true),
              "--rendered: '" + output + "' is " + type + ": expected a regular file to write");
  }
}

// A built-in gearbox or device is no file: an output of that name in the
// current directory is no input.
TEST_F(CommandFilesTest, ABuiltInNameIsNoInputButAPathIs) {
  const std::string profile = file("c635.toml");
  CommandFiles files;
  files.named_input("c635");
  files.output_file(path("c635"), "-o");
  EXPECT_EQ(refusal(files, true), "");
  CommandFiles by_path;
  by_path.named_input(profile);
  by_path.output_file(profile, "-o");
  EXPECT_NE(refusal(by_path, true).find("is an input"), std::string::npos);
}

TEST_F(CommandFilesTest, AnOutputDirectoryMayBeAbsentOrEmptyAndNeedsForceOtherwise) {
  CommandFiles absent;
  absent.output_directory(path("report"), "-o", {"report.html", "*.png"});
  EXPECT_EQ(refusal(absent, false), "");

  fs::create_directories(dir_ / "report");
  CommandFiles empty;
  empty.output_directory(path("report"), "-o", {"report.html", "*.png"});
  EXPECT_EQ(refusal(empty, false), "");

  file("report/notes.txt");
  CommandFiles full;
  full.output_directory(path("report"), "-o", {"report.html", "*.png"});
  EXPECT_NE(refusal(full, false).find("exists and is not empty: pass --force"), std::string::npos);
  EXPECT_EQ(refusal(full, true), "");

  const std::string not_a_directory = file("report.txt");
  CommandFiles wrong;
  wrong.output_directory(not_a_directory, "-o", {"report.html"});
  EXPECT_NE(refusal(wrong, true).find("is a regular file, not a directory"), std::string::npos);
}

TEST_F(CommandFilesTest, AnInputInTheOutputDirectoryUnderANameTheCommandWritesIsRefused) {
  fs::create_directories(dir_ / "report");
  const std::string named_like_a_figure = file("report/pattern.png");
  const std::string other = file("report/session.csv");
  CommandFiles files;
  files.input(other);
  files.output_directory(path("report"), "-o", {"report.html", "*.png"});
  EXPECT_EQ(refusal(files, true), "");  // session.csv is not one of the report's files
  files.input(named_like_a_figure);
  const std::string message = refusal(files, true);
  EXPECT_NE(message.find("'" + named_like_a_figure + "' is an input of this command and a file"),
            std::string::npos)
      << message;
}

}  // namespace
}  // namespace gearshift::io::command_files_test
