#include "gearshift/session/penetration_attribution.hpp"

#include <gtest/gtest.h>

namespace gearshift::session {
namespace {

using Verdict = PenetrationAttribution::Verdict;
constexpr double kPeriodS = 0.001;

TEST(PenetrationAttribution, APenetrationWithoutAnyMissedReadingIsUnexplained) {
  PenetrationAttribution a;
  EXPECT_EQ(a.observe(0.000, false, false), Verdict::none);
  EXPECT_EQ(a.observe(0.001, false, true), Verdict::unexplained);
  EXPECT_EQ(a.observe(0.002, false, true), Verdict::unexplained);
}

TEST(PenetrationAttribution, AnEpisodeBegunWithinTheAftermathIsTheSilencesToItsLastTick) {
  PenetrationAttribution a;
  for (int i = 0; i < 4; ++i) {  // 4 ms of silence
    EXPECT_EQ(a.observe(i * kPeriodS, true, false), Verdict::none);
  }
  // The knob is still moving into the wall when the torque is back.
  const double first_s = 0.003 + kSilenceAftermathS - 0.0001;
  EXPECT_EQ(a.observe(first_s, false, true), Verdict::after_missed_readings);
  // The whole episode, however long the wall takes to push the knob out.
  EXPECT_EQ(a.observe(first_s + 0.050, false, true), Verdict::after_missed_readings);
}

TEST(PenetrationAttribution, AnEpisodeBegunAfterTheAftermathIsUnexplained) {
  PenetrationAttribution a;
  a.observe(0.000, true, false);
  EXPECT_EQ(a.observe(0.001, false, false), Verdict::none);
  EXPECT_EQ(a.observe(0.0011 + kSilenceAftermathS, false, true), Verdict::unexplained);
}

TEST(PenetrationAttribution, AMissedReadingInsideAnEpisodeExplainsItFromThenOn) {
  PenetrationAttribution a;
  EXPECT_EQ(a.observe(0.000, false, true), Verdict::unexplained);
  EXPECT_EQ(a.observe(0.001, true, false), Verdict::none);  // no render: the episode goes on
  EXPECT_EQ(a.observe(0.002, false, true), Verdict::after_missed_readings);
}

TEST(PenetrationAttribution, TheFirstRenderWithoutPenetrationEndsTheEpisode) {
  PenetrationAttribution a;
  a.observe(0.000, true, false);
  EXPECT_EQ(a.observe(0.001, false, true), Verdict::after_missed_readings);
  EXPECT_EQ(a.observe(0.002, false, false), Verdict::none);
  // Judged anew, long after the silence.
  EXPECT_EQ(a.observe(0.100, false, true), Verdict::unexplained);
}

TEST(PenetrationAttribution, ALongerSilenceHasALongerAftermath) {
  PenetrationAttribution a;
  for (int i = 0; i <= 40; ++i) {  // 40 ms without a reading
    a.observe(i * kPeriodS, true, false);
  }
  const double aftermath_s = kSilenceAftermathS + kAftermathPerSilence * 0.040;
  EXPECT_EQ(a.observe(0.040 + aftermath_s - 0.001, false, true), Verdict::after_missed_readings);
  EXPECT_EQ(a.observe(0.040 + aftermath_s + 0.001, false, false), Verdict::none);
  EXPECT_EQ(a.observe(0.040 + aftermath_s + 0.002, false, true), Verdict::unexplained);
}

TEST(PenetrationAttribution, OnlyASilenceOfAMillisecondOrMoreSilencesWhatFollows) {
  PenetrationAttribution a;
  a.observe(0.0, false, false);
  EXPECT_FALSE(a.silenced(0.0));
  // Two lost cycles at 4 kHz: 0.5 ms without a reading.
  a.observe(0.00025, true, false);
  a.observe(0.0005, true, false);
  EXPECT_FALSE(a.silenced(0.0005));
  a.observe(0.00075, false, false);
  EXPECT_FALSE(a.silenced(0.00075));
  // Five: 1.25 ms.
  for (int i = 1; i <= 5; ++i) {
    a.observe(0.001 + i * 0.00025, true, false);
  }
  a.observe(0.0025, false, false);
  EXPECT_TRUE(a.silenced(0.0025));
  const double aftermath_s = kSilenceAftermathS + kAftermathPerSilence * 0.00125;
  EXPECT_TRUE(a.silenced(0.0025 + aftermath_s - 0.0001));
  EXPECT_FALSE(a.silenced(0.0025 + aftermath_s + 0.0001));
}

TEST(PenetrationAttribution, ASingleLostCycleAtOneKilohertzSilencesNothing) {
  PenetrationAttribution a;
  a.observe(0.000, false, false);
  a.observe(0.001, true, false);  // 1 ms, but one cycle
  a.observe(0.002, false, false);
  EXPECT_FALSE(a.silenced(0.002));
  a.observe(0.003, true, false);  // two cycles in a row: 2 ms
  a.observe(0.004, true, false);
  a.observe(0.005, false, false);
  EXPECT_TRUE(a.silenced(0.005));
}

}  // namespace
}  // namespace gearshift::session
