// Segment count by a known-variance Schwarz criterion (docs/fitting.md).
#include "gearshift/fit/segment_count.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <vector>

namespace gearshift::fit {

std::size_t free_parameters(std::size_t segments) noexcept {
  return segments == 0 ? 0 : 3 * segments - 1;
}

double segment_count_criterion(double sse, std::size_t segments, std::size_t points,
                               double noise_sigma, double y_scale) noexcept {
  // Floor for noise-free data: relative to the data's scale, far below any
  // real noise, so the criterion then prefers the fewest segments that fit exactly.
  const double floor_sigma = 1e-12 * (std::abs(y_scale) > 0.0 ? std::abs(y_scale) : 1.0);
  const double sigma = std::max(noise_sigma, floor_sigma);
  const double log_n = std::log(static_cast<double>(std::max<std::size_t>(points, 2)));
  return sse / (sigma * sigma) + static_cast<double>(free_parameters(segments)) * log_n;
}

std::size_t choose_segment_count(const std::vector<double>& sse,
                                 const std::vector<std::size_t>& segments, std::size_t points,
                                 double noise_sigma, double y_scale) {
  if (sse.empty() || sse.size() != segments.size()) {
    throw std::invalid_argument("choose_segment_count: expected equal, non-empty inputs");
  }
  std::size_t best = 0;
  double best_value = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < sse.size(); ++i) {
    const double value = segment_count_criterion(sse[i], segments[i], points, noise_sigma, y_scale);
    const bool fewer = segments[i] < segments[best];
    if (value < best_value || (value == best_value && fewer)) {
      best = i;
      best_value = value;
    }
  }
  return best;
}

}  // namespace gearshift::fit
