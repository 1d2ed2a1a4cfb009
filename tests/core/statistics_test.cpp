#include "gearshift/core/statistics.hpp"

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/core/random.hpp"

namespace gearshift {
namespace {

TEST(Statistics, MedianOfAnEvenCountIsTheMeanOfTheMiddleTwo) {
  EXPECT_DOUBLE_EQ(median({4.0, 1.0, 3.0, 2.0}), 2.5);
  EXPECT_DOUBLE_EQ(median({5.0, 1.0, 3.0}), 3.0);
  EXPECT_DOUBLE_EQ(median({}), 0.0);
}

TEST(Statistics, PopulationDeviationDividesByTheCount) {
  EXPECT_DOUBLE_EQ(mean({1.0, 3.0}), 2.0);
  EXPECT_DOUBLE_EQ(population_deviation({1.0, 3.0}), 1.0);
}

TEST(Statistics, NoiseEstimateIgnoresTheKinksOfAPiecewiseLinearSignal) {
  std::vector<double> y;
  Random noise(3);
  for (int i = 0; i < 4000; ++i) {
    const double x = i % 200 < 100 ? i % 200 : 200 - i % 200;  // triangle wave, 2 kinks/200
    y.push_back(0.5 * x + 2.0 * noise.normal());
  }
  EXPECT_NEAR(noise_standard_deviation(y), 2.0, 0.15);
}

TEST(Statistics, NoiseEstimateOfTooFewSamplesIsZero) {
  EXPECT_DOUBLE_EQ(noise_standard_deviation({1.0, 5.0}), 0.0);
}

TEST(Statistics, DemingSlopeIsUnbiasedWhereLeastSquaresIsAttenuated) {
  // A steep line seen through noise on both axes, as a blocker ring's force
  // against the knob's position: x spread 0.2, noise 0.05 on x and 1.5 on y.
  Random noise(11);
  std::vector<double> x;
  std::vector<double> y;
  for (int i = 0; i < 20000; ++i) {
    const double truth = 0.2 * noise.normal();
    x.push_back(truth + 0.05 * noise.normal());
    y.push_back(10.0 + 100.0 * truth + 1.5 * noise.normal());
  }
  const double ratio = (1.5 * 1.5) / (0.05 * 0.05);
  EXPECT_NEAR(deming_slope(x, y, ratio), 100.0, 2.0);
  // Least squares (ratio -> infinity) is pulled down by 0.2^2 / (0.2^2 + 0.05^2).
  EXPECT_NEAR(deming_slope(x, y, 1e12), 100.0 * 0.04 / 0.0425, 2.0);
  EXPECT_LT(deming_slope(x, y, 1e12), 97.0);
}

TEST(Statistics, DemingSlopeWithExactXIsLeastSquares) {
  const std::vector<double> x{0.0, 1.0, 2.0, 3.0, 4.0};
  const std::vector<double> y{0.1, 2.2, 3.9, 6.3, 7.8};
  const double mx = mean(x);
  const double my = mean(y);
  double sxx = 0.0;
  double sxy = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  EXPECT_NEAR(deming_slope(x, y, std::numeric_limits<double>::infinity()), sxy / sxx, 1e-12);
}

TEST(Statistics, CentredSumsCoverOnlyTheirRange) {
  // The outer 9s lie outside [1, 4): means 2 and 13/3 over the rest.
  const std::vector<double> x{9.0, 1.0, 2.0, 3.0, 9.0};
  const std::vector<double> y{9.0, 2.0, 4.0, 7.0, 9.0};
  const CentredSums sums = centred_sums(x, y, 1, 4);
  EXPECT_NEAR(sums.sxx, 2.0, 1e-12);
  EXPECT_NEAR(sums.syy, 114.0 / 9.0, 1e-12);
  EXPECT_NEAR(sums.sxy, 5.0, 1e-12);
  const CentredSums empty = centred_sums(x, y, 2, 2);
  EXPECT_EQ(empty.sxx, 0.0);
  EXPECT_EQ(empty.sxy, 0.0);
}

TEST(Statistics, DemingSlopeOfUncorrelatedPointsIsNotANumber) {
  EXPECT_TRUE(std::isnan(deming_slope({1.0}, {2.0}, 1.0)));
  EXPECT_TRUE(std::isnan(deming_slope({0.0, 1.0, 0.0, 1.0}, {0.0, 0.0, 1.0, 1.0}, 1.0)));
}

}  // namespace
}  // namespace gearshift
