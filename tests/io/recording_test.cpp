#include "gearshift/io/recording.hpp"

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include <gtest/gtest.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/stopped.hpp"
#include "gearshift/io/csv_table.hpp"

namespace gearshift::io {
namespace {

constexpr std::string_view kHeader =
    "time_s,selection_m,engagement_m,force_selection_n,force_engagement_n\n";

std::string error_of(std::string_view text) {
  try {
    (void)parse_recording(text, "rec.csv");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Recording, ParsesMetadataAndColumns) {
  const std::string text =
      std::string("# gearbox: C635\n# maneuver: static-engagement 1\n# free text\n") +
      std::string(kHeader) + "0,0.001,0.002,1.5,-2\n0.001,0.0011,0.0021,1.6,-2.1\n";
  const Recording r = parse_recording(text, "rec.csv");
  ASSERT_EQ(r.size(), 2U);
  EXPECT_EQ(r.meta("gearbox").value_or(""), "C635");
  EXPECT_EQ(r.meta("maneuver").value_or(""), "static-engagement 1");
  EXPECT_EQ(r.metadata[2].first, "");
  EXPECT_EQ(r.metadata[2].second, "free text");
  EXPECT_DOUBLE_EQ(r.engagement_m[1], 0.0021);
  EXPECT_DOUBLE_EQ(r.force_engagement_n[1], -2.1);
  EXPECT_EQ(r.line_of_row[0], 5U);
}

TEST(Recording, AcceptsWindowsLineEndsAndNoFinalNewline) {
  const std::string text =
      "time_s,selection_m,engagement_m,force_selection_n,force_engagement_n\r\n0,0,0,0,0\r\n1,0,0,"
      "0,0";
  EXPECT_EQ(parse_recording(text, "rec.csv").size(), 2U);
}

TEST(Recording, WrongHeaderNamesTheLineAndTheExpectedColumns) {
  const std::string e =
      error_of("time,selection_m,engagement_m,force_selection_n,force_engagement_n\n0,0,0,0,0\n");
  EXPECT_NE(e.find("rec.csv:1: header: expected 'time_s,selection_m"), std::string::npos) << e;
}

TEST(Recording, NanIsAnErrorWithLineAndColumn) {
  const std::string e = error_of(std::string(kHeader) + "0,0,0,0,0\n0.001,0,nan,0,0\n");
  EXPECT_NE(e.find("rec.csv:3: column engagement_m: expected a finite number, got 'nan'"),
            std::string::npos)
      << e;
}

TEST(Recording, NonNumericAndEmptyFieldsAreErrors) {
  EXPECT_NE(
      error_of(std::string(kHeader) + "0,0,0,0,abc\n").find("rec.csv:2: column force_engagement_n"),
      std::string::npos);
  EXPECT_NE(error_of(std::string(kHeader) + "0,0,,0,0\n").find("rec.csv:2: column engagement_m"),
            std::string::npos);
  EXPECT_NE(error_of(std::string(kHeader) + "0,0,0.1x,0,0\n").find("got '0.1x'"),
            std::string::npos);
}

TEST(Recording, TimeGoingBackwardsNamesTheLine) {
  const std::string e =
      error_of(std::string(kHeader) + "0,0,0,0,0\n0.002,0,0,0,0\n0.001,0,0,0,0\n");
  EXPECT_NE(e.find("rec.csv:4: time_s: expected strictly increasing time"), std::string::npos) << e;
}

TEST(Recording, RepeatedTimestampIsAnError) {
  EXPECT_NE(error_of(std::string(kHeader) + "0,0,0,0,0\n0,0,0,0,0\n").find("rec.csv:3"),
            std::string::npos);
}

TEST(Recording, TruncatedLastLineIsAnErrorWithItsLine) {
  const std::string e = error_of(std::string(kHeader) + "0,0,0,0,0\n0.001,0,0.0");
  EXPECT_NE(e.find("rec.csv:3: expected 5 fields"), std::string::npos) << e;
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
}

TEST(Recording, EmptyFileAndHeaderOnlyAreErrors) {
  EXPECT_NE(error_of("").find("empty file"), std::string::npos);
  EXPECT_NE(error_of("# only comments\n").find("header"), std::string::npos);
  EXPECT_NE(error_of(std::string(kHeader)).find("at least 2 samples"), std::string::npos);
}

TEST(Recording, CommentAfterTheHeaderIsAnError) {
  EXPECT_NE(error_of(std::string(kHeader) + "0,0,0,0,0\n# late\n1,0,0,0,0\n").find("rec.csv:3"),
            std::string::npos);
}

TEST(Recording, WriteThenReadRoundTripsExactly) {
  Recording r;
  r.origin = "memory";
  r.add_meta("gearbox", "C514");
  r.add_meta("synthetic", "yes");
  for (int i = 0; i < 100; ++i) {
    r.push_back(i * 1e-3, 0.1 / 3 * i, -1.0 / 7 * i, 1e-9 * i, 12345.678 * i);
  }
  const std::string path =
      (std::filesystem::temp_directory_path() / "gearshift_recording_roundtrip.csv").string();
  write_recording(path, r);
  EXPECT_FALSE(std::filesystem::exists(path + ".partial"));
  const Recording back = read_recording(path);
  EXPECT_EQ(back.meta("gearbox").value_or(""), "C514");
  ASSERT_EQ(back.size(), r.size());
  for (std::size_t i = 0; i < r.size(); ++i) {
    EXPECT_EQ(back.time_s[i], r.time_s[i]);
    EXPECT_EQ(back.selection_m[i], r.selection_m[i]);
    EXPECT_EQ(back.engagement_m[i], r.engagement_m[i]);
    EXPECT_EQ(back.force_selection_n[i], r.force_selection_n[i]);
    EXPECT_EQ(back.force_engagement_n[i], r.force_engagement_n[i]);
  }
  std::filesystem::remove(path);
}

TEST(Recording, WritingAnInvalidRecordingLeavesNoFile) {
  Recording r;
  r.origin = "memory";
  r.push_back(0.0, 0, 0, 0, 0);
  r.push_back(0.0, 0, 0, 0, 0);  // time does not increase
  const std::string path =
      (std::filesystem::temp_directory_path() / "gearshift_recording_invalid.csv").string();
  std::filesystem::remove(path);
  EXPECT_THROW(write_recording(path, r), InputError);
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(path + ".partial"));
}

TEST(CsvTable, MissingFileNamesThePath) {
  try {
    (void)read_numeric_csv("/nonexistent/x.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), "/nonexistent/x.csv");
  }
}

TEST(CsvTable, UnknownColumnListsTheColumnsThereAre) {
  const CsvTable t = parse_numeric_csv("a,b\n1,2\n", "t.csv");
  try {
    (void)t.column("c", "--y");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--y: t.csv has no column 'c' (columns: a, b)"),
              std::string::npos)
        << e.what();
  }
}

TEST(CsvTable, DuplicateColumnNamesAreAnError) {
  EXPECT_THROW((void)parse_numeric_csv("a,a\n1,2\n", "t.csv"), InputError);
}

// A long file is not parsed to its end after a stop (Ctrl-C): Stopped.
TEST(CsvTable, AStopRequestedWhileParsingALongFileThrowsStopped) {
  std::string text = std::string(kHeader);
  for (int i = 0; i < 10000; ++i) {
    text += std::to_string(i) + ",0,0,0,0\n";
  }
  std::atomic<bool> stop{true};
  EXPECT_THROW((void)parse_numeric_csv(text, "long.csv", &stop), Stopped);
  EXPECT_THROW((void)parse_recording(text, "long.csv", &stop), Stopped);
  stop = false;
  EXPECT_EQ(parse_recording(text, "long.csv", &stop).size(), 10000U);
}

}  // namespace
}  // namespace gearshift::io
