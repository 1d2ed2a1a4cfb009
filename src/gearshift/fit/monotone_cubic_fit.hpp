// Monotone piecewise cubic fits: the alternative to the piecewise-linear
// shape (gearbox::Interpolation::MonotoneCubic, Fritsch & Carlson 1980). The
// knot positions come from the piecewise-linear fit (docs/fitting.md); the
// knot values are then refined by Levenberg-Marquardt least squares on the
// monotone cubic through them, keeping only steps that lower the SSE, so
// sse <= sse_linear_knots always holds. Off the tick only (allocates).
#pragma once

#include <atomic>
#include <cstddef>
#include <vector>

#include "gearshift/fit/piecewise_linear_fit.hpp"
#include "gearshift/gearbox/curve.hpp"

namespace gearshift::fit {

struct MonotoneCubicFit {
  std::size_t segments{0};
  double sse{0.0};               // of the monotone cubic through knots_x, knots_y
  double sse_linear_knots{0.0};  // of the monotone cubic through the linear fit's knots
  std::vector<double> knots_x;   // strictly increasing, segments + 1 of them
  std::vector<double> knots_y;
  gearbox::Curve curve;  // the same knots as a renderable curve

  double operator()(double x) const noexcept { return curve(x); }
};

struct MonotoneCubicResult {
  std::vector<MonotoneCubicFit> fits;  // one per segment count, ascending
  std::size_t chosen{0};               // index into fits (criterion of segment_count.hpp)
  double noise_sigma{0.0};             // difference-based estimate (same units as y)
  const MonotoneCubicFit& best() const { return fits.at(chosen); }
};

// Refines the knot values of `start` (a fit of the same x, y) for the
// monotone cubic interpretation. Throws InputError("fit", ...) on bad data.
// `stop` (may be null) is polled every iteration; a stop throws
// gearshift::Stopped.
MonotoneCubicFit refine_monotone_cubic(const std::vector<double>& x, const std::vector<double>& y,
                                       const PiecewiseLinearFit& start,
                                       const std::atomic<bool>* stop = nullptr);

// fit_piecewise_linear, then refine_monotone_cubic for every segment count;
// the count is chosen again on the cubic SSEs. `stop` as in both.
MonotoneCubicResult fit_monotone_cubic(const std::vector<double>& x, const std::vector<double>& y,
                                       const FitOptions& options = {},
                                       const std::atomic<bool>* stop = nullptr);

}  // namespace gearshift::fit
