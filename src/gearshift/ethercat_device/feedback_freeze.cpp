#include "gearshift/ethercat_device/feedback_freeze.hpp"

#include <algorithm>
#include <cmath>

namespace gearshift::ethercat_device {

FeedbackFreezeDetector::FeedbackFreezeDetector(const FeedbackFreezeSettings& settings,
                                               double period_s) noexcept
    : period_s_(period_s), threshold_counts_(settings.min_integrated_counts) {
  const double cycles = period_s > 0.0 ? std::ceil(settings.window_s / period_s - 1e-9) : 0.0;
  const int wanted = std::isfinite(cycles) && cycles < kMaxWindowCycles ? static_cast<int>(cycles)
                                                                        : kMaxWindowCycles;
  window_ = std::clamp(std::max(wanted, settings.min_window_cycles), 1, kMaxWindowCycles);
}

void FeedbackFreezeDetector::reset() noexcept {
  displacement_counts_.fill(0.0);
  next_ = 0;
  samples_ = 0;
  unchanged_ = 0;
  have_position_ = false;
  frozen_ = false;
}

double FeedbackFreezeDetector::integrated_counts() const noexcept {
  double sum = 0.0;
  const int n = std::min(samples_, window_);
  for (int i = 0; i < n; ++i) {
    sum += displacement_counts_[static_cast<std::size_t>((next_ - 1 - i + window_) % window_)];
  }
  return sum;
}

bool FeedbackFreezeDetector::update(std::int32_t position_counts,
                                    double velocity_counts_per_s) noexcept {
  // A non-finite velocity says nothing about motion.
  const double step =
      std::isfinite(velocity_counts_per_s) ? velocity_counts_per_s * period_s_ : 0.0;
  displacement_counts_[static_cast<std::size_t>(next_)] = step;
  next_ = (next_ + 1) % window_;
  samples_ = std::min(samples_ + 1, window_);
  if (have_position_ && position_counts == last_position_) {
    unchanged_ = std::min(unchanged_ + 1, window_);
  } else {
    unchanged_ = 0;
  }
  have_position_ = true;
  last_position_ = position_counts;
  frozen_ = unchanged_ >= window_ && std::abs(integrated_counts()) >= threshold_counts_;
  return frozen_;
}

}  // namespace gearshift::ethercat_device
