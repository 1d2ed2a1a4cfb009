// Recordings of a real (or simulated) gearshift: the fixed CSV format other
// tools write (docs/recording-format.md):
//
//   # gearbox: C635                      <- optional '#' metadata lines
//   time_s,selection_m,engagement_m,force_selection_n,force_engagement_n
//   0.000,0.0,0.0,0.1,-0.2
//
// Positions are knob displacements from the neutral rest point (selection
// positive toward the higher gears' planes, engagement positive toward the
// odd gears); forces are the operator's on the knob along each axis. Any
// sample rate; time strictly increasing; several repetitions and gears per
// file.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace gearshift::io {

inline constexpr std::array<std::string_view, 5> kRecordingColumns{
    "time_s", "selection_m", "engagement_m", "force_selection_n", "force_engagement_n"};

struct Recording {
  std::string origin;  // the file, for messages
  // Metadata from '#' lines: "key: value" pairs in file order; lines without
  // a colon are kept with an empty key.
  std::vector<std::pair<std::string, std::string>> metadata;
  std::vector<double> time_s;
  std::vector<double> selection_m;
  std::vector<double> engagement_m;
  std::vector<double> force_selection_n;
  std::vector<double> force_engagement_n;
  std::vector<std::size_t> line_of_row;  // 1-based file line of each sample (empty if built)

  std::size_t size() const noexcept { return time_s.size(); }
  // The first metadata value with this key.
  std::optional<std::string> meta(std::string_view key) const;
  void add_meta(std::string key, std::string value) {
    metadata.emplace_back(std::move(key), std::move(value));
  }
  void push_back(double t, double selection, double engagement, double f_selection,
                 double f_engagement);
  // Throws InputError unless the columns have equal length and time is
  // strictly increasing (for recordings built in memory).
  void check() const;
};

// Throws InputError "<file>:<line>: ..." for a wrong header, a missing or
// non-numeric field, a non-finite value, time not strictly increasing, a
// truncated row, or fewer than two samples. `stop` (may be null) is polled
// while the text is parsed; a stop throws gearshift::Stopped.
Recording parse_recording(std::string_view text, const std::string& origin,
                          const std::atomic<bool>* stop = nullptr);
Recording read_recording(const std::string& path, const std::atomic<bool>* stop = nullptr);

std::string format_recording(const Recording& recording);
// Written through <path>.partial and a rename: a file that exists is complete.
void write_recording(const std::string& path, const Recording& recording);

}  // namespace gearshift::io
