// Continuous piecewise-linear least squares with free knots (thesis 5.5:
// force-vs-position profiles are knot lists). Off the tick only (allocates).
//
// Method: the breakpoints are chosen among candidate abscissae (the data's
// own x, thinned to at most `max_candidates` quantiles). An exact dynamic
// programme over the candidates gives the optimal continuous fit for every
// segment count in one pass; a continuous polish then moves the interior
// knots off the candidate grid and is accepted only when it lowers the SSE.
// The segment count is chosen by an information criterion using a
// difference-based estimate of the noise variance (see docs/fitting.md).
#pragma once

#include <atomic>
#include <cstddef>
#include <vector>

namespace gearshift::fit {

struct FitOptions {
  std::size_t min_segments{1};
  std::size_t max_segments{12};
  // Shortest allowed segment, in x units (0: any length; two candidates
  // apart at least).
  double min_segment_length{0.0};
  // Candidate breakpoints (including both ends) after thinning.
  std::size_t max_candidates{200};
  bool polish{true};
};

// One fitted curve: knots_x strictly increasing, knots_x.size() == segments + 1.
struct PiecewiseLinearFit {
  std::size_t segments{0};
  double sse{0.0};                // sum of squared residuals over all points
  double sse_before_polish{0.0};  // the dynamic programme's optimum on the candidates
  std::vector<double> knots_x;
  std::vector<double> knots_y;

  double operator()(double x) const noexcept;  // end values held outside the knots
};

struct FitResult {
  std::vector<PiecewiseLinearFit> fits;  // one per segment count, ascending
  std::size_t chosen{0};                 // index into fits
  double noise_sigma{0.0};               // difference-based estimate (same units as y)
  const PiecewiseLinearFit& best() const { return fits.at(chosen); }
};

// Throws InputError("fit", ...) unless x and y have equal length, are
// finite, and there are enough distinct x for min_segments. x need not be
// sorted (it is sorted with y internally). Segment counts that cannot be
// fitted (too few candidates for the minimum length) are left out. `stop`
// (may be null) is polled in the programme (per candidate) and the polish
// (per sweep); a stop throws gearshift::Stopped.
FitResult fit_piecewise_linear(const std::vector<double>& x, const std::vector<double>& y,
                               const FitOptions& options = {},
                               const std::atomic<bool>* stop = nullptr);

// The same optimum by exhaustive search over the same candidate knots (for
// tests on small inputs; exponential cost).
PiecewiseLinearFit brute_force_piecewise_linear(const std::vector<double>& x,
                                                const std::vector<double>& y, std::size_t segments,
                                                const FitOptions& options);

// sigma^2 ~ sum (y[i+1] - y[i])^2 / (2 (n - 1)) over x-sorted data
// (Rice 1984), robust to a smooth trend.
double difference_noise_sigma(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace gearshift::fit
