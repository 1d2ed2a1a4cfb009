#include "gearshift/extract/extraction.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/stopped.hpp"
#include "gearshift/gearbox/curve.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/io/gearbox_writer.hpp"
#include "gearshift/io/recording.hpp"
#include "synthetic_recording.hpp"

namespace gearshift::extract {
namespace {

using testing::make_synthetic_recording;
using testing::SyntheticOptions;
using testing::SyntheticRecording;

// Accuracy bounds of extraction (docs/extraction.md).
constexpr double kGateToleranceM = 0.0005;
constexpr double kEngagedToleranceM = 0.001;
constexpr double kSyncRelativeTolerance = 0.03;

struct TruthPerGear {
  double peak_sum{0.0};
  double impulse_sum{0.0};
  std::size_t dynamic{0};
};

std::map<std::string, TruthPerGear> sync_truth(const SyntheticRecording& data) {
  std::map<std::string, TruthPerGear> truth;
  for (const testing::SyntheticEvent& event : data.truth.events) {
    if (event.dynamic && !event.aborted) {
      TruthPerGear& t = truth[event.gear];
      t.peak_sum += event.sync_peak_n;
      t.impulse_sum += event.sync_impulse_n_s;
      ++t.dynamic;
    }
  }
  return truth;
}

void expect_recovers_truth(const std::string& box, std::uint64_t seed) {
  const gearbox::GearboxProfile pattern = io::load_gearbox_profile(box);
  SyntheticOptions options;
  options.seed = seed;
  const SyntheticRecording data = make_synthetic_recording(pattern, options);
  const ExtractionResult result = extract_profile({data.recording}, pattern);

  ASSERT_EQ(result.planes.size(), pattern.planes.size());
  for (std::size_t p = 0; p < pattern.planes.size(); ++p) {
    SCOPED_TRACE(box + " plane " + pattern.planes[p].name);
    // The sweep covers both sides of every inner gate's detent; the outer
    // ones may fall back to their engagements.
    if (p > 0 && p + 1 < pattern.planes.size()) {
      EXPECT_EQ(result.planes[p].source, PlaneSource::Crossgate);
    } else {
      EXPECT_NE(result.planes[p].source, PlaneSource::Pattern);
    }
    EXPECT_NEAR(result.planes[p].selection_m, data.truth.plane_selection_m[p], kGateToleranceM);
    EXPECT_EQ(result.profile.planes[p].selection_m, result.planes[p].selection_m);
  }
  const std::map<std::string, TruthPerGear> sync = sync_truth(data);
  for (std::size_t g = 0; g < pattern.gears.size(); ++g) {
    const GearResult& gear = result.gears[g];
    SCOPED_TRACE(box + " gear " + gear.name);
    EXPECT_EQ(gear.used_repetitions, options.static_repetitions + options.dynamic_repetitions);
    EXPECT_NEAR(gear.engaged_m, data.truth.engaged_m[g], kEngagedToleranceM);
    EXPECT_EQ(result.profile.gears[g].engaged_m, gear.engaged_m);
    const TruthPerGear& t = sync.at(gear.name);
    ASSERT_EQ(gear.dynamic_repetitions, t.dynamic);
    ASSERT_TRUE(gear.sync_peak_n.has_value());
    ASSERT_TRUE(gear.sync_impulse_n_s.has_value());
    const double peak = t.peak_sum / static_cast<double>(t.dynamic);
    const double impulse = t.impulse_sum / static_cast<double>(t.dynamic);
    EXPECT_NEAR(*gear.sync_peak_n, peak, kSyncRelativeTolerance * peak);
    EXPECT_NEAR(*gear.sync_impulse_n_s, impulse, kSyncRelativeTolerance * impulse);
  }
  EXPECT_TRUE(result.crossgate_measured);
  // No warning, although the file holds static and dynamic repetitions: its
  // static ones pass the ring without a hold, which within a recording that
  // has dynamic ones does not tell a static shift (extract::mixed kinds are
  // recognised from holds far below the sync peak, or from whole recordings).
  EXPECT_TRUE(result.warnings.empty()) << result.warnings.front();
}

TEST(Extraction, RecoversGatesEngagedPositionsAndSyncOfEveryC635Gear) {
  expect_recovers_truth("c635", 11);
}

TEST(Extraction, RecoversGatesEngagedPositionsAndSyncOfEveryC514Gear) {
  expect_recovers_truth("c514", 12);
}

class ExtractionOnC635 : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    pattern_ = new gearbox::GearboxProfile(io::load_gearbox_profile("c635"));
    SyntheticOptions options;
    options.seed = 21;
    data_ = new SyntheticRecording(make_synthetic_recording(*pattern_, options));
    result_ = new ExtractionResult(extract_profile({data_->recording}, *pattern_));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete data_;
    delete pattern_;
  }
  static gearbox::GearboxProfile* pattern_;
  static SyntheticRecording* data_;
  static ExtractionResult* result_;
};
gearbox::GearboxProfile* ExtractionOnC635::pattern_ = nullptr;
SyntheticRecording* ExtractionOnC635::data_ = nullptr;
ExtractionResult* ExtractionOnC635::result_ = nullptr;

TEST_F(ExtractionOnC635, WritesAProfileTheLoaderAcceptsWithBranchesCoveringTheStroke) {
  const gearbox::GearboxProfile& profile = result_->profile;
  const gearbox::GearboxProfile reloaded =
      io::parse_gearbox_profile(io::format_gearbox_profile(profile), "reloaded.toml");
  ASSERT_EQ(reloaded.gears.size(), pattern_->gears.size());
  for (const gearbox::GearProfile& gear : profile.gears) {
    SCOPED_TRACE(gear.name);
    EXPECT_LE(gear.push.min_x(), 0.0);
    EXPECT_GE(gear.push.max_x(), gear.end_stop_m);
    EXPECT_LE(gear.pull.min_x(), 0.0);
    EXPECT_GE(gear.pull.max_x(), gear.end_stop_m);
    EXPECT_GT(gear.end_stop_m, gear.engaged_m);
  }
  EXPECT_EQ(profile.planes[profile.rest_plane].name, "3-4");
}

// The truth the generator renders on a return: the pattern's pull branch
// stretched to the truth engaged position.
double truth_pull_n(const gearbox::GearProfile& gear, double engaged_m, double s) {
  const double profile_s =
      s <= engaged_m ? s * gear.engaged_m / engaged_m : s - engaged_m + gear.engaged_m;
  return gear.pull(profile_s);
}

TEST_F(ExtractionOnC635, FitsPullBranchesThatFollowTheRecordedForce) {
  for (std::size_t g = 0; g < pattern_->gears.size(); ++g) {
    const gearbox::GearProfile& fitted = result_->profile.gears[g];
    const double engaged = data_->truth.engaged_m[g];
    double sum = 0.0;
    int count = 0;
    for (double s = 0.001; s < engaged - 0.001; s += 0.0002) {
      const double error = fitted.pull(s) - truth_pull_n(pattern_->gears[g], engaged, s);
      sum += error * error;
      ++count;
    }
    const double rms = std::sqrt(sum / count);
    // Much below the 1.5 N sample noise and below 3.2 % of a 16 N pull-out.
    EXPECT_LT(rms, 0.5) << "gear " << fitted.name;
  }
}

TEST_F(ExtractionOnC635, PushBranchClimbsTheBlockerAtItsStiffnessToTheMeasuredSyncPeak) {
  for (std::size_t g = 0; g < pattern_->gears.size(); ++g) {
    const GearResult& gear = result_->gears[g];
    const gearbox::GearProfile& fitted = result_->profile.gears[g];
    ASSERT_TRUE(gear.sync_peak_n.has_value());
    ASSERT_TRUE(gear.blocker_stiffness_n_per_m.has_value());
    // The generator's blocker contact: 300 N/mm (synthetic_recording.cpp).
    EXPECT_NEAR(*gear.blocker_stiffness_n_per_m, 300000.0, 30000.0) << gear.name;
    const std::vector<double>& x = fitted.push.x();
    const std::vector<double>& y = fitted.push.y();
    std::size_t top = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (x[i] >= fitted.sync_start_m && x[i] <= fitted.sync_end_m && y[i] > y[top]) {
        top = i;
      }
    }
    EXPECT_NEAR(y[top], *gear.sync_peak_n, 1e-9) << gear.name;
    // The knot before the peak is the foot of the blocker line: the branch
    // rises at the measured stiffness, not as a step or a flat plateau.
    ASSERT_GT(top, 0U);
    const double slope = (y[top] - y[top - 1]) / (x[top] - x[top - 1]);
    EXPECT_NEAR(slope, *gear.blocker_stiffness_n_per_m, 1e-6 * slope) << gear.name;
  }
}

TEST_F(ExtractionOnC635, BothBranchesPassThroughZeroAtNeutral) {
  for (const gearbox::GearProfile& fitted : result_->profile.gears) {
    EXPECT_DOUBLE_EQ(fitted.push(0.0), 0.0) << fitted.name;
    EXPECT_DOUBLE_EQ(fitted.pull(0.0), 0.0) << fitted.name;
    // No step at rest: the next knot is at least 0.25 mm out.
    EXPECT_GE(fitted.push.x()[1], 0.00025 - 1e-12) << fitted.name;
    EXPECT_GE(fitted.pull.x()[1], 0.00025 - 1e-12) << fitted.name;
  }
}

TEST_F(ExtractionOnC635, FitsTheCrossgateCurveToTheSweep) {
  const gearbox::GearboxProfile& profile = result_->profile;
  const gearbox::SelectionProfiles& fitted = profile.selection;
  double sum = 0.0;
  int count = 0;
  for (double x = pattern_->grid.selection_min_m + 0.003;
       x < pattern_->grid.selection_max_m - 0.003; x += 0.0002) {
    const auto side = [](const gearbox::SelectionProfiles& s, double at) {
      return (at - s.reverse_boundary_m) * s.reverse_side > 0.0 ? s.reverse(at) : s.crossgate(at);
    };
    const double error =
        side(fitted, x) - testing::truth_selection_force_n(*pattern_, data_->truth, x);
    sum += error * error;
    ++count;
  }
  EXPECT_LT(std::sqrt(sum / count), 1.0);
  EXPECT_NEAR(fitted.crossgate(fitted.reverse_boundary_m),
              fitted.reverse(fitted.reverse_boundary_m), 1e-9);
}

// A synthetic recording's options for one static shift of every gear.
SyntheticOptions one_static_shift_per_gear(std::uint64_t seed) {
  SyntheticOptions options;
  options.seed = seed;
  options.static_repetitions = 1;
  options.dynamic_repetitions = 0;
  return options;
}

// Crossgate sweeps with the selection linkage's Coulomb friction, which the
// direction-averaged curve cancels only where both sweep directions passed:
// near a sweep's turnaround some bins hold one direction, with the friction
// left in them. The detent centres are taken from bins that hold both.
TEST(Extraction, GatePositionsFromSweepsWithFrictionUseOnlyBinsBothDirectionsPassed) {
  for (const std::string box : {"c635", "c514"}) {
    SCOPED_TRACE(box);
    const gearbox::GearboxProfile pattern = io::load_gearbox_profile(box);
    SyntheticOptions options = one_static_shift_per_gear(31);
    options.force_noise_n = 0.0;
    options.position_noise_m = 0.0;
    SyntheticRecording data = make_synthetic_recording(pattern, options);
    io::Recording& rec = data.recording;
    // 3 N of friction against the selection motion in the lane.
    for (std::size_t i = 1; i + 1 < rec.size(); ++i) {
      const double v = rec.selection_m[i + 1] - rec.selection_m[i - 1];
      if (std::abs(rec.engagement_m[i]) < pattern.grid.neutral_lane_half_width_m &&
          std::abs(v) > 1e-7) {
        rec.force_selection_n[i] += v > 0.0 ? 3.0 : -3.0;
      }
    }
    const ExtractionResult result = extract_profile({rec}, pattern);
    for (std::size_t p = 0; p < pattern.planes.size(); ++p) {
      SCOPED_TRACE(pattern.planes[p].name);
      EXPECT_NEAR(result.planes[p].selection_m, data.truth.plane_selection_m[p], 0.1e-3);
    }
  }
}

// Where both measure a gate, the sweep's detent centre is used and the
// engagements' mean is kept next to it; past 0.5 mm apart, a warning names
// the plane.
TEST(Extraction, AGateWhoseSweepAndEngagementsDisagreeIsWarnedAboutNamingThePlane) {
  const gearbox::GearboxProfile pattern = io::load_gearbox_profile("c635");
  SyntheticRecording data = make_synthetic_recording(pattern, one_static_shift_per_gear(32));
  const ExtractionResult agreeing = extract_profile({data.recording}, pattern);
  ASSERT_TRUE(agreeing.planes[2].engagements_selection_m.has_value());
  const double apart_before_m =
      *agreeing.planes[2].engagements_selection_m - agreeing.planes[2].selection_m;
  ASSERT_LT(std::abs(apart_before_m), 0.0005);
  io::Recording& rec = data.recording;
  // The knob in the 3-4 gate 0.8 mm further off the plane the sweep shows.
  for (std::size_t i = 0; i < rec.size(); ++i) {
    if (std::abs(rec.engagement_m[i]) > pattern.grid.neutral_lane_half_width_m &&
        std::abs(rec.selection_m[i]) < 0.006) {
      rec.selection_m[i] += 0.0008;
    }
  }
  const ExtractionResult result = extract_profile({rec}, pattern);
  const PlaneResult& plane = result.planes[2];
  ASSERT_EQ(plane.name, "3-4");
  EXPECT_EQ(plane.source, PlaneSource::Crossgate);
  ASSERT_TRUE(plane.engagements_selection_m.has_value());
  EXPECT_NEAR(*plane.engagements_selection_m - plane.selection_m - apart_before_m, 0.0008, 1e-5);
  const auto warned =
      std::find_if(result.warnings.begin(), result.warnings.end(),
                   [](const std::string& w) { return w.starts_with("plane 3-4:"); });
  ASSERT_NE(warned, result.warnings.end());
  EXPECT_NE(warned->find("the crossgate sweep puts the gate at"), std::string::npos) << *warned;
  // The other planes agree: no warning for them.
  for (const std::string& w : result.warnings) {
    EXPECT_TRUE(!w.starts_with("plane ") || w.starts_with("plane 3-4:")) << w;
  }
}

TEST(Extraction, WarnsNamingTheRecordingGearAndRepetitionThatNeverEngages) {
  const gearbox::GearboxProfile pattern = io::load_gearbox_profile("c514");
  SyntheticOptions options;
  options.seed = 5;
  options.static_repetitions = 0;
  options.dynamic_repetitions = 3;
  options.gears = {"1", "2", "3", "4", "5", "R"};
  options.aborted = {8};  // third gear in the order, second round: gear 3, repetition 2
  SyntheticRecording data = make_synthetic_recording(pattern, options);
  data.recording.origin = "aborted.csv";
  const ExtractionResult result = extract_profile({data.recording}, pattern);
  ASSERT_EQ(result.warnings.size(), 1u);
  const std::string& warning = result.warnings.front();
  EXPECT_NE(warning.find("aborted.csv"), std::string::npos) << warning;
  EXPECT_NE(warning.find("gear 3"), std::string::npos) << warning;
  EXPECT_NE(warning.find("repetition 2"), std::string::npos) << warning;
  const GearResult& gear3 = result.gears[2];
  ASSERT_EQ(gear3.name, "3");
  EXPECT_EQ(gear3.repetitions.size(), 3u);
  EXPECT_EQ(gear3.used_repetitions, 2u);
  EXPECT_FALSE(gear3.repetitions[1].used);
  EXPECT_NEAR(gear3.engaged_m, data.truth.engaged_m[2], kEngagedToleranceM);
}

TEST(Extraction, AGearWithoutDataIsAnErrorUnlessMissingGearsAreAllowed) {
  const gearbox::GearboxProfile pattern = io::load_gearbox_profile("c635");
  SyntheticOptions options;
  options.gears = {"1", "2", "3", "4", "5", "6"};
  options.static_repetitions = 1;
  options.dynamic_repetitions = 0;
  const SyntheticRecording data = make_synthetic_recording(pattern, options);
  try {
    extract_profile({data.recording}, pattern);
    FAIL() << "expected an InputError for gear R";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("gear R"), std::string::npos) << error.what();
  }
  ExtractionOptions allow;
  allow.allow_missing_gears = true;
  const ExtractionResult result = extract_profile({data.recording}, pattern, allow);
  const GearResult& reverse = result.gears.back();
  ASSERT_EQ(reverse.name, "R");
  EXPECT_TRUE(reverse.from_pattern);
  EXPECT_TRUE(std::any_of(result.warnings.begin(), result.warnings.end(), [](const std::string& w) {
    return w.find("gear R") != std::string::npos;
  }));
  EXPECT_EQ(result.profile.find_gear("R")->push.x(), pattern.find_gear("R")->push.x());
  // R's plane has no engagement, but the crossgate sweep still finds it.
  EXPECT_EQ(result.planes.front().engagements, 0u);
  EXPECT_EQ(result.planes.front().source, PlaneSource::Crossgate);
  EXPECT_NEAR(result.planes.front().selection_m, data.truth.plane_selection_m.front(),
              kGateToleranceM);
}

TEST(Extraction, AnExcursionBeyondThePatternsOuterPlaneIsLeftOutWithAWarningNotMergedIntoIt) {
  // C635's R is left of its 1-2 gate, at -40 mm; C514's pattern has no
  // plane there (its R is right-rear, at +40 mm). R's engagements were
  // merged into the 1-2 gate's gear of their direction, and moved the gate.
  const gearbox::GearboxProfile recorded = io::load_gearbox_profile("c635");
  const gearbox::GearboxProfile pattern = io::load_gearbox_profile("c514");
  SyntheticOptions options;
  options.gears = {"1", "2", "R"};
  options.static_repetitions = 1;
  options.dynamic_repetitions = 0;
  SyntheticRecording data = make_synthetic_recording(recorded, options);
  data.recording.origin = "c635.csv";
  ExtractionOptions allow;
  allow.allow_missing_gears = true;
  const ExtractionResult result = extract_profile({data.recording}, pattern, allow);
  const auto warned =
      std::find_if(result.warnings.begin(), result.warnings.end(), [](const std::string& w) {
        return w.find("more than half the way to its neighbour") != std::string::npos;
      });
  ASSERT_NE(warned, result.warnings.end());
  EXPECT_NE(warned->find("c635.csv: excursion at t = "), std::string::npos) << *warned;
  EXPECT_NE(warned->find("from the nearest plane \"1-2\" of pattern C514"), std::string::npos)
      << *warned;
  // Gears 1 and 2 keep their one repetition each, and their gate where it is.
  ASSERT_EQ(result.gears[0].name, "1");
  ASSERT_EQ(result.gears[1].name, "2");
  EXPECT_EQ(result.gears[0].repetitions.size(), 1u);
  EXPECT_EQ(result.gears[1].repetitions.size(), 1u);
  const std::size_t gate = 1;  // C635's plane 1-2, truth at -20 mm (+ its offset)
  ASSERT_EQ(result.planes[0].name, "1-2");
  EXPECT_NEAR(result.planes[0].selection_m, data.truth.plane_selection_m[gate], 0.0005);
}

TEST(Extraction, CombinesSeveralRecordingsAndNumbersRepetitionsPerRecording) {
  const gearbox::GearboxProfile pattern = io::load_gearbox_profile("c514");
  SyntheticOptions first;
  first.seed = 31;
  first.static_repetitions = 1;
  first.dynamic_repetitions = 0;
  SyntheticOptions second = first;
  second.seed = 32;
  second.static_repetitions = 0;
  second.dynamic_repetitions = 2;
  second.crossgate = false;
  SyntheticRecording a = make_synthetic_recording(pattern, first);
  SyntheticRecording b = make_synthetic_recording(pattern, second);
  a.recording.origin = "static.csv";
  b.recording.origin = "dynamic.csv";
  const ExtractionResult result = extract_profile({a.recording, b.recording}, pattern);
  for (const GearResult& gear : result.gears) {
    ASSERT_EQ(gear.repetitions.size(), 3u) << gear.name;
    EXPECT_EQ(gear.repetitions[0].recording, "static.csv");
    EXPECT_EQ(gear.repetitions[0].repetition, 1u);
    EXPECT_EQ(gear.repetitions[1].recording, "dynamic.csv");
    EXPECT_EQ(gear.repetitions[1].repetition, 1u);
    EXPECT_EQ(gear.repetitions[2].repetition, 2u);
    EXPECT_EQ(gear.dynamic_repetitions, 2u) << gear.name;
    EXPECT_FALSE(gear.repetitions[0].dynamic) << gear.name;
    EXPECT_TRUE(gear.repetitions[1].dynamic) << gear.name;
  }
  EXPECT_EQ(result.samples, a.recording.size() + b.recording.size());
}

// One static engagement of every gear of `pattern`: a quick extraction.
SyntheticRecording one_static_engagement_per_gear(const gearbox::GearboxProfile& pattern) {
  SyntheticOptions options;
  options.static_repetitions = 1;
  options.dynamic_repetitions = 0;
  return make_synthetic_recording(pattern, options);
}

TEST(Extraction, ReportsProgressInOrderEndingAtOne) {
  const gearbox::GearboxProfile pattern = io::load_gearbox_profile("c514");
  const SyntheticRecording data = one_static_engagement_per_gear(pattern);
  std::vector<double> fractions;
  extract_profile({data.recording}, pattern, {}, [&fractions](double fraction, std::string_view) {
    fractions.push_back(fraction);
  });
  ASSERT_GE(fractions.size(), 3u);
  EXPECT_TRUE(std::is_sorted(fractions.begin(), fractions.end()));
  EXPECT_DOUBLE_EQ(fractions.back(), 1.0);
}

// A stop is heard at the next stage (per recording, per gear): Stopped, no
// profile, and no stage after the one that saw it.
TEST(Extraction, AStopRequestedBetweenStagesThrowsStoppedAtTheNextOne) {
  const gearbox::GearboxProfile pattern = io::load_gearbox_profile("c514");
  const SyntheticRecording data = one_static_engagement_per_gear(pattern);
  std::atomic<bool> stop{false};
  std::vector<std::string> stages;
  const ProgressCallback progress = [&](double, std::string_view stage) {
    stages.emplace_back(stage);
    if (stage.find("fitting gear") != std::string_view::npos) {
      stop = true;
    }
  };
  EXPECT_THROW((void)extract_profile({data.recording}, pattern, {}, progress, &stop), Stopped);
  ASSERT_FALSE(stages.empty());
  EXPECT_NE(stages.back().find("fitting gear"), std::string::npos) << stages.back();
}

TEST(Extraction, NoRecordingsIsAnError) {
  EXPECT_THROW(extract_profile({}, io::load_gearbox_profile("c635")), InputError);
}

}  // namespace
}  // namespace gearshift::extract
