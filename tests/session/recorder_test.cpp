// The recorder from physics (session/recorder.hpp): determinism, the truth
// it reports against the data it writes, and bad input.
#include "gearshift/session/recorder.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/stopped.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/io/gearbox_model_loader.hpp"
#include "gearshift/io/recording.hpp"

namespace gearshift::session {
namespace {

physics::GearboxModelParams c635() { return io::load_gearbox_model("c635"); }

RecordResult record_c635(const std::string& maneuver, int repetitions, std::uint64_t seed,
                         double rate_hz = 500.0) {
  RecorderOptions options;
  options.maneuver = maneuver;
  options.repetitions = repetitions;
  options.seed = seed;
  options.rate_hz = rate_hz;
  return record(c635(), "data/models/c635.toml", options);
}

std::string input_error_where(const RecorderOptions& options) {
  try {
    record(c635(), "c635", options);
  } catch (const InputError& error) {
    return error.where();
  }
  return "(no error)";
}

const GearTruth& gear_truth(const RecordingTruth& truth, const std::string& name) {
  for (const GearTruth& gear : truth.gears) {
    if (gear.name == name) {
      return gear;
    }
  }
  throw std::runtime_error("no gear " + name);
}

TEST(Recorder, SameSeedGivesTheSameRecordingAndAnotherSeedAnother) {
  const RecordResult a = record_c635("dynamic:3", 1, 7);
  const RecordResult b = record_c635("dynamic:3", 1, 7);
  const RecordResult c = record_c635("dynamic:3", 1, 8);
  EXPECT_EQ(io::format_recording(a.recording), io::format_recording(b.recording));
  EXPECT_EQ(to_json(a.truth).dump(), to_json(b.truth).dump());
  EXPECT_NE(io::format_recording(a.recording), io::format_recording(c.recording));
}

TEST(Recorder, WritesTheContractMetadataAndAFileReadRecordingParses) {
  const RecordResult result = record_c635("static:2;crossgate", 1, 3);
  const std::string path =
      (std::filesystem::temp_directory_path() / "gearshift_recorder_test.csv").string();
  io::write_recording(path, result.recording);
  const io::Recording back = io::read_recording(path);
  std::remove(path.c_str());
  EXPECT_EQ(back.size(), result.recording.size());
  EXPECT_EQ(back.meta("gearbox"), "c635");
  EXPECT_EQ(back.meta("model"), "data/models/c635.toml");
  EXPECT_EQ(back.meta("maneuver"), "static:2;crossgate");
  EXPECT_EQ(back.meta("repetitions"), "1");
  EXPECT_EQ(back.meta("rate_hz"), "500");
  EXPECT_EQ(back.meta("noise"), "force 1.5 N, position 0.05 mm");
  ASSERT_TRUE(back.meta("synthetic").has_value());
  EXPECT_NE(back.meta("synthetic")->find("not a measurement"), std::string::npos);
  // Sampled at the rate asked for.
  EXPECT_NEAR(back.time_s[1] - back.time_s[0], 1.0 / 500.0, 1e-9);
}

TEST(Recorder, TruthSyncPeakAndPlateauShowInTheRecordedData) {
  const RecordResult result = record_c635("dynamic:1,6", 2, 11, 1000.0);
  const io::Recording& rec = result.recording;
  ASSERT_EQ(result.truth.engagements.size(), 4u);
  for (const EngagementTruth& event : result.truth.engagements) {
    SCOPED_TRACE(event.gear + " #" + std::to_string(event.repetition));
    ASSERT_TRUE(event.synchronized);
    EXPECT_TRUE(event.dynamic);
    const GearTruth& gear = gear_truth(result.truth, event.gear);
    // Full synchronization: 0.05-0.5 s (typical range, assumption).
    EXPECT_GT(event.sync_end_s - event.sync_start_s, 0.05);
    EXPECT_LT(event.sync_end_s - event.sync_start_s, 0.5);
    // The noisy force along s peaks near the truth inside the interval, and
    // the knob stands (a plateau) over its second half.
    double noisy_peak = -1e9;
    double low = 1.0;
    double high = -1.0;
    double impulse = 0.0;
    const double middle = 0.5 * (event.sync_start_s + event.sync_end_s);
    for (std::size_t i = 1; i < rec.size(); ++i) {
      const double t = rec.time_s[i];
      if (t < event.sync_start_s || t > event.sync_end_s) {
        continue;
      }
      const double f = gear.direction * rec.force_engagement_n[i];
      noisy_peak = std::max(noisy_peak, f);
      if (rec.time_s[i - 1] >= event.sync_start_s) {
        impulse +=
            0.5 * (f + gear.direction * rec.force_engagement_n[i - 1]) * (t - rec.time_s[i - 1]);
      }
      if (t > middle) {
        const double s = gear.direction * rec.engagement_m[i];
        low = std::min(low, s);
        high = std::max(high, s);
      }
    }
    // The max of ~100 noisy samples near the peak sits a few sigma above it.
    EXPECT_GT(noisy_peak, event.sync_peak_n - 1.5);
    EXPECT_LT(noisy_peak, event.sync_peak_n + 6.0);
    // Noise averages out of the impulse (sigma 1.5 N * sqrt(N) * dt ~ 0.02 N*s).
    EXPECT_NEAR(impulse, event.sync_impulse_n_s, 0.03 * event.sync_impulse_n_s);
    EXPECT_LT(high - low, 0.0008);  // position noise +-3 sigma is 0.3 mm
    // The operator's impulse is the cone's plus what friction takes.
    EXPECT_NEAR(event.sync_impulse_n_s, event.model_sync_impulse_n_s,
                0.1 * event.model_sync_impulse_n_s);
    // After the sync the knob goes in and rests at the engaged position.
    std::vector<double> engaged;
    for (std::size_t i = 0; i < rec.size(); ++i) {
      const double s = gear.direction * rec.engagement_m[i];
      if (rec.time_s[i] > event.sync_end_s && rec.time_s[i] < event.end_s &&
          s > gear.engaged_m - 0.003) {
        engaged.push_back(s);
      }
    }
    ASSERT_GT(engaged.size(), 200u);  // the 0.3 s hold at 1 kHz
    std::nth_element(engaged.begin(), engaged.begin() + engaged.size() / 2, engaged.end());
    EXPECT_NEAR(engaged[engaged.size() / 2], gear.engaged_m, 0.001);
  }
}

TEST(Recorder, StaticEngagementHasAMuchSmallerSyncPeakThanDynamic) {
  const RecordResult result = record_c635("static:3;dynamic:3", 2, 5);
  double static_peak = 0.0;
  double dynamic_peak = 0.0;
  double static_impulse = 0.0;
  double dynamic_impulse = 0.0;
  for (const EngagementTruth& event : result.truth.engagements) {
    (event.dynamic ? dynamic_peak : static_peak) += event.sync_peak_n / 2.0;
    (event.dynamic ? dynamic_impulse : static_impulse) += event.sync_impulse_n_s / 2.0;
  }
  EXPECT_LT(static_peak, 0.5 * dynamic_peak);
  EXPECT_LT(static_impulse, 0.1 * dynamic_impulse);
}

TEST(Recorder, DynamicEngagementStaysInGearWithoutSlammingTheEndStop) {
  // The arm's push fades with the knob's speed (a force-limited source with
  // a velocity limit): after the synchronizer the knob flies into the gear
  // and stays there. Without the limit it went 3 mm into the end stop and
  // rebounded 20-27 mm, out past the profile's engage threshold.
  const physics::GearboxModelParams params = c635();
  const gearbox::GearboxProfile profile = io::load_gearbox_profile("c635");
  const RecordResult result = record_c635("dynamic:all", 1, 3, 1000.0);
  const io::Recording& rec = result.recording;
  ASSERT_EQ(result.truth.engagements.size(), params.gears.size());
  for (const EngagementTruth& event : result.truth.engagements) {
    SCOPED_TRACE("gear " + event.gear);
    const physics::ModelGear& gear = params.gears[params.find_gear(event.gear)];
    const gearbox::GearProfile* rendered = profile.find_gear(event.gear);
    ASSERT_NE(rendered, nullptr);
    const double engaged_m = gear_truth(result.truth, event.gear).engaged_m;
    const auto s_at = [&](std::size_t i) { return gear.direction * rec.engagement_m[i]; };
    std::size_t arrival = rec.size();
    for (std::size_t i = 0; i < rec.size(); ++i) {
      if (rec.time_s[i] >= event.start_s && s_at(i) > engaged_m - 0.001) {
        arrival = i;
        break;
      }
    }
    ASSERT_LT(arrival, rec.size());
    // The 150 ms after the knob arrives in gear (the hold lasts 300 ms).
    double deepest_m = 0.0;
    double shallowest_m = engaged_m;
    for (std::size_t i = arrival; i < rec.size() && rec.time_s[i] < rec.time_s[arrival] + 0.15;
         ++i) {
      deepest_m = std::max(deepest_m, s_at(i));
      shallowest_m = std::min(shallowest_m, s_at(i));
    }
    EXPECT_LT(deepest_m, gear.end_stop_m + 0.001);
    EXPECT_GT(shallowest_m, rendered->engage_threshold_m);
  }
}

TEST(Recorder, CrossgateSweepVisitsEveryPlaneIncludingR) {
  const RecordResult result = record_c635("crossgate", 1, 2);
  EXPECT_TRUE(result.truth.engagements.empty());
  const io::Recording& rec = result.recording;
  for (const PlaneTruth& plane : result.truth.planes) {
    std::size_t near = 0;
    for (std::size_t i = 0; i < rec.size(); ++i) {
      near += std::abs(rec.selection_m[i] - plane.selection_m) < 0.001 ? 1 : 0;
    }
    // The hold at each plane: 0.3 s at 500 Hz.
    EXPECT_GT(near, 100u) << plane.name;
  }
  // Never engaged.
  for (const double e : rec.engagement_m) {
    ASSERT_LT(std::abs(e), 0.004);
  }
}

TEST(Recorder, BadInputNamesTheOption) {
  RecorderOptions options;
  options.maneuver = "dynamic:9";
  EXPECT_EQ(input_error_where(options), "--maneuver");
  options.maneuver = "warp:1";
  EXPECT_EQ(input_error_where(options), "--maneuver");
  options.maneuver = "static:";
  EXPECT_EQ(input_error_where(options), "--maneuver");
  options.maneuver = " ; ";
  EXPECT_EQ(input_error_where(options), "--maneuver");
  options.maneuver = "crossgate:3";
  EXPECT_EQ(input_error_where(options), "--maneuver");
  options.maneuver = "static:1";
  options.repetitions = 0;
  EXPECT_EQ(input_error_where(options), "--repetitions");
  options.repetitions = 1;
  options.rate_hz = 10.0;
  EXPECT_EQ(input_error_where(options), "--rate");
  options.rate_hz = 1000.0;
  options.grip = "iron";
  EXPECT_EQ(input_error_where(options), "--grip");
  options.grip = "firm";
  options.model = "no-such-model";
  try {
    record(options);
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& error) {
    EXPECT_EQ(error.where(), "--model");
  }
}

// A stop (SIGINT in the CLI) ends the recording within a sample of being
// asked: Stopped, and the progress heard no more of it.
TEST(Recorder, AStopRequestedWhileRecordingThrowsStoppedAtOnce) {
  RecorderOptions options;
  options.maneuver = "dynamic:all";
  options.rate_hz = 500.0;
  std::atomic<bool> stop{false};
  double last_heard = 0.0;
  const ProgressCallback progress = [&](double fraction, std::string_view) {
    last_heard = fraction;
    if (fraction >= 0.1) {
      stop = true;
    }
  };
  EXPECT_THROW((void)record(c635(), "c635", options, progress, &stop), Stopped);
  EXPECT_GE(last_heard, 0.1);
  EXPECT_LT(last_heard, 0.12);
}

}  // namespace
}  // namespace gearshift::session
