// A fixed-memory histogram of durations (round trips, wake-up latencies):
// equal bins from 0, one bin for everything beyond, the exact count, minimum
// and maximum. record() never allocates, locks or throws, so the cycle
// records every frame. Percentiles come from the bins: the upper edge of the
// bin holding the sample of rank ceil(q * count), never above the exact
// maximum.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace gearshift::ethercat::master {

class DurationHistogram {
 public:
  static constexpr std::size_t kBinCount = 4000;

  // With the default 500 ns bins the bins reach 2 ms; beyond, only the
  // maximum is exact.
  explicit DurationHistogram(std::int64_t bin_ns = 500) noexcept
      : bin_ns_(bin_ns < 1 ? 1 : bin_ns) {}

  void record(std::int64_t duration_ns) noexcept;
  void clear() noexcept;

  std::uint64_t count() const noexcept { return count_; }
  std::int64_t min_ns() const noexcept { return count_ == 0 ? 0 : min_; }
  std::int64_t max_ns() const noexcept { return count_ == 0 ? 0 : max_; }
  std::uint64_t beyond_range() const noexcept { return beyond_; }
  std::int64_t bin_ns() const noexcept { return bin_ns_; }
  // q in [0, 1]; 0 while empty.
  std::int64_t percentile_ns(double q) const noexcept;

 private:
  std::int64_t bin_ns_;
  std::array<std::uint32_t, kBinCount> bins_{};
  std::uint64_t beyond_ = 0;
  std::uint64_t count_ = 0;
  std::int64_t min_ = 0;
  std::int64_t max_ = 0;
};

}  // namespace gearshift::ethercat::master
