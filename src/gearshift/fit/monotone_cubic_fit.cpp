// Monotone cubic fits by Levenberg-Marquardt on the knot values (Marquardt
// 1963, "An algorithm for least-squares estimation of nonlinear parameters",
// J. SIAM 11(2)): the Fritsch-Carlson tangents are piecewise smooth in the
// knot values, so the Jacobian is taken by forward differences.
#include "gearshift/fit/monotone_cubic_fit.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/statistics.hpp"
#include "gearshift/core/stopped.hpp"
#include "gearshift/fit/segment_count.hpp"

namespace gearshift::fit {
namespace {

constexpr const char* kCubicFitWhere = "fit";

gearbox::Curve cubic_curve(const std::vector<double>& knots_x, const std::vector<double>& knots_y) {
  return gearbox::Curve(knots_x, knots_y, gearbox::Interpolation::MonotoneCubic, kCubicFitWhere);
}

double sse_of(const gearbox::Curve& curve, const std::vector<double>& x,
              const std::vector<double>& y) {
  double sse = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double r = y[i] - curve(x[i]);
    sse += r * r;
  }
  return sse;
}

// Solves the small dense symmetric system a z = b by Gaussian elimination
// with partial pivoting; false if singular.
bool solve_dense(std::vector<double> a, std::vector<double> b, std::vector<double>& z) {
  const std::size_t n = b.size();
  for (std::size_t col = 0; col < n; ++col) {
    std::size_t pivot = col;
    for (std::size_t row = col + 1; row < n; ++row) {
      if (std::abs(a[row * n + col]) > std::abs(a[pivot * n + col])) {
        pivot = row;
      }
    }
    if (!(std::abs(a[pivot * n + col]) > 0.0)) {
      return false;
    }
    if (pivot != col) {
      for (std::size_t k = 0; k < n; ++k) {
        std::swap(a[col * n + k], a[pivot * n + k]);
      }
      std::swap(b[col], b[pivot]);
    }
    for (std::size_t row = col + 1; row < n; ++row) {
      const double factor = a[row * n + col] / a[col * n + col];
      for (std::size_t k = col; k < n; ++k) {
        a[row * n + k] -= factor * a[col * n + k];
      }
      b[row] -= factor * b[col];
    }
  }
  z.assign(n, 0.0);
  for (std::size_t row = n; row-- > 0;) {
    double sum = b[row];
    for (std::size_t k = row + 1; k < n; ++k) {
      sum -= a[row * n + k] * z[k];
    }
    z[row] = sum / a[row * n + row];
  }
  return true;
}

}  // namespace

MonotoneCubicFit refine_monotone_cubic(const std::vector<double>& x, const std::vector<double>& y,
                                       const PiecewiseLinearFit& start,
                                       const std::atomic<bool>* stop) {
  if (x.size() != y.size()) {
    throw InputError(
        kCubicFitWhere,
        fmt::format("x has {} values but y has {} (expected equal lengths)", x.size(), y.size()));
  }
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) {
      throw InputError(kCubicFitWhere, fmt::format("point {} is ({}, {}) (expected finite numbers)",
                                                   i, x[i], y[i]));
    }
  }
  if (start.knots_x.size() < 2 || start.knots_x.size() != start.knots_y.size()) {
    throw InputError(kCubicFitWhere,
                     "the starting fit has no knots (expected a piecewise-linear fit)");
  }
  MonotoneCubicFit fit;
  fit.segments = start.knots_x.size() - 1;
  fit.knots_x = start.knots_x;
  fit.knots_y = start.knots_y;
  fit.curve = cubic_curve(fit.knots_x, fit.knots_y);
  fit.sse = sse_of(fit.curve, x, y);
  fit.sse_linear_knots = fit.sse;

  double y_scale = 0.0;
  for (const double value : y) {
    y_scale = std::max(y_scale, std::abs(value));
  }
  const std::size_t p = fit.knots_y.size();
  const std::size_t n = x.size();
  std::vector<double> residual(n);
  std::vector<double> jacobian(n * p);  // [i * p + k] = d curve(x_i) / d knots_y[k]
  std::vector<double> normal(p * p);
  std::vector<double> gradient(p);
  std::vector<double> step;
  double damping = 1e-3;
  constexpr int kMaxIterations = 30;
  for (int iteration = 0; iteration < kMaxIterations; ++iteration) {
    throw_if_stopped(stop);
    for (std::size_t i = 0; i < n; ++i) {
      residual[i] = y[i] - fit.curve(x[i]);
    }
    for (std::size_t k = 0; k < p; ++k) {
      std::vector<double> shifted = fit.knots_y;
      const double h = 1e-7 * (std::abs(shifted[k]) + y_scale + 1e-300);
      shifted[k] += h;
      const gearbox::Curve moved = cubic_curve(fit.knots_x, shifted);
      for (std::size_t i = 0; i < n; ++i) {
        jacobian[i * p + k] = (moved(x[i]) - (y[i] - residual[i])) / h;
      }
    }
    std::fill(normal.begin(), normal.end(), 0.0);
    std::fill(gradient.begin(), gradient.end(), 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      const double* row = &jacobian[i * p];
      for (std::size_t a = 0; a < p; ++a) {
        gradient[a] += row[a] * residual[i];
        for (std::size_t b = a; b < p; ++b) {
          normal[a * p + b] += row[a] * row[b];
        }
      }
    }
    for (std::size_t a = 0; a < p; ++a) {
      for (std::size_t b = 0; b < a; ++b) {
        normal[a * p + b] = normal[b * p + a];
      }
    }
    // Try damped Gauss-Newton steps until one lowers the SSE (or give up).
    bool improved = false;
    for (int attempt = 0; attempt < 8 && !improved; ++attempt) {
      std::vector<double> damped = normal;
      for (std::size_t a = 0; a < p; ++a) {
        damped[a * p + a] += damping * (normal[a * p + a] + 1e-12);
      }
      if (!solve_dense(damped, gradient, step)) {
        damping *= 10.0;
        continue;
      }
      std::vector<double> trial = fit.knots_y;
      for (std::size_t k = 0; k < p; ++k) {
        trial[k] += step[k];
      }
      gearbox::Curve trial_curve = cubic_curve(fit.knots_x, trial);
      const double trial_sse = sse_of(trial_curve, x, y);
      if (trial_sse < fit.sse) {
        const double gain = fit.sse - trial_sse;
        fit.knots_y = std::move(trial);
        fit.curve = std::move(trial_curve);
        fit.sse = trial_sse;
        damping = std::max(damping / 10.0, 1e-9);
        improved = true;
        if (gain < 1e-10 * trial_sse) {
          return fit;
        }
      } else {
        damping *= 10.0;
      }
    }
    if (!improved) {
      break;
    }
  }
  return fit;
}

MonotoneCubicResult fit_monotone_cubic(const std::vector<double>& x, const std::vector<double>& y,
                                       const FitOptions& options, const std::atomic<bool>* stop) {
  const FitResult linear = fit_piecewise_linear(x, y, options, stop);
  MonotoneCubicResult result;
  result.noise_sigma = linear.noise_sigma;
  std::vector<double> sse;
  std::vector<std::size_t> counts;
  for (const PiecewiseLinearFit& start : linear.fits) {
    result.fits.push_back(refine_monotone_cubic(x, y, start, stop));
    sse.push_back(result.fits.back().sse);
    counts.push_back(result.fits.back().segments);
  }
  const double y_scale = population_deviation(y);
  result.chosen = choose_segment_count(sse, counts, x.size(), result.noise_sigma, y_scale);
  return result;
}

}  // namespace gearshift::fit
