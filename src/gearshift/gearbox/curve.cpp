// Knot curves (thesis 5.5): piecewise linear, or a monotone cubic Hermite
// interpolant with the tangents of Fritsch & Carlson (1980), SIAM J. Numer.
// Anal. 17(2), 238-246: start from the average of the neighbouring secants,
// zero at local extrema and on flat segments, and scale a segment's pair of
// tangents into the circle alpha^2 + beta^2 <= 9 (their sufficient condition
// for monotonicity, eq. 5 region), so the curve never overshoots its knots.
#include "gearshift/gearbox/curve.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "gearshift/core/input_error.hpp"

namespace gearshift::gearbox {
namespace {

// The file format names the knot arrays x_m and force_n (docs/gearbox-format.md).
constexpr const char* kXKey = ".x_m";
constexpr const char* kYKey = ".force_n";

std::string number_text(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

std::vector<double> fritsch_carlson_tangents(const std::vector<double>& x,
                                             const std::vector<double>& y) {
  const std::size_t n = x.size();
  std::vector<double> secant(n - 1);
  for (std::size_t k = 0; k + 1 < n; ++k) {
    secant[k] = (y[k + 1] - y[k]) / (x[k + 1] - x[k]);
  }
  std::vector<double> tangent(n);
  tangent[0] = secant[0];
  tangent[n - 1] = secant[n - 2];
  for (std::size_t k = 1; k + 1 < n; ++k) {
    // A sign change or a flat neighbour makes knot k an extremum: zero slope.
    tangent[k] = secant[k - 1] * secant[k] <= 0.0 ? 0.0 : 0.5 * (secant[k - 1] + secant[k]);
  }
  for (std::size_t k = 0; k + 1 < n; ++k) {
    if (secant[k] == 0.0) {
      tangent[k] = 0.0;
      tangent[k + 1] = 0.0;
      continue;
    }
    const double alpha = tangent[k] / secant[k];
    const double beta = tangent[k + 1] / secant[k];
    const double radius_squared = alpha * alpha + beta * beta;
    if (radius_squared > 9.0) {
      const double tau = 3.0 / std::sqrt(radius_squared);
      tangent[k] = tau * alpha * secant[k];
      tangent[k + 1] = tau * beta * secant[k];
    }
  }
  return tangent;
}

}  // namespace

const char* to_string(Interpolation interpolation) noexcept {
  switch (interpolation) {
    case Interpolation::Linear:
      return "linear";
    case Interpolation::MonotoneCubic:
      return "monotone-cubic";
  }
  return "unknown";
}

Curve::Curve(std::vector<double> x, std::vector<double> y, Interpolation interpolation,
             const std::string& key)
    : x_(std::move(x)), y_(std::move(y)), interpolation_(interpolation) {
  if (x_.size() != y_.size()) {
    throw InputError(key, "x_m has " + std::to_string(x_.size()) + " knots but force_n has " +
                              std::to_string(y_.size()) + " (expected equal lengths)");
  }
  if (x_.size() < 2) {
    throw InputError(key + kXKey, "expected at least 2 knots, got " + std::to_string(x_.size()));
  }
  for (std::size_t i = 0; i < x_.size(); ++i) {
    if (!std::isfinite(x_[i])) {
      throw InputError(key + kXKey + "[" + std::to_string(i) + "]",
                       "expected a finite position in m, got " + number_text(x_[i]));
    }
    if (!std::isfinite(y_[i])) {
      throw InputError(key + kYKey + "[" + std::to_string(i) + "]",
                       "expected a finite force in N, got " + number_text(y_[i]));
    }
    if (i > 0 && !(x_[i] > x_[i - 1])) {
      throw InputError(key + kXKey, "expected strictly increasing knots, got " +
                                        number_text(x_[i]) + " after " + number_text(x_[i - 1]));
    }
  }
  if (interpolation_ == Interpolation::MonotoneCubic) {
    tangent_ = fritsch_carlson_tangents(x_, y_);
  }
}

std::size_t Curve::segment(double x) const noexcept {
  // Index k of the segment [x_k, x_{k+1}] holding x, for x inside the knots.
  const auto after = std::upper_bound(x_.begin(), x_.end(), x);
  const auto index = static_cast<std::size_t>(after - x_.begin());
  return std::clamp<std::size_t>(index == 0 ? 0 : index - 1, 0, x_.size() - 2);
}

double Curve::operator()(double x) const noexcept {
  if (x_.empty()) {
    return 0.0;
  }
  if (x <= x_.front()) {
    return y_.front();
  }
  if (x >= x_.back()) {
    return y_.back();
  }
  const std::size_t k = segment(x);
  const double h = x_[k + 1] - x_[k];
  const double t = (x - x_[k]) / h;
  if (interpolation_ == Interpolation::Linear) {
    return y_[k] + t * (y_[k + 1] - y_[k]);
  }
  // Cubic Hermite basis on [0, 1].
  const double t2 = t * t;
  const double t3 = t2 * t;
  const double h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
  const double h10 = t3 - 2.0 * t2 + t;
  const double h01 = -2.0 * t3 + 3.0 * t2;
  const double h11 = t3 - t2;
  return h00 * y_[k] + h10 * h * tangent_[k] + h01 * y_[k + 1] + h11 * h * tangent_[k + 1];
}

double Curve::slope(double x) const noexcept {
  if (x_.empty() || !(x > x_.front()) || !(x < x_.back())) {
    return 0.0;
  }
  const std::size_t k = segment(x);
  const double h = x_[k + 1] - x_[k];
  if (interpolation_ == Interpolation::Linear) {
    return (y_[k + 1] - y_[k]) / h;
  }
  const double t = (x - x_[k]) / h;
  const double t2 = t * t;
  // Derivatives of the Hermite basis with respect to t, divided by h for d/dx.
  const double d00 = 6.0 * t2 - 6.0 * t;
  const double d10 = 3.0 * t2 - 4.0 * t + 1.0;
  const double d01 = -6.0 * t2 + 6.0 * t;
  const double d11 = 3.0 * t2 - 2.0 * t;
  return (d00 * y_[k] + d01 * y_[k + 1]) / h + d10 * tangent_[k] + d11 * tangent_[k + 1];
}

double Curve::peak_abs() const noexcept {
  double peak = 0.0;
  for (const double value : y_) {
    peak = std::max(peak, std::abs(value));
  }
  return peak;
}

}  // namespace gearshift::gearbox
