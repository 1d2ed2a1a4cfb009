// One curve y(x) fitted for every segment count of a range, in either shape
// (continuous piecewise-linear or monotone cubic through free knots), with
// the information criterion of each fit: what `gearshift fit` prints and
// what the Python bindings return, computed in one place (docs/fitting.md).
// Off the tick (allocates).
#pragma once

#include <atomic>
#include <cstddef>
#include <string_view>
#include <vector>

#include "gearshift/fit/piecewise_linear_fit.hpp"

namespace gearshift::fit {

enum class CurveShape { Linear, MonotoneCubic };

// Largest segment count a fit of every count is asked for (the programme
// costs O(K C^2) for K segments over C candidate knots).
inline constexpr std::size_t kMaxCurveFitSegments = 100;

// "linear" or "cubic", as the CLI's --shape spells them.
std::string_view to_string(CurveShape shape) noexcept;

struct CurveFitRow {
  std::size_t segments{0};
  double sse{0.0};
  // Linear: the dynamic programme's optimum before the knots were polished;
  // cubic: the SSE of the cubic through the linear fit's knots.
  double sse_start{0.0};
  double criterion{0.0};  // segment_count_criterion
  std::vector<double> knots_x;
  std::vector<double> knots_y;
};

struct CurveFit {
  CurveShape shape{CurveShape::Linear};
  std::size_t points{0};
  double noise_sigma{0.0};        // difference-based estimate, in y's units
  std::vector<CurveFitRow> fits;  // one per segment count, ascending
  std::size_t chosen{0};          // index into fits: the criterion's choice
};

// fit_piecewise_linear or fit_monotone_cubic (their InputErrors, their
// `stop`), then each fit's criterion against the noise and the spread of y.
// InputError("fit", ...) for fewer than two points.
CurveFit fit_curve(const std::vector<double>& x, const std::vector<double>& y,
                   const FitOptions& options, CurveShape shape,
                   const std::atomic<bool>* stop = nullptr);

}  // namespace gearshift::fit
