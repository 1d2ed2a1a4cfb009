// The push/return play operator (gearbox/branch_play.hpp).
#include "gearshift/gearbox/branch_play.hpp"

#include <cmath>

#include <gtest/gtest.h>

namespace gearshift::gearbox {
namespace {

constexpr double kBandM = 0.0005;

TEST(BranchPlay, PushStaysOnThePushBranchAndTheReturnBlendsLinearlyOverTheBand) {
  BranchPlay play{+1, 0.0};
  for (double s = 0.0; s <= 0.02; s += 0.0001) {
    EXPECT_EQ(play.update(s, kBandM), 0.0) << s;
  }
  // Back from the extremum at 20 mm: a quarter, then half of the band.
  EXPECT_NEAR(play.update(0.02 - 0.25 * kBandM, kBandM), 0.25, 1e-12);
  EXPECT_NEAR(play.update(0.02 - 0.5 * kBandM, kBandM), 0.5, 1e-12);
  EXPECT_EQ(play.travel, +1);
  // The full band: travel has turned, the return branch alone.
  EXPECT_EQ(play.update(0.02 - 1.01 * kBandM, kBandM), 1.0);
  EXPECT_EQ(play.travel, -1);
  EXPECT_EQ(play.update(0.01, kBandM), 1.0);
}

TEST(BranchPlay, BlendIsRateIndependentAndNeverJumpsMoreThanTheTravelOverTheBand) {
  // The same path sampled coarsely and finely ends at the same blend, and
  // no step moves the blend by more than |ds| / band.
  const auto path = [](double u) { return 0.01 + 0.002 * std::sin(6.0 * u) + 0.0003 * u; };
  for (const int steps : {50, 5000}) {
    BranchPlay play{+1, path(0.0)};
    double blend = play.update(path(0.0), kBandM);
    double s_previous = path(0.0);
    for (int k = 1; k <= steps; ++k) {
      const double s = path(static_cast<double>(k) / steps);
      const double next = play.update(s, kBandM);
      EXPECT_LE(std::abs(next - blend), std::abs(s - s_previous) / kBandM + 1e-12);
      blend = next;
      s_previous = s;
    }
    BranchPlay fine{+1, path(0.0)};
    for (int k = 0; k <= 20000; ++k) {
      fine.update(path(static_cast<double>(k) / 20000), kBandM);
    }
    EXPECT_NEAR(blend, fine.blend_at(path(1.0), kBandM), 0.02) << steps << " steps";
  }
}

TEST(BranchPlay, ZeroBandSwitchesBranchesAtTheReversal) {
  BranchPlay play{+1, 0.0};
  EXPECT_EQ(play.update(0.01, 0.0), 0.0);
  EXPECT_EQ(play.update(0.0099, 0.0), 1.0);
  EXPECT_EQ(play.update(0.0100, 0.0), 0.0);
}

}  // namespace
}  // namespace gearshift::gearbox
