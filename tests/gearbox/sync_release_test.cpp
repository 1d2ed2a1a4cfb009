// The impulse-timed release of the blocker ring (gearbox/sync_release.hpp).
#include "gearshift/gearbox/sync_release.hpp"

#include <cmath>

#include <gtest/gtest.h>

namespace gearshift::gearbox {
namespace {

constexpr double kDt = 0.001;
constexpr double kImpulseNs = 6.0;

// A push branch with a blocker line as extraction writes it: the pre-sync
// ramp to 20 N at 16.0 mm (the foot), the line to 80 N at 16.6 mm (100 N/mm),
// the branch after the ring at 16.9 mm (35 N), then the free fly.
GearProfile gear_with_ring(double impulse_n_s) {
  GearProfile gear;
  gear.sync_start_m = 0.015;
  gear.sync_end_m = 0.0175;
  gear.sync_impulse_n_s = impulse_n_s;
  gear.push = Curve({0.0, 0.014, 0.016, 0.0166, 0.0169, 0.05}, {0.0, 5.0, 20.0, 80.0, 35.0, 5.0},
                    Interpolation::Linear, "push");
  return gear;
}

TEST(BlockerLine, IsTheRiseToTheLargestPushForceInsideTheSyncWindow) {
  const BlockerLine line = BlockerLine::of(gear_with_ring(kImpulseNs));
  ASSERT_TRUE(line.valid);
  EXPECT_DOUBLE_EQ(line.foot_m, 0.016);
  EXPECT_DOUBLE_EQ(line.peak_m, 0.0166);
  EXPECT_DOUBLE_EQ(line.peak_n, 80.0);
  EXPECT_DOUBLE_EQ(line.release_m, 0.0169);
  EXPECT_DOUBLE_EQ(line.release_n, 35.0);
  EXPECT_NEAR(line.stiffness_n_per_m, 1.0e5, 1e-6);
}

TEST(BlockerLine, APlateauOfEqualKnotsIsHeldToItsEnd) {
  GearProfile gear = gear_with_ring(kImpulseNs);
  gear.push = Curve({0.0, 0.0155, 0.016, 0.0168, 0.018, 0.05}, {0.0, 15.0, 60.0, 60.0, 18.0, 4.0},
                    Interpolation::Linear, "push");
  const BlockerLine line = BlockerLine::of(gear);
  ASSERT_TRUE(line.valid);
  EXPECT_DOUBLE_EQ(line.foot_m, 0.0155);
  EXPECT_DOUBLE_EQ(line.peak_m, 0.0168);
  EXPECT_DOUBLE_EQ(line.release_m, 0.018);
  EXPECT_NEAR(line.stiffness_n_per_m, 45.0 / 0.0005, 1e-6);
}

// Holds the knob at s with the full push on the ring until it indexes;
// returns the time that took (or -1 if it did not within 10 s).
double time_to_release(double s_m) {
  const GearProfile gear = gear_with_ring(kImpulseNs);
  const BlockerLine line = BlockerLine::of(gear);
  SyncRelease ring;
  for (int k = 1; k <= 10000; ++k) {
    ring.push_n(gear, line, s_m, 1.0, kDt);
    if (ring.released()) {
      return k * kDt;
    }
  }
  return -1.0;
}

TEST(SyncRelease, RingIndexesWhenThePushHasGivenTheImpulseSoAHarderPushReleasesSooner) {
  // On the line at 40 N and at 70 N: t = J / F (docs/gearbox-rendering.md).
  const double soft_s = time_to_release(0.016 + 20.0 / 1.0e5);
  const double hard_s = time_to_release(0.016 + 50.0 / 1.0e5);
  EXPECT_NEAR(soft_s, kImpulseNs / 40.0, 1.5 * kDt);
  EXPECT_NEAR(hard_s, kImpulseNs / 70.0, 1.5 * kDt);
}

TEST(SyncRelease, BlockingRingIsAWallBeyondThePeakAndTheReleasedForceNeverRises) {
  const GearProfile gear = gear_with_ring(kImpulseNs);
  const BlockerLine line = BlockerLine::of(gear);
  SyncRelease ring;
  // 0.2 mm beyond the peak the line goes on: 80 + 20 N, where the branch as
  // written has already dropped toward 35 N.
  EXPECT_NEAR(ring.push_n(gear, line, 0.0168, 1.0, kDt), 100.0, 1e-9);
  EXPECT_LT(gear.push(0.0168), 60.0);
  SyncRelease at_rest;
  const double s_m = 0.0163;  // 50 N on the line
  double before_n = 0.0;
  while (!at_rest.released()) {
    before_n = at_rest.push_n(gear, line, s_m, 1.0, kDt);
  }
  EXPECT_NEAR(before_n, 50.0, 1e-9);
  // Indexed: where the knob stands the force drops to the branch after the
  // ring (35 N), and follows the branch from there on.
  EXPECT_NEAR(at_rest.push_n(gear, line, s_m, 1.0, kDt), 35.0, 1e-9);
  EXPECT_NEAR(at_rest.push_n(gear, line, 0.0161, 1.0, kDt), 30.0, 1e-9);  // never above the line
  EXPECT_NEAR(at_rest.push_n(gear, line, 0.03, 1.0, kDt), gear.push(0.03), 1e-12);
}

TEST(SyncRelease, ReturnBlendPushesLessOnTheRingAndBackBeforeTheRingItBlocksAgain) {
  const GearProfile gear = gear_with_ring(kImpulseNs);
  const BlockerLine line = BlockerLine::of(gear);
  const double s_m = 0.0162;  // 40 N
  SyncRelease half;
  for (int k = 0; k < 100; ++k) {
    half.push_n(gear, line, s_m, 0.5, kDt);
  }
  EXPECT_NEAR(half.impulse_n_s(), 0.5 * 40.0 * 100 * kDt, 1e-9);
  SyncRelease ring;
  while (!ring.released()) {
    ring.push_n(gear, line, s_m, 1.0, kDt);
  }
  ring.push_n(gear, line, 0.010, 0.0, kDt);  // back toward neutral, before sync_start
  EXPECT_FALSE(ring.released());
  EXPECT_EQ(ring.impulse_n_s(), 0.0);
  EXPECT_NEAR(ring.push_n(gear, line, 0.0168, 1.0, kDt), 100.0, 1e-9);
}

TEST(SyncRelease, PushOnThePreSyncRampCountsFromTheStartOfTheWindow) {
  const GearProfile gear = gear_with_ring(kImpulseNs);
  const BlockerLine line = BlockerLine::of(gear);
  SyncRelease ring;
  // Before the window nothing counts; on the ramp below the blocker line's
  // foot (15.5 mm: 16.25 N) the struts already load the cone.
  ring.push_n(gear, line, 0.0145, 1.0, kDt);
  EXPECT_EQ(ring.impulse_n_s(), 0.0);
  for (int k = 0; k < 100; ++k) {
    EXPECT_NEAR(ring.push_n(gear, line, 0.0155, 1.0, kDt), 16.25, 1e-9);
  }
  EXPECT_NEAR(ring.impulse_n_s(), 16.25 * 100 * kDt, 1e-9);
  EXPECT_FALSE(ring.released());
}

TEST(SyncRelease, ForcedPastTheSyncWindowTheRingCountsAsIndexed) {
  const GearProfile gear = gear_with_ring(kImpulseNs);
  const BlockerLine line = BlockerLine::of(gear);
  SyncRelease ring;
  EXPECT_NEAR(ring.push_n(gear, line, 0.018, 1.0, kDt), gear.push(0.018), 1e-12);
  EXPECT_TRUE(ring.released());
}

TEST(SyncRelease, WithoutAnImpulseTheBranchIsThePositionProfile) {
  const GearProfile gear = gear_with_ring(0.0);
  const BlockerLine line = BlockerLine::of(gear);
  SyncRelease ring;
  for (double s = 0.0; s < 0.05; s += 0.0001) {
    EXPECT_EQ(ring.push_n(gear, line, s, 1.0, kDt), gear.push(s)) << s;
  }
  EXPECT_FALSE(ring.released());
}

}  // namespace
}  // namespace gearshift::gearbox
