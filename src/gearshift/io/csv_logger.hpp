// The logger thread: drains the telemetry ring and writes CSV. The file is
// written as <path>.partial and renamed to <path> when the logger stops, so a
// log that exists is complete; stop() drains everything first, so a Ctrl-C
// loses no sample that left the tick. Numbers are printed in shortest
// round-trip form (std::to_chars), so equal runs give byte-identical files.
// Before the header come the log's provenance lines, "# key: value"
// (docs/telemetry.md): what made the log, which `gearshift report` reads.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "gearshift/control/telemetry.hpp"

namespace gearshift::io {

// "key: value" pairs, in order; a control character (a line break, a tab) in
// a key or a value is written as a space.
using LogMetadata = std::vector<std::pair<std::string, std::string>>;

class CsvTelemetryLogger {
 public:
  // Opens <path>.partial and writes `metadata` as "# key: value" lines, then
  // the header; throws InputError("--log", ...) if it cannot open the file.
  // on_sample, if set, sees every sample on the logger thread (statistics).
  CsvTelemetryLogger(const std::string& path, control::TelemetryRing& ring,
                     const LogMetadata& metadata = {},
                     std::function<void(const control::TelemetrySample&)> on_sample = {});
  ~CsvTelemetryLogger();
  CsvTelemetryLogger(const CsvTelemetryLogger&) = delete;
  CsvTelemetryLogger& operator=(const CsvTelemetryLogger&) = delete;

  // Drain, flush, close and rename. Idempotent. Returns false on an I/O error.
  bool stop();
  // Stop without publishing: the run it logged did not finish, so the
  // partial file is removed and an earlier log at the path is left as it
  // was. After stop() it does nothing.
  void discard();
  std::uint64_t samples_written() const noexcept { return written_.load(); }
  const std::string& path() const noexcept { return path_; }

  static const char* header() noexcept;
  // Formats one row (without newline) into `out`; exposed for tests.
  static void format_row(const control::TelemetrySample& sample, std::string& out);

 private:
  void run();
  // Pops and writes everything in the ring; false if it was empty.
  bool drain_once();

  std::string path_;
  std::string partial_path_;
  control::TelemetryRing& ring_;
  std::function<void(const control::TelemetrySample&)> on_sample_;
  std::FILE* file_{nullptr};
  std::vector<char> file_buffer_;  // the stream's buffer (setvbuf); outlives file_
  std::string row_;                // reused for every row: no allocation per row
  std::atomic<bool> stop_requested_{false};
  std::atomic<std::uint64_t> written_{0};
  bool io_error_{false};  // logger thread until joined, then stop()
  bool stopped_{false};
  bool stop_succeeded_{false};
  bool discarding_{false};
  std::thread thread_;  // last: started once everything above is initialized
};

}  // namespace gearshift::io
