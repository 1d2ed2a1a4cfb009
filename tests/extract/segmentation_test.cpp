#include "gearshift/extract/segmentation.hpp"

#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/io/recording.hpp"
#include "synthetic_recording.hpp"

namespace gearshift::extract {
namespace {

using testing::make_synthetic_recording;
using testing::SyntheticOptions;
using testing::SyntheticRecording;

SegmentationOptions options_for(const gearbox::GearboxProfile& profile) {
  SegmentationOptions options;
  options.lane_half_width_m = profile.grid.neutral_lane_half_width_m;
  return options;
}

double time_at(const io::Recording& rec, std::size_t i) { return rec.time_s.at(i); }

TEST(MovingAverage, KeepsAConstantAndAveragesNoiseDown) {
  std::vector<double> t;
  std::vector<double> flat;
  std::vector<double> alternating;
  for (int i = 0; i < 200; ++i) {
    t.push_back(i * 0.001);
    flat.push_back(3.5);
    alternating.push_back(i % 2 == 0 ? 1.0 : -1.0);
  }
  const std::vector<double> a = moving_average(t, flat, 0.005);
  const std::vector<double> b = moving_average(t, alternating, 0.005);
  for (std::size_t i = 0; i < t.size(); ++i) {
    EXPECT_DOUBLE_EQ(a[i], 3.5);
    EXPECT_LE(std::abs(b[i]), 1.0 / 5.0 + 1e-12) << i;  // 11-sample window: |mean| <= 1/11 inside
  }
}

TEST(CentralDifference, GivesTheSlopeOfARamp) {
  std::vector<double> t;
  std::vector<double> x;
  for (int i = 0; i < 100; ++i) {
    t.push_back(0.002 * i);
    x.push_back(0.25 * 0.002 * i - 1.0);
  }
  for (const double v : central_difference(t, x, 0.004)) {
    EXPECT_NEAR(v, 0.25, 1e-9);
  }
}

TEST(FindPlateaus, FindsTheStillRunsLongEnough) {
  std::vector<double> t;
  std::vector<double> x;
  std::vector<double> v;
  for (int i = 0; i < 1000; ++i) {
    t.push_back(0.001 * i);
    // still 0-99, moving 100-299, still 300-319 (too short), moving 320-499, still 500-999
    const bool still = i < 100 || (i >= 300 && i < 320) || i >= 500;
    v.push_back(still ? 0.0 : 0.05);
    x.push_back(i < 100 ? 0.0 : (i >= 500 ? 0.02 : 0.01));
  }
  const std::vector<Plateau> plateaus = find_plateaus(t, x, v, 0.01, 0.03, 0, t.size());
  ASSERT_EQ(plateaus.size(), 2u);
  EXPECT_EQ(plateaus[0].begin, 0u);
  EXPECT_EQ(plateaus[0].end, 100u);
  EXPECT_EQ(plateaus[1].begin, 500u);
  EXPECT_EQ(plateaus[1].end, 1000u);
  EXPECT_DOUBLE_EQ(plateaus[1].position_m, 0.02);
  EXPECT_NEAR(plateaus[1].duration_s(), 0.499, 1e-9);
}

class SegmentationOnSynthetic : public ::testing::Test {
 protected:
  void SetUp() override {
    profile_ = io::load_gearbox_profile("c635");
    SyntheticOptions options;
    options.seed = 7;
    options.static_repetitions = 1;
    options.dynamic_repetitions = 1;
    data_ = make_synthetic_recording(profile_, options);
    seg_ = segment_recording(data_.recording, options_for(profile_));
  }
  gearbox::GearboxProfile profile_;
  SyntheticRecording data_;
  Segmentation seg_;
};

TEST_F(SegmentationOnSynthetic, FindsOneExcursionPerEngagementInItsGateAndDirection) {
  ASSERT_EQ(seg_.excursions.size(), data_.truth.events.size());
  for (std::size_t k = 0; k < seg_.excursions.size(); ++k) {
    const Excursion& x = seg_.excursions[k];
    const gearbox::GearProfile& gear = *profile_.find_gear(data_.truth.events[k].gear);
    SCOPED_TRACE("engagement " + std::to_string(k) + " gear " + gear.name);
    EXPECT_EQ(x.direction, gear.direction);
    EXPECT_NEAR(x.selection_m, data_.truth.plane_selection_m[gear.plane], 0.001);
    EXPECT_TRUE(x.starts_at_rest);
    EXPECT_TRUE(x.ends_at_rest);
    // The excursion runs from the neutral rest (still, within a quarter of the lane)
    // back to it, around the engagement event of the generator.
    EXPECT_LT(std::abs(data_.recording.engagement_m[x.begin]), 0.002);
    EXPECT_LT(std::abs(data_.recording.engagement_m[x.end - 1]), 0.002);
    EXPECT_GE(time_at(data_.recording, x.begin), data_.truth.events[k].start_s - 0.002);
    EXPECT_LE(time_at(data_.recording, x.end - 1), data_.truth.events[k].end_s);
    EXPECT_LT(time_at(data_.recording, x.begin), data_.truth.events[k].start_s + 0.15);
    EXPECT_GT(time_at(data_.recording, x.end - 1), data_.truth.events[k].end_s - 0.15);
  }
}

TEST_F(SegmentationOnSynthetic, FindsTheEngagedHoldAtTheEngagedPosition) {
  for (std::size_t k = 0; k < seg_.excursions.size(); ++k) {
    const Excursion& x = seg_.excursions[k];
    const std::size_t g = static_cast<std::size_t>(profile_.find_gear(data_.truth.events[k].gear) -
                                                   profile_.gears.data());
    ASSERT_TRUE(x.engaged.has_value()) << k;
    EXPECT_NEAR(x.engaged->position_m, data_.truth.engaged_m[g], 0.0002) << k;
    EXPECT_GE(x.engaged->duration_s(), 0.2) << k;  // the generator holds 0.3 s
  }
}

TEST_F(SegmentationOnSynthetic, SplitsADynamicEngagementIntoSixPhasesAndAStaticOneIntoFour) {
  for (std::size_t k = 0; k < seg_.excursions.size(); ++k) {
    const Excursion& x = seg_.excursions[k];
    std::vector<Phase> phases;
    std::size_t covered = x.begin;
    for (const PhaseSpan& span : x.phases) {
      EXPECT_EQ(span.begin, covered) << "phases must tile the excursion";
      covered = span.end;
      phases.push_back(span.phase);
    }
    EXPECT_EQ(covered, x.end);
    if (data_.truth.events[k].dynamic) {
      EXPECT_EQ(phases, (std::vector<Phase>{Phase::Neutral, Phase::FreeTravel, Phase::Sync,
                                            Phase::FreeFly, Phase::Engaged, Phase::Return}))
          << k;
    } else {
      EXPECT_EQ(phases, (std::vector<Phase>{Phase::Neutral, Phase::FreeTravel, Phase::Engaged,
                                            Phase::Return}))
          << k;
    }
  }
}

TEST_F(SegmentationOnSynthetic, PlacesTheSyncPlateauEdgesWithinTwoSamplesOfTheHold) {
  for (std::size_t k = 0; k < seg_.excursions.size(); ++k) {
    const testing::SyntheticEvent& event = data_.truth.events[k];
    if (!event.dynamic) {
      continue;
    }
    const Excursion& x = seg_.excursions[k];
    ASSERT_TRUE(x.sync.has_value()) << k;
    EXPECT_NEAR(x.sync->start_s, event.sync_start_s, 0.0021) << k;
    EXPECT_NEAR(x.sync->end_s, event.sync_end_s, 0.0021) << k;
  }
}

TEST_F(SegmentationOnSynthetic, SyncPlateauStartsAtTheTouchWhenTheKnobBouncesOffTheRing) {
  // The knob touches the ring, bounces 0.6 mm back over 25 ms and settles
  // on it (a fast knob with presliding linkage friction, docs/recorder.md);
  // the force is the recording's. The hold began at the touch.
  constexpr double kPi = 3.14159265358979323846;
  constexpr double kBounceM = 0.0006;
  constexpr double kBounceS = 0.025;
  io::Recording bounced = data_.recording;
  std::vector<std::size_t> dynamic_events;
  for (std::size_t k = 0; k < data_.truth.events.size(); ++k) {
    const testing::SyntheticEvent& event = data_.truth.events[k];
    if (!event.dynamic) {
      continue;
    }
    dynamic_events.push_back(k);
    const gearbox::GearProfile* gear = profile_.find_gear(event.gear);
    ASSERT_NE(gear, nullptr);
    for (std::size_t i = 0; i < bounced.size(); ++i) {
      const double u = (bounced.time_s[i] - event.sync_start_s) / kBounceS;
      if (u > 0.0 && u < 1.0) {
        bounced.engagement_m[i] -= gear->direction * kBounceM * std::sin(kPi * u);
      }
    }
  }
  ASSERT_FALSE(dynamic_events.empty());
  const Segmentation seg = segment_recording(bounced, options_for(profile_));
  ASSERT_EQ(seg.excursions.size(), data_.truth.events.size());
  for (const std::size_t k : dynamic_events) {
    const testing::SyntheticEvent& event = data_.truth.events[k];
    const Excursion& x = seg.excursions[k];
    ASSERT_TRUE(x.sync.has_value()) << k;
    EXPECT_NEAR(x.sync->start_s, event.sync_start_s, 0.0021) << k;
    EXPECT_NEAR(x.sync->end_s, event.sync_end_s, 0.0021) << k;
  }
}

TEST_F(SegmentationOnSynthetic, CrossgateRegistrationsLieInTheLaneOutsideEngagements) {
  ASSERT_FALSE(seg_.crossgate_samples.empty());
  double lowest = 1.0;
  double highest = -1.0;
  for (const std::size_t i : seg_.crossgate_samples) {
    EXPECT_LT(std::abs(data_.recording.engagement_m[i]), profile_.grid.neutral_lane_half_width_m);
    for (const Excursion& x : seg_.excursions) {
      EXPECT_FALSE(i >= x.begin && i < x.end) << i;
    }
    lowest = std::min(lowest, data_.recording.selection_m[i]);
    highest = std::max(highest, data_.recording.selection_m[i]);
  }
  // The generator's sweep reaches 1.5 mm from each lane stop.
  EXPECT_LT(lowest, profile_.grid.selection_min_m + 0.003);
  EXPECT_GT(highest, profile_.grid.selection_max_m - 0.003);
}

TEST(Segmentation, FlagsAnExcursionCutOffByTheEndOfTheRecording) {
  const gearbox::GearboxProfile profile = io::load_gearbox_profile("c514");
  SyntheticOptions options;
  options.gears = {"3"};
  options.static_repetitions = 1;
  options.dynamic_repetitions = 0;
  options.crossgate = false;
  SyntheticRecording data = make_synthetic_recording(profile, options);
  // Cut the recording in the middle of the engaged hold.
  io::Recording cut;
  cut.origin = "cut.csv";
  const double cut_s = data.truth.events[0].end_s - 0.5;
  for (std::size_t i = 0; i < data.recording.size() && data.recording.time_s[i] < cut_s; ++i) {
    cut.push_back(data.recording.time_s[i], data.recording.selection_m[i],
                  data.recording.engagement_m[i], data.recording.force_selection_n[i],
                  data.recording.force_engagement_n[i]);
  }
  const Segmentation seg = segment_recording(cut, options_for(profile));
  ASSERT_EQ(seg.excursions.size(), 1u);
  EXPECT_TRUE(seg.excursions[0].starts_at_rest);
  EXPECT_FALSE(seg.excursions[0].ends_at_rest);
}

TEST(Segmentation, RejectsNonPositiveOptions) {
  const gearbox::GearboxProfile profile = io::load_gearbox_profile("c635");
  SyntheticOptions synthetic;
  synthetic.gears = {"1"};
  synthetic.crossgate = false;
  const SyntheticRecording data = make_synthetic_recording(profile, synthetic);
  SegmentationOptions options = options_for(profile);
  options.smoothing_s = 0.0;
  EXPECT_THROW(segment_recording(data.recording, options), InputError);
}

}  // namespace
}  // namespace gearshift::extract
