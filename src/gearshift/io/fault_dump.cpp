#include "gearshift/io/fault_dump.hpp"

#include <cerrno>
#include <cstdlib>
#include <string_view>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/text.hpp"
#include "gearshift/io/csv_logger.hpp"
#include "gearshift/io/csv_table.hpp"
#include "gearshift/io/input_file.hpp"

namespace gearshift::io {
namespace {

constexpr std::string_view kTitle = "gearshift fault dump";

std::string at_line(const std::string& path, std::size_t line) {
  return path + ":" + std::to_string(line);
}

}  // namespace

void write_fault_dump(const std::string& path, control::FaultCause cause,
                      const std::vector<control::TelemetrySample>& cycles,
                      const DumpMetadata& metadata) {
  std::string text;
  text.reserve(256 + cycles.size() * 320);
  text += "# ";
  text += kTitle;
  text += "\n# fault: ";
  text += control::to_string(cause);
  text += "\n# cycles: " + std::to_string(cycles.size()) + "\n";
  for (const auto& [key, value] : metadata) {
    text += "# ";
    text += key;
    text += ": ";
    text += value;
    text += '\n';
  }
  text += CsvTelemetryLogger::header();
  text += '\n';
  std::string row;
  for (const control::TelemetrySample& sample : cycles) {
    row.clear();
    CsvTelemetryLogger::format_row(sample, row);
    text += row;
    text += '\n';
  }
  write_file_atomically(path, text);
}

FaultDump read_fault_dump(const std::string& path) {
  const std::string text = read_text_file(path, kMaxFaultDumpBytes, "fault dump");
  FaultDump dump;
  const std::vector<std::string_view> expected_header = split(CsvTelemetryLogger::header(), ',');
  bool titled = false;
  bool have_cause = false;
  long long cycles = -1;
  std::size_t line_number = 0;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) {
      end = text.size();
    }
    const std::string_view line(text.data() + start, end - start);
    start = end + 1;
    ++line_number;
    if (line.empty()) {
      continue;
    }
    if (line.front() == '#') {
      const std::string_view body = trim(line.substr(1));
      if (!titled) {
        if (body != kTitle) {
          throw InputError(at_line(path, line_number),
                           "expected '# " + std::string(kTitle) + "' as the first line");
        }
        titled = true;
        continue;
      }
      const std::size_t colon = body.find(':');
      const std::string key(trim(body.substr(0, colon)));
      const std::string value(colon == std::string_view::npos ? "" : trim(body.substr(colon + 1)));
      if (key == "fault") {
        const auto cause = control::fault_cause_from_string(value);
        if (!cause) {
          throw InputError(
              at_line(path, line_number),
              "fault: unknown cause '" + value + "' (expected a control::FaultCause name)");
        }
        dump.cause = *cause;
        have_cause = true;
      } else if (key == "cycles") {
        char* stop = nullptr;
        cycles = std::strtoll(value.c_str(), &stop, 10);
        if (value.empty() || *stop != '\0' || cycles < 0) {
          throw InputError(at_line(path, line_number),
                           "cycles: expected a count, got '" + value + "'");
        }
      } else {
        dump.metadata.emplace_back(key, value);
      }
      continue;
    }
    if (!titled) {
      throw InputError(at_line(path, line_number),
                       "expected '# " + std::string(kTitle) + "' as the first line");
    }
    const std::vector<std::string_view> fields = split(line, ',');
    if (dump.header.empty()) {
      if (fields != expected_header) {
        throw InputError(at_line(path, line_number),
                         "expected the telemetry header (docs/telemetry.md)");
      }
      for (const std::string_view field : fields) {
        dump.header.emplace_back(field);
      }
      continue;
    }
    if (fields.size() != dump.header.size()) {
      throw InputError(at_line(path, line_number),
                       "expected " + std::to_string(dump.header.size()) + " fields, got " +
                           std::to_string(fields.size()));
    }
    std::vector<double> values;
    values.reserve(fields.size());
    for (std::size_t i = 0; i < fields.size(); ++i) {
      const std::string field(fields[i]);
      char* stop = nullptr;
      errno = 0;
      const double value = std::strtod(field.c_str(), &stop);
      if (field.empty() || *stop != '\0') {
        throw InputError(at_line(path, line_number),
                         "column " + dump.header[i] + ": expected a number, got '" + field + "'");
      }
      values.push_back(value);
    }
    dump.rows.push_back(std::move(values));
  }
  if (!have_cause) {
    throw InputError(path, "no '# fault: <cause>' line (expected one before the header)");
  }
  if (dump.header.empty()) {
    throw InputError(path, "no telemetry header (expected one after the '#' lines)");
  }
  if (cycles < 0 || static_cast<std::size_t>(cycles) != dump.rows.size()) {
    throw InputError(path, "'# cycles:' says " + std::to_string(cycles) + ", the file has " +
                               std::to_string(dump.rows.size()) + " rows");
  }
  return dump;
}

}  // namespace gearshift::io
