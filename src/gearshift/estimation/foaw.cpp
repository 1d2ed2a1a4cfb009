#include "gearshift/estimation/foaw.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace gearshift::estimation {

FoawEstimator::FoawEstimator(const FoawConfig& config) : config_(config) {
  if (config.max_window < 1 || config.max_window > kFoawMaxWindow) {
    throw std::invalid_argument("FOAW: max_window must be 1.." + std::to_string(kFoawMaxWindow));
  }
  if (config.min_window < 1 || config.min_window > config.max_window) {
    throw std::invalid_argument("FOAW: min_window must be 1..max_window");
  }
  if (!(config.noise_bound > 0.0) || !std::isfinite(config.noise_bound)) {
    throw std::invalid_argument("FOAW: noise_bound must be positive and finite");
  }
}

void FoawEstimator::reset(double position) noexcept {
  head_ = 0;
  count_ = 0;
  last_window_ = 0;
  last_velocity_ = 0.0;
  if (std::isfinite(position)) {
    positions_[0] = position;
    periods_s_[0] = 0.0;
    count_ = 1;
  }
}

double FoawEstimator::update(double position, double dt_s) noexcept {
  if (!std::isfinite(position) || !(dt_s > 0.0) || !std::isfinite(dt_s)) {
    return last_velocity_;
  }
  if (count_ == 0) {  // first sample ever: nothing to differentiate against
    positions_[0] = position;
    periods_s_[0] = 0.0;
    head_ = 0;
    count_ = 1;
    last_window_ = 0;
    last_velocity_ = 0.0;
    return 0.0;
  }
  head_ = (head_ + 1) % kBufferSize;
  positions_[head_] = position;
  periods_s_[head_] = dt_s;
  count_ = std::min(count_ + 1, kBufferSize);

  // Relative coordinates keep the sums well conditioned however far the lever
  // has travelled since reset.
  const std::size_t available = std::min(config_.max_window, count_ - 1);
  std::array<double, kBufferSize> offsets{};
  std::array<double, kBufferSize> times{};
  std::size_t index = head_;
  double time = 0.0;
  for (std::size_t i = 0; i <= available; ++i) {
    offsets[i] = positions_[index] - position;
    times[i] = time;
    time -= periods_s_[index];
    index = (index + kBufferSize - 1) % kBufferSize;
  }

  const Fit fit =
      config_.fit == FoawFit::EndFit
          ? end_fit(offsets, times, available)
          : least_squares_fit(offsets, times, available, config_.fit == FoawFit::AnchoredFit);
  last_window_ = fit.window;
  last_velocity_ = fit.velocity;
  return fit.velocity;
}

FoawEstimator::Fit FoawEstimator::end_fit(const std::array<double, kBufferSize>& offsets,
                                          const std::array<double, kBufferSize>& times,
                                          std::size_t available) const noexcept {
  const double band = band_limit();
  Fit accepted{offsets[1] / times[1], 1};  // n = 1: backward difference, no inner samples
  for (std::size_t n = 2; n <= available; ++n) {
    // Line through the newest sample (origin) and sample k-n.
    const double slope = offsets[n] / times[n];
    if (n > config_.min_window) {
      bool inside = true;
      for (std::size_t i = 1; i < n && inside; ++i) {
        inside = std::abs(offsets[i] - slope * times[i]) <= band;
      }
      if (!inside) {
        break;
      }
    }
    accepted = Fit{slope, n};
  }
  return accepted;
}

FoawEstimator::Fit FoawEstimator::least_squares_fit(const std::array<double, kBufferSize>& offsets,
                                                    const std::array<double, kBufferSize>& times,
                                                    std::size_t available,
                                                    bool anchored) const noexcept {
  const double band = band_limit();
  // Running sums over samples 0..n (sample 0 is the origin and adds nothing
  // but its count).
  double sum_t = times[1];
  double sum_y = offsets[1];
  double sum_tt = times[1] * times[1];
  double sum_ty = times[1] * offsets[1];
  Fit accepted{offsets[1] / times[1], 1};  // two points: the line fits them exactly
  for (std::size_t n = 2; n <= available; ++n) {
    sum_t += times[n];
    sum_y += offsets[n];
    sum_tt += times[n] * times[n];
    sum_ty += times[n] * offsets[n];
    const double count = static_cast<double>(n + 1);
    // Least-squares line y = intercept + slope t over the n + 1 samples.
    const double spread = count * sum_tt - sum_t * sum_t;  // > 0: distinct times
    const double slope = (count * sum_ty - sum_t * sum_y) / spread;
    // Anchored: through the newest sample, the origin of the offsets.
    const double intercept = anchored ? 0.0 : (sum_y - slope * sum_t) / count;
    if (n > config_.min_window) {
      bool inside = true;
      for (std::size_t i = anchored ? 1 : 0; i <= n && inside; ++i) {
        inside = std::abs(offsets[i] - intercept - slope * times[i]) <= band;
      }
      if (!inside) {
        break;
      }
    }
    accepted = Fit{slope, n};
  }
  return accepted;
}

double FoawEstimator::band_limit() const noexcept {
  // Quantized data often puts a residual at exactly d (a whole number of
  // counts); the relative margin keeps such a sample inside whatever the
  // rounding of the subtraction, so equal data give equal windows on any
  // platform and after any shift of the origin.
  constexpr double kRoundingMargin = 1e-9;
  return config_.noise_bound * (1.0 + kRoundingMargin);
}

const char* FoawEstimator::name() const noexcept {
  switch (config_.fit) {
    case FoawFit::EndFit:
      return "foaw-end";
    case FoawFit::AnchoredFit:
      return "foaw-anchored";
    case FoawFit::BestFit:
      break;
  }
  return "foaw-best";
}

}  // namespace gearshift::estimation
