// Reading numeric CSV files: one header row, then rows of finite numbers,
// with optional leading comment lines starting with '#'. Used for recordings
// (io/recording.hpp), telemetry logs and any two columns `gearshift fit` is
// pointed at. Every problem is an InputError naming the file and line, e.g.
//   "rec.csv:17: column force_engagement_n: expected a finite number, got 'nan'"
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace gearshift::io {

struct CsvTable {
  std::string origin;                 // the file, for messages
  std::vector<std::string> comments;  // leading '#' lines, without the '#' and one space
  std::vector<std::string> header;
  std::vector<std::vector<double>> columns;  // columns[c][row]
  std::vector<std::size_t> line_of_row;      // 1-based file line of each row
  std::size_t header_line{0};

  std::size_t rows() const noexcept { return line_of_row.size(); }
  std::optional<std::size_t> find_column(std::string_view name) const noexcept;
  // The column called `name`; throws InputError(option, ...) listing the
  // columns there are when it does not exist.
  const std::vector<double>& column(std::string_view name, const std::string& option) const;
};

// Parses `text` (the contents of `origin`). Blank lines after the header are
// skipped; a row with a missing or extra field, an empty field or a value
// that is not a finite number is an error with its line. `stop` (may be null)
// is polled every few thousand lines; a stop throws gearshift::Stopped.
CsvTable parse_numeric_csv(std::string_view text, const std::string& origin,
                           const std::atomic<bool>* stop = nullptr);
// The whole file through io::read_input_file (a regular file of at most
// `max_bytes`, `kind` naming it in the size error); throws InputError(path,
// ...) if it cannot be read or is empty.
std::string read_text_file(const std::string& path, std::uintmax_t max_bytes,
                           std::string_view kind);
// Reads (at most kMaxRecordingBytes) and parses a file; a file that cannot be
// read or is empty is an error. `stop` as in parse_numeric_csv.
CsvTable read_numeric_csv(const std::string& path, const std::atomic<bool>* stop = nullptr);

// Writes `text` to `path` through <path>.partial and a rename, so a file that
// exists is complete. Throws InputError(path, ...) if it cannot.
void write_file_atomically(const std::string& path, std::string_view text);

}  // namespace gearshift::io
