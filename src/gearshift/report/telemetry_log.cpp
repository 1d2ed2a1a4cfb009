#include "gearshift/report/telemetry_log.hpp"

#include <cmath>

#include <fmt/format.h>

#include "gearshift/control/fault.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/core/text.hpp"
#include "gearshift/io/csv_logger.hpp"
#include "gearshift/io/csv_table.hpp"
#include "gearshift/io/input_file.hpp"

namespace gearshift::report {
namespace {

constexpr int kLastFaultCause = static_cast<int>(control::kLastFaultCause);
constexpr double kMaxFlags = 255.0;  // 8 flag bits (docs/telemetry.md)

// The first line that is neither blank nor a '#' comment, with its number
// (0 if there is none).
std::pair<std::size_t, std::string_view> header_line(std::string_view text) {
  std::size_t number = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t end = text.find('\n', pos);
    const std::string_view line =
        trim(text.substr(pos, end == std::string_view::npos ? std::string_view::npos : end - pos));
    pos = end == std::string_view::npos ? text.size() : end + 1;
    ++number;
    if (!line.empty() && line.front() != '#') {
      return {number, line};
    }
  }
  return {0, {}};
}

// The header must be the logger's, column for column: a recording or any
// other CSV given as the log is caught here, before its rows are parsed.
void check_header(std::string_view text, const std::string& origin) {
  const auto [number, line] = header_line(text);
  if (number == 0) {
    return;  // empty: parse_numeric_csv says so
  }
  const std::vector<std::string_view> expected = split(io::CsvTelemetryLogger::header(), ',');
  const std::vector<std::string_view> got = split(line, ',');
  const std::string where = fmt::format("{}:{}", origin, number);
  for (std::size_t c = 0; c < expected.size(); ++c) {
    if (c >= got.size()) {
      throw InputError(where, fmt::format("header: expected {} telemetry columns (tick,time_s,...; "
                                          "docs/telemetry.md), got {}",
                                          expected.size(), got.size()));
    }
    if (trim(got[c]) != expected[c]) {
      throw InputError(where, fmt::format("header: column {} is '{}', expected '{}' (a telemetry "
                                          "log of gearshift simulate --log; docs/telemetry.md)",
                                          c + 1, trim(got[c]), expected[c]));
    }
  }
  if (got.size() > expected.size()) {
    throw InputError(where,
                     fmt::format("header: expected {} telemetry columns (docs/telemetry.md), "
                                 "got {}",
                                 expected.size(), got.size()));
  }
}

bool is_integer(double value) { return std::floor(value) == value; }

}  // namespace

std::optional<std::string> TelemetryLog::meta(std::string_view key) const {
  for (const auto& [k, v] : metadata) {
    if (k == key) {
      return v;
    }
  }
  return std::nullopt;
}

TelemetryLog parse_telemetry_log(std::string_view text, const std::string& origin,
                                 const std::atomic<bool>* stop) {
  check_header(text, origin);
  io::CsvTable table = io::parse_numeric_csv(text, origin, stop);
  if (table.rows() < 2) {
    throw InputError(origin,
                     fmt::format("expected at least two rows of telemetry, got {}", table.rows()));
  }
  TelemetryLog log;
  log.origin = origin;
  for (const std::string& comment : table.comments) {
    const std::size_t colon = comment.find(':');
    if (colon == std::string::npos) {
      log.metadata.emplace_back("", std::string(trim(comment)));
    } else {
      log.metadata.emplace_back(std::string(trim(std::string_view(comment).substr(0, colon))),
                                std::string(trim(std::string_view(comment).substr(colon + 1))));
    }
  }
  const auto take = [&table](std::string_view name) {
    return std::move(table.columns[*table.find_column(name)]);
  };
  log.time_s = take("time_s");
  log.selection_m = take("selection_m");
  log.engagement_m = take("engagement_m");
  log.commanded_force_selection_n = take("commanded_force_selection_n");
  log.commanded_force_engagement_n = take("commanded_force_engagement_n");
  log.sensor_force_selection_n = take("sensor_force_selection_n");
  log.sensor_force_engagement_n = take("sensor_force_engagement_n");
  log.ramp_scale = take("ramp_scale");
  const std::vector<double> fault = take("fault");
  const std::vector<double> flags = take("flags");
  log.line_of_row = std::move(table.line_of_row);
  const std::size_t rows = log.line_of_row.size();
  log.fault.reserve(rows);
  log.flags.reserve(rows);
  for (std::size_t k = 0; k < rows; ++k) {
    const std::string where = fmt::format("{}:{}", origin, log.line_of_row[k]);
    if (k > 0 && !(log.time_s[k] > log.time_s[k - 1])) {
      throw InputError(where, fmt::format("time_s: expected strictly increasing time, got {} "
                                          "after {}",
                                          log.time_s[k], log.time_s[k - 1]));
    }
    if (!is_integer(fault[k]) || fault[k] < 0.0 || fault[k] > kLastFaultCause) {
      throw InputError(where, fmt::format("column fault: expected a fault cause number 0..{} "
                                          "(docs/telemetry.md), got {}",
                                          kLastFaultCause, fault[k]));
    }
    if (!is_integer(flags[k]) || flags[k] < 0.0 || flags[k] > kMaxFlags) {
      throw InputError(where, fmt::format("column flags: expected an integer 0..255 "
                                          "(docs/telemetry.md), got {}",
                                          flags[k]));
    }
    if (log.ramp_scale[k] < 0.0 || log.ramp_scale[k] > 1.0) {
      throw InputError(where, fmt::format("column ramp_scale: expected a factor in [0, 1], got {}",
                                          log.ramp_scale[k]));
    }
    log.fault.push_back(static_cast<int>(fault[k]));
    log.flags.push_back(static_cast<std::uint32_t>(flags[k]));
  }
  return log;
}

TelemetryLog read_telemetry_log(const std::string& path, const std::atomic<bool>* stop) {
  return parse_telemetry_log(io::read_text_file(path, io::kMaxTelemetryLogBytes, "telemetry log"),
                             path, stop);
}

io::Recording to_recording(const TelemetryLog& log) {
  io::Recording recording;
  recording.origin = log.origin;
  recording.metadata = log.metadata;
  recording.time_s = log.time_s;
  recording.selection_m = log.selection_m;
  recording.engagement_m = log.engagement_m;
  recording.force_selection_n = log.sensor_force_selection_n;
  recording.force_engagement_n = log.sensor_force_engagement_n;
  recording.line_of_row = log.line_of_row;
  return recording;
}

}  // namespace gearshift::report
