#include "gearshift/io/csv_table.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

#include <fmt/format.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/stopped.hpp"
#include "gearshift/core/text.hpp"
#include "gearshift/io/input_file.hpp"
#include "gearshift/io/partial_file.hpp"

namespace gearshift::io {
namespace {

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields = split(line, ',');
  for (std::string_view& field : fields) {
    field = trim(field);
  }
  return fields;
}

std::string quoted(std::string_view s) {
  constexpr std::size_t kMaxShown = 24;
  if (s.size() > kMaxShown) {
    return fmt::format("'{}...'", s.substr(0, kMaxShown));
  }
  return fmt::format("'{}'", s);
}

}  // namespace

std::optional<std::size_t> CsvTable::find_column(std::string_view name) const noexcept {
  for (std::size_t c = 0; c < header.size(); ++c) {
    if (header[c] == name) {
      return c;
    }
  }
  return std::nullopt;
}

const std::vector<double>& CsvTable::column(std::string_view name,
                                            const std::string& option) const {
  if (const auto c = find_column(name)) {
    return columns[*c];
  }
  throw InputError(option, fmt::format("{} has no column '{}' (columns: {})", origin, name,
                                       fmt::join(header, ", ")));
}

CsvTable parse_numeric_csv(std::string_view text, const std::string& origin,
                           const std::atomic<bool>* stop) {
  // A 128 MiB file holds some 3 million lines: polled every few milliseconds.
  constexpr std::size_t kLinesPerStopPoll = 4096;
  CsvTable table;
  table.origin = origin;
  std::size_t line_number = 0;
  std::size_t pos = 0;
  bool have_header = false;
  while (pos < text.size()) {
    const std::size_t end = text.find('\n', pos);
    const bool terminated = end != std::string_view::npos;
    const std::string_view raw = text.substr(pos, terminated ? end - pos : std::string_view::npos);
    pos = terminated ? end + 1 : text.size();
    ++line_number;
    if (line_number % kLinesPerStopPoll == 0) {
      throw_if_stopped(stop);
    }
    const std::string where = fmt::format("{}:{}", origin, line_number);
    const std::string_view line = trim(raw);
    if (!have_header) {
      if (line.empty()) {
        continue;
      }
      if (line.front() == '#') {
        std::string_view comment = line.substr(1);
        if (!comment.empty() && comment.front() == ' ') {
          comment.remove_prefix(1);
        }
        table.comments.emplace_back(comment);
        continue;
      }
      for (const std::string_view name : split_fields(line)) {
        if (name.empty()) {
          throw InputError(where, "header: expected column names, got an empty one");
        }
        table.header.emplace_back(name);
      }
      for (std::size_t a = 0; a < table.header.size(); ++a) {
        for (std::size_t b = a + 1; b < table.header.size(); ++b) {
          if (table.header[a] == table.header[b]) {
            throw InputError(where,
                             fmt::format("header: column '{}' appears twice", table.header[a]));
          }
        }
      }
      table.columns.assign(table.header.size(), {});
      table.header_line = line_number;
      have_header = true;
      continue;
    }
    if (line.empty()) {
      continue;
    }
    if (line.front() == '#') {
      throw InputError(where, "expected a data row, got a comment (comments go before the header)");
    }
    const std::vector<std::string_view> fields = split_fields(line);
    if (fields.size() != table.header.size()) {
      throw InputError(where, fmt::format("expected {} fields ({}), got {}{}", table.header.size(),
                                          fmt::join(table.header, ","), fields.size(),
                                          terminated ? "" : " (truncated last line?)"));
    }
    for (std::size_t c = 0; c < fields.size(); ++c) {
      const std::string_view field = fields[c];
      double value = 0.0;
      const char* first = field.data();
      const char* last = field.data() + field.size();
      if (!field.empty() && *first == '+') {
        ++first;
      }
      const auto [ptr, ec] = std::from_chars(first, last, value);
      if (field.empty() || ec != std::errc{} || ptr != last || !std::isfinite(value)) {
        throw InputError(where, fmt::format("column {}: expected a finite number, got {}",
                                            table.header[c], quoted(field)));
      }
      table.columns[c].push_back(value);
    }
    table.line_of_row.push_back(line_number);
  }
  if (!have_header) {
    throw InputError(origin, "expected a header row, got an empty file");
  }
  return table;
}

std::string read_text_file(const std::string& path, std::uintmax_t max_bytes,
                           std::string_view kind) {
  std::string text = read_input_file(path, max_bytes, kind);
  if (text.empty()) {
    throw InputError(path, "expected a header row, got an empty file");
  }
  return text;
}

CsvTable read_numeric_csv(const std::string& path, const std::atomic<bool>* stop) {
  return parse_numeric_csv(read_text_file(path, kMaxRecordingBytes, "numeric CSV file"), path,
                           stop);
}

void write_file_atomically(const std::string& path, std::string_view text) {
  const std::string partial = path + ".partial";
  std::FILE* file = create_partial_file(partial);
  if (file == nullptr) {
    throw InputError(path, "cannot open the file for writing");
  }
  const bool written = std::fwrite(text.data(), 1, text.size(), file) == text.size();
  const bool closed = std::fclose(file) == 0;
  if (!written || !closed || std::rename(partial.c_str(), path.c_str()) != 0) {
    std::remove(partial.c_str());
    throw InputError(path, "write error");
  }
}

}  // namespace gearshift::io
