// Per-cycle timing statistics of the control thread, kept in fixed memory:
// every array is sized at compile time, record() never allocates, locks or
// throws, so the wall-clock driver can record every cycle from the control
// thread (ros2_control's controller manager publishes per-cycle execution
// and period statistics too).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "gearshift/control/clock.hpp"

namespace gearshift::control {

// A histogram of durations with kBinCount equal bins from 0, one overflow
// bin beyond them, and the exact count, minimum, maximum and mean.
// Percentiles are read from the bins: percentile_ns(q) is the upper edge of
// the bin that holds the sample of rank ceil(q * count), so at least a share
// q of the samples is at or below it (never above the exact maximum). With
// 1 us bins this is the resolution of cyclictest's histogram.
class LatencyHistogram {
 public:
  static constexpr std::size_t kBinCount = 5000;

  // bin_width_ns < 1 is taken as 1 ns.
  explicit LatencyHistogram(Nanoseconds bin_width_ns = 1000) noexcept;

  // Negative values (a clock that stepped back) count in the first bin; the
  // minimum and the mean keep them as they are.
  void record(Nanoseconds value_ns) noexcept;
  void clear() noexcept;

  Nanoseconds bin_width_ns() const noexcept { return bin_width_ns_; }
  // Values at or beyond this land in the overflow bin.
  Nanoseconds range_ns() const noexcept {
    return bin_width_ns_ * static_cast<Nanoseconds>(kBinCount);
  }
  std::uint64_t count() const noexcept { return count_; }
  std::uint64_t bin(std::size_t index) const noexcept {
    return index < kBinCount ? bins_[index] : 0;
  }
  std::uint64_t overflow_count() const noexcept { return overflow_; }
  // 0 while empty.
  Nanoseconds min_ns() const noexcept { return count_ > 0 ? min_ : 0; }
  Nanoseconds max_ns() const noexcept { return count_ > 0 ? max_ : 0; }
  // The value recorded last (0 while empty): the live dashboard's figure.
  Nanoseconds last_ns() const noexcept { return count_ > 0 ? last_ : 0; }
  double mean_ns() const noexcept;
  // q in [0, 1] (clamped); 0 while empty. Samples in the overflow bin are
  // only known by the exact maximum, which is returned for them.
  Nanoseconds percentile_ns(double q) const noexcept;

 private:
  Nanoseconds bin_width_ns_;
  std::array<std::uint64_t, kBinCount> bins_{};
  std::uint64_t overflow_{0};
  std::uint64_t count_{0};
  Nanoseconds min_{0};
  Nanoseconds max_{0};
  Nanoseconds last_{0};
  double sum_ns_{0.0};  // double: no overflow for any realistic run
};

// What one histogram says, in microseconds, for reports and JSON.
struct HistogramSummary {
  std::uint64_t count{0};
  double min_us{0.0};
  double mean_us{0.0};
  double p50_us{0.0};
  double p99_us{0.0};
  double p999_us{0.0};
  double max_us{0.0};
  std::uint64_t overflow{0};  // samples beyond the histogram's range
};

HistogramSummary summarize(const LatencyHistogram& histogram) noexcept;

// Timing of a wall-clock run (control/drivers.hpp), recorded every cycle.
struct CycleTiming {
  // Bins: wake-up latency 1 us (as cyclictest, range 5 ms); tick duration
  // 100 ns or a ten-thousandth of the period; period 1 us or a thousandth
  // of the period, so the range is at least 5 periods.
  explicit CycleTiming(Nanoseconds period_ns = 1'000'000) noexcept;

  // Actual wake-up minus the deadline slept to (not recorded for the first
  // cycle, which does not sleep).
  LatencyHistogram wakeup_latency;
  // From the wake-up to the end of the cycle's work (the tick and the
  // after-cycle hook).
  LatencyHistogram tick_duration;
  // Start of one cycle to the start of the next.
  LatencyHistogram period;
  std::uint64_t overruns{0};             // cycles that ended after the next deadline
  std::uint64_t missed_deadlines{0};     // deadlines skipped because of overruns
  std::uint64_t longest_overrun_run{0};  // most overruns in a row
  // Stalls: a command held longer than the driver's stall limit (drivers.hpp).
  std::uint64_t stalls{0};
  Nanoseconds longest_stall_ns{0};         // the longest command hold that was a stall
  Nanoseconds first_stall_detected_ns{0};  // clock time the first one was seen (0: none)

  void clear() noexcept;
};

struct CycleTimingSummary {
  HistogramSummary wakeup_latency{};
  HistogramSummary tick_duration{};
  HistogramSummary period{};
  std::uint64_t overruns{0};
  std::uint64_t missed_deadlines{0};
  std::uint64_t longest_overrun_run{0};
  std::uint64_t stalls{0};
  double longest_stall_s{0.0};
  Nanoseconds first_stall_detected_ns{0};
};

CycleTimingSummary summarize(const CycleTiming& timing) noexcept;

}  // namespace gearshift::control
