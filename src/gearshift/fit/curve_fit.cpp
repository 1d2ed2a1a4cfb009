#include "gearshift/fit/curve_fit.hpp"

#include <fmt/format.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/statistics.hpp"
#include "gearshift/fit/monotone_cubic_fit.hpp"
#include "gearshift/fit/segment_count.hpp"

namespace gearshift::fit {

std::string_view to_string(CurveShape shape) noexcept {
  return shape == CurveShape::Linear ? "linear" : "cubic";
}

CurveFit fit_curve(const std::vector<double>& x, const std::vector<double>& y,
                   const FitOptions& options, CurveShape shape, const std::atomic<bool>* stop) {
  if (x.size() < 2) {
    throw InputError("fit", fmt::format("{} point(s): expected at least 2 to fit", x.size()));
  }
  CurveFit out;
  out.shape = shape;
  out.points = x.size();
  if (shape == CurveShape::Linear) {
    const FitResult result = fit_piecewise_linear(x, y, options, stop);
    for (const PiecewiseLinearFit& f : result.fits) {
      out.fits.push_back({f.segments, f.sse, f.sse_before_polish, 0.0, f.knots_x, f.knots_y});
    }
    out.chosen = result.chosen;
    out.noise_sigma = result.noise_sigma;
  } else {
    const MonotoneCubicResult result = fit_monotone_cubic(x, y, options, stop);
    for (const MonotoneCubicFit& f : result.fits) {
      out.fits.push_back({f.segments, f.sse, f.sse_linear_knots, 0.0, f.knots_x, f.knots_y});
    }
    out.chosen = result.chosen;
    out.noise_sigma = result.noise_sigma;
  }
  const double y_scale = population_deviation(y);
  for (CurveFitRow& row : out.fits) {
    row.criterion =
        segment_count_criterion(row.sse, row.segments, out.points, out.noise_sigma, y_scale);
  }
  return out;
}

}  // namespace gearshift::fit
