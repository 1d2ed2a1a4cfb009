// Reading telemetry logs for the report (src/gearshift/report/telemetry_log.hpp): the
// columns it uses, and one-line errors naming the file and the line.
#include "gearshift/report/telemetry_log.hpp"

#include <string>

#include <gtest/gtest.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/io/csv_logger.hpp"

namespace telemetry_log_test {

using gearshift::InputError;
using gearshift::report::parse_telemetry_log;
using gearshift::report::TelemetryLog;
using gearshift::report::to_recording;

// A row of the 23 telemetry columns (docs/telemetry.md) with the values the
// report reads set apart from each other, everything else 0.
std::string row(int tick, double time_s, double selection_m, double engagement_m,
                double commanded_engagement_n, double sensor_engagement_n, double ramp_scale,
                int fault, int flags) {
  // tick,time_s,raw1,raw2,q1,q2,w1,w2,sel,eng,vsel,veng,rend_sel,rend_eng,cmd_sel,cmd_eng,
  // tau1,tau2,sens_sel,sens_eng,ramp,fault,flags
  return std::to_string(tick) + "," + std::to_string(time_s) + ",0,0,0,0,0,0," +
         std::to_string(selection_m) + "," + std::to_string(engagement_m) + ",0,0,0,0," +
         std::to_string(-0.5 * commanded_engagement_n) + "," +
         std::to_string(commanded_engagement_n) + ",0,0," +
         std::to_string(0.25 * sensor_engagement_n) + "," + std::to_string(sensor_engagement_n) +
         "," + std::to_string(ramp_scale) + "," + std::to_string(fault) + "," +
         std::to_string(flags) + "\n";
}

std::string header() { return std::string(gearshift::io::CsvTelemetryLogger::header()) + "\n"; }

std::string good_log() {
  return header() + row(0, 0.000, 0.001, 0.002, 3.0, 7.0, 0.5, 0, 1) +
         row(1, 0.001, 0.011, 0.012, 13.0, 17.0, 1.0, 0, 17) +
         row(2, 0.002, 0.021, 0.022, 23.0, 27.0, 1.0, 10, 65);
}

// The error's message, which must be one line.
std::string error_of(const std::string& text) {
  try {
    (void)parse_telemetry_log(text, "log.csv");
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    return message;
  }
  ADD_FAILURE() << "expected an InputError";
  return {};
}

TEST(TelemetryLog, ReadsTheColumnsTheReportUses) {
  const TelemetryLog log = parse_telemetry_log(good_log(), "log.csv");
  ASSERT_EQ(log.size(), 3U);
  EXPECT_DOUBLE_EQ(log.time_s[2], 0.002);
  EXPECT_DOUBLE_EQ(log.selection_m[1], 0.011);
  EXPECT_DOUBLE_EQ(log.engagement_m[1], 0.012);
  EXPECT_DOUBLE_EQ(log.commanded_force_engagement_n[1], 13.0);
  EXPECT_DOUBLE_EQ(log.commanded_force_selection_n[1], -6.5);
  EXPECT_DOUBLE_EQ(log.sensor_force_engagement_n[2], 27.0);
  EXPECT_DOUBLE_EQ(log.sensor_force_selection_n[2], 6.75);
  EXPECT_DOUBLE_EQ(log.ramp_scale[0], 0.5);
  EXPECT_EQ(log.fault[2], 10);
  EXPECT_EQ(log.flags[1], 17U);
  EXPECT_EQ(log.line_of_row[0], 2U);
}

TEST(TelemetryLog, KeepsCommentLinesBeforeTheHeaderAsMetadata) {
  const TelemetryLog log =
      parse_telemetry_log("# gearbox: c635\n# device: thesis-akd\n" + good_log(), "log.csv");
  EXPECT_EQ(log.meta("gearbox").value_or(""), "c635");
  EXPECT_EQ(log.meta("device").value_or(""), "thesis-akd");
  EXPECT_FALSE(log.meta("grip").has_value());
  EXPECT_EQ(log.line_of_row[0], 4U);
}

TEST(TelemetryLog, TheRecordingOfALogHoldsTheLoadCellForceNotTheCommandedOne) {
  const gearshift::io::Recording recording =
      to_recording(parse_telemetry_log(good_log(), "log.csv"));
  ASSERT_EQ(recording.size(), 3U);
  EXPECT_DOUBLE_EQ(recording.force_engagement_n[1], 17.0);
  EXPECT_DOUBLE_EQ(recording.force_selection_n[1], 4.25);
  EXPECT_DOUBLE_EQ(recording.engagement_m[2], 0.022);
  EXPECT_NO_THROW(recording.check());
}

TEST(TelemetryLog, ARecordingGivenAsTheLogIsAHeaderErrorOnItsHeaderLine) {
  const std::string message = error_of(
      "# gearbox: c635\ntime_s,selection_m,engagement_m,force_selection_n,force_engagement_n\n"
      "0,0,0,0,0\n0.001,0,0,0,0\n");
  EXPECT_NE(message.find("log.csv:2:"), std::string::npos) << message;
  EXPECT_NE(message.find("header"), std::string::npos) << message;
  EXPECT_NE(message.find("'tick'"), std::string::npos) << message;
}

TEST(TelemetryLog, AMissingColumnIsAHeaderError) {
  std::string text = header();
  text.erase(text.rfind(",flags"));
  text += "\n";
  const std::string message = error_of(text);
  EXPECT_NE(message.find("log.csv:1:"), std::string::npos) << message;
  EXPECT_NE(message.find("23"), std::string::npos) << message;
}

TEST(TelemetryLog, ANonNumericValueNamesItsLineAndColumn) {
  std::string text = good_log();
  const std::size_t third_row = text.find("\n2,") + 1;
  text.replace(text.find(",0,0,0,0,0,0,", third_row), 3, ",x,");
  const std::string message = error_of(text);
  EXPECT_NE(message.find("log.csv:4:"), std::string::npos) << message;
  EXPECT_NE(message.find("raw_counts_1"), std::string::npos) << message;
}

TEST(TelemetryLog, TimeGoingBackNamesItsLine) {
  const std::string message =
      error_of(header() + row(0, 0.002, 0, 0, 0, 0, 1, 0, 1) + row(1, 0.001, 0, 0, 0, 0, 1, 0, 1));
  EXPECT_NE(message.find("log.csv:3:"), std::string::npos) << message;
  EXPECT_NE(message.find("increasing"), std::string::npos) << message;
}

TEST(TelemetryLog, AFaultThatIsNoCauseNumberNamesItsLine) {
  const std::string message =
      error_of(header() + row(0, 0.0, 0, 0, 0, 0, 1, 0, 1) + row(1, 0.001, 0, 0, 0, 0, 1, 99, 1));
  EXPECT_NE(message.find("log.csv:3:"), std::string::npos) << message;
  EXPECT_NE(message.find("fault"), std::string::npos) << message;
}

TEST(TelemetryLog, ATruncatedLastRowNamesItsLine) {
  std::string text = good_log();
  text.resize(text.size() - 10);
  const std::string message = error_of(text);
  EXPECT_NE(message.find("log.csv:4:"), std::string::npos) << message;
}

TEST(TelemetryLog, FewerThanTwoRowsIsAnError) {
  EXPECT_NE(error_of(header() + row(0, 0.0, 0, 0, 0, 0, 1, 0, 1)).find("log.csv"),
            std::string::npos);
  EXPECT_NE(error_of("").find("log.csv"), std::string::npos);
}

}  // namespace telemetry_log_test
