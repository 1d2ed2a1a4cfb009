#include <gtest/gtest.h>

#include "gearshift/estimation/velocity_estimator.hpp"

namespace gearshift::estimation {
namespace {

TEST(BackwardDifference, FirstSampleAfterResetGivesZeroVelocity) {
  BackwardDifference estimator;
  estimator.reset(0.25);
  EXPECT_EQ(estimator.update(0.25, 0.001), 0.0);
}

TEST(BackwardDifference, SlopeOfARampIsExact) {
  BackwardDifference estimator;
  estimator.reset(0.0);
  for (int k = 1; k <= 10; ++k) {
    EXPECT_NEAR(estimator.update(0.002 * k, 0.001), 2.0, 1e-9);
  }
}

TEST(BackwardDifference, UnprimedEstimatorDoesNotInventAVelocity) {
  BackwardDifference estimator;
  EXPECT_EQ(estimator.update(5.0, 0.001), 0.0);  // no previous sample
  EXPECT_NEAR(estimator.update(5.001, 0.001), 1.0, 1e-9);
}

TEST(BackwardDifference, NonPositivePeriodGivesZeroInsteadOfInfinity) {
  BackwardDifference estimator;
  estimator.reset(0.0);
  EXPECT_EQ(estimator.update(1.0, 0.0), 0.0);
}

}  // namespace
}  // namespace gearshift::estimation
