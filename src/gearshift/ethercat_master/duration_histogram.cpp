#include "gearshift/ethercat_master/duration_histogram.hpp"

#include <algorithm>
#include <cmath>

namespace gearshift::ethercat::master {

void DurationHistogram::record(std::int64_t duration_ns) noexcept {
  if (count_ == 0) {
    min_ = duration_ns;
    max_ = duration_ns;
  } else {
    min_ = std::min(min_, duration_ns);
    max_ = std::max(max_, duration_ns);
  }
  ++count_;
  const std::int64_t bin = std::max<std::int64_t>(duration_ns, 0) / bin_ns_;
  if (bin >= static_cast<std::int64_t>(kBinCount)) {
    ++beyond_;
  } else if (bins_[static_cast<std::size_t>(bin)] < UINT32_MAX) {
    ++bins_[static_cast<std::size_t>(bin)];
  }
}

void DurationHistogram::clear() noexcept {
  bins_.fill(0);
  beyond_ = 0;
  count_ = 0;
  min_ = 0;
  max_ = 0;
}

std::int64_t DurationHistogram::percentile_ns(double q) const noexcept {
  if (count_ == 0) {
    return 0;
  }
  const double share = std::clamp(q, 0.0, 1.0);
  const auto rank = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::ceil(share * static_cast<double>(count_))));
  std::uint64_t seen = 0;
  for (std::size_t i = 0; i < kBinCount; ++i) {
    seen += bins_[i];
    if (seen >= rank) {
      return std::min(static_cast<std::int64_t>(i + 1) * bin_ns_, max_);
    }
  }
  return max_;
}

}  // namespace gearshift::ethercat::master
