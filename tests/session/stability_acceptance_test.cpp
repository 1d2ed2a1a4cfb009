// Stability methods in closed loop (docs/stability.md): the simulated operator presses into a
// virtual wall on the simulated thesis-akd lever (1 cycle of command delay,
// friction, cogging, encoder noise), with each stability method. The wall
// stiffness is a multiple of Colgate's passive limit 2 b / T of the device
// alone (b = 0.378 N s/m at the knob: 756 N/m at 1 kHz, 3024 N/m at 4 kHz).
#include <atomic>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/random.hpp"
#include "gearshift/core/stopped.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/session/stability_experiments.hpp"
#include "gearshift/sim/hand.hpp"
#include "gearshift/stability/method_factory.hpp"
#include "randomized_budget.hpp"

namespace gearshift::session {
namespace {

const std::vector<std::string> kGrips = {"fingertip", "relaxed", "firm", "co-contracted"};

WallExperimentOptions wall(const std::string& method, double rate_hz, const std::string& grip,
                           double colgate_multiple) {
  WallExperimentOptions o;
  o.method = method;
  o.rate_hz = rate_hz;
  o.grip = grip;
  o.stiffness_n_per_m = colgate_multiple * colgate_stiffness_n_per_m("", rate_hz);
  return o;
}

TEST(WallContact, ColgateStiffnessIsTwiceTheKnobDampingOverThePeriod) {
  // 0.02 N m s/rad at the joint over (0.23 m)^2, times 2 / T.
  EXPECT_NEAR(colgate_stiffness_n_per_m("", 1000.0), 2.0 * 0.02 / (0.23 * 0.23) * 1000.0, 1e-9);
  EXPECT_NEAR(colgate_stiffness_n_per_m("", 4000.0), 4.0 * colgate_stiffness_n_per_m("", 1000.0),
              1e-9);
}

TEST(WallContact, PlainCouplingAtFiveTimesColgateGeneratesEnergyWithEveryGrip) {
  for (const double rate : {1000.0, 4000.0}) {
    for (const std::string& grip : kGrips) {
      const WallExperimentResult r = run_wall_experiment(wall("none", rate, grip, 5.0));
      EXPECT_GT(r.energy_generated_j, r.one_sample_work_j) << rate << " Hz " << grip;
    }
  }
}

TEST(WallContact, PlainCouplingAtFiveTimesColgateOscillatesUnderAFingertip) {
  // The light grip has too little damping of its own to carry the wall;
  // the heavier grips' damping does (their result above: active, but still).
  for (const double rate : {1000.0, 4000.0}) {
    const WallExperimentResult r = run_wall_experiment(wall("none", rate, "fingertip", 5.0));
    EXPECT_FALSE(r.stable) << rate << " Hz";
    EXPECT_GT(r.hold_final_peak_to_peak_counts, 10.0 * r.stability_threshold_counts);
  }
}

struct Case {
  std::string method;
  double rate_hz;
  std::string grip;
};

std::string case_name(const testing::TestParamInfo<Case>& info) {
  std::string grip = info.param.grip;
  for (char& c : grip) {
    if (c == '-') {
      c = '_';
    }
  }
  return info.param.method + "_" + std::to_string(static_cast<int>(info.param.rate_hz)) + "Hz_" +
         grip;
}

std::vector<Case> passivity_cases() {
  std::vector<Case> cases;
  for (const char* method : {"tdpa", "mmbpa"}) {
    for (const double rate : {1000.0, 4000.0}) {
      for (const std::string& grip : kGrips) {
        cases.push_back({method, rate, grip});
      }
    }
  }
  return cases;
}

class PassivityController : public testing::TestWithParam<Case> {};

TEST_P(PassivityController, HoldsFiveTimesColgateStillWithoutGeneratingEnergy) {
  const Case& c = GetParam();
  const WallExperimentResult r = run_wall_experiment(wall(c.method, c.rate_hz, c.grip, 5.0));
  EXPECT_EQ(r.fault, "none");
  EXPECT_TRUE(r.stable) << "end of hold moves " << r.hold_final_peak_to_peak_counts
                        << " counts back and forth, limit " << r.stability_threshold_counts;
  EXPECT_LE(r.energy_generated_j, r.one_sample_work_j);
  if (c.method == "mmbpa") {
    // Release deficit <= 25 % at 1 kHz, <= 10 % at 4 kHz (assumed targets);
    // the press branch is the VE's own.
    EXPECT_LE(r.release_force_deficit, c.rate_hz < 2000.0 ? 0.25 : 0.10);
    EXPECT_LE(r.press_force_change, 1e-9);
  } else {
    // No chattering above 10 % of the peak force per sample (assumption).
    EXPECT_LE(r.max_force_step_ratio, 0.10);
  }
}

INSTANTIATE_TEST_SUITE_P(Wall, PassivityController, testing::ValuesIn(passivity_cases()),
                         case_name);

TEST(WallContact, ModifiedMbpaHoldsThreeTimesColgateStillWithEveryGripAt1kHz) {
  for (const std::string& grip : kGrips) {
    const WallExperimentResult r = run_wall_experiment(wall("mmbpa", 1000.0, grip, 3.0));
    EXPECT_TRUE(r.stable) << grip;
  }
}

TEST(WallContact, ModifiedMbpaStableStiffnessWithAFingertipIsAtLeastThreeTimesThePlainLimit) {
  // The closed-loop limit of plain coupling with the lightest grip (its own
  // damping included) against the modified MBPA's, both found by bisection.
  WallExperimentOptions o = wall("none", 1000.0, "fingertip", 1.0);
  const double colgate = o.stiffness_n_per_m;
  const StiffnessSearch plain = max_stable_wall_stiffness(o, colgate, 100.0 * colgate, 0.05);
  o.method = "mmbpa";
  const StiffnessSearch mmbpa = max_stable_wall_stiffness(o, colgate, 100.0 * colgate, 0.05);
  EXPECT_TRUE(plain.bounded);
  EXPECT_GE(mmbpa.max_stable_stiffness_n_per_m, 3.0 * plain.max_stable_stiffness_n_per_m)
      << "plain " << plain.max_stable_stiffness_n_per_m << " N/m, mmbpa "
      << mmbpa.max_stable_stiffness_n_per_m << " N/m";
}

// Random press / partial release / re-press sequences at
// 0.1 to 20 counts per sample with random grips and walls.
class RandomContacts : public testing::TestWithParam<std::string> {};

TEST_P(RandomContacts, NeverGenerateMoreThanOneSamplesWork) {
  // Under ThreadSanitizer 20 runs: every run takes the same code path on the
  // same threads (the logger's hand-off), and 100 took 27 s of make test's
  // 2-core CI budget. The optimized build runs 1000, the ASan tree 100.
  constexpr int kRuns =
      testing_support::kThreadSanitizedBuild ? 20 : testing_support::randomized_runs(1000);
  const double resolution_m = 0.23 * 2.0 * 3.141592653589793 / (1048576.0 * 10.0);
  Random rng(2026);
  int worst_run = -1;
  double worst_ratio = -1e9;
  for (int run = 0; run < kRuns; ++run) {
    WallExperimentOptions o;
    o.method = GetParam();
    o.rate_hz = 1000.0;
    o.grip = kGrips[static_cast<std::size_t>(rng.uniform(0.0, 3.999))];
    o.seed = static_cast<std::uint64_t>(run + 1);
    const double colgate = colgate_stiffness_n_per_m("", 1000.0);
    o.stiffness_n_per_m = colgate * rng.uniform(1.0, 10.0);
    const double hand_stiffness = sim::grip_preset(o.grip).stiffness_n_per_m;
    const double knob_per_newton = 1.0 / (o.stiffness_n_per_m + hand_stiffness);
    double force = rng.uniform(5.0, 30.0);
    o.contact_steps.push_back("push:engagement:" + std::to_string(force) + ":0.15");
    for (int leg = 0; leg < 3; ++leg) {
      // Alternately release part of the push and press again.
      const double next =
          leg % 2 == 0 ? force * rng.uniform(0.2, 0.9) : force * rng.uniform(1.1, 2.0);
      const double counts_per_sample = std::exp(rng.uniform(std::log(0.1), std::log(20.0)));
      const double speed_m_s = counts_per_sample * resolution_m * 1000.0;
      const double travel_m = std::abs(next - force) * knob_per_newton;
      const double ramp_s = std::clamp(travel_m / speed_m_s, 0.02, 0.3);
      o.contact_steps.push_back("push:engagement:" + std::to_string(std::min(next, 150.0)) + ":" +
                                std::to_string(ramp_s));
      force = std::min(next, 150.0);
    }
    o.contact_steps.emplace_back("push:engagement:0:0.1");
    const WallExperimentResult r = run_wall_experiment(o);
    ASSERT_EQ(r.fault, "none") << "run " << run;
    const double ratio = r.energy_generated_j / r.one_sample_work_j;
    if (ratio > worst_ratio) {
      worst_ratio = ratio;
      worst_run = run;
    }
    std::string steps;
    for (const std::string& step : o.contact_steps) {
      steps += step + ";";
    }
    EXPECT_LE(r.energy_generated_j, r.one_sample_work_j)
        << "run " << run << " --grip " << o.grip << " --stiffness " << o.stiffness_n_per_m
        << " --seed " << o.seed << " steps " << steps;
  }
  RecordProperty("worst_energy_in_sample_works", std::to_string(worst_ratio));
  std::printf("[ item 6 ] %s: worst run %d generated %.3f of one sample's work\n",
              GetParam().c_str(), worst_run, worst_ratio);
}

INSTANTIATE_TEST_SUITE_P(Wall, RandomContacts, testing::Values("tdpa", "mmbpa"));

TEST(Comparison, RunsTheFiveThesisMethodsOnTheSameContact) {
  WallExperimentOptions o = wall("none", 1000.0, "relaxed", 5.0);
  const std::vector<CompareRow> rows = run_comparison(o, 5.0);
  ASSERT_EQ(rows.size(), 5U);
  EXPECT_EQ(rows[0].result.method, "none");
  EXPECT_EQ(rows[1].result.method, "fixed");
  EXPECT_EQ(rows[2].result.method, "adaptive");
  EXPECT_EQ(rows[3].result.method, "tdpa");
  EXPECT_EQ(rows[4].result.method, "mmbpa");
  for (const CompareRow& row : rows) {
    EXPECT_DOUBLE_EQ(row.result.stiffness_n_per_m, o.stiffness_n_per_m) << row.label;
  }
}

TEST(Comparison, AdaptiveDampingFollowsTheDampingOfThePlainContact) {
  // The reference run renders the wall with its own damping B; the fit of
  // the operator's force differences against the velocity differences sees
  // the device's damping without it and more with it. (The fit is rough:
  // the wall's force is clipped at zero near the surface and the knob's
  // inertia is not a regressor; docs/stability.md gives the figures.)
  double previous = -1.0;
  for (const double wall_damping : {0.0, 5.0, 15.0}) {
    WallExperimentOptions o = wall("none", 1000.0, "firm", 5.0);
    o.damping_n_s_per_m = wall_damping;
    const std::string spec = identify_wall_adaptive_spec(o);
    ASSERT_EQ(spec.rfind("adaptive:g0=", 0), 0U) << spec;
    const double identified = std::stod(spec.substr(12));
    std::printf("[ adaptive ] wall B %.1f: identified %.3f N s/m\n", wall_damping, identified);
    EXPECT_GT(identified, 0.378) << spec;
    EXPECT_LT(identified, wall_damping + 5.0) << spec;
    EXPECT_GT(identified, previous) << spec;
    previous = identified;
  }
}

TEST(GearDamping, IdentifiesEachC635GearWithinAQuarterOfTheDampingItRenders) {
  SimulationOptions options;
  options.gearbox = "c635";
  options.grip = "firm";
  const std::vector<GearDamping> gears = identify_gear_damping(options);
  ASSERT_EQ(gears.size(), 7U);
  for (const GearDamping& g : gears) {
    // The profile's damping along the gate plus the device's own 0.378 N s/m.
    const double rendered = g.profile_damping_n_s_per_m + 0.378;
    std::printf(
        "[ adaptive ] c635 gear %s: identified %.2f N s/m (renders %.2f), %.3f kg, r^2 %.3f, %zu "
        "samples\n",
        g.gear.c_str(), g.damping_n_s_per_m, rendered, g.mass_kg, g.r_squared, g.samples);
    EXPECT_NEAR(g.damping_n_s_per_m, rendered, 0.25 * rendered) << "gear " << g.gear;
    EXPECT_GT(g.samples, 500U) << "gear " << g.gear;
  }
  // The identified table is a method spec the factory accepts, gear by gear.
  const std::string spec = adaptive_spec(gears);
  const stability::MethodSpec parsed = stability::parse_method_spec(spec, "--method");
  EXPECT_EQ(parsed.kind, stability::MethodKind::Adaptive);
  for (const GearDamping& g : gears) {
    EXPECT_NEAR(parsed.adaptive.at(g.index), std::max(0.0, g.damping_n_s_per_m), 1e-9);
  }
}

// With the acceleration as a column, the fit explains the force in each bin
// (with the velocity alone r^2 was 0.02-0.12: the inertia of the hand and the
// knob was most of what differed between passes), and its slope is the mass
// the hand's load cell moves: the hand's own and the device's at the knob.
TEST(GearDamping, TheAccelerationColumnIsTheMassOfTheHandAndTheKnob) {
  SimulationOptions options;
  options.gearbox = "c514";
  options.grip = "firm";
  const sim::LeverModel model = io::load_device_preset(std::string(io::kDefaultDevicePreset));
  const double radius_m = model.geometry.radius_m();
  const double knob_mass_kg = model.axes[1].joint_inertia_kg_m2() / (radius_m * radius_m);
  const double moved_kg = sim::grip_preset("firm").mass_kg + knob_mass_kg;
  const std::vector<GearDamping> gears = identify_gear_damping(options);
  ASSERT_EQ(gears.size(), 6U);
  for (const GearDamping& g : gears) {
    const double rendered = g.profile_damping_n_s_per_m + 0.378;
    std::printf(
        "[ adaptive ] c514 gear %s: %.2f N s/m (renders %.2f), %.3f kg (moves %.3f), "
        "r^2 %.3f\n",
        g.gear.c_str(), g.damping_n_s_per_m, rendered, g.mass_kg, moved_kg, g.r_squared);
    EXPECT_GT(g.r_squared, 0.8) << "gear " << g.gear;
    EXPECT_NEAR(g.mass_kg, moved_kg, 0.1 * moved_kg) << "gear " << g.gear;
    EXPECT_NEAR(g.damping_n_s_per_m, rendered, 0.1 * rendered) << "gear " << g.gear;
  }
}

TEST(GearDamping, NeedsAGearbox) {
  EXPECT_THROW(identify_gear_damping(SimulationOptions{}), InputError);
}

// A stop (SIGINT in the CLI) ends a wall run at the next control cycle: the
// run throws Stopped and leaves no log, not even a partial one.
TEST(WallContact, AStopThrowsStoppedAndLeavesNoLog) {
  const std::filesystem::path log = std::filesystem::path(testing::TempDir()) /
                                    ("gearshift_wall_stop_" + std::to_string(::getpid()) + ".csv");
  std::atomic<bool> stop{true};
  WallExperimentOptions options;
  options.log_path = log.string();
  options.stop = &stop;
  EXPECT_THROW((void)run_wall_experiment(options), Stopped);
  EXPECT_FALSE(std::filesystem::exists(log));
  EXPECT_FALSE(std::filesystem::exists(log.string() + ".partial"));
  EXPECT_THROW((void)run_comparison(options, 5.0), Stopped);
}

}  // namespace
}  // namespace gearshift::session
