#include "gearshift/fit/piecewise_linear_fit.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/random.hpp"
#include "gearshift/core/stopped.hpp"
#include "gearshift/fit/segment_count.hpp"

namespace gearshift::fit {
namespace {
// Its own namespace: in a unity build this file shares a translation unit.
namespace piecewise_linear_fit_test {

// Exactness (docs/fitting.md): the programme's SSE equals the brute force's.
constexpr double kExactRelative = 1e-9;

struct Data {
  std::vector<double> x;
  std::vector<double> y;
};

// A continuous piecewise-linear truth through (knot_x, knot_y).
double truth(const std::vector<double>& knot_x, const std::vector<double>& knot_y, double x) {
  PiecewiseLinearFit curve;
  curve.knots_x = knot_x;
  curve.knots_y = knot_y;
  return curve(x);
}

Data noisy_polyline(const std::vector<double>& knot_x, const std::vector<double>& knot_y,
                    std::size_t n, double sigma, std::uint64_t seed) {
  Random random(seed);
  Data d;
  for (std::size_t i = 0; i < n; ++i) {
    const double x = random.uniform(knot_x.front(), knot_x.back());
    d.x.push_back(x);
    d.y.push_back(truth(knot_x, knot_y, x) + sigma * random.normal());
  }
  return d;
}

// Small random cases with a few kinks, some with repeated abscissae.
Data small_case(std::uint64_t seed, bool repeated_x) {
  Random random(seed);
  const std::size_t n = 18 + static_cast<std::size_t>(random.uniform() * 22.0);
  Data d;
  for (std::size_t i = 0; i < n; ++i) {
    double x = random.uniform(-2.0, 3.0);
    if (repeated_x) {
      x = std::round(x * 4.0) / 4.0;  // 21 levels, several points on each
    }
    d.x.push_back(x);
    d.y.push_back(std::abs(x - 0.5) * 3.0 - std::max(x - 1.7, 0.0) * 5.0 + random.normal());
  }
  return d;
}

double sum_of_squared_residuals(const PiecewiseLinearFit& fit, const Data& d) {
  double sse = 0.0;
  for (std::size_t i = 0; i < d.x.size(); ++i) {
    const double r = d.y[i] - fit(d.x[i]);
    sse += r * r;
  }
  return sse;
}

double relative_difference(double a, double b) {
  return std::abs(a - b) / std::max(std::abs(b), 1e-300);
}

void expect_matches_brute_force(const Data& d, const FitOptions& options, double& worst) {
  FitOptions exact = options;
  exact.polish = false;
  const FitResult result = fit_piecewise_linear(d.x, d.y, exact);
  for (const PiecewiseLinearFit& fit : result.fits) {
    const PiecewiseLinearFit brute = brute_force_piecewise_linear(d.x, d.y, fit.segments, exact);
    ASSERT_TRUE(std::isfinite(brute.sse));
    const double difference = relative_difference(fit.sse_before_polish, brute.sse);
    worst = std::max(worst, difference);
    EXPECT_LE(difference, kExactRelative) << fit.segments << " segments: programme "
                                          << fit.sse_before_polish << ", brute force " << brute.sse;
  }
}

TEST(PiecewiseLinearFit, DynamicProgrammeEqualsBruteForceOnRandomData) {
  double worst = 0.0;
  for (std::uint64_t seed = 1; seed <= 30; ++seed) {
    FitOptions options;
    options.max_segments = 5;
    options.max_candidates = 12;  // thins most cases (they have 18..40 distinct x)
    expect_matches_brute_force(small_case(seed, false), options, worst);
  }
  RecordProperty("worst_relative_difference", std::to_string(worst));
}

TEST(PiecewiseLinearFit, DynamicProgrammeEqualsBruteForceWithMinimumSegmentLength) {
  double worst = 0.0;
  for (std::uint64_t seed = 31; seed <= 55; ++seed) {
    FitOptions options;
    options.max_segments = 5;
    options.max_candidates = 13;
    options.min_segment_length = 0.4 + 0.05 * static_cast<double>(seed % 7);
    expect_matches_brute_force(small_case(seed, false), options, worst);
  }
  RecordProperty("worst_relative_difference", std::to_string(worst));
}

TEST(PiecewiseLinearFit, DynamicProgrammeEqualsBruteForceWithRepeatedAbscissae) {
  double worst = 0.0;
  for (std::uint64_t seed = 56; seed <= 75; ++seed) {
    FitOptions options;
    options.max_segments = 4;
    options.max_candidates = 11;
    options.min_segment_length = seed % 2 == 0 ? 0.0 : 0.5;
    expect_matches_brute_force(small_case(seed, true), options, worst);
  }
  RecordProperty("worst_relative_difference", std::to_string(worst));
}

TEST(PiecewiseLinearFit, DynamicProgrammeEqualsBruteForceOnPureNoise) {
  // Many nearly equivalent knot sets: the hardest case for the pruning.
  double worst = 0.0;
  for (std::uint64_t seed = 76; seed <= 90; ++seed) {
    Random random(seed);
    Data d;
    for (int i = 0; i < 36; ++i) {
      d.x.push_back(random.uniform(0.0, 1.0));
      d.y.push_back(random.normal());
    }
    FitOptions options;
    options.max_segments = 5;
    options.max_candidates = 14;
    expect_matches_brute_force(d, options, worst);
  }
  RecordProperty("worst_relative_difference", std::to_string(worst));
}

TEST(PiecewiseLinearFit, ReportedSseIsTheSumOfSquaredResidualsOfTheReturnedKnots) {
  const Data d = noisy_polyline({0.0, 0.3, 0.6, 1.0}, {0.0, 2.0, -1.0, 0.5}, 400, 0.2, 3);
  const FitResult result = fit_piecewise_linear(d.x, d.y, {});
  for (const PiecewiseLinearFit& fit : result.fits) {
    EXPECT_NEAR(fit.sse, sum_of_squared_residuals(fit, d), 1e-9 * fit.sse);
  }
}

TEST(PiecewiseLinearFit, PolishNeverIncreasesTheSse) {
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    const Data d =
        noisy_polyline({0.0, 0.23, 0.41, 0.77, 1.0}, {1.0, -1.0, 2.5, 0.0, 1.0}, 300, 0.3, seed);
    FitOptions options;
    options.max_candidates = 40;
    options.min_segment_length = seed % 3 == 0 ? 0.05 : 0.0;
    const FitResult result = fit_piecewise_linear(d.x, d.y, options);
    for (const PiecewiseLinearFit& fit : result.fits) {
      EXPECT_LE(fit.sse, fit.sse_before_polish) << fit.segments << " segments, seed " << seed;
    }
  }
}

TEST(PiecewiseLinearFit, PolishFindsKinksBetweenCandidates) {
  // 8 candidates at most: the true kinks (0.37, 0.71) are far from the grid.
  const Data d = noisy_polyline({0.0, 0.37, 0.71, 1.0}, {0.0, 3.0, 0.5, 2.0}, 2000, 0.05, 9);
  FitOptions options;
  options.min_segments = 3;
  options.max_segments = 3;
  options.max_candidates = 8;
  const FitResult result = fit_piecewise_linear(d.x, d.y, options);
  const PiecewiseLinearFit& fit = result.best();
  EXPECT_LT(fit.sse, 0.5 * fit.sse_before_polish);
  EXPECT_NEAR(fit.knots_x[1], 0.37, 0.01);
  EXPECT_NEAR(fit.knots_x[2], 0.71, 0.01);
}

TEST(PiecewiseLinearFit, RecoversKnownKnotsFromNoisyData) {
  const std::vector<double> knot_x = {-0.02, 0.004, 0.011, 0.018, 0.03};  // m
  const std::vector<double> knot_y = {5.0, 40.0, 12.0, 60.0, 20.0};       // N
  const Data d = noisy_polyline(knot_x, knot_y, 2000, 1.5, 21);
  FitOptions options;
  options.max_segments = 7;
  const FitResult result = fit_piecewise_linear(d.x, d.y, options);
  const PiecewiseLinearFit& fit = result.best();
  ASSERT_EQ(fit.segments, 4U);
  for (std::size_t k = 1; k + 1 < knot_x.size(); ++k) {
    EXPECT_NEAR(fit.knots_x[k], knot_x[k], 0.0003) << "knot " << k;  // 0.6 % of the range
    EXPECT_NEAR(fit.knots_y[k], knot_y[k], 1.0) << "knot " << k;
  }
  EXPECT_NEAR(fit.knots_x.front(), *std::min_element(d.x.begin(), d.x.end()), 0.0);
  EXPECT_NEAR(fit.knots_x.back(), *std::max_element(d.x.begin(), d.x.end()), 0.0);
}

TEST(PiecewiseLinearFit, CriterionPicksTheTrueSegmentCount) {
  struct Case {
    std::vector<double> knot_x;
    std::vector<double> knot_y;
  };
  const std::vector<Case> cases = {
      {{0.0, 0.5, 1.0}, {0.0, 4.0, 1.0}},
      {{0.0, 0.2, 0.45, 1.0}, {1.0, 3.0, -1.0, 2.0}},
      {{0.0, 0.15, 0.3, 0.5, 0.7, 1.0}, {0.0, 2.0, 0.0, 3.0, 1.0, 2.5}},
  };
  for (std::size_t c = 0; c < cases.size(); ++c) {
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      const Data d = noisy_polyline(cases[c].knot_x, cases[c].knot_y, 500, 0.25, 100 * c + seed);
      FitOptions options;
      options.max_segments = 8;
      const FitResult result = fit_piecewise_linear(d.x, d.y, options);
      EXPECT_EQ(result.best().segments, cases[c].knot_x.size() - 1)
          << "case " << c << ", seed " << seed;
    }
  }
}

TEST(PiecewiseLinearFit, CriterionDoesNotOverfitNoiseOnALine) {
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const Data d = noisy_polyline({0.0, 1.0}, {-1.0, 2.0}, 500, 0.5, 700 + seed);
    FitOptions options;
    options.max_segments = 6;
    const FitResult result = fit_piecewise_linear(d.x, d.y, options);
    EXPECT_EQ(result.best().segments, 1U) << "seed " << seed;
  }
}

TEST(PiecewiseLinearFit, CriterionChargesKnotValuesAndTwiceTheKnotPositions) {
  const double sigma = 0.5;
  const std::size_t n = 1000;
  const double one = segment_count_criterion(100.0, 1, n, sigma, 1.0);
  const double two = segment_count_criterion(100.0, 2, n, sigma, 1.0);
  EXPECT_NEAR(one, 100.0 / 0.25 + 2.0 * std::log(1000.0), 1e-9);  // two knot values
  EXPECT_NEAR(two - one, 3.0 * std::log(1000.0), 1e-9);           // a value and a position
}

TEST(PiecewiseLinearFit, NoiseEstimateFollowsTheNoiseNotTheTrend) {
  Random random(5);
  std::vector<double> x;
  std::vector<double> y;
  for (int i = 0; i < 5000; ++i) {
    x.push_back(random.uniform(0.0, 1.0));
    y.push_back(10.0 * std::sin(6.0 * x.back()) + 0.3 * random.normal());
  }
  EXPECT_NEAR(difference_noise_sigma(x, y), 0.3, 0.3 * 0.05);
}

TEST(PiecewiseLinearFit, FitsEverySegmentCountInAscendingOrder) {
  const Data d = noisy_polyline({0.0, 0.5, 1.0}, {0.0, 1.0, 0.0}, 200, 0.1, 4);
  FitOptions options;
  options.min_segments = 2;
  options.max_segments = 7;
  const FitResult result = fit_piecewise_linear(d.x, d.y, options);
  ASSERT_EQ(result.fits.size(), 6U);
  for (std::size_t i = 0; i < result.fits.size(); ++i) {
    const PiecewiseLinearFit& fit = result.fits[i];
    EXPECT_EQ(fit.segments, i + 2);
    ASSERT_EQ(fit.knots_x.size(), fit.segments + 1);
    ASSERT_EQ(fit.knots_y.size(), fit.segments + 1);
    for (std::size_t k = 1; k < fit.knots_x.size(); ++k) {
      EXPECT_LT(fit.knots_x[k - 1], fit.knots_x[k]);
    }
  }
  EXPECT_LT(result.chosen, result.fits.size());
}

TEST(PiecewiseLinearFit, MoreSegmentsNeverFitWorse) {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const Data d = noisy_polyline({0.0, 0.3, 0.5, 1.0}, {0.0, 2.0, 1.0, 1.5}, 500, 0.2, seed);
    FitOptions options;
    options.max_segments = 8;
    const FitResult result = fit_piecewise_linear(d.x, d.y, options);
    for (std::size_t i = 1; i < result.fits.size(); ++i) {
      EXPECT_LE(result.fits[i].sse, result.fits[i - 1].sse)
          << result.fits[i].segments << " segments, seed " << seed;
      EXPECT_LE(result.fits[i].sse_before_polish, result.fits[i - 1].sse_before_polish)
          << result.fits[i].segments << " segments, seed " << seed;
    }
  }
}

TEST(PiecewiseLinearFit, MinimumSegmentLengthIsRespectedAfterPolish) {
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    // Sharp features closer together than the minimum length.
    const Data d =
        noisy_polyline({0.0, 0.40, 0.43, 0.46, 1.0}, {0.0, 0.0, 5.0, 0.0, 0.0}, 800, 0.1, seed);
    FitOptions options;
    options.min_segment_length = 0.08;
    const FitResult result = fit_piecewise_linear(d.x, d.y, options);
    for (const PiecewiseLinearFit& fit : result.fits) {
      for (std::size_t k = 1; k < fit.knots_x.size(); ++k) {
        EXPECT_GE(fit.knots_x[k] - fit.knots_x[k - 1], options.min_segment_length)
            << fit.segments << " segments, seed " << seed;
      }
    }
  }
}

TEST(PiecewiseLinearFit, SegmentCountsTheMinimumLengthForbidsAreLeftOut) {
  const Data d = noisy_polyline({0.0, 1.0}, {0.0, 1.0}, 300, 0.1, 8);
  FitOptions options;
  options.min_segment_length = 0.3;  // at most 3 segments fit in the range (< 1)
  const FitResult result = fit_piecewise_linear(d.x, d.y, options);
  ASSERT_FALSE(result.fits.empty());
  EXPECT_LE(result.fits.back().segments, 3U);
  EXPECT_GE(result.fits.back().segments, 2U);
}

TEST(PiecewiseLinearFit, UnsortedInputGivesTheSameFitAsSorted) {
  const Data d = noisy_polyline({0.0, 0.4, 1.0}, {0.0, 1.0, -1.0}, 300, 0.1, 12);
  std::vector<std::size_t> order(d.x.size());
  for (std::size_t i = 0; i < order.size(); ++i) {
    order[i] = i;
  }
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return d.x[a] < d.x[b]; });
  Data sorted;
  for (const std::size_t i : order) {
    sorted.x.push_back(d.x[i]);
    sorted.y.push_back(d.y[i]);
  }
  const FitResult a = fit_piecewise_linear(d.x, d.y, {});
  const FitResult b = fit_piecewise_linear(sorted.x, sorted.y, {});
  ASSERT_EQ(a.fits.size(), b.fits.size());
  for (std::size_t i = 0; i < a.fits.size(); ++i) {
    EXPECT_EQ(a.fits[i].knots_x, b.fits[i].knots_x);
    EXPECT_DOUBLE_EQ(a.fits[i].sse, b.fits[i].sse);
  }
}

TEST(PiecewiseLinearFit, EvaluationHoldsTheEndValuesOutsideTheKnots) {
  PiecewiseLinearFit fit;
  fit.knots_x = {0.0, 1.0, 3.0};
  fit.knots_y = {2.0, 4.0, 0.0};
  EXPECT_DOUBLE_EQ(fit(-5.0), 2.0);
  EXPECT_DOUBLE_EQ(fit(0.5), 3.0);
  EXPECT_DOUBLE_EQ(fit(2.0), 2.0);
  EXPECT_DOUBLE_EQ(fit(9.0), 0.0);
}

void expect_fit_error(const std::vector<double>& x, const std::vector<double>& y,
                      const FitOptions& options, const std::string& needle) {
  try {
    fit_piecewise_linear(x, y, options);
    ADD_FAILURE() << "expected an InputError mentioning '" << needle << "'";
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), "fit");
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(PiecewiseLinearFit, BadInputsAreInputErrorsNamingFit) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  expect_fit_error({0.0, 1.0, nan}, {0.0, 1.0, 2.0}, {}, "x[2]");
  expect_fit_error({0.0, 1.0, 2.0}, {0.0, inf, 2.0}, {}, "y[1]");
  expect_fit_error({0.0, 1.0, 2.0}, {0.0, 1.0}, {}, "equal lengths");
  expect_fit_error({}, {}, {}, "distinct x");
  expect_fit_error({1.0, 1.0, 1.0}, {0.0, 1.0, 2.0}, {}, "distinct x");
  FitOptions three;
  three.min_segments = 3;
  expect_fit_error({0.0, 1.0, 2.0}, {0.0, 1.0, 0.0}, three, "distinct x");
  FitOptions reversed;
  reversed.min_segments = 4;
  reversed.max_segments = 2;
  expect_fit_error({0.0, 1.0, 2.0}, {0.0, 1.0, 0.0}, reversed, "min_segments");
  FitOptions negative;
  negative.min_segment_length = -1.0;
  expect_fit_error({0.0, 1.0, 2.0}, {0.0, 1.0, 0.0}, negative, "min_segment_length");
  FitOptions too_long;
  too_long.min_segment_length = 5.0;
  expect_fit_error({0.0, 1.0, 2.0}, {0.0, 1.0, 0.0}, too_long, "no segment count");
  EXPECT_THROW(difference_noise_sigma({0.0}, {1.0}), InputError);
}

// A stop (SIGINT in `gearshift fit`) is heard inside the fit: Stopped,
// rather than a fit of every segment count first.
TEST(PiecewiseLinearFit, AStopRequestedThrowsStopped) {
  const Data d = noisy_polyline({0.0, 1.0, 2.0}, {0.0, 1.0, 0.0}, 2000, 0.05, 3);
  std::atomic<bool> stop{true};
  EXPECT_THROW((void)fit_piecewise_linear(d.x, d.y, {}, &stop), Stopped);
}

}  // namespace piecewise_linear_fit_test
}  // namespace
}  // namespace gearshift::fit
