// Small statistics for the analysis side (off the tick; median copies).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>
#include <vector>

namespace gearshift {

// The median (mean of the two middle values for an even count; 0 when
// empty). Takes a copy because nth_element reorders.
inline double median(std::vector<double> values) {
  if (values.empty()) {
    return 0.0;
  }
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  const double upper = *middle;
  if (values.size() % 2 == 0) {
    const double lower = *std::max_element(values.begin(), middle);
    return 0.5 * (lower + upper);
  }
  return upper;
}

// The arithmetic mean (0 when empty).
inline double mean(const std::vector<double>& values) {
  if (values.empty()) {
    return 0.0;
  }
  double sum = 0.0;
  for (const double value : values) {
    sum += value;
  }
  return sum / static_cast<double>(values.size());
}

// The root-mean-square deviation from the mean, sqrt(sum (v - mean)^2 / n)
// (0 when empty).
inline double population_deviation(const std::vector<double>& values) {
  if (values.empty()) {
    return 0.0;
  }
  const double centre = mean(values);
  double scatter = 0.0;
  for (const double value : values) {
    scatter += (value - centre) * (value - centre);
  }
  return std::sqrt(scatter / static_cast<double>(values.size()));
}

// Standard deviation of white measurement noise on y, from second differences
// (robust: 1.4826 * median absolute deviation / sqrt(6)), so that the kinks
// of a piecewise-linear signal do not count as noise. 0 for < 3 samples.
inline double noise_standard_deviation(const std::vector<double>& y) {
  if (y.size() < 3) {
    return 0.0;
  }
  std::vector<double> second;
  second.reserve(y.size() - 2);
  for (std::size_t i = 1; i + 1 < y.size(); ++i) {
    second.push_back(y[i + 1] - 2.0 * y[i] + y[i - 1]);
  }
  const double centre = median(second);
  for (double& d : second) {
    d = std::abs(d - centre);
  }
  // Var(y[i+1] - 2 y[i] + y[i-1]) = 6 sigma^2 for white noise; 1.4826 * MAD
  // estimates a Gaussian's standard deviation.
  return 1.4826 * median(std::move(second)) / std::sqrt(6.0);
}

// Centred sums of squares and of the cross product of paired values over
// [begin, end): sxx = sum (x - mean x)^2, syy likewise, sxy = sum (x - mean
// x)(y - mean y). All 0 for an empty range.
struct CentredSums {
  double sxx{0.0};
  double syy{0.0};
  double sxy{0.0};
};
inline CentredSums centred_sums(const std::vector<double>& x, const std::vector<double>& y,
                                std::size_t begin, std::size_t end) {
  CentredSums sums;
  if (end <= begin) {
    return sums;
  }
  double mx = 0.0;
  double my = 0.0;
  for (std::size_t i = begin; i < end; ++i) {
    mx += x[i];
    my += y[i];
  }
  const auto n = static_cast<double>(end - begin);
  mx /= n;
  my /= n;
  for (std::size_t i = begin; i < end; ++i) {
    sums.sxx += (x[i] - mx) * (x[i] - mx);
    sums.syy += (y[i] - my) * (y[i] - my);
    sums.sxy += (x[i] - mx) * (y[i] - my);
  }
  return sums;
}

// Slope of the straight line y = a + b x through points whose x and y both
// carry independent noise (Deming regression): minimises the squared
// residuals in y plus variance_ratio times those in x, where variance_ratio =
// var(noise on y) / var(noise on x). Ordinary least squares of y on x would
// bias the slope toward 0 by the noise on x. An infinite ratio (x exact) is
// ordinary least squares of y on x. Returns NaN when the points do not
// determine a line (fewer than 2, or no covariance).
inline double deming_slope(const std::vector<double>& x, const std::vector<double>& y,
                           double variance_ratio) {
  if (x.size() < 2 || x.size() != y.size()) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  const auto [sxx, syy, sxy] = centred_sums(x, y, 0, x.size());
  if (sxy == 0.0) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  if (std::isinf(variance_ratio)) {
    return sxy / sxx;
  }
  const double spread = syy - variance_ratio * sxx;
  return (spread + std::sqrt(spread * spread + 4.0 * variance_ratio * sxy * sxy)) / (2.0 * sxy);
}

}  // namespace gearshift
