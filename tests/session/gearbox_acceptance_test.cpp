// Acceptance of gearbox rendering in closed loop:
// the simulated operator drives the simulated thesis-akd lever rendering a
// shipped gearbox through the simulation session, and the tests judge what a
// bench with a knob load cell would see: which gears became engaged, the
// violation counters, and the logged operator force against the profile.
//
// Profiles hold the operator's quasi-static force (docs/gearbox-format.md), so
// in a slow traverse the load-cell force along the axis must follow the
// profile. The residual comes from what the profile does not contain: the
// device's torque ripple and cogging and its joint friction (thesis-akd
// preset, not compensated by the control loop), the rendered viscous terms at
// the traverse speed, the hand's inertia and the encoder noise.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/gearbox/branch_play.hpp"
#include "gearshift/gearbox/curve.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/io/embedded_presets.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/session/simulation_session.hpp"
#include "gearshift/sim/hand.hpp"
#include "randomized_budget.hpp"

namespace gearshift::session {
namespace {

using gearbox::Curve;
using gearbox::GearboxProfile;
using gearbox::GearProfile;

const std::vector<std::string> kShippedGearboxes = {"c510", "c514", "c635"};
// The device the acceptance is judged on. Diagnostics (not used by ctest):
// GEARSHIFT_ACCEPTANCE_DEVICE=<preset or TOML path> runs the same tests on
// another device, e.g. a copy of thesis-akd without ripple and cogging, to
// separate the device's share of the residual from the renderer's;
// GEARSHIFT_ACCEPTANCE_VERBOSE=1 prints every compared bin.
constexpr const char* kDevice = "thesis-akd";
// The stiffest hand (docs/maneuvers.md): K = 3 N/mm, B = 30 N s/m.
constexpr const char* kStiffGrip = "co-contracted";

// Rendering fidelity: RMS over bins <= 2 % of the profile's peak force (assumption).
constexpr double kRmsBoundFraction = 0.02;
constexpr double kBinWidthM = 0.0005;

// Quasi-static traverse: the set-point moves at this peak speed
// (minimum-jerk, so most of the way slower). At 10 mm/s the rendered gate
// damping (20 N s/m in the shipped gears) is at most 0.2 N, the selection
// damping (3-10 N s/m) at most 0.1 N.
constexpr double kTraverseSpeedMS = 0.01;
// A sample counts as quasi-static while the knob moves slower than twice the
// set-point's peak speed: the hand never drives the knob faster, so faster
// motion is the knob snapping through a region where the profile falls more
// steeply than the hand is stiff (after the synchronizer plateau, the
// second bump, the inhibitor onset). There the operator force is set by the
// hand's and the knob's inertia and damping, not by the profile, so those
// samples cannot measure it.
constexpr double kQuasiStaticSpeedMS = 2.0 * kTraverseSpeedMS;
// The knob velocity of a sample: central difference of the logged position
// over +-5 cycles (10 ms), which keeps the encoder's noise and rare spikes
// (thesis-akd preset) from flagging a slow sample as fast.
constexpr int kVelocityHalfWindow = 5;
// A sample counts as quasi-static only while the inertial force of the hand
// and the knob (co-contracted hand 1.2 kg + ~0.2 kg of lever reflected to the
// knob) stays below ~0.1 N: the knob ringing after a snap reverses with low
// speed but high acceleration.
constexpr double kQuasiStaticAccelMS2 = 0.1 / 1.4;
// A branch is "fully chosen" when the blend is within 2 % of it (the push and
// return branches differ by 5-10 N, so the other branch contributes < 0.2 N).
constexpr double kPureBranchBlend = 0.02;
// A bin is compared only if it holds at least this many quasi-static
// samples (10 ms at 1 kHz): fewer cannot average out the noise.
constexpr int kMinSamplesPerBin = 10;
// A branch is "reproduced" only if enough of it was compared: at least 10 mm
// of quasi-static bins (the rest may be crossed in snaps, see above).
constexpr int kMinComparedBins = 20;

// ---------------------------------------------------------------------------
// Helpers

class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "gbacc-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) {
      ADD_FAILURE() << "mkdtemp failed for " << pattern;
    }
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

std::string number(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", value);
  return buffer;
}

// The columns of the telemetry log (docs/telemetry.md) the tests read.
struct LogRow {
  double time_s{0.0};
  double selection_m{0.0};
  double engagement_m{0.0};
  double sensor_selection_n{0.0};  // load cell: the operator's force on the knob
  double sensor_engagement_n{0.0};
};

std::vector<LogRow> read_log(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << "cannot open " << path;
  std::string line;
  while (std::getline(in, line) && line.rfind('#', 0) == 0) {
    // the log's provenance lines
  }
  std::vector<std::string> header;
  {
    std::stringstream fields(line);
    std::string field;
    while (std::getline(fields, field, ',')) {
      header.push_back(field);
    }
  }
  const auto column = [&](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    EXPECT_NE(it, header.end()) << "no column " << name << " in " << path;
    return static_cast<std::size_t>(it - header.begin());
  };
  const std::size_t time = column("time_s");
  const std::size_t selection = column("selection_m");
  const std::size_t engagement = column("engagement_m");
  const std::size_t sensor_selection = column("sensor_force_selection_n");
  const std::size_t sensor_engagement = column("sensor_force_engagement_n");
  std::vector<LogRow> rows;
  std::vector<double> values;
  while (std::getline(in, line)) {
    values.clear();
    const char* cursor = line.c_str();
    while (true) {
      char* end = nullptr;
      const double value = std::strtod(cursor, &end);
      if (end == cursor) {
        break;  // not a number: the row is malformed, the size check fails below
      }
      values.push_back(value);
      if (*end != ',') {
        break;  // end of the row (or garbage after a number: size check)
      }
      cursor = end + 1;
    }
    EXPECT_EQ(values.size(), header.size()) << "malformed row in " << path << ": " << line;
    if (values.size() != header.size()) {
      break;
    }
    rows.push_back({values[time], values[selection], values[engagement], values[sensor_selection],
                    values[sensor_engagement]});
  }
  return rows;
}

// One logged sample projected on the axis under test.
struct AxisSample {
  double position_m{0.0};    // s for a gear, selection for the lane
  double force_n{0.0};       // operator force along +position
  double speed_m_s{0.0};     // |knob velocity| along the axis
  double accel_m_s2{0.0};    // |knob acceleration| along the axis
  double return_blend{0.0};  // 0: push branch, 1: return branch (gear axis only)
};

// Projects the rows with time in [first_s, last_s) onto an axis:
// position = sign * coordinate(row), force = sign * force(row).
template <typename Coordinate, typename Force>
std::vector<AxisSample> project(const std::vector<LogRow>& rows, double first_s, double last_s,
                                double sign, Coordinate coordinate, Force force) {
  std::vector<AxisSample> samples;
  const auto n = static_cast<int>(rows.size());
  for (int i = kVelocityHalfWindow; i + kVelocityHalfWindow < n; ++i) {
    const LogRow& row = rows[static_cast<std::size_t>(i)];
    if (row.time_s < first_s || row.time_s >= last_s) {
      continue;
    }
    const LogRow& before = rows[static_cast<std::size_t>(i - kVelocityHalfWindow)];
    const LogRow& after = rows[static_cast<std::size_t>(i + kVelocityHalfWindow)];
    const double half_window_s = 0.5 * (after.time_s - before.time_s);
    const double speed = std::abs(coordinate(after) - coordinate(before)) / (2.0 * half_window_s);
    const double accel = std::abs(coordinate(after) - 2.0 * coordinate(row) + coordinate(before)) /
                         (half_window_s * half_window_s);
    samples.push_back({sign * coordinate(row), sign * force(row), speed, accel, 0.0});
  }
  return samples;
}

// Which branch of a gear's profile applies to each sample: the travel
// direction with hysteresis `hysteresis_m` on the measured s, the rule the
// format defines for the push and return branches (docs/gearbox-rendering.md
// "Travel direction and the branch blend"). Inside the neutral lane (s below
// `lane_m`) the gear is not being moved, and re-entering starts at the push
// branch.
void assign_branches(std::vector<AxisSample>& samples, double lane_m, double hysteresis_m) {
  gearbox::BranchPlay play{};
  bool in_gate = false;
  for (AxisSample& sample : samples) {
    const double s = sample.position_m;
    if (s < lane_m) {
      in_gate = false;
      sample.return_blend = 0.0;
      continue;
    }
    if (!in_gate) {
      in_gate = true;
      play = gearbox::BranchPlay{+1, s};
    }
    sample.return_blend = play.update(s, hysteresis_m);
  }
}

struct BinnedComparison {
  int bins_total{0};
  int bins_compared{0};
  double rms_n{0.0};
  double worst_error_n{0.0};
  double worst_at_m{0.0};
  double mean_error_n{0.0};  // mean over the compared bins: a bias (friction, damping)
};

// Keeps a sample if `keep(sample)`, averages per kBinWidthM bin of
// [low_m, high_m] the difference between the measured force and the curve at
// the sample's own position (on the steep flanks the curve changes by up to
// 80 N across one bin, so its value at the bin centre is not what a knob
// dwelling at one edge of the bin was rendered), and takes the RMS over bins.
template <typename Keep>
BinnedComparison compare_binned(const std::vector<AxisSample>& samples, double low_m, double high_m,
                                const Curve& curve, Keep keep) {
  BinnedComparison out{};
  out.bins_total = static_cast<int>(std::floor((high_m - low_m) / kBinWidthM + 1e-9));
  std::vector<double> sum(static_cast<std::size_t>(out.bins_total), 0.0);
  std::vector<int> count(static_cast<std::size_t>(out.bins_total), 0);
  for (const AxisSample& sample : samples) {
    if (!keep(sample) || sample.speed_m_s > kQuasiStaticSpeedMS ||
        sample.accel_m_s2 > kQuasiStaticAccelMS2) {
      continue;
    }
    const double index = std::floor((sample.position_m - low_m) / kBinWidthM);
    if (index < 0.0 || index >= out.bins_total) {
      continue;
    }
    sum[static_cast<std::size_t>(index)] += sample.force_n - curve(sample.position_m);
    ++count[static_cast<std::size_t>(index)];
  }
  double square_sum = 0.0;
  double error_sum = 0.0;
  for (int bin = 0; bin < out.bins_total; ++bin) {
    const auto b = static_cast<std::size_t>(bin);
    if (count[b] < kMinSamplesPerBin) {
      continue;
    }
    const double centre = low_m + (bin + 0.5) * kBinWidthM;
    const double error = sum[b] / count[b];
    if (std::getenv("GEARSHIFT_ACCEPTANCE_VERBOSE") != nullptr) {
      std::printf("  bin %.2f mm n=%d curve %.3f err %+.3f\n", 1e3 * centre, count[b],
                  curve(centre), error);
    }
    square_sum += error * error;
    error_sum += error;
    ++out.bins_compared;
    if (std::abs(error) > std::abs(out.worst_error_n)) {
      out.worst_error_n = error;
      out.worst_at_m = centre;
    }
  }
  if (out.bins_compared > 0) {
    out.rms_n = std::sqrt(square_sum / out.bins_compared);
    out.mean_error_n = error_sum / out.bins_compared;
  }
  return out;
}

std::string describe(const BinnedComparison& c) {
  char buffer[200];
  std::snprintf(buffer, sizeof buffer,
                "RMS %.3f N (mean %+.3f N) over %d/%d bins, worst %+.2f N at %.2f mm", c.rms_n,
                c.mean_error_n, c.bins_compared, c.bins_total, c.worst_error_n, 1e3 * c.worst_at_m);
  return buffer;
}

// The shipped profile's gears in the order the default full sequence engages
// them: forward gears as listed, then R.
std::vector<std::string> expected_gear_order(const GearboxProfile& profile) {
  std::vector<std::string> order;
  for (const GearProfile& gear : profile.gears) {
    if (gear.name != "R") {
      order.push_back(gear.name);
    }
  }
  if (profile.find_gear("R") != nullptr) {
    order.emplace_back("R");
  }
  return order;
}

SimulationOptions gearbox_options(const std::string& gearbox, const std::string& grip) {
  SimulationOptions options{};
  const char* device = std::getenv("GEARSHIFT_ACCEPTANCE_DEVICE");
  options.device = device != nullptr ? device : kDevice;
  options.gearbox = gearbox;
  options.grip = grip;
  // The walls and end stops (60 N/mm) run through TDPA (docs/stability.md);
  // the motors' ripple and cogging are compensated from calibration sweeps,
  // as on the thesis's rig.
  const char* method = std::getenv("GEARSHIFT_ACCEPTANCE_METHOD");
  options.stability = method != nullptr ? method : "tdpa";
  options.ripple_compensation = "identify";
  return options;
}

// ---------------------------------------------------------------------------
// Item 3: the full sequence on every shipped gearbox with every grip.

struct SequenceCase {
  std::string gearbox;
  std::string grip;
};

void PrintTo(const SequenceCase& c, std::ostream* out) { *out << c.gearbox << " " << c.grip; }

std::vector<SequenceCase> sequence_cases() {
  std::vector<SequenceCase> cases;
  for (const std::string& gearbox : kShippedGearboxes) {
    for (const sim::GripPreset& grip : sim::grip_presets()) {
      cases.push_back({gearbox, grip.name});
    }
  }
  return cases;
}

class FullSequence : public ::testing::TestWithParam<SequenceCase> {};

TEST_P(FullSequence, ReachesEveryGearInOrderWithoutViolations) {
  const SequenceCase& c = GetParam();
  const GearboxProfile profile = io::load_gearbox_profile(c.gearbox);
  SimulationOptions options = gearbox_options(c.gearbox, c.grip);
  // The operator waits for a lagging knob instead of running its set-point
  // away (sim::Pacing), as a driver does: without it the hand's spring grows
  // to its 150 N saturation against a synchronizer and breaks through walls
  // that the envelope clamps at 136 N.
  options.wait_for_knob = true;
  const SimulationResult result = run_simulation(options);

  EXPECT_EQ(result.gears_reached, expected_gear_order(profile));
  EXPECT_EQ(result.violations.two_gears, 0U);
  EXPECT_EQ(result.violations.gate_crossing_engaged, 0U);
  EXPECT_EQ(result.violations.wall_penetration, 0U);
  EXPECT_EQ(result.violations.total(), 0U);
  EXPECT_EQ(result.fault, "none");
  EXPECT_FALSE(result.stopped_early);
  std::string peaks;
  for (const GearPeak& peak : result.peak_engagement_force_n) {
    RecordProperty("peak_engagement_force_n_" + peak.gear, number(peak.peak_engagement_force_n));
    peaks += " " + peak.gear + ":" + number(peak.peak_engagement_force_n);
  }
  std::printf("[ item 3 ] %s %s: %zu gears reached, violations %u, peak engagement force (N)%s\n",
              c.gearbox.c_str(), c.grip.c_str(), result.gears_reached.size(),
              result.violations.total(), peaks.c_str());
}

std::string sequence_case_name(const ::testing::TestParamInfo<SequenceCase>& param_info) {
  std::string name = param_info.param.gearbox + "_" + param_info.param.grip;
  std::replace(name.begin(), name.end(), '-', '_');
  return name;
}

// Every shipped gearbox with every grip, the fingertip included (it used to
// buzz against c514's and c635's backlash walls: the gate's free play
// stepped from 4 mm to the 1-1.5 mm backlash when the gear engaged, and the
// operator anticipated the forces of a plan the knob was lagging; see
// docs/gearbox-rendering.md "Gate funnel").
INSTANTIATE_TEST_SUITE_P(ShippedGearboxesAndGrips, FullSequence,
                         ::testing::ValuesIn(testing_support::sweep_under_tsan(sequence_cases())),
                         sequence_case_name);

// ---------------------------------------------------------------------------
// Item 2: quasi-static push-and-return of every gear with a stiff grip.

struct GearCase {
  std::string gearbox;
  std::string gear;
};

void PrintTo(const GearCase& c, std::ostream* out) { *out << c.gearbox << " gear " << c.gear; }

std::vector<GearCase> gear_cases() {
  std::vector<GearCase> cases;
  for (const std::string& name : kShippedGearboxes) {
    for (const GearProfile& gear : io::load_gearbox_profile(name).gears) {
      cases.push_back({name, gear.name});
    }
  }
  return cases;
}

class QuasiStaticGear : public ::testing::TestWithParam<GearCase> {};

TEST_P(QuasiStaticGear, PushAndReturnReproduceBothBranchesWithinTwoPercentOfPeak) {
  const GearCase& c = GetParam();
  const GearboxProfile profile = io::load_gearbox_profile(c.gearbox);
  const GearProfile& gear = *profile.find_gear(c.gear);
  const double plane_m = profile.planes[gear.plane].selection_m;
  const double engaged_m = gear.direction * gear.engaged_m;

  TempDir dir;
  SimulationOptions options = gearbox_options(c.gearbox, kStiffGrip);
  options.log_path = dir.file("push-return.csv");
  // Steps: 0 into the gear's plane in the neutral lane, 1 settle (1 s: the
  // hand needs time to build up the effort against the crossgate bias and
  // R's inhibitor), 2 push in slowly, 3 hold engaged, 4 return slowly,
  // 5 settle in neutral.
  options.maneuver = {
      "move:" + number(plane_m) + ",0:0.1",
      "hold:1",
      "move:" + number(plane_m) + "," + number(engaged_m) + ":" + number(kTraverseSpeedMS),
      "hold:0.5",
      "move:" + number(plane_m) + ",0:" + number(kTraverseSpeedMS),
      "hold:0.3",
  };
  const SimulationResult result = run_simulation(options);
  ASSERT_EQ(result.fault, "none");
  ASSERT_EQ(result.steps.size(), 6U);
  // The push engages the gear and no other. (It may engage it more than
  // once: after the synchronizer releases, the knob can shoot past the engage
  // threshold and be pulled back by the stiff hand before the set-point
  // arrives.)
  EXPECT_FALSE(result.gears_reached.empty());
  for (const std::string& reached : result.gears_reached) {
    EXPECT_EQ(reached, c.gear);
  }
  EXPECT_EQ(result.violations.total(), 0U);

  const std::vector<LogRow> rows = read_log(options.log_path);
  ASSERT_FALSE(rows.empty());
  const auto engagement = [](const LogRow& row) { return row.engagement_m; };
  const auto engagement_force = [](const LogRow& row) { return row.sensor_engagement_n; };
  const double sign = gear.direction;
  std::vector<AxisSample> push = project(rows, result.steps[2].start_s, result.steps[4].start_s,
                                         sign, engagement, engagement_force);
  std::vector<AxisSample> ret = project(rows, result.steps[4].start_s, result.steps[5].end_s, sign,
                                        engagement, engagement_force);
  const double lane_m = profile.grid.neutral_lane_half_width_m;
  assign_branches(push, lane_m, profile.grid.branch_hysteresis_m);
  assign_branches(ret, lane_m, profile.grid.branch_hysteresis_m);
  // Samples belong to a branch only where the travel rule has fully chosen
  // it: within the branch hysteresis after a reversal (the start of the
  // return, a knob rebounding after a snap) the rendering blends both
  // branches by definition, and neither curve alone is the reference.
  const auto on_push = [](const AxisSample& sample) {
    return sample.return_blend <= kPureBranchBlend;
  };
  const auto on_return = [](const AxisSample& sample) {
    return sample.return_blend >= 1.0 - kPureBranchBlend;
  };

  // Between the neutral lane's edge (inside it the lane detent, not the
  // gear's profile, is rendered) and the engaged position.
  const BinnedComparison push_fit =
      compare_binned(push, lane_m, gear.engaged_m, gear.push, on_push);
  const BinnedComparison pull_fit =
      compare_binned(ret, lane_m, gear.engaged_m, gear.pull, on_return);
  const double bound_n = kRmsBoundFraction * gear.push.peak_abs();
  RecordProperty("push_rms_n", number(push_fit.rms_n));
  RecordProperty("pull_rms_n", number(pull_fit.rms_n));
  RecordProperty("push_bins", std::to_string(push_fit.bins_compared) + "/" +
                                  std::to_string(push_fit.bins_total));
  RecordProperty("pull_bins", std::to_string(pull_fit.bins_compared) + "/" +
                                  std::to_string(pull_fit.bins_total));
  std::printf("[ item 2 ] %s gear %s (bound %.3f N): push %s; pull %s\n", c.gearbox.c_str(),
              c.gear.c_str(), bound_n, describe(push_fit).c_str(), describe(pull_fit).c_str());

  EXPECT_GE(push_fit.bins_compared, kMinComparedBins) << "push branch: " << describe(push_fit);
  EXPECT_GE(pull_fit.bins_compared, kMinComparedBins) << "return branch: " << describe(pull_fit);
  EXPECT_LE(push_fit.rms_n, bound_n) << "push branch: " << describe(push_fit);
  EXPECT_LE(pull_fit.rms_n, bound_n) << "return branch: " << describe(pull_fit);
}

std::string gear_case_name(const ::testing::TestParamInfo<GearCase>& param_info) {
  return param_info.param.gearbox + "_gear_" + param_info.param.gear;
}

// Every gear of every box, c635's R behind its 77 N inhibitor included (it
// stalled on the crest until the walls ran through TDPA and the motors'
// ripple was compensated).
INSTANTIATE_TEST_SUITE_P(ShippedGears, QuasiStaticGear,
                         ::testing::ValuesIn(testing_support::sweep_under_tsan(gear_cases())),
                         gear_case_name);

// ---------------------------------------------------------------------------
// Item 4: a slow sweep across the neutral lane reproduces the crossgate and
// the reverse-crossing profiles.

class LaneSweep : public ::testing::TestWithParam<std::string> {};

TEST_P(LaneSweep, CrossgateAndReverseCrossingWithinTwoPercentOfPeak) {
  const std::string& name = GetParam();
  const GearboxProfile profile = io::load_gearbox_profile(name);
  const gearbox::SelectionProfiles& selection = profile.selection;
  const bool has_reverse = profile.find_gear("R") != nullptr;
  // From beyond the outermost plane on one side to beyond the one on the
  // other, 2 mm short of the lateral stops (so across every plane's detent and
  // R's inhibitor), and back.
  constexpr double kStopMarginM = 0.002;
  const double low_m = profile.grid.selection_min_m + kStopMarginM;
  const double high_m = profile.grid.selection_max_m - kStopMarginM;

  TempDir dir;
  SimulationOptions options = gearbox_options(name, kStiffGrip);
  options.log_path = dir.file("lane-sweep.csv");
  // Steps: 0 to the + end, 1 settle, 2 slowly to the - end, 3 settle,
  // 4 slowly back to the + end, 5 settle.
  options.maneuver = {
      "move:" + number(high_m) + ",0:0.1",
      "hold:0.5",
      "move:" + number(low_m) + ",0:" + number(kTraverseSpeedMS),
      "hold:0.5",
      "move:" + number(high_m) + ",0:" + number(kTraverseSpeedMS),
      "hold:0.3",
  };
  const SimulationResult result = run_simulation(options);
  ASSERT_EQ(result.fault, "none");
  ASSERT_EQ(result.steps.size(), 6U);
  EXPECT_TRUE(result.gears_reached.empty());
  EXPECT_EQ(result.violations.total(), 0U);

  const std::vector<LogRow> rows = read_log(options.log_path);
  ASSERT_FALSE(rows.empty());
  const auto coordinate = [](const LogRow& row) { return row.selection_m; };
  const auto force = [](const LogRow& row) { return row.sensor_selection_n; };
  const std::vector<AxisSample> toward_low =
      project(rows, result.steps[2].start_s, result.steps[4].start_s, 1.0, coordinate, force);
  const std::vector<AxisSample> toward_high =
      project(rows, result.steps[4].start_s, result.steps[5].end_s, 1.0, coordinate, force);

  struct Region {
    const char* what;
    const Curve* curve;
    double low_m;
    double high_m;
  };
  std::vector<Region> regions;
  if (has_reverse && selection.reverse_side < 0) {
    regions.push_back({"reverse", &selection.reverse, low_m, selection.reverse_boundary_m});
    regions.push_back({"crossgate", &selection.crossgate, selection.reverse_boundary_m, high_m});
  } else if (has_reverse) {
    regions.push_back({"crossgate", &selection.crossgate, low_m, selection.reverse_boundary_m});
    regions.push_back({"reverse", &selection.reverse, selection.reverse_boundary_m, high_m});
  } else {
    regions.push_back({"crossgate", &selection.crossgate, low_m, high_m});
  }
  const auto all = [](const AxisSample&) { return true; };
  for (const Region& region : regions) {
    const double bound_n = kRmsBoundFraction * region.curve->peak_abs();
    const BinnedComparison down =
        compare_binned(toward_low, region.low_m, region.high_m, *region.curve, all);
    const BinnedComparison up =
        compare_binned(toward_high, region.low_m, region.high_m, *region.curve, all);
    std::printf("[ item 4 ] %s %s (bound %.3f N): toward - %s; toward + %s\n", name.c_str(),
                region.what, bound_n, describe(down).c_str(), describe(up).c_str());
    RecordProperty(std::string(region.what) + "_toward_minus_rms_n", number(down.rms_n));
    RecordProperty(std::string(region.what) + "_toward_plus_rms_n", number(up.rms_n));
    // Coverage: R's inhibitor falls by ~34 N/mm past its crest, ten times
    // the hand's stiffness, so the knob snaps across 5-10 mm of the 16 mm
    // crossing; a quarter of a region's bins must still be compared.
    const int min_bins = std::min(kMinComparedBins, (down.bins_total + 3) / 4);
    EXPECT_GE(down.bins_compared, min_bins) << region.what << " toward -: " << describe(down);
    EXPECT_GE(up.bins_compared, min_bins) << region.what << " toward +: " << describe(up);
    EXPECT_LE(down.rms_n, bound_n) << region.what << " toward -: " << describe(down);
    EXPECT_LE(up.rms_n, bound_n) << region.what << " toward +: " << describe(up);
  }
}

// c510's crossgate peaks at only 28 N (bound 0.56 N): uncompensated, the
// thesis-akd motors' 18-per-turn ripple and cogging left 0.6-1.1 N RMS; with
// the identified compensation 0.30 N remains, almost all the joint friction's
// direction-dependent +-0.3 N.
INSTANTIATE_TEST_SUITE_P(ShippedGearboxes, LaneSweep,
                         ::testing::Values(std::string("c510"), std::string("c514"),
                                           std::string("c635")));

// ---------------------------------------------------------------------------
// A malformed --gearbox stops the session before it runs with a one-line
// InputError naming the file and the key.

TEST(GearboxSession, MalformedGearboxFileThrowsOneLineInputErrorNamingFileAndKey) {
  std::string text;
  for (const io::EmbeddedPreset& preset : io::embedded_gearboxes()) {
    if (preset.name == "c635") {
      text = std::string(preset.toml);
    }
  }
  ASSERT_FALSE(text.empty());
  // Gear 1's push knots lose their order: 0.0155 comes before 0.014.
  const std::string knots = "0.014, 0.0155,";
  const std::size_t at = text.find(knots);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, knots.size(), "0.0155, 0.014,");

  TempDir dir;
  const std::string path = dir.file("broken.toml");
  {
    std::ofstream out(path);
    out << text;
  }
  SimulationOptions options = gearbox_options(path, "relaxed");
  options.log_path = dir.file("never.csv");
  try {
    (void)run_simulation(options);
    FAIL() << "expected an InputError for " << path;
  } catch (const InputError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_NE(message.find("gears[0].push.x_m"), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
  // Nothing was written: the error came before the run.
  EXPECT_FALSE(std::filesystem::exists(options.log_path));
  EXPECT_FALSE(std::filesystem::exists(options.log_path + ".partial"));
}

// A library caller that names a gearbox and no method gets TDPA on its walls
// and end stops, as the CLI, the demo and `serve` do: plain sampled walls
// under the selection springs' preload bounce. The spring-wall demo keeps
// plain coupling; an explicit method, or an axis's own, wins.
TEST(GearboxSession, DefaultMethodIsTdpaWithAGearboxAndNoneWithout) {
  SimulationOptions with_gearbox;
  with_gearbox.gearbox = "c635";
  with_gearbox.duration_s = 0.2;
  with_gearbox.fault_dump_path.clear();
  const SimulationResult gearbox_run = run_simulation(with_gearbox);
  EXPECT_EQ(gearbox_run.selection_stability, "tdpa");
  EXPECT_EQ(gearbox_run.engagement_stability, "tdpa");

  SimulationOptions spring_wall = with_gearbox;
  spring_wall.gearbox.clear();
  const SimulationResult spring_wall_run = run_simulation(spring_wall);
  EXPECT_EQ(spring_wall_run.selection_stability, "none");
  EXPECT_EQ(spring_wall_run.engagement_stability, "none");

  SimulationOptions overridden = with_gearbox;
  overridden.stability = "none";
  overridden.selection_stability = "mmbpa";
  const SimulationResult overridden_run = run_simulation(overridden);
  EXPECT_EQ(overridden_run.selection_stability, "mmbpa");
  EXPECT_EQ(overridden_run.engagement_stability, "none");
}

TEST(GearboxSession, UnknownGearboxNameThrowsInputErrorListingTheShippedOnes) {
  SimulationOptions options = gearbox_options("c999", "relaxed");
  try {
    (void)run_simulation(options);
    FAIL() << "expected an InputError for c999";
  } catch (const InputError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("c999"), std::string::npos) << message;
    for (const std::string& shipped : kShippedGearboxes) {
      EXPECT_NE(message.find(shipped), std::string::npos) << message;
    }
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace gearshift::session
