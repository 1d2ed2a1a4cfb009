// Small order statistics for the analysis side (off the tick: they copy).
#pragma once

#include <algorithm>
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

}  // namespace gearshift
