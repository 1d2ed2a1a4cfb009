#include "gearshift/control/timing_stats.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace gearshift::control {
namespace {

// The exact value a percentile must cover: the sample of rank ceil(q * n).
Nanoseconds exact_percentile(std::vector<Nanoseconds> samples, double q) {
  std::sort(samples.begin(), samples.end());
  const auto rank = static_cast<std::size_t>(
      std::max(1.0, std::ceil(q * static_cast<double>(samples.size()) - 1e-9)));
  return samples[rank - 1];
}

TEST(LatencyHistogram, PercentilesOfAKnownDistributionBoundTheRankedSampleWithinOneBin) {
  // Exponential latencies with a 20 us mean, offset by 5 us: the shape of a
  // wake-up latency (a floor and a long tail).
  std::mt19937_64 rng(42);
  std::exponential_distribution<double> tail(1.0 / 20'000.0);
  LatencyHistogram histogram(1000);
  std::vector<Nanoseconds> samples;
  for (int i = 0; i < 200'000; ++i) {
    const auto value = static_cast<Nanoseconds>(5'000.0 + tail(rng));
    samples.push_back(value);
    histogram.record(value);
  }
  ASSERT_EQ(histogram.overflow_count(), 0U);
  for (const double q : {0.5, 0.9, 0.99, 0.999}) {
    const Nanoseconds exact = exact_percentile(samples, q);
    const Nanoseconds binned = histogram.percentile_ns(q);
    EXPECT_GE(binned, exact) << "q=" << q;
    EXPECT_LT(binned, exact + histogram.bin_width_ns()) << "q=" << q;
  }
  // The exponential's median is mean * ln 2 beyond the floor: within one bin
  // (the upper edge) and the sampling noise (about 50 ns for 200 000 samples).
  EXPECT_NEAR(static_cast<double>(histogram.percentile_ns(0.5)), 5'000.0 + 20'000.0 * std::log(2.0),
              1'200.0);
}

TEST(LatencyHistogram, UniformSamplesLandOneInEachBin) {
  LatencyHistogram histogram(1000);
  for (Nanoseconds us = 0; us < 1000; ++us) {
    histogram.record(us * 1000 + 500);  // the middle of bin `us`
  }
  for (std::size_t bin = 0; bin < 1000; ++bin) {
    EXPECT_EQ(histogram.bin(bin), 1U) << bin;
  }
  EXPECT_EQ(histogram.bin(1000), 0U);
  // Rank 500 is the sample at 499.5 us: its bin ends at 500 us.
  EXPECT_EQ(histogram.percentile_ns(0.5), 500'000);
  // Rank 999 (not 1000: 0.999 * 1000 is not exact in binary).
  EXPECT_EQ(histogram.percentile_ns(0.999), 999'000);
  // The top percentile is the exact maximum, not the bin's edge.
  EXPECT_EQ(histogram.percentile_ns(1.0), 999'500);
}

TEST(LatencyHistogram, ValuesBeyondTheRangeCountInTheOverflowBinAndKeepTheExactMaximum) {
  LatencyHistogram histogram(1000);
  const Nanoseconds range = histogram.range_ns();
  for (int i = 0; i < 98; ++i) {
    histogram.record(10'000);
  }
  histogram.record(range);              // the first value past the last bin
  histogram.record(range * 3 + 1'234);  // far beyond
  EXPECT_EQ(histogram.count(), 100U);
  EXPECT_EQ(histogram.overflow_count(), 2U);
  EXPECT_EQ(histogram.bin(LatencyHistogram::kBinCount - 1), 0U);
  EXPECT_EQ(histogram.max_ns(), range * 3 + 1'234);
  // The 99th sample is in the overflow bin: only the maximum is known for it.
  EXPECT_EQ(histogram.percentile_ns(0.99), range * 3 + 1'234);
  EXPECT_EQ(histogram.percentile_ns(0.98), 11'000);
}

TEST(LatencyHistogram, MinimumMaximumAndMeanAreExactNotBinned) {
  LatencyHistogram histogram(1000);
  histogram.record(1'234'567);
  histogram.record(3'001);
  histogram.record(999);
  EXPECT_EQ(histogram.min_ns(), 999);
  EXPECT_EQ(histogram.max_ns(), 1'234'567);
  EXPECT_DOUBLE_EQ(histogram.mean_ns(), (1'234'567.0 + 3'001.0 + 999.0) / 3.0);
  EXPECT_EQ(histogram.count(), 3U);
}

TEST(LatencyHistogram, AnEmptyHistogramReportsZeros) {
  const LatencyHistogram histogram;
  EXPECT_EQ(histogram.count(), 0U);
  EXPECT_EQ(histogram.percentile_ns(0.99), 0);
  EXPECT_EQ(histogram.max_ns(), 0);
  EXPECT_EQ(histogram.mean_ns(), 0.0);
  const HistogramSummary s = summarize(histogram);
  EXPECT_EQ(s.count, 0U);
  EXPECT_EQ(s.p999_us, 0.0);
}

TEST(LatencyHistogram, NegativeValuesCountInTheFirstBinAndKeepTheirSign) {
  LatencyHistogram histogram(1000);
  histogram.record(-2'000);
  histogram.record(4'000);
  EXPECT_EQ(histogram.bin(0), 1U);
  EXPECT_EQ(histogram.min_ns(), -2'000);
  EXPECT_DOUBLE_EQ(histogram.mean_ns(), 1'000.0);
}

TEST(LatencyHistogram, ClearForgetsEverySample) {
  LatencyHistogram histogram(100);
  histogram.record(50);
  histogram.record(histogram.range_ns() * 2);
  histogram.clear();
  EXPECT_EQ(histogram.count(), 0U);
  EXPECT_EQ(histogram.overflow_count(), 0U);
  EXPECT_EQ(histogram.bin(0), 0U);
  histogram.record(250);
  EXPECT_EQ(histogram.min_ns(), 250);
  EXPECT_EQ(histogram.max_ns(), 250);
}

TEST(LatencyHistogram, RecordIsNoexceptAndTheHistogramHasFixedSize) {
  LatencyHistogram histogram;
  static_assert(noexcept(histogram.record(0)));
  // Everything lives in the object: nothing to allocate when recording.
  static_assert(sizeof(LatencyHistogram) >= LatencyHistogram::kBinCount * sizeof(std::uint64_t));
  SUCCEED();
}

TEST(LatencyHistogram, SummaryIsInMicroseconds) {
  LatencyHistogram histogram(1000);
  for (int i = 0; i < 1000; ++i) {
    histogram.record(42'500);
  }
  const HistogramSummary s = summarize(histogram);
  EXPECT_EQ(s.count, 1000U);
  EXPECT_DOUBLE_EQ(s.max_us, 42.5);
  EXPECT_DOUBLE_EQ(s.min_us, 42.5);
  EXPECT_DOUBLE_EQ(s.mean_us, 42.5);
  EXPECT_DOUBLE_EQ(s.p50_us, 42.5);  // capped at the exact maximum
}

TEST(CycleTiming, HistogramRangesFollowThePeriod) {
  for (const Nanoseconds period :
       {Nanoseconds{125'000}, Nanoseconds{1'000'000}, Nanoseconds{10'000'000}}) {
    const CycleTiming timing(period);
    EXPECT_GE(timing.period.range_ns(), 5 * period) << period;
    EXPECT_EQ(timing.wakeup_latency.bin_width_ns(), 1000) << period;
    EXPECT_LE(timing.tick_duration.bin_width_ns(), std::max<Nanoseconds>(100, period / 1000))
        << period;
  }
}

}  // namespace
}  // namespace gearshift::control
