// Extraction accuracy (docs/extraction.md) on the physics recorder (session/recorder.hpp):
// extraction recovers the known model's gates, engaged positions and
// synchronization from noisy recordings of every gear of C635 and C514.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/extract/extraction.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/gearbox/sync_release.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/io/gearbox_model_loader.hpp"
#include "gearshift/io/gearbox_writer.hpp"
#include "gearshift/io/recording.hpp"
#include "gearshift/physics/gearbox_model.hpp"
#include "gearshift/session/recorder.hpp"
#include "gearshift/validation/replay.hpp"
#include "source_tree.hpp"

namespace gearshift::extract {
namespace {
// Its own namespace: in a unity build this file shares a translation unit.
namespace recorder_extraction_test {

// Accuracy bounds of extraction (docs/extraction.md).
constexpr double kGateToleranceM = 0.0005;
constexpr double kEngagedToleranceM = 0.001;
constexpr double kSyncRelativeTolerance = 0.03;

using testing_support::source_dir;

// The maneuvers of the shipped recordings (data/recordings/*-{static,dynamic,crossgate}.csv).
std::vector<session::RecordResult> record_box(const std::string& box) {
  std::vector<session::RecordResult> results;
  for (const std::string maneuver : {"static:all", "dynamic:all", "crossgate"}) {
    session::RecorderOptions options;
    options.model = source_dir() + "/data/models/" + box + ".toml";
    options.maneuver = maneuver;
    options.repetitions = 3;
    options.rate_hz = 500.0;
    options.seed = 1;
    results.push_back(session::record(options));
    results.back().recording.origin = box + "-" + maneuver;
  }
  return results;
}

void expect_recovers_the_model(const std::string& box) {
  const std::vector<session::RecordResult> recorded = record_box(box);
  std::vector<io::Recording> recordings;
  for (const session::RecordResult& r : recorded) {
    recordings.push_back(r.recording);
  }
  const gearbox::GearboxProfile pattern = io::load_gearbox_profile(box);
  const ExtractionResult result = extract_profile(recordings, pattern);
  const session::RecordingTruth& truth = recorded.front().truth;

  for (const session::PlaneTruth& plane : truth.planes) {
    SCOPED_TRACE(box + " plane " + plane.name);
    const auto found = std::find_if(result.planes.begin(), result.planes.end(),
                                    [&](const PlaneResult& p) { return p.name == plane.name; });
    ASSERT_NE(found, result.planes.end());
    EXPECT_NE(found->source, PlaneSource::Pattern);
    EXPECT_NEAR(found->selection_m, plane.selection_m, kGateToleranceM);
  }
  ASSERT_EQ(truth.gears.size(), result.gears.size());
  for (const session::GearTruth& gear_truth : truth.gears) {
    SCOPED_TRACE(box + " gear " + gear_truth.name);
    const auto found = std::find_if(result.gears.begin(), result.gears.end(),
                                    [&](const GearResult& g) { return g.name == gear_truth.name; });
    ASSERT_NE(found, result.gears.end());
    const GearResult& gear = *found;
    EXPECT_GE(gear.used_repetitions, 1u);
    EXPECT_NEAR(gear.engaged_m, gear_truth.engaged_m, kEngagedToleranceM);

    double peak = 0.0;
    double impulse = 0.0;
    std::size_t dynamic = 0;
    for (const session::EngagementTruth& e : recorded[1].truth.engagements) {
      if (e.gear == gear.name && e.dynamic && e.synchronized) {
        peak += e.sync_peak_n;
        impulse += e.sync_impulse_n_s;
        ++dynamic;
      }
    }
    ASSERT_GT(dynamic, 0u);
    peak /= static_cast<double>(dynamic);
    impulse /= static_cast<double>(dynamic);
    // Only the dynamic engagements have a synchronization plateau.
    EXPECT_EQ(gear.dynamic_repetitions, dynamic);
    ASSERT_TRUE(gear.sync_peak_n.has_value());
    ASSERT_TRUE(gear.sync_impulse_n_s.has_value());
    EXPECT_NEAR(*gear.sync_peak_n, peak, kSyncRelativeTolerance * peak);
    EXPECT_NEAR(*gear.sync_impulse_n_s, impulse, kSyncRelativeTolerance * impulse);
  }
  // The profile loads as written.
  const gearbox::GearboxProfile reloaded =
      io::parse_gearbox_profile(io::format_gearbox_profile(result.profile), box + ".toml");
  EXPECT_EQ(reloaded.gears.size(), pattern.gears.size());
}

TEST(ExtractionOnRecorder, RecoversGatesEngagedPositionsAndSyncOfEveryC635Gear) {
  expect_recovers_the_model("c635");
}

TEST(ExtractionOnRecorder, RecoversGatesEngagedPositionsAndSyncOfEveryC514Gear) {
  expect_recovers_the_model("c514");
}

// The second model family (data/models/rd6.toml): a ridge at the lane's edge
// for a neutral detent, no selection springs in the gates, Stribeck
// friction, a softer blocker, R far left and rear at 23 mm pitch.
TEST(ExtractionOnRecorder, RecoversGatesEngagedPositionsAndSyncOfEveryGearOfTheSecondFamily) {
  expect_recovers_the_model("rd6");
}

// Dynamic shifts of the c635 model into gear 1, with the recorder's noise.
session::RecorderOptions c635_dynamic_shifts_to_first(int repetitions) {
  session::RecorderOptions options;
  options.model = source_dir() + "/data/models/c635.toml";
  options.maneuver = "dynamic:1";
  options.repetitions = repetitions;
  options.rate_hz = 500.0;
  options.seed = 1;
  return options;
}

ExtractionResult extract_first_gear_only(const io::Recording& recording) {
  ExtractionOptions extraction;
  extraction.allow_missing_gears = true;
  return extract_profile({recording}, io::load_gearbox_profile("c635"), extraction);
}

// A simulated recording without sensor noise still gives the blocker line
// (least squares where the noise ratio is undefined): before, the zero
// position noise left the sync hold without its line and the push branch
// 9 N off there.
// The recording of c635_dynamic_shifts_to_first(repetitions), made once
// per process: two tests analyse the same three shifts (the physics at
// 20 kHz is most of this suite's time under the sanitizers).
const session::RecordResult& c635_dynamic_recording(int repetitions) {
  static std::map<int, session::RecordResult> recorded;
  auto found = recorded.find(repetitions);
  if (found == recorded.end()) {
    found =
        recorded.emplace(repetitions, session::record(c635_dynamic_shifts_to_first(repetitions)))
            .first;
  }
  return found->second;
}

TEST(ExtractionOnRecorder, NoiseFreeRecordingStillGivesTheBlockerLine) {
  session::RecorderOptions options = c635_dynamic_shifts_to_first(2);
  options.force_noise_n = 0.0;
  options.position_noise_m = 0.0;
  const session::RecordResult recorded = session::record(options);
  const ExtractionResult result = extract_first_gear_only(recorded.recording);
  const auto gear = std::find_if(result.gears.begin(), result.gears.end(),
                                 [](const GearResult& g) { return g.name == "1"; });
  ASSERT_NE(gear, result.gears.end());
  ASSERT_TRUE(gear->blocker_stiffness_n_per_m.has_value());
  // The model's blocker ring with the linkage in series: 100 N/mm.
  EXPECT_NEAR(*gear->blocker_stiffness_n_per_m, 1.0e5, 0.1e5);
}

// After a dynamic shift the knob comes to rest in gear: the renderer then
// gives the branch of its last travel, so both branches must give the force
// it rests with. Before, the push branch ended on the braking of the fast
// free fly, and a knob at rest in gear 1 was pushed toward the end stop
// with 13 N.
TEST(ExtractionOnRecorder, BothBranchesGiveTheForceTheKnobRestsWithInGear) {
  const session::RecordResult& recorded = c635_dynamic_recording(3);
  const ExtractionResult result = extract_first_gear_only(recorded.recording);
  const auto gear = std::find_if(result.profile.gears.begin(), result.profile.gears.end(),
                                 [](const gearbox::GearProfile& g) { return g.name == "1"; });
  ASSERT_NE(gear, result.profile.gears.end());
  // The recorded force along s while the knob rests near the engaged position.
  const io::Recording& rec = recorded.recording;
  double sum = 0.0;
  std::size_t samples = 0;
  for (std::size_t i = 1; i + 1 < rec.size(); ++i) {
    const double s = gear->direction * rec.engagement_m[i];
    const double speed = std::abs(rec.engagement_m[i + 1] - rec.engagement_m[i - 1]) /
                         (rec.time_s[i + 1] - rec.time_s[i - 1]);
    if (std::abs(s - gear->engaged_m) < 0.5e-3 && speed < 0.02) {
      sum += gear->direction * rec.force_engagement_n[i];
      ++samples;
    }
  }
  ASSERT_GT(samples, 100u);
  const double rest_n = sum / static_cast<double>(samples);
  // Within the linkage's friction band (3 N).
  EXPECT_NEAR(gear->push(gear->engaged_m), rest_n, 3.0);
  EXPECT_NEAR(gear->pull(gear->engaged_m), rest_n, 3.0);
}

// A ring that blocked in every dynamic repetition is rendered impulse-timed
// (gearbox::SyncRelease) with the measured impulse; static engagements,
// where only some repetitions hold at the blocker, keep the release of
// their branch.
TEST(ExtractionOnRecorder, DynamicShiftsGiveEveryGearAnImpulseTimedRingAndStaticShiftsDoNot) {
  const auto extract_kind = [](const std::string& kind) {
    std::vector<io::Recording> recordings;
    for (const std::string& name : {kind, std::string("crossgate")}) {
      recordings.push_back(
          io::read_recording(source_dir() + "/data/recordings/c635-" + name + ".csv"));
    }
    return extract_profile(recordings, io::load_gearbox_profile("c635"));
  };
  const ExtractionResult dynamic = extract_kind("dynamic");
  for (std::size_t g = 0; g < dynamic.gears.size(); ++g) {
    SCOPED_TRACE("gear " + dynamic.gears[g].name);
    ASSERT_TRUE(dynamic.gears[g].sync_impulse_n_s.has_value());
    EXPECT_GT(dynamic.profile.gears[g].sync_impulse_n_s, 0.0);
    EXPECT_DOUBLE_EQ(dynamic.profile.gears[g].sync_impulse_n_s, *dynamic.gears[g].sync_impulse_n_s);
    EXPECT_TRUE(gearbox::BlockerLine::of(dynamic.profile.gears[g]).valid);
  }
  const ExtractionResult statics = extract_kind("static");
  for (const gearbox::GearProfile& gear : statics.profile.gears) {
    EXPECT_EQ(gear.sync_impulse_n_s, 0.0) << "gear " << gear.name;
  }
  // One kind each: nothing to warn about (the mixed case is below).
  EXPECT_TRUE(dynamic.warnings.empty()) << dynamic.warnings.front();
  EXPECT_TRUE(statics.warnings.empty()) << statics.warnings.front();
}

// Validated against its own dynamic recording, the profile whose ring lets
// go by impulse halves the error of the same profile released by position,
// and renders the recorded sync impulse.
TEST(ExtractionOnRecorder, ImpulseTimedRingHalvesTheDynamicSelfValidationError) {
  const session::RecordResult& recorded = c635_dynamic_recording(3);
  const ExtractionResult result = extract_first_gear_only(recorded.recording);
  gearbox::GearboxProfile by_position = result.profile;
  for (gearbox::GearProfile& gear : by_position.gears) {
    gear.sync_impulse_n_s = 0.0;
  }
  const auto first_gear = [](const validation::Validation& v) {
    const auto g = std::find_if(v.report.gears.begin(), v.report.gears.end(),
                                [](const validation::GearComparison& c) { return c.gear == "1"; });
    EXPECT_NE(g, v.report.gears.end());
    return *g;
  };
  const validation::GearComparison timed =
      first_gear(validation::validate_profile(result.profile, recorded.recording));
  const validation::GearComparison positioned =
      first_gear(validation::validate_profile(by_position, recorded.recording));
  // Measured: 6.3 % against 15.4 %.
  EXPECT_LT(timed.error.rms_percent, 0.6 * positioned.error.rms_percent);
  ASSERT_TRUE(timed.recorded.sync_impulse_n_s && timed.rendered.sync_impulse_n_s &&
              positioned.rendered.sync_impulse_n_s);
  const double recorded_n_s = *timed.recorded.sync_impulse_n_s;
  // Measured: 0.2 % against 25 % off.
  EXPECT_NEAR(*timed.rendered.sync_impulse_n_s, recorded_n_s, 0.03 * recorded_n_s);
  EXPECT_GT(std::abs(*positioned.rendered.sync_impulse_n_s - recorded_n_s), 0.1 * recorded_n_s);
}

// The recorded hand holds the selection bias spring in the 1-2 gate: the
// spring sits on the selector, so it acts in the gate and in gear as well,
// and the rendered gate must push back with it. Before, the springs were
// rendered in the lane only, and the replay pushed the knob aside into its
// grip with the whole spring force: 27 N RMS across the gate.
TEST(ExtractionOnRecorder, RenderedGateHoldsTheSelectionSpringTheRecordedHandHeld) {
  const session::RecordResult recorded = session::record(c635_dynamic_shifts_to_first(2));
  const io::Recording& rec = recorded.recording;
  double lateral_sum_n = 0.0;
  int in_gate = 0;
  for (std::size_t k = 0; k < rec.size(); ++k) {
    if (rec.engagement_m[k] > 0.010) {
      lateral_sum_n += std::abs(rec.force_selection_n[k]);
      ++in_gate;
    }
  }
  ASSERT_GT(in_gate, 100);
  const double recorded_lateral_n = lateral_sum_n / in_gate;
  // The bias at the 1-2 plane: 10 N preload + 1 N/mm over 19 mm.
  EXPECT_GT(recorded_lateral_n, 20.0);
  const validation::Validation v =
      validation::validate_profile(extract_first_gear_only(rec).profile, rec);
  const auto gear = std::find_if(v.report.gears.begin(), v.report.gears.end(),
                                 [](const validation::GearComparison& c) { return c.gear == "1"; });
  ASSERT_NE(gear, v.report.gears.end());
  // Measured: 1.2 N against 30 N held.
  EXPECT_LT(gear->across_gate.rms_n, 0.1 * recorded_lateral_n);
  EXPECT_LT(v.replay.rms_tracking_error_m, 0.1e-3);
}

// The shipped recordings extract to a complete profile with every gear
// measured and synchronization found in the dynamic file only, and a warning
// that the two kinds of shift were mixed.
TEST(ExtractionOnRecorder, ShippedRecordingsGiveAProfileWithEveryGearMeasured) {
  for (const std::string box : {"c635", "c514"}) {
    SCOPED_TRACE(box);
    std::vector<io::Recording> recordings;
    for (const std::string kind : {"static", "dynamic", "crossgate"}) {
      const std::string path = source_dir() + "/data/recordings/" + box + "-" + kind + ".csv";
      ASSERT_TRUE(std::filesystem::exists(path)) << path << " is shipped with the recorder";
      recordings.push_back(io::read_recording(path));
    }
    const gearbox::GearboxProfile pattern = io::load_gearbox_profile(box);
    const ExtractionResult result = extract_profile(recordings, pattern);
    for (const GearResult& gear : result.gears) {
      EXPECT_FALSE(gear.from_pattern) << gear.name;
      // Every repetition reaches its gear, also those that pause on the way
      // in (the operator braking against the in-gear detent's pull-in).
      EXPECT_EQ(gear.used_repetitions, gear.repetitions.size()) << gear.name;
      EXPECT_TRUE(gear.sync_peak_n.has_value()) << gear.name;
      for (const RepetitionResult& rep : gear.repetitions) {
        EXPECT_EQ(rep.dynamic, rep.recording.find("dynamic") != std::string::npos)
            << gear.name << " " << rep.recording << " repetition " << rep.repetition;
      }
    }
    EXPECT_TRUE(result.crossgate_measured);
    EXPECT_NO_THROW(
        io::parse_gearbox_profile(io::format_gearbox_profile(result.profile), box + ".toml"));
    // Static and dynamic shifts in one extraction: one warning, naming both files.
    ASSERT_EQ(result.warnings.size(), 1u);
    const std::string& warning = result.warnings.front();
    EXPECT_NE(warning.find("static and dynamic shifts mixed"), std::string::npos) << warning;
    EXPECT_NE(warning.find(box + "-static.csv"), std::string::npos) << warning;
    EXPECT_NE(warning.find(box + "-dynamic.csv"), std::string::npos) << warning;
  }
}

// The selection force inside each gate is measured as the gear's curve
// across it (format version 2). RD6's springs let go in the gates, C635's act
// there: the curves say so, and the rendered gates follow. Before, every
// extracted profile kept the springs in the gates: RD6's dynamic
// self-validation was 20-44 % of the peak across the gates of its outer
// planes (17-35 N), against 0.8-1.9 % now.
TEST(ExtractionOnRecorder, CurvesAcrossTheGatesSayWhetherTheSelectionSpringsActThere) {
  const auto extract_dynamic = [](const std::string& box) {
    std::vector<io::Recording> recordings;
    for (const std::string kind : {"dynamic", "crossgate"}) {
      recordings.push_back(
          io::read_recording(source_dir() + "/data/recordings/" + box + "-" + kind + ".csv"));
    }
    return std::make_pair(extract_profile(recordings, io::load_gearbox_profile(box)),
                          recordings.front());
  };
  const auto [rd6, rd6_recording] = extract_dynamic("rd6");
  const auto [c635, c635_recording] = extract_dynamic("c635");
  EXPECT_EQ(rd6.profile.format_version(), 2);
  EXPECT_EQ(rd6.gears_with_across, rd6.gears.size());
  EXPECT_EQ(c635.gears_with_across, c635.gears.size());
  // Deep in each gate (s = 30 mm, between the blocker and the dog teeth,
  // where nothing else acts across), the curve is what the hand holds
  // against the model's mechanism there: nothing in RD6 (but the hand's small
  // aim error), the bias springs in C635.
  for (const auto& [box, result] :
       {std::pair<std::string, const ExtractionResult*>{"rd6", &rd6}, {"c635", &c635}}) {
    const physics::GearboxModel model(io::load_gearbox_model(box));
    for (const gearbox::GearProfile& gear : result->profile.gears) {
      SCOPED_TRACE(box + " gear " + gear.name);
      ASSERT_FALSE(gear.across.empty());
      const physics::ModelGear& truth = model.params().gears[model.params().find_gear(gear.name)];
      const double plane_m = model.params().planes[truth.plane].selection_m;
      const double held_n = -model.elastic_force_at({plane_m, truth.direction * 0.030}).x;
      // 3 N: the hand's aim scatters by 0.2 mm, and the bias spring's soft
      // centre at the rest plane rises 13 N/mm (10 N over 0.75 mm).
      EXPECT_NEAR(gear.across(0.030), held_n, 3.0);
    }
  }
  const validation::Validation v = validation::validate_profile(rd6.profile, rd6_recording);
  ASSERT_EQ(v.report.gears.size(), rd6.profile.gears.size());
  for (const validation::GearComparison& gear : v.report.gears) {
    SCOPED_TRACE("rd6 gear " + gear.gear);
    EXPECT_LT(gear.across_gate.rms_n, 0.032 * gear.peak_force_n);
  }
}

}  // namespace recorder_extraction_test
}  // namespace
}  // namespace gearshift::extract
