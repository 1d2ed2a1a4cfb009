// Whole-file writes go through a fresh PATH.partial (io/partial_file.hpp): a
// symbolic link or an earlier file left at that name is replaced, never
// written through.
#include "gearshift/io/partial_file.hpp"

#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "gearshift/control/telemetry.hpp"
#include "gearshift/io/csv_logger.hpp"
#include "gearshift/io/csv_table.hpp"
#include "scratch_directory.hpp"

namespace gearshift::io::partial_file_test {
namespace {

namespace fs = std::filesystem;

std::string contents(const fs::path& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(PartialFile, ALinkAtThePartialNameIsReplacedNotWrittenThrough) {
  const testing_support::ScratchDirectory scratch("gearshift_partial_file");
  const fs::path elsewhere = scratch.path() / "elsewhere.txt";
  std::ofstream(elsewhere) << "keep me";
  const fs::path out = scratch.path() / "out.toml";
  fs::create_symlink(elsewhere, out.string() + ".partial");
  write_file_atomically(out.string(), "written");
  EXPECT_EQ(contents(out), "written");
  EXPECT_EQ(contents(elsewhere), "keep me");
  EXPECT_FALSE(fs::exists(fs::symlink_status(out.string() + ".partial")));

  const fs::path log = scratch.path() / "run.csv";
  fs::create_symlink(elsewhere, log.string() + ".partial");
  auto ring = std::make_unique<control::TelemetryRing>();
  CsvTelemetryLogger logger(log.string(), *ring);
  ASSERT_TRUE(logger.stop());
  EXPECT_EQ(contents(log).rfind("tick,", 0), 0U);
  EXPECT_EQ(contents(elsewhere), "keep me");
}

TEST(PartialFile, AnEarlierPartialFileIsReplacedByAnEmptyOne) {
  const testing_support::ScratchDirectory scratch("gearshift_partial_file");
  const std::string partial = (scratch.path() / "out.csv.partial").string();
  std::ofstream(partial) << "left by a crash";
  std::FILE* file = create_partial_file(partial);
  ASSERT_NE(file, nullptr);
  std::fclose(file);
  EXPECT_EQ(fs::file_size(partial), 0U);
}

}  // namespace
}  // namespace gearshift::io::partial_file_test
