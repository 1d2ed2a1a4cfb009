// A force-vs-position curve given by knots (thesis 5.5): piecewise linear (the
// thesis's choice) or a monotone piecewise cubic (Fritsch & Carlson 1980,
// "Monotone piecewise cubic interpolation", SIAM J. Numer. Anal. 17(2)),
// which never overshoots between knots. Built off the tick (allocates);
// evaluated in the tick (noexcept, O(log n), no allocation). Outside the
// knots the end values are held.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace gearshift::gearbox {

enum class Interpolation : std::uint8_t { Linear, MonotoneCubic };

const char* to_string(Interpolation interpolation) noexcept;

class Curve {
 public:
  Curve() = default;
  // Throws InputError(key, ...) unless there are >= 2 knots, x strictly
  // increasing, all values finite and x and y of equal length. `key` is the
  // key path of the curve in its file (e.g. "gears[0].push").
  Curve(std::vector<double> x, std::vector<double> y, Interpolation interpolation,
        const std::string& key);

  double operator()(double x) const noexcept;
  // dy/dx at x (0 outside the knots).
  double slope(double x) const noexcept;

  bool empty() const noexcept { return x_.empty(); }
  double min_x() const noexcept { return x_.empty() ? 0.0 : x_.front(); }
  double max_x() const noexcept { return x_.empty() ? 0.0 : x_.back(); }
  // Largest |y| over the knots (the peak force of a profile).
  double peak_abs() const noexcept;
  Interpolation interpolation() const noexcept { return interpolation_; }
  const std::vector<double>& x() const noexcept { return x_; }
  const std::vector<double>& y() const noexcept { return y_; }

 private:
  std::size_t segment(double x) const noexcept;

  std::vector<double> x_;
  std::vector<double> y_;
  std::vector<double> tangent_;  // Hermite tangents (monotone cubic only)
  Interpolation interpolation_{Interpolation::Linear};
};

}  // namespace gearshift::gearbox
