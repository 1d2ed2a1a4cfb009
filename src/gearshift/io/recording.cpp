#include "gearshift/io/recording.hpp"

#include <charconv>

#include <fmt/format.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/text.hpp"
#include "gearshift/io/csv_table.hpp"
#include "gearshift/io/input_file.hpp"

namespace gearshift::io {
namespace {

void append_number(std::string& out, double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  out.append(buffer, result.ptr);
}

}  // namespace

std::optional<std::string> Recording::meta(std::string_view key) const {
  for (const auto& [k, v] : metadata) {
    if (k == key) {
      return v;
    }
  }
  return std::nullopt;
}

void Recording::push_back(double t, double selection, double engagement, double f_selection,
                          double f_engagement) {
  time_s.push_back(t);
  selection_m.push_back(selection);
  engagement_m.push_back(engagement);
  force_selection_n.push_back(f_selection);
  force_engagement_n.push_back(f_engagement);
}

void Recording::check() const {
  const std::size_t n = time_s.size();
  if (selection_m.size() != n || engagement_m.size() != n || force_selection_n.size() != n ||
      force_engagement_n.size() != n) {
    throw InputError(origin, "recording columns differ in length");
  }
  if (n < 2) {
    throw InputError(origin, fmt::format("expected at least 2 samples, got {}", n));
  }
  for (std::size_t i = 1; i < n; ++i) {
    if (!(time_s[i] > time_s[i - 1])) {
      const std::string where =
          line_of_row.size() == n ? fmt::format("{}:{}", origin, line_of_row[i]) : origin;
      throw InputError(where, fmt::format("time_s: expected strictly increasing time, got {} "
                                          "after {}",
                                          time_s[i], time_s[i - 1]));
    }
  }
}

Recording parse_recording(std::string_view text, const std::string& origin,
                          const std::atomic<bool>* stop) {
  CsvTable table = parse_numeric_csv(text, origin, stop);
  const std::string header_where = fmt::format("{}:{}", origin, table.header_line);
  bool header_ok = table.header.size() == kRecordingColumns.size();
  for (std::size_t c = 0; header_ok && c < kRecordingColumns.size(); ++c) {
    header_ok = table.header[c] == kRecordingColumns[c];
  }
  if (!header_ok) {
    throw InputError(header_where,
                     fmt::format("header: expected '{}', got '{}'",
                                 fmt::join(kRecordingColumns, ","), fmt::join(table.header, ",")));
  }
  Recording recording;
  recording.origin = origin;
  for (const std::string& comment : table.comments) {
    const std::size_t colon = comment.find(':');
    if (colon == std::string::npos) {
      recording.add_meta("", std::string(trim(comment)));
    } else {
      recording.add_meta(std::string(trim(std::string_view(comment).substr(0, colon))),
                         std::string(trim(std::string_view(comment).substr(colon + 1))));
    }
  }
  recording.time_s = std::move(table.columns[0]);
  recording.selection_m = std::move(table.columns[1]);
  recording.engagement_m = std::move(table.columns[2]);
  recording.force_selection_n = std::move(table.columns[3]);
  recording.force_engagement_n = std::move(table.columns[4]);
  recording.line_of_row = std::move(table.line_of_row);
  recording.check();
  return recording;
}

Recording read_recording(const std::string& path, const std::atomic<bool>* stop) {
  return parse_recording(read_text_file(path, kMaxRecordingBytes, "recording"), path, stop);
}

std::string format_recording(const Recording& recording) {
  recording.check();
  std::string out;
  out.reserve(64 * (recording.size() + 4));
  for (const auto& [key, value] : recording.metadata) {
    out += "# ";
    if (!key.empty()) {
      out += key;
      out += ": ";
    }
    out += value;
    out += '\n';
  }
  out += fmt::format("{}\n", fmt::join(kRecordingColumns, ","));
  for (std::size_t i = 0; i < recording.size(); ++i) {
    append_number(out, recording.time_s[i]);
    out += ',';
    append_number(out, recording.selection_m[i]);
    out += ',';
    append_number(out, recording.engagement_m[i]);
    out += ',';
    append_number(out, recording.force_selection_n[i]);
    out += ',';
    append_number(out, recording.force_engagement_n[i]);
    out += '\n';
  }
  return out;
}

void write_recording(const std::string& path, const Recording& recording) {
  write_file_atomically(path, format_recording(recording));
}

}  // namespace gearshift::io
