#include "gearshift/ethercat_device/feedback_freeze.hpp"

#include <cmath>
#include <cstdint>

#include <gtest/gtest.h>

#include "gearshift/core/random.hpp"

namespace gearshift::ethercat_device {
namespace {

TEST(FeedbackFreeze, TheWindowIsTenMillisecondsAndAtLeastEightCycles) {
  const FeedbackFreezeSettings settings;
  EXPECT_EQ(FeedbackFreezeDetector(settings, 0.00025).window_cycles(), 40);
  EXPECT_EQ(FeedbackFreezeDetector(settings, 0.001).window_cycles(), 10);
  EXPECT_EQ(FeedbackFreezeDetector(settings, 0.002).window_cycles(), 8);
  EXPECT_EQ(FeedbackFreezeDetector(settings, 0.004).window_cycles(), 8);
}

TEST(FeedbackFreeze, APositionStuckWhileTheVelocitySaysItMovesTripsAfterOneWindow) {
  FeedbackFreezeDetector detector({}, 0.001);
  // 5000 counts/s: 5 counts per cycle, 50 over the window.
  int cycles = 0;
  while (!detector.update(1234, 5000.0) && cycles < 100) {
    ++cycles;
  }
  // The first sample has nothing to compare with; then ten unchanged ones.
  EXPECT_EQ(cycles, 10);
  EXPECT_NEAR(detector.integrated_counts(), 50.0, 1e-9);
}

TEST(FeedbackFreeze, MovementClearsItAtOnce) {
  FeedbackFreezeDetector detector({}, 0.001);
  for (int k = 0; k < 20; ++k) {
    detector.update(1234, -5000.0);
  }
  ASSERT_TRUE(detector.frozen());  // the sign does not matter
  EXPECT_FALSE(detector.update(1229, -5000.0));
}

TEST(FeedbackFreeze, AMovingPositionNeverTrips) {
  FeedbackFreezeDetector detector({}, 0.00025);
  for (int k = 0; k < 10000; ++k) {
    // A slow move: one count every third cycle.
    ASSERT_FALSE(detector.update(1000 + k / 3, 1333.0));
  }
}

TEST(FeedbackFreeze, ALeverAtRestNeverTripsHoweverNoisyTheVelocity) {
  // At rest the position is constant and the drive's velocity (filtered
  // from its own position) only rattles around zero: as much as 30 % of a
  // count per cycle of noise, spikes of a full count per cycle both ways.
  for (const double period_s : {0.00025, 0.001, 0.004}) {
    FeedbackFreezeDetector detector({}, period_s);
    Random random(11);
    double previous_noise = 0.0;
    for (int k = 0; k < 40000; ++k) {
      // Differenced noise, as a derivative of a jittering position is.
      const double noise = 0.3 * random.normal();
      double counts_per_cycle = noise - previous_noise;
      previous_noise = noise;
      if (k % 997 == 0) {
        counts_per_cycle += (k % 2 == 0 ? 1.0 : -1.0);
      }
      ASSERT_FALSE(detector.update(369649, counts_per_cycle / period_s))
          << "period " << period_s << " cycle " << k;
    }
  }
}

TEST(FeedbackFreeze, AVelocityBelowTheThresholdDoesNotTrip) {
  // 15 counts over the window: a position that may well not have changed.
  FeedbackFreezeDetector detector({}, 0.001);
  for (int k = 0; k < 100; ++k) {
    ASSERT_FALSE(detector.update(42, 1500.0));
  }
  FeedbackFreezeDetector over({}, 0.001);
  bool tripped = false;
  for (int k = 0; k < 100; ++k) {
    tripped = over.update(42, 1700.0) || tripped;
  }
  EXPECT_TRUE(tripped);
}

TEST(FeedbackFreeze, ANonFiniteVelocityCountsAsNoMotion) {
  FeedbackFreezeDetector detector({}, 0.001);
  for (int k = 0; k < 50; ++k) {
    ASSERT_FALSE(detector.update(7, std::nan("")));
  }
}

}  // namespace
}  // namespace gearshift::ethercat_device
