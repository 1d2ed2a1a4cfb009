// Frozen position feedback: the drive's position actual (0x6064) has not
// changed by a single count over a window while its velocity actual
// (0x606C, measured by the drive from its own feedback path) integrated over
// the same window amounts to several counts. A stuck encoder interface, a
// frozen process-data buffer or a drive that stopped updating its position
// looks like this; the control loop then latches FeedbackFrozen.
//
// The figures (assumptions, reasoned):
//  - window: 10 ms and at least 8 cycles (40 cycles at 4 kHz, 10 at 1 kHz,
//    8 = 32 ms at 250 Hz), long enough that the drive's velocity filter
//    has settled and short against the 10 ms communication timeout of the
//    control loop;
//  - several counts: |sum of v dt| >= 16 counts. The signed integral of a
//    velocity the drive derives from its position equals the position
//    change the window saw, up to its filter's transients and quantization
//    (a count or two); a lever at rest, its position constant, integrates
//    to about zero however noisy the velocity is, so 16 counts leaves a
//    margin of 8 against that. With 2^20 counts per motor turn and a 10:1
//    transmission, 16 counts in 10 ms is 0.001 rad/s at the joint: any
//    motion a hand makes trips it within the window.
// Real-time safe: noexcept, no allocation, bounded work (the window).
#pragma once

#include <array>
#include <cstdint>

namespace gearshift::ethercat_device {

struct FeedbackFreezeSettings {
  double window_s{0.010};
  int min_window_cycles{8};
  double min_integrated_counts{16.0};
};

class FeedbackFreezeDetector {
 public:
  static constexpr int kMaxWindowCycles = 64;

  FeedbackFreezeDetector() noexcept = default;
  // The window in cycles: ceil(window_s / period_s), at least
  // min_window_cycles, at most kMaxWindowCycles.
  FeedbackFreezeDetector(const FeedbackFreezeSettings& settings, double period_s) noexcept;

  // One fresh sample: the position count and the drive's velocity in
  // counts per second. True while the position is frozen.
  bool update(std::int32_t position_counts, double velocity_counts_per_s) noexcept;
  void reset() noexcept;

  bool frozen() const noexcept { return frozen_; }
  int window_cycles() const noexcept { return window_; }
  // The velocity integrated over the last window, in counts (signed).
  double integrated_counts() const noexcept;

 private:
  double period_s_{0.001};
  double threshold_counts_{16.0};
  int window_{8};
  std::array<double, kMaxWindowCycles> displacement_counts_{};  // v dt per sample, a ring
  int next_{0};
  int samples_{0};
  int unchanged_{0};  // samples in a row with the same position as the one before
  bool have_position_{false};
  std::int32_t last_position_{0};
  bool frozen_{false};
};

}  // namespace gearshift::ethercat_device
