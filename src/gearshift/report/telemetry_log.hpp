// Reading a telemetry log (the CSV `gearshift simulate --log` writes, one row
// per control cycle; docs/telemetry.md) for the report, and turning it into
// an io::Recording (time, knob position, the operator's force on the knob
// from the load cell) so that the recording tools (segmentation, the
// shift-quality metrics) apply to it unchanged. Off-line (allocates).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "gearshift/io/recording.hpp"

namespace gearshift::report {

struct TelemetryLog {
  std::string origin;  // the file, for messages
  // '#' lines before the header (the logger's provenance, or another tool's):
  // "key: value" pairs, lines without a colon with an empty key.
  std::vector<std::pair<std::string, std::string>> metadata;
  std::vector<double> time_s;
  std::vector<double> selection_m;
  std::vector<double> engagement_m;
  std::vector<double> commanded_force_selection_n;
  std::vector<double> commanded_force_engagement_n;
  std::vector<double> sensor_force_selection_n;  // the operator's force on the knob
  std::vector<double> sensor_force_engagement_n;
  std::vector<double> ramp_scale;
  std::vector<int> fault;  // control::FaultCause as its number
  std::vector<std::uint32_t> flags;
  std::vector<std::size_t> line_of_row;  // 1-based file line of each row

  std::size_t size() const noexcept { return time_s.size(); }
  std::optional<std::string> meta(std::string_view key) const;
};

// Throws InputError("<file>:<line>", ...) for a header that is not the
// telemetry header (naming the first column that differs), a missing or
// non-numeric field, a fault that is not a FaultCause number, flags that are
// not an 8-bit integer, time not strictly increasing, or fewer than two rows.
// `stop` (may be null) is polled while the text is parsed; a stop throws
// gearshift::Stopped.
TelemetryLog parse_telemetry_log(std::string_view text, const std::string& origin,
                                 const std::atomic<bool>* stop = nullptr);
TelemetryLog read_telemetry_log(const std::string& path, const std::atomic<bool>* stop = nullptr);

// The log as a recording: time, measured knob position and the load cell's
// force (the operator's on the knob), metadata copied, lines kept.
io::Recording to_recording(const TelemetryLog& log);

}  // namespace gearshift::report
