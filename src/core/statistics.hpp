// Small statistics for the analysis side (off the tick; median copies).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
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

}  // namespace gearshift
