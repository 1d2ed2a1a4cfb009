#include "gearshift/control/timing_stats.hpp"

#include <algorithm>
#include <cmath>

namespace gearshift::control {
namespace {

constexpr double kNanosPerMicro = 1000.0;

// Tick-duration and period bins follow the period so a slow loop keeps its
// period inside the histogram's range.
constexpr Nanoseconds kTickBinNs = 100;
constexpr Nanoseconds kPeriodBinNs = 1000;
constexpr Nanoseconds kTickBinsPerPeriod = 10'000;
constexpr Nanoseconds kPeriodBinsPerPeriod = 1000;

}  // namespace

LatencyHistogram::LatencyHistogram(Nanoseconds bin_width_ns) noexcept
    : bin_width_ns_(std::max<Nanoseconds>(bin_width_ns, 1)) {}

void LatencyHistogram::record(Nanoseconds value_ns) noexcept {
  if (count_ == 0) {
    min_ = value_ns;
    max_ = value_ns;
  } else {
    min_ = std::min(min_, value_ns);
    max_ = std::max(max_, value_ns);
  }
  ++count_;
  last_ = value_ns;
  sum_ns_ += static_cast<double>(value_ns);
  const Nanoseconds index = std::max<Nanoseconds>(value_ns, 0) / bin_width_ns_;
  if (index < static_cast<Nanoseconds>(kBinCount)) {
    ++bins_[static_cast<std::size_t>(index)];
  } else {
    ++overflow_;
  }
}

void LatencyHistogram::clear() noexcept {
  bins_.fill(0);
  overflow_ = 0;
  count_ = 0;
  min_ = 0;
  max_ = 0;
  sum_ns_ = 0.0;
}

double LatencyHistogram::mean_ns() const noexcept {
  return count_ > 0 ? sum_ns_ / static_cast<double>(count_) : 0.0;
}

Nanoseconds LatencyHistogram::percentile_ns(double q) const noexcept {
  if (count_ == 0) {
    return 0;
  }
  const double share = std::isfinite(q) ? std::clamp(q, 0.0, 1.0) : 1.0;
  // Rank of the sample (1-based) that the percentile must cover; the slack
  // keeps 0.999 * 1000 (not exact in binary) at rank 999.
  constexpr double kRankSlack = 1e-9;
  const auto rank = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::ceil(share * static_cast<double>(count_) - kRankSlack)));
  std::uint64_t cumulative = 0;
  for (std::size_t i = 0; i < kBinCount; ++i) {
    cumulative += bins_[i];
    if (cumulative >= rank) {
      const Nanoseconds upper_edge = static_cast<Nanoseconds>(i + 1) * bin_width_ns_;
      return std::min(upper_edge, max_);
    }
  }
  return max_;  // the rank is in the overflow bin
}

HistogramSummary summarize(const LatencyHistogram& histogram) noexcept {
  HistogramSummary s{};
  s.count = histogram.count();
  s.min_us = static_cast<double>(histogram.min_ns()) / kNanosPerMicro;
  s.mean_us = histogram.mean_ns() / kNanosPerMicro;
  s.p50_us = static_cast<double>(histogram.percentile_ns(0.50)) / kNanosPerMicro;
  s.p99_us = static_cast<double>(histogram.percentile_ns(0.99)) / kNanosPerMicro;
  s.p999_us = static_cast<double>(histogram.percentile_ns(0.999)) / kNanosPerMicro;
  s.max_us = static_cast<double>(histogram.max_ns()) / kNanosPerMicro;
  s.overflow = histogram.overflow_count();
  return s;
}

CycleTiming::CycleTiming(Nanoseconds period_ns) noexcept
    : wakeup_latency(1000),
      tick_duration(std::max(kTickBinNs, period_ns / kTickBinsPerPeriod)),
      period(std::max(kPeriodBinNs, period_ns / kPeriodBinsPerPeriod)) {}

void CycleTiming::clear() noexcept {
  wakeup_latency.clear();
  tick_duration.clear();
  period.clear();
  overruns = 0;
  missed_deadlines = 0;
  longest_overrun_run = 0;
  stalls = 0;
  longest_stall_ns = 0;
  first_stall_detected_ns = 0;
}

CycleTimingSummary summarize(const CycleTiming& timing) noexcept {
  CycleTimingSummary s{};
  s.wakeup_latency = summarize(timing.wakeup_latency);
  s.tick_duration = summarize(timing.tick_duration);
  s.period = summarize(timing.period);
  s.overruns = timing.overruns;
  s.missed_deadlines = timing.missed_deadlines;
  s.longest_overrun_run = timing.longest_overrun_run;
  s.stalls = timing.stalls;
  s.longest_stall_s = static_cast<double>(timing.longest_stall_ns) * 1e-9;
  s.first_stall_detected_ns = timing.first_stall_detected_ns;
  return s;
}

}  // namespace gearshift::control
