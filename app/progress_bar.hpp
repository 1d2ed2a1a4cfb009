// A one-line progress bar on stderr for the long commands (extract, record,
// validate with --progress, or whenever stderr is a terminal), redrawn in
// place; the line ends when the bar goes away, so that what follows on
// stderr (a warning, the line of a stop) starts on a line of its own.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <string>
#include <string_view>

#include <unistd.h>

namespace gearshift::app {

class ProgressBar {
 public:
  // Draws when `requested` or stderr is a terminal.
  explicit ProgressBar(bool requested) : enabled_(requested || isatty(fileno(stderr)) != 0) {}
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;
  ~ProgressBar() { finish(); }

  void update(double fraction, std::string_view stage) {
    if (!enabled_) {
      return;
    }
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(std::lround(std::clamp(fraction, 0.0, 1.0) * kWidth));
    std::string label(stage.substr(0, 40));
    std::fprintf(stderr, "\r[%s%s] %3d%% %-40s",
                 std::string(static_cast<std::size_t>(filled), '#').c_str(),
                 std::string(static_cast<std::size_t>(kWidth - filled), '.').c_str(),
                 static_cast<int>(std::lround(fraction * 100.0)), label.c_str());
    std::fflush(stderr);
    drawn_ = true;
  }
  void finish() {
    if (drawn_) {
      std::fputc('\n', stderr);
      drawn_ = false;
    }
  }

 private:
  bool enabled_;
  bool drawn_{false};
};

}  // namespace gearshift::app
