// Validation (docs/validation.md): replaying a recording on a profile
// and comparing rendered with recorded force. Until the physics recorder and
// extraction exist, the recording comes from the simulation session's rig: a
// stiff test robot pushes and returns gears of the simulated thesis-akd lever
// rendering a shipped profile, the knob's position and the robot's force on
// it are logged every cycle, and sensor noise as the recorder adds it
// (1.5 N, 0.05 mm) is laid on top. Validating the same profile against that
// recording is item 4's property (a profile against its own recordings); a
// different gearbox, or the same with a stronger synchronizer, must show a
// clearly larger error. The metrics are checked on a synthetic recording
// with known answers.
#include "gearshift/validation/replay.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/random.hpp"
#include "gearshift/core/stopped.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/io/recording.hpp"
#include "gearshift/session/simulation_session.hpp"
#include "gearshift/validation/shift_quality.hpp"

namespace gearshift::validation {
namespace {
// Its own namespace: in a unity build this file shares a translation unit.
namespace replay_test {

using gearbox::GearboxProfile;

// Force differences under ~3.2 % go unnoticed (Giacomin & Mackenzie 2001).
constexpr double kItem4BoundPercent = 3.2;
// The recorder's sensor noise (docs/recorder.md).
constexpr double kForceNoiseN = 1.5;
constexpr double kPositionNoiseM = 0.00005;

std::string number(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", value);
  return buffer;
}

// The recording's operator: a stiff test robot following the maneuver plan
// (minimum-jerk moves, no anticipation of the gearbox), its force measured at
// the knob (no attached mass). Against the synchronizer it lags and builds up
// its push on the steep pre-sync ramp while the knob nearly stops, as a knob
// held by a blocker ring does, until it breaks through. Its damping
// (400 N s/m) keeps the rendered pre-sync ramp (156 N/mm in c635) passive
// at 1 kHz (b > K T / 2 = 78 N s/m, Colgate & Schenkel): with a human grip's 5-30
// N s/m the knob chatters on that ramp, and a limit cycle is no recording a
// replay can reproduce sample by sample.
sim::GripPreset recording_grip() {
  sim::GripPreset grip;
  grip.name = "test-robot";
  grip.mass_kg = 0.0;
  grip.stiffness_n_per_m = 30000.0;
  grip.damping_n_s_per_m = 400.0;
  grip.max_force_n = 300.0;
  return grip;
}

// A recording made on the simulation session's rig (thesis-akd, the profile
// rendered with TDPA on the walls and identified ripple compensation): every
// cycle the true knob position and the operator's force on it, then
// Gaussian sensor noise as the recorder adds it.
io::Recording record_session(const std::string& gearbox, const std::vector<std::string>& maneuver,
                             std::uint64_t seed) {
  const GearboxProfile profile = io::load_gearbox_profile(gearbox);
  const sim::LeverModel model = io::load_device_preset("thesis-akd");
  session::SimulationOptions options{};
  options.device = "thesis-akd";
  options.gearbox = gearbox;
  options.stability = "tdpa";
  options.ripple_compensation = "identify";
  options.seed = seed;
  const double rate_hz = session::resolve_control_rate(model, std::nullopt);
  session::SimulationRig rig(model, options, rate_hz, &profile);
  sim::SimulatedOperator robot(
      recording_grip(),
      sim::ManeuverPlan::compile(maneuver, session::shift_pattern_from(profile), Vec2{}));
  rig.plant().attach_load(&robot);
  rig.loop().enable(0.0);
  io::Recording recording;
  recording.origin = "session:" + gearbox;
  recording.add_meta("gearbox", profile.name);
  recording.add_meta("synthetic", "simulation session, test robot, thesis-akd");
  Random noise(seed * 7919 + 1);
  control::TelemetrySample discard{};
  const auto cycles = static_cast<std::uint64_t>((robot.plan().duration_s() + 0.2) * rate_hz);
  for (std::uint64_t k = 0; k < cycles; ++k) {
    rig.cycle(static_cast<double>(k) * rig.period_s());
    while (rig.telemetry().try_pop(discard)) {
    }
    const sim::PlantTruth& truth = rig.plant().truth();
    recording.push_back(truth.time_s, truth.knob_position_m.x + kPositionNoiseM * noise.normal(),
                        truth.knob_position_m.y + kPositionNoiseM * noise.normal(),
                        truth.load_force_n.x + kForceNoiseN * noise.normal(),
                        truth.load_force_n.y + kForceNoiseN * noise.normal());
  }
  rig.loop().disable();
  return recording;
}

// Push-and-return of gear `gear` of the profile's pattern: into its plane in
// the lane, hold, in, hold engaged, out, hold.
std::vector<std::string> push_and_return(const GearboxProfile& profile, const std::string& name,
                                         double speed_m_s) {
  const gearbox::GearProfile& gear = *profile.find_gear(name);
  const std::string plane = number(profile.planes[gear.plane].selection_m);
  const std::string speed = number(speed_m_s);
  return {"move:" + plane + ",0:" + speed,
          "hold:0.3",
          "move:" + plane + "," + number(gear.direction * gear.engaged_m) + ":" + speed,
          "hold:0.3",
          "move:" + plane + ",0:" + speed,
          "hold:0.3"};
}

// The c635 self-validation recording: push-and-return of gears 1 and 3 at a
// 0.1 m/s peak set-point speed, after a 0.4 s hold while the session's force
// ramp-in ends. Shared by the tests (made once).
const io::Recording& c635_recording() {
  static const io::Recording recording = [] {
    const GearboxProfile profile = io::load_gearbox_profile("c635");
    std::vector<std::string> maneuver = {"hold:0.4"};
    for (const char* gear : {"1", "3"}) {
      const std::vector<std::string> steps = push_and_return(profile, gear, 0.1);
      maneuver.insert(maneuver.end(), steps.begin(), steps.end());
    }
    return record_session("c635", maneuver, 11);
  }();
  return recording;
}

void print_report(const char* label, const ValidationReport& report) {
  for (const GearComparison& g : report.gears) {
    std::printf(
        "[ %s ] gear %s: %zu samples, peak %.1f N, rms %.2f N = %.2f %% (raw %.2f N), "
        "travel %.2f N = %.2f %%\n",
        label, g.gear.c_str(), g.error.samples, g.peak_force_n, g.error.rms_n, g.error.rms_percent,
        g.error.raw_rms_n, g.travel_error.rms_n, g.travel_error.rms_percent);
    for (const PhaseComparison& p : g.phases) {
      std::printf("[ %s ]    %-16s %s %5zu samples rms %.2f N = %.2f %%\n", label,
                  to_string(p.phase), to_string(p.stroke), p.error.samples, p.error.rms_n,
                  p.error.rms_percent);
    }
  }
  std::printf("[ %s ] crossgate: %zu samples rms %.2f N = %.2f %% of %.1f N; noise %.2f/%.2f N\n",
              label, report.crossgate.error.samples, report.crossgate.error.rms_n,
              report.crossgate.error.rms_percent, report.crossgate.peak_force_n,
              report.force_noise_n[0], report.force_noise_n[1]);
}

// The c635 profile with every synchronizer knot's force scaled (the
// pre-sync ramp's top, the plateau and the drop's start).
GearboxProfile c635_with_sync_scaled(double factor) {
  GearboxProfile profile = io::load_gearbox_profile("c635");
  for (gearbox::GearProfile& gear : profile.gears) {
    std::vector<double> x = gear.push.x();
    std::vector<double> y = gear.push.y();
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (x[i] >= gear.sync_start_m && x[i] <= gear.sync_end_m + kUnblockMarginM) {
        y[i] *= factor;
      }
    }
    gear.push = gearbox::Curve(x, y, gear.push.interpolation(), "test");
  }
  return profile;
}

const Validation& self_validation() {
  static const Validation v = validate_profile(io::load_gearbox_profile("c635"), c635_recording());
  return v;
}

const PhaseComparison* find_phase(const GearComparison& gear, Phase phase, Stroke stroke) {
  for (const PhaseComparison& p : gear.phases) {
    if (p.phase == phase && p.stroke == stroke) {
      return &p;
    }
  }
  return nullptr;
}

TEST(Validation, ProfileAgainstItsOwnRecordingIsWithinItem4Bound) {
  const Validation& v = self_validation();
  print_report("self", v.report);
  std::printf("[ self ] tracking rms %.3f mm max %.3f mm, fault %s\n",
              v.replay.rms_tracking_error_m * 1e3, v.replay.max_tracking_error_m * 1e3,
              v.replay.fault.c_str());
  ASSERT_EQ(v.replay.fault, "none");
  EXPECT_EQ(v.replay.violations.total(), 0U);
  // The replay engaged the gears the recording engaged, in order.
  EXPECT_EQ(v.replay.gears_reached, (std::vector<std::string>{"1", "3"}));
  ASSERT_EQ(v.report.gears.size(), 2U);
  for (const GearComparison& g : v.report.gears) {
    EXPECT_EQ(g.engagements, 1) << "gear " << g.gear;
    EXPECT_LT(g.error.rms_percent, kItem4BoundPercent) << "gear " << g.gear;
    EXPECT_LT(g.travel_error.rms_percent, kItem4BoundPercent) << "gear " << g.gear;
    EXPECT_LE(g.travel_error.rms_n, g.error.raw_rms_n) << "gear " << g.gear;
    RecordProperty("rms_percent_gear_" + g.gear, number(g.error.rms_percent));
    RecordProperty("travel_rms_percent_gear_" + g.gear, number(g.travel_error.rms_percent));
  }
  ASSERT_TRUE(v.report.worst_rms_percent.has_value());
  EXPECT_LT(*v.report.worst_rms_percent, kItem4BoundPercent);
  // The grip went where the recording went (the noise is 0.05 mm).
  EXPECT_LT(v.replay.rms_tracking_error_m, 0.1e-3);
}

TEST(Validation, NoiseEstimateRecoversTheSensorNoise) {
  const ValidationReport& report = self_validation().report;
  EXPECT_NEAR(report.force_noise_n[0], kForceNoiseN, 0.1 * kForceNoiseN);
  EXPECT_NEAR(report.force_noise_n[1], kForceNoiseN, 0.1 * kForceNoiseN);
  // Removing the noise lowers the RMS, never raises it.
  for (const GearComparison& g : report.gears) {
    EXPECT_LE(g.error.rms_n, g.error.raw_rms_n);
    EXPECT_GT(g.error.raw_rms_n, 0.0);
  }
}

TEST(Validation, StrongerSynchronizerShowsAClearlyLargerError) {
  const Validation& self = self_validation();
  const Validation scaled = validate_profile(c635_with_sync_scaled(1.3), c635_recording());
  print_report("sync x1.3", scaled.report);
  ASSERT_EQ(scaled.report.gears.size(), 2U);
  for (std::size_t i = 0; i < 2; ++i) {
    const GearComparison& a = self.report.gears[i];
    const GearComparison& b = scaled.report.gears[i];
    ASSERT_EQ(a.gear, b.gear);
    // The gear's RMS at least doubles, and the error sits in the sync phase
    // of the push: the plateau is 30 % stronger there.
    EXPECT_GT(b.error.rms_percent, 2.0 * a.error.rms_percent) << "gear " << a.gear;
    EXPECT_GT(b.travel_error.rms_percent, 2.0 * a.travel_error.rms_percent) << "gear " << a.gear;
    const PhaseComparison* sync_self = find_phase(a, Phase::Sync, Stroke::Push);
    const PhaseComparison* sync_scaled = find_phase(b, Phase::Sync, Stroke::Push);
    ASSERT_NE(sync_self, nullptr);
    ASSERT_NE(sync_scaled, nullptr);
    EXPECT_GT(sync_scaled->error.rms_percent, 3.0 * sync_self->error.rms_percent);
    EXPECT_GT(sync_scaled->error.rms_percent, 10.0);
    // The other phases of the push are untouched.
    const PhaseComparison* fly_self = find_phase(a, Phase::FreeFly, Stroke::Push);
    const PhaseComparison* fly_scaled = find_phase(b, Phase::FreeFly, Stroke::Push);
    ASSERT_NE(fly_self, nullptr);
    ASSERT_NE(fly_scaled, nullptr);
    EXPECT_LT(fly_scaled->error.rms_percent, kItem4BoundPercent);
    // The metrics show it too: the rendered sync peak is ~1.3 x the recorded.
    ASSERT_TRUE(b.rendered.sync_peak_n && b.recorded.sync_peak_n);
    EXPECT_GT(*b.rendered.sync_peak_n, 1.15 * *b.recorded.sync_peak_n) << "gear " << a.gear;
  }
  ASSERT_TRUE(scaled.report.worst_rms_percent && self.report.worst_rms_percent);
  EXPECT_GT(*scaled.report.worst_rms_percent, kItem4BoundPercent);
  ASSERT_TRUE(scaled.report.worst_travel_rms_percent);
  EXPECT_GT(*scaled.report.worst_travel_rms_percent, kItem4BoundPercent);
}

TEST(Validation, AnotherGearboxShowsAClearlyLargerError) {
  const Validation& self = self_validation();
  const Validation other = validate_profile(io::load_gearbox_profile("c514"), c635_recording());
  print_report("c514", other.report);
  ASSERT_FALSE(other.report.gears.empty());
  ASSERT_TRUE(other.report.worst_rms_percent && self.report.worst_rms_percent);
  EXPECT_GT(*other.report.worst_rms_percent, kItem4BoundPercent);
  EXPECT_GT(*other.report.worst_rms_percent, 2.0 * *self.report.worst_rms_percent);
  for (const GearComparison& g : other.report.gears) {
    EXPECT_GT(g.travel_error.rms_percent, kItem4BoundPercent) << "gear " << g.gear;
  }
  // Larger, but not plainly another gearbox's (C514's gears 1 and 3 are
  // within 8-9 % of C635's); and never the profile's own recording.
  EXPECT_EQ(another_gearbox_warning(other.report), "");
  EXPECT_EQ(another_gearbox_warning(self.report), "");
}

ValidationReport report_with_travel_errors(const std::vector<double>& percents) {
  ValidationReport report;
  report.profile = "C514";
  report.recording = "other.csv";
  const char* names[] = {"1", "2", "3", "4", "5", "6", "R"};
  for (std::size_t i = 0; i < percents.size(); ++i) {
    GearComparison gear;
    gear.gear = names[i];
    gear.travel_error.rms_percent = percents[i];
    report.gears.push_back(gear);
  }
  return report;
}

TEST(Validation, AGearOffByMoreThanItsPeakOrHalfTheGearsPastFiftyPercentIsAnotherGearbox) {
  EXPECT_EQ(another_gearbox_warning(report_with_travel_errors({118.0, 9.0, 12.0})),
            "other.csv: the recording looks like another gearbox than C514: along the travel, "
            "gear 1 118 % of 3 recorded (a recording of the profile's own gearbox stays well "
            "under 50 % of each gear's peak force)");
  EXPECT_EQ(another_gearbox_warning(report_with_travel_errors({55.4, 51.7, 20.0, 57.1})),
            "other.csv: the recording looks like another gearbox than C514: along the travel, "
            "gears 1 55 %, 2 52 %, 4 57 % of 4 recorded (a recording of the profile's own "
            "gearbox stays well under 50 % of each gear's peak force)");
}

TEST(Validation, AProfileOfTheRecordedKindOfGearboxOrOneGearPastFiftyPercentIsNoOtherGearbox) {
  // C635 on its model's static recording, whose synchronizer is a third as strong.
  EXPECT_EQ(another_gearbox_warning(
                report_with_travel_errors({46.8, 59.3, 52.7, 41.8, 26.3, 23.9, 41.9})),
            "");
  EXPECT_EQ(another_gearbox_warning(report_with_travel_errors({70.0, 3.0, 4.0, 5.0})), "");
  EXPECT_EQ(another_gearbox_warning(ValidationReport{}), "");
}

TEST(Validation, ReplayIsDeterministicForASeed) {
  const GearboxProfile profile = io::load_gearbox_profile("c635");
  // A short piece of the recording: the first gear's push.
  io::Recording piece;
  piece.origin = "piece";
  const io::Recording& full = c635_recording();
  for (std::size_t i = 0; i < full.size() && full.time_s[i] < 1.6; ++i) {
    piece.push_back(full.time_s[i], full.selection_m[i], full.engagement_m[i],
                    full.force_selection_n[i], full.force_engagement_n[i]);
  }
  const ReplayResult a = replay_recording(profile, piece);
  const ReplayResult b = replay_recording(profile, piece);
  ASSERT_EQ(a.rendered.size(), piece.size());
  EXPECT_EQ(a.rendered.time_s, piece.time_s);
  EXPECT_EQ(a.rendered.force_engagement_n, b.rendered.force_engagement_n);
  EXPECT_EQ(a.rendered.engagement_m, b.rendered.engagement_m);
}

// A stop ends the replay within a control cycle of being asked: Stopped, and
// no comparison runs on half a replay.
TEST(Validation, AStopRequestedDuringTheReplayThrowsStoppedAtOnce) {
  std::atomic<bool> stop{false};
  double last_heard = 0.0;
  const ProgressCallback progress = [&](double fraction, std::string_view stage) {
    EXPECT_EQ(stage, "replaying");
    last_heard = fraction;
    if (fraction >= 0.05) {
      stop = true;
    }
  };
  EXPECT_THROW((void)validate_profile(io::load_gearbox_profile("c635"), c635_recording(), {},
                                      progress, &stop),
               Stopped);
  EXPECT_GE(last_heard, 0.05);
  EXPECT_LT(last_heard, 0.07);
}

TEST(Validation, RecordingOutsideTheWorkspaceIsAnInputErrorNamingTheLine) {
  io::Recording rec = io::parse_recording(
      "time_s,selection_m,engagement_m,force_selection_n,force_engagement_n\n"
      "0,0,0,0,0\n"
      "0.001,0,0.5,0,0\n",
      "far.csv");
  try {
    (void)replay_recording(io::load_gearbox_profile("c635"), rec);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), "far.csv:3");
    EXPECT_NE(std::string(e.what()).find("workspace"), std::string::npos) << e.what();
  }
}

TEST(Validation, RenderedRecordingWithAnotherTimeBaseIsAnInputError) {
  const GearboxProfile profile = io::load_gearbox_profile("c635");
  io::Recording a;
  io::Recording b;
  a.origin = "a";
  b.origin = "b";
  for (int i = 0; i < 10; ++i) {
    a.push_back(0.001 * i, 0, 0, 0, 0);
    b.push_back(0.001 * i + (i == 5 ? 0.0004 : 0.0), 0, 0, 0, 0);
  }
  EXPECT_THROW((void)compare_recordings(profile, a, b), InputError);
  b.time_s.pop_back();
  EXPECT_THROW((void)compare_recordings(profile, a, b), InputError);
}

TEST(Validation, ReportJsonHasGearsPhasesMetricsAndWorst) {
  const nlohmann::json j = to_json(self_validation().report);
  ASSERT_TRUE(j.contains("gears"));
  ASSERT_EQ(j["gears"].size(), 2U);
  const nlohmann::json& g = j["gears"][0];
  EXPECT_EQ(g["gear"], "1");
  EXPECT_TRUE(g["rms_n"].is_number());
  EXPECT_TRUE(g["rms_percent"].is_number());
  EXPECT_DOUBLE_EQ(g["standstill"]["rms_n"].get<double>(),
                   self_validation().report.gears[0].standstill.rms_n);
  ASSERT_TRUE(g["phases"].is_array());
  ASSERT_FALSE(g["phases"].empty());
  EXPECT_TRUE(g["phases"][0].contains("phase"));
  EXPECT_TRUE(g["phases"][0].contains("stroke"));
  EXPECT_TRUE(g["metrics"]["recorded"]["sync_peak_n"].is_number());
  EXPECT_TRUE(g["metrics"]["rendered"]["sync_impulse_n_s"].is_number());
  EXPECT_TRUE(j["worst_rms_percent"].is_number());
  EXPECT_DOUBLE_EQ(j["worst_rms_percent"].get<double>(),
                   std::max(j["gears"][0]["rms_percent"].get<double>(),
                            j["gears"][1]["rms_percent"].get<double>()));
}

// ---------------------------------------------------------------------------
// Shift-quality metrics on a synthetic recording with known answers: c635's
// 1-2 plane (selection -20 mm), noise-free, sampled at 1 kHz.

constexpr double kDt = 0.001;
constexpr double kSyncHoldS = 0.15;
constexpr double kSyncS = 0.016;     // inside c635's window [15, 17] mm
constexpr double kSyncPeakN = 80.0;  // 5 N + a 75 N half sine
constexpr double kApproachSpeed = 0.08;
constexpr double kSpeed = 0.1;
constexpr double kBumpS = 0.031;
constexpr double kBumpHalfWidthM = 0.0015;
constexpr double kBumpPeakN = 20.0;  // 5 N + a 15 N raised cosine
constexpr double kDetentPeakN = 12.0;
constexpr double kPullOutPeakN = 12.0;
constexpr double kPlayM = 0.001;  // selection range while engaged

// One engagement: into the 1-2 plane through the lane, push in (neutral
// detent, free travel, a synchronizer hold at 16 mm, free fly, a second bump
// at 31 mm), hold engaged at 50 mm with the selection rattling in its play,
// pull out (in-gear detent at 48 mm), back across the lane. `direction`
// +1: gear 1, -1: gear 2.
void append_engagement(io::Recording& rec, int direction, double sync_hold_s = kSyncHoldS) {
  double t = rec.size() > 0 ? rec.time_s.back() + kDt : 0.0;
  const double plane = -0.02;
  const double d = direction;
  const auto add = [&](double sel, double s, double fx, double fs) {
    rec.push_back(t, sel, d * s, fx, d * fs);
    t += kDt;
  };
  constexpr double kPi = 3.14159265358979323846;
  // Across the lane toward -selection: a 20 N half sine against the bias.
  for (int i = 0; i < 200; ++i) {
    add(plane * i / 200.0, 0.0, -20.0 * std::sin(kPi * i / 200.0), 0.0);
  }
  for (int i = 0; i < 100; ++i) {
    add(plane, 0.0, 0.0, 0.0);
  }
  // Push to the synchronizer.
  for (double s = 0.0; s < kSyncS; s += kApproachSpeed * kDt) {
    const double detent = s < 0.006 ? 7.0 * std::sin(kPi * s / 0.006) : 0.0;
    add(plane, s, 0.0, 5.0 + detent);
  }
  const int hold = static_cast<int>(std::lround(sync_hold_s / kDt));
  for (int i = 0; i <= hold; ++i) {
    add(plane, kSyncS, 0.0, 5.0 + (kSyncPeakN - 5.0) * std::sin(kPi * i / hold));
  }
  // Free fly, second bump, final engagement.
  for (double s = kSyncS + kSpeed * kDt; s < 0.05; s += kSpeed * kDt) {
    const double x = (s - kBumpS) / kBumpHalfWidthM;
    const double bump =
        std::abs(x) < 1.0 ? 0.5 * (kBumpPeakN - 5.0) * (1.0 + std::cos(kPi * x)) : 0.0;
    add(plane, s, 0.0, 5.0 + bump);
  }
  for (int i = 0; i < 300; ++i) {
    add(plane + 0.5 * kPlayM * std::sin(2.0 * kPi * 10.0 * i * kDt), 0.05, 0.0, 0.0);
  }
  // Pull out: -3 N plus the in-gear detent between 46 and 50 mm.
  for (double s = 0.05 - kSpeed * kDt; s > 0.0; s -= kSpeed * kDt) {
    const double detent =
        s > 0.046 ? (kPullOutPeakN - 3.0) * std::sin(kPi * (0.05 - s) / 0.004) : 0.0;
    add(plane, s, 0.0, -3.0 - detent);
  }
  for (int i = 0; i < 100; ++i) {
    add(plane, 0.0, 0.0, 0.0);
  }
  // Back across the lane: 15 N toward +selection.
  for (int i = 0; i < 200; ++i) {
    add(plane * (1.0 - i / 200.0), 0.0, 15.0 * std::sin(kPi * i / 200.0), 0.0);
  }
  for (int i = 0; i < 100; ++i) {
    add(0.0, 0.0, 0.0, 0.0);
  }
}

io::Recording synthetic_recording(int direction, int repetitions, double sync_hold_s = kSyncHoldS) {
  io::Recording rec;
  rec.origin = "synthetic";
  for (int r = 0; r < repetitions; ++r) {
    append_engagement(rec, direction, sync_hold_s);
  }
  rec.check();
  return rec;
}

// Expected impulse: the hold's half sine (peak - 5) * T * 2 / pi plus 5 N
// over the time s spends inside [15, 17] mm: the hold and 1 mm on each side.
double expected_sync_impulse_n_s() {
  constexpr double kPi = 3.14159265358979323846;
  const double inside_s = kSyncHoldS + 0.001 / kApproachSpeed + 0.001 / kSpeed;
  return 5.0 * inside_s + (kSyncPeakN - 5.0) * kSyncHoldS * 2.0 / kPi;
}

// Expected push effort: 5 N over 50 mm, the neutral detent's half sine
// (7 N over 6 mm) and the bump's raised cosine (15 N over 3 mm); the
// synchronizer hold does no work (ds = 0).
double expected_effort_j() {
  constexpr double kPi = 3.14159265358979323846;
  return 5.0 * 0.05 + 7.0 * 0.006 * 2.0 / kPi + (kBumpPeakN - 5.0) * kBumpHalfWidthM;
}

TEST(ShiftQuality, SyntheticEngagementGivesItsKnownMetrics) {
  const GearboxProfile profile = io::load_gearbox_profile("c635");
  const io::Recording rec = synthetic_recording(+1, 2);
  const ShiftQuality q = compute_shift_quality(rec, profile);
  ASSERT_EQ(q.gears.size(), 1U);
  const GearMetrics& m = q.gears[0];
  EXPECT_EQ(m.gear, "1");
  EXPECT_EQ(m.engagements, 2);
  ASSERT_TRUE(m.sync_peak_n && m.sync_impulse_n_s && m.second_bump_peak_n && m.second_bump_ratio &&
              m.effort_j && m.neutral_detent_peak_n && m.in_gear_detent_peak_n && m.hysteresis_n &&
              m.free_play_m);
  EXPECT_NEAR(*m.sync_peak_n, kSyncPeakN, 0.01 * kSyncPeakN);
  EXPECT_NEAR(*m.sync_impulse_n_s, expected_sync_impulse_n_s(), 0.01 * expected_sync_impulse_n_s());
  EXPECT_NEAR(*m.second_bump_peak_n, kBumpPeakN, 0.02 * kBumpPeakN);
  EXPECT_NEAR(*m.second_bump_ratio, kBumpPeakN / kSyncPeakN, 0.03 * kBumpPeakN / kSyncPeakN);
  EXPECT_NEAR(*m.effort_j, expected_effort_j(), 0.01 * expected_effort_j());
  EXPECT_NEAR(*m.neutral_detent_peak_n, kDetentPeakN, 0.02 * kDetentPeakN);
  EXPECT_NEAR(*m.in_gear_detent_peak_n, kPullOutPeakN, 0.02 * kPullOutPeakN);
  EXPECT_NEAR(*m.hysteresis_n, 5.0 - (-3.0), 0.05);
  EXPECT_NEAR(*m.free_play_m, kPlayM, 0.02 * kPlayM);
  ASSERT_TRUE(q.crossgate.peak_toward_negative_n && q.crossgate.peak_toward_positive_n);
  EXPECT_NEAR(*q.crossgate.peak_toward_negative_n, 20.0, 0.2);
  EXPECT_NEAR(*q.crossgate.peak_toward_positive_n, 15.0, 0.15);
}

// The travel error: the difference of the two force-travel characteristics
// (the error's mean per kTravelBinM bin of s), weighted by samples.

// The recorded engagement of gear 1 with its force changed by `change`
// (sample index, s) on the rendered side.
template <typename Change>
io::Recording with_rendered_force(const io::Recording& recorded, Change change) {
  io::Recording rendered = recorded;
  for (std::size_t k = 0; k < rendered.size(); ++k) {
    rendered.force_engagement_n[k] += change(k, rendered.engagement_m[k]);
  }
  return rendered;
}

TEST(Validation, TravelErrorIgnoresJitterThatAveragesOutAtEachPosition) {
  const GearboxProfile profile = io::load_gearbox_profile("c635");
  const io::Recording recorded = synthetic_recording(+1, 3);
  // +-2 N from one sample to the next: 2 N RMS in time, no bias anywhere.
  const io::Recording rendered =
      with_rendered_force(recorded, [](std::size_t k, double) { return k % 2 == 0 ? 2.0 : -2.0; });
  const ValidationReport report = compare_recordings(profile, recorded, rendered);
  ASSERT_EQ(report.gears.size(), 1U);
  const GearComparison& gear = report.gears[0];
  EXPECT_NEAR(gear.error.rms_n, 2.0, 0.05);
  EXPECT_LT(gear.travel_error.rms_n, 0.25 * gear.error.rms_n);
  EXPECT_EQ(gear.travel_error.samples, gear.error.samples);
}

TEST(Validation, TravelErrorKeepsASystematicDifferenceWithItsShareOfTheSamples) {
  const GearboxProfile profile = io::load_gearbox_profile("c635");
  const io::Recording recorded = synthetic_recording(+1, 3);
  // 3 N more from 30 mm on: the same at every visit of those positions.
  const io::Recording rendered =
      with_rendered_force(recorded, [](std::size_t, double s) { return s >= 0.03 ? 3.0 : 0.0; });
  const ValidationReport report = compare_recordings(profile, recorded, rendered);
  ASSERT_EQ(report.gears.size(), 1U);
  const GearComparison& gear = report.gears[0];
  // The sample RMS is 3 N * sqrt(share of the gear's samples beyond 30 mm);
  // the travel error keeps all of it (bins cross 30 mm only at smoothed
  // corners).
  EXPECT_GT(gear.error.rms_n, 1.0);
  EXPECT_NEAR(gear.travel_error.rms_n, gear.error.rms_n, 0.03 * gear.error.rms_n);
  EXPECT_NEAR(gear.travel_error.rms_percent, 100.0 * gear.travel_error.rms_n / gear.peak_force_n,
              1e-9);
}

TEST(Validation, EachBranchHasItsOwnErrorAlongTheTravel) {
  const GearboxProfile profile = io::load_gearbox_profile("c635");
  const io::Recording recorded = synthetic_recording(+1, 3);
  // 3 N more while the knob moves toward the gear only: the push curve is
  // off, the pull curve is not.
  io::Recording rendered = recorded;
  for (std::size_t k = 0; k + 1 < rendered.size(); ++k) {
    if (recorded.engagement_m[k + 1] > recorded.engagement_m[k] + 1e-6) {
      rendered.force_engagement_n[k] += 3.0;
    }
  }
  const ValidationReport report = compare_recordings(profile, recorded, rendered);
  ASSERT_EQ(report.gears.size(), 1U);
  const GearComparison& gear = report.gears[0];
  const ForceError& push = gear.branch_travel_error[0];
  const ForceError& pull = gear.branch_travel_error[1];
  EXPECT_GT(push.samples, 0U);
  EXPECT_GT(pull.samples, 0U);
  EXPECT_EQ(push.samples + pull.samples, gear.travel_error.samples);
  EXPECT_GT(push.rms_n, 1.5);
  EXPECT_LT(pull.rms_n, 0.5 * push.rms_n);
  EXPECT_EQ(report.worst_branch, "gear 1 push");
  EXPECT_DOUBLE_EQ(*report.worst_branch_travel_percent, push.rms_percent);
}

TEST(Validation, ShiftQualityMetricsAreComparedInPercentAgainstTheDiscriminationThreshold) {
  const GearboxProfile profile = io::load_gearbox_profile("c635");
  const io::Recording recorded = synthetic_recording(+1, 3);
  const ValidationReport same = compare_recordings(profile, recorded, recorded);
  ASSERT_EQ(same.gears.size(), 1U);
  ASSERT_GT(same.metrics_compared, 0U);
  EXPECT_EQ(same.metrics_within_threshold, same.metrics_compared);
  EXPECT_EQ(*same.worst_metric_percent, 0.0);
  // 6 % more force everywhere: every force metric 6 % off, above 3.2 %.
  io::Recording rendered = recorded;
  for (double& f : rendered.force_engagement_n) {
    f *= 1.06;
  }
  const ValidationReport report = compare_recordings(profile, recorded, rendered);
  const std::vector<MetricComparison>& metrics = report.gears[0].metrics;
  const auto sync_peak =
      std::find_if(metrics.begin(), metrics.end(),
                   [](const MetricComparison& m) { return m.key == "sync_peak_n"; });
  ASSERT_NE(sync_peak, metrics.end());
  ASSERT_TRUE(sync_peak->error_percent.has_value());
  EXPECT_NEAR(*sync_peak->error_percent, 6.0, 0.01);
  EXPECT_GT(*sync_peak->error_percent, kDiscriminationThresholdPercent);
  EXPECT_LT(report.metrics_within_threshold, report.metrics_compared);
  EXPECT_GE(*report.worst_metric_percent, 6.0 - 0.01);
  // In the JSON, next to the values.
  const nlohmann::json j = to_json(report);
  EXPECT_NEAR(j["gears"][0]["metric_errors_percent"]["sync_peak_n"].get<double>(), 6.0, 0.01);
  EXPECT_EQ(j["discrimination_threshold_percent"].get<double>(), 3.2);
  EXPECT_TRUE(j["gears"][0]["branches"]["push"]["rms_percent"].is_number());
}

TEST(Validation, TravelErrorRemovesTheRecordedNoiseLeftInEachBin) {
  const GearboxProfile profile = io::load_gearbox_profile("c635");
  const io::Recording clean = synthetic_recording(+1, 3);
  io::Recording noisy = clean;
  Random noise(7);
  for (double& f : noisy.force_engagement_n) {
    f += kForceNoiseN * noise.normal();
  }
  // Rendered = the noise-free force: nothing is wrong but the sensor noise.
  const ValidationReport report = compare_recordings(profile, noisy, clean);
  ASSERT_EQ(report.gears.size(), 1U);
  const GearComparison& gear = report.gears[0];
  EXPECT_GT(gear.travel_error.raw_rms_n, 0.2 * kForceNoiseN);
  EXPECT_LT(gear.travel_error.rms_n, 0.2 * kForceNoiseN);
  EXPECT_LE(gear.travel_error.rms_n, gear.travel_error.raw_rms_n);
}

// The standstill figure: the recorded force's variation while the knob
// stood still, which a rendering driven by the position cannot follow.

TEST(Validation, StandstillFigureIsTheForceThatChangedWhileTheKnobStoodStill) {
  const GearboxProfile profile = io::load_gearbox_profile("c635");
  constexpr int kRepetitions = 3;
  // A long hold, so that the few samples around it that the smoothing
  // draws into the run weigh little.
  constexpr double kHoldS = 0.6;
  const io::Recording recorded = synthetic_recording(+1, kRepetitions, kHoldS);
  // Rendered = recorded: no error, but the synchronizer holds stay what they are.
  const ValidationReport report = compare_recordings(profile, recorded, recorded);
  ASSERT_EQ(report.gears.size(), 1U);
  const GearComparison& gear = report.gears[0];
  EXPECT_LT(gear.error.raw_rms_n, 1e-9);
  // Each hold stands at 16 mm while its force runs through a 75 N half sine.
  constexpr double kPi = 3.14159265358979323846;
  const int hold = static_cast<int>(std::lround(kHoldS / kDt));
  double sum = 0.0;
  double sum_sq = 0.0;
  for (int i = 0; i <= hold; ++i) {
    const double f = 5.0 + (kSyncPeakN - 5.0) * std::sin(kPi * i / hold);
    sum += f;
    sum_sq += f * f;
  }
  const double n_hold = hold + 1.0;
  const double hold_sq = sum_sq - sum * sum / n_hold;
  const double expected_n =
      std::sqrt(kRepetitions * hold_sq / static_cast<double>(gear.error.samples));
  // Those few samples and the line of force on s through their smoothed
  // positions take up 0.7 % of it.
  EXPECT_NEAR(gear.standstill.rms_n, expected_n, 0.01 * expected_n);
  EXPECT_NEAR(gear.standstill.rms_percent, 100.0 * gear.standstill.rms_n / gear.peak_force_n, 1e-9);
}

TEST(Validation, StandstillFigureBoundsTheErrorOfEveryRenderingThatFollowsThePosition) {
  const GearboxProfile profile = io::load_gearbox_profile("c635");
  const io::Recording recorded = synthetic_recording(+1, 3);
  // The best a function of (s, direction of travel) can do: the recorded
  // force's mean per 0.1 mm of s and stroke.
  std::map<std::pair<long, bool>, std::pair<double, int>> bins;
  const auto key = [&](std::size_t k) {
    const bool out = k > 0 && recorded.engagement_m[k] < recorded.engagement_m[k - 1];
    return std::make_pair(std::lround(std::floor(recorded.engagement_m[k] / 1e-4)), out);
  };
  for (std::size_t k = 0; k < recorded.size(); ++k) {
    auto& bin = bins[key(k)];
    bin.first += recorded.force_engagement_n[k];
    ++bin.second;
  }
  const std::vector<std::function<double(std::size_t, double)>> renderings{
      [](std::size_t, double) { return 0.0; }, [](std::size_t, double s) { return 800.0 * s; },
      [&](std::size_t k, double) {
        const auto& bin = bins.at(key(k));
        return bin.first / bin.second;
      }};
  for (std::size_t r = 0; r < renderings.size(); ++r) {
    io::Recording rendered = recorded;
    for (std::size_t k = 0; k < rendered.size(); ++k) {
      rendered.force_engagement_n[k] = renderings[r](k, recorded.engagement_m[k]);
    }
    const ValidationReport report = compare_recordings(profile, recorded, rendered);
    ASSERT_EQ(report.gears.size(), 1U);
    const GearComparison& gear = report.gears[0];
    EXPECT_GT(gear.standstill.rms_n, 5.0);
    EXPECT_GE(gear.error.rms_n, gear.standstill.rms_n) << "rendering " << r;
  }
}

// The gear's samples compared across the gate: a rendering that differs
// only in its selection force shows there and nowhere in the gear's figure.
TEST(Validation, AcrossTheGateErrorIsTheSelectionForceOfTheGearsSamplesOnly) {
  const GearboxProfile profile = io::load_gearbox_profile("c635");
  const io::Recording recorded = synthetic_recording(+1, 2);
  io::Recording rendered = recorded;
  constexpr double kOffsetN = 4.0;
  for (std::size_t k = 0; k < rendered.size(); ++k) {
    rendered.force_selection_n[k] += kOffsetN;
  }
  const ValidationReport report = compare_recordings(profile, recorded, rendered);
  ASSERT_EQ(report.gears.size(), 1U);
  const GearComparison& gear = report.gears[0];
  EXPECT_LT(gear.error.raw_rms_n, 1e-9);
  EXPECT_EQ(gear.across_gate.samples, gear.error.samples);
  EXPECT_NEAR(gear.across_gate.raw_rms_n, kOffsetN, 1e-9);
  EXPECT_NEAR(gear.across_gate.rms_percent, 100.0 * gear.across_gate.rms_n / gear.peak_force_n,
              1e-9);
  ASSERT_TRUE(report.worst_rms_percent.has_value());
  EXPECT_LT(*report.worst_rms_percent, 1e-6);
  EXPECT_TRUE(to_json(report)["gears"][0].contains("across_gate"));
}

TEST(ShiftQuality, EngagementTowardMinusEngagementIsTheOtherGearOfThePlane) {
  const GearboxProfile profile = io::load_gearbox_profile("c635");
  const ShiftQuality q = compute_shift_quality(synthetic_recording(-1, 1), profile);
  ASSERT_EQ(q.gears.size(), 1U);
  EXPECT_EQ(q.gears[0].gear, "2");
  ASSERT_TRUE(q.gears[0].sync_peak_n);
  EXPECT_NEAR(*q.gears[0].sync_peak_n, kSyncPeakN, 0.01 * kSyncPeakN);
}

TEST(ShiftQuality, SegmentationLabelsPhasesAndStrokesByPosition) {
  const GearboxProfile profile = io::load_gearbox_profile("c635");
  const io::Recording rec = synthetic_recording(+1, 1);
  const Segmentation seg = segment_recording(rec, profile);
  ASSERT_EQ(seg.engagements.size(), 1U);
  const Engagement& e = seg.engagements[0];
  EXPECT_TRUE(e.reached_engaged);
  const PhaseWindows w = phase_windows(*profile.find_gear("1"), profile.grid);
  for (std::size_t k = 0; k < rec.size(); ++k) {
    const SampleLabel& label = seg.labels[k];
    if (k < e.begin || k >= e.end) {
      EXPECT_EQ(label.gear, -1) << "sample " << k;
      continue;
    }
    EXPECT_EQ(label.phase, phase_at(w, label.s_m));
    EXPECT_EQ(label.stroke, k < e.deepest ? Stroke::Push : Stroke::Pull);
  }
  // The synchronizer hold is in the sync phase of the push, the engaged
  // hold in the engaged phase; the lane moves are outside the engagement.
  EXPECT_LT(rec.engagement_m[e.begin], 0.001);
  EXPECT_EQ(seg.labels[e.begin + 50].phase, Phase::NeutralDetent);
  const auto sync_sample =
      static_cast<std::size_t>(std::find(rec.engagement_m.begin(), rec.engagement_m.end(), kSyncS) -
                               rec.engagement_m.begin());
  ASSERT_LT(sync_sample, rec.size());
  EXPECT_EQ(seg.labels[sync_sample + 75].phase, Phase::Sync);
  EXPECT_EQ(seg.labels[sync_sample + 75].stroke, Stroke::Push);
  // c635's push curve has its bump at 31 mm.
  EXPECT_TRUE(w.has_second_bump);
  EXPECT_NEAR(w.second_bump_m, 0.031, 0.0002);
}

TEST(ShiftQuality, LocalQuadraticSmoothingIsExactOnAParabolaWithUnevenSampling) {
  std::vector<double> t;
  std::vector<double> y;
  double time = 0.0;
  for (int i = 0; i < 300; ++i) {
    time += i % 3 == 0 ? 0.0007 : 0.0012;
    t.push_back(time);
    y.push_back(3.0 - 2.0 * time + 40.0 * time * time);
  }
  const SmoothedSignal s = smooth_local_quadratic(t, y, 0.005);
  for (std::size_t i = 0; i < t.size(); ++i) {
    EXPECT_NEAR(s.value[i], y[i], 1e-9);
    EXPECT_NEAR(s.derivative[i], -2.0 + 80.0 * t[i], 1e-6);
  }
}

}  // namespace replay_test
}  // namespace
}  // namespace gearshift::validation
