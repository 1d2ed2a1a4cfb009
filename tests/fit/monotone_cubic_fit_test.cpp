#include "gearshift/fit/monotone_cubic_fit.hpp"

#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/random.hpp"
#include "gearshift/core/stopped.hpp"
#include "gearshift/gearbox/curve.hpp"

namespace gearshift::fit {
namespace {

struct Data {
  std::vector<double> x;
  std::vector<double> y;
};

// A smooth monotone step (the shape of a synchronizer's force rise), noisy.
Data smooth_step(std::size_t n, double sigma, std::uint64_t seed) {
  Random random(seed);
  Data d;
  for (std::size_t i = 0; i < n; ++i) {
    const double x = random.uniform(0.0, 1.0);
    d.x.push_back(x);
    d.y.push_back(10.0 * std::tanh(8.0 * (x - 0.45)) + sigma * random.normal());
  }
  return d;
}

double sse_of(const MonotoneCubicFit& fit, const Data& d) {
  double sse = 0.0;
  for (std::size_t i = 0; i < d.x.size(); ++i) {
    const double r = d.y[i] - fit(d.x[i]);
    sse += r * r;
  }
  return sse;
}

TEST(MonotoneCubicFit, RefinementNeverIncreasesTheSse) {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const Data d = smooth_step(400, 0.3, seed);
    FitOptions options;
    options.max_segments = 6;
    const MonotoneCubicResult result = fit_monotone_cubic(d.x, d.y, options);
    ASSERT_EQ(result.fits.size(), 6U);
    for (const MonotoneCubicFit& fit : result.fits) {
      EXPECT_LE(fit.sse, fit.sse_linear_knots) << fit.segments << " segments";
      EXPECT_NEAR(fit.sse, sse_of(fit, d), 1e-9 * fit.sse);
    }
  }
}

TEST(MonotoneCubicFit, EvaluatesLikeTheGearboxCurveThroughItsKnots) {
  const Data d = smooth_step(300, 0.3, 7);
  FitOptions options;
  options.max_segments = 4;
  const MonotoneCubicResult result = fit_monotone_cubic(d.x, d.y, options);
  const MonotoneCubicFit& fit = result.best();
  const gearbox::Curve curve(fit.knots_x, fit.knots_y, gearbox::Interpolation::MonotoneCubic,
                             "test");
  for (double x = -0.1; x <= 1.1; x += 0.01) {
    EXPECT_DOUBLE_EQ(fit(x), curve(x));
  }
}

TEST(MonotoneCubicFit, FitsASmoothCurveBetterThanTheLinearFitWithTheSameKnots) {
  const Data d = smooth_step(1000, 0.2, 11);
  FitOptions options;
  options.min_segments = 4;
  options.max_segments = 4;
  const FitResult linear = fit_piecewise_linear(d.x, d.y, options);
  const MonotoneCubicFit cubic = refine_monotone_cubic(d.x, d.y, linear.best());
  EXPECT_EQ(cubic.knots_x, linear.best().knots_x);
  EXPECT_LT(cubic.sse, linear.best().sse);
}

TEST(MonotoneCubicFit, BadInputsAreInputErrorsNamingFit) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  PiecewiseLinearFit start;
  start.segments = 1;
  start.knots_x = {0.0, 1.0};
  start.knots_y = {0.0, 1.0};
  try {
    refine_monotone_cubic({0.0, nan}, {0.0, 1.0}, start);
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), "fit");
  }
  EXPECT_THROW(refine_monotone_cubic({0.0, 1.0}, {0.0}, start), InputError);
  EXPECT_THROW(refine_monotone_cubic({0.0, 1.0}, {0.0, 1.0}, PiecewiseLinearFit{}), InputError);
  EXPECT_THROW(fit_monotone_cubic({0.0}, {0.0}), InputError);
}

// A stop is heard in the linear start and in every refinement: Stopped.
TEST(MonotoneCubicFit, AStopRequestedThrowsStopped) {
  const Data d = smooth_step(500, 0.5, 4);
  std::atomic<bool> stop{true};
  EXPECT_THROW((void)fit_monotone_cubic(d.x, d.y, {}, &stop), Stopped);
  const FitResult linear = fit_piecewise_linear(d.x, d.y);
  EXPECT_THROW((void)refine_monotone_cubic(d.x, d.y, linear.best(), &stop), Stopped);
}

}  // namespace
}  // namespace gearshift::fit
