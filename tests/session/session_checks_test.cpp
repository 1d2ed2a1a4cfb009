// A session checks itself after the run (SessionChecks): one that rendered no
// force, or whose gearbox interlock broke, does not pass for a success; the
// live session refuses a method spec outside its ranges.
#include <cmath>
#include <fstream>
#include <limits>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "gearshift/io/embedded_presets.hpp"
#include "gearshift/render/gearbox_renderer.hpp"
#include "gearshift/session/live_session.hpp"
#include "gearshift/session/simulation_session.hpp"
#include "shipped_files.hpp"

namespace gearshift::session {
namespace {

constexpr double kC635PeakN = 93.0;  // gear 1's synchronizer plateau

// `text` with every line `key = old` made `key = value`.
std::string with_all(std::string text, const std::string& line, const std::string& replacement) {
  for (std::size_t at = text.find(line); at != std::string::npos;
       at = text.find(line, at + replacement.size())) {
    text.replace(at, line.size(), replacement);
  }
  return text;
}

std::string write_file(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "session_checks_" + name;
  std::ofstream(path) << text;
  return path;
}

TEST(SessionChecks, ASessionThatAskedForForceAndDeliveredAlmostNoneFailsRenderedForce) {
  const SessionChecks nothing = judge_session(120.0, 0.0, kC635PeakN, nullptr, 0);
  EXPECT_FALSE(nothing.rendered_force);
  EXPECT_FALSE(nothing.passed());
  EXPECT_EQ(nothing.reference_force_n, kC635PeakN) << "judged against the profile's peak";
  EXPECT_NE(failed_check_message(nothing).find("check rendered_force failed"), std::string::npos);
  // A weak device that gives a quarter of the profile's peak passes.
  EXPECT_TRUE(judge_session(1600.0, 0.25 * kC635PeakN, kC635PeakN, nullptr, 0).rendered_force);
  EXPECT_FALSE(judge_session(1600.0, 0.24 * kC635PeakN, kC635PeakN, nullptr, 0).rendered_force);
  // Asked for nothing substantial: nothing to judge.
  EXPECT_TRUE(judge_session(kSubstantialForceN - 0.1, 0.0, kC635PeakN, nullptr, 0).passed());
  // A figure that is not finite never passes.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(judge_session(nan, 50.0, kC635PeakN, nullptr, 0).rendered_force);
  EXPECT_FALSE(judge_session(120.0, nan, kC635PeakN, nullptr, 0).rendered_force);
  EXPECT_EQ(failed_check_message(judge_session(120.0, 100.0, kC635PeakN, nullptr, 0)), "");
}

TEST(SessionChecks, TwoGearsAGateCrossingWhileEngagedOrAWallGivenUpBelowTheLimitsFailTheInterlock) {
  const auto interlock = [](render::GearboxViolations violations, std::uint32_t below_limit) {
    return judge_session(120.0, 100.0, kC635PeakN, &violations, below_limit);
  };
  EXPECT_TRUE(interlock({}, 0).passed());
  EXPECT_FALSE(interlock({1, 0, 0}, 0).interlock);
  EXPECT_FALSE(interlock({0, 1, 0}, 0).interlock);
  EXPECT_FALSE(interlock({0, 0, 5}, 1).interlock);
  // Penetrations with the device at its limit (a weak device, a strong hand)
  // are the device's limit, counted but not a failure.
  const SessionChecks weak = interlock({0, 0, 581}, 0);
  EXPECT_TRUE(weak.interlock);
  EXPECT_NE(failed_check_message(interlock({0, 1, 0}, 0)).find("check interlock failed"),
            std::string::npos);
}

TEST(SessionChecks, TheDemoSessionPassesItsChecksAndTheJsonCarriesThem) {
  SimulationOptions options;
  options.gearbox = "c635";
  options.grip = "firm";
  options.stability = "tdpa";
  const SimulationResult result = run_simulation(options);
  EXPECT_TRUE(result.checks.passed()) << failed_check_message(result.checks);
  EXPECT_GT(result.checks.requested_force_n, kC635PeakN);
  EXPECT_EQ(result.checks.wall_penetration_below_limit, 0u);
  const nlohmann::json checks = to_json(result)["checks"];
  EXPECT_TRUE(checks["passed"].get<bool>());
  EXPECT_TRUE(checks["rendered_force"]["passed"].get<bool>());
  EXPECT_TRUE(checks["interlock"]["passed"].get<bool>());
  EXPECT_EQ(checks["interlock"]["wall_penetration_below_limit"].get<int>(), 0);
}

TEST(SessionChecks, AGearboxSessionThatEndsWithinTheSoftStartRenderedNothingAndFails) {
  SimulationOptions options;
  options.gearbox = "c635";
  options.duration_s = 0.002;  // two cycles: the forces never ramp in
  options.fault_dump_path.clear();
  const SimulationResult result = run_simulation(options);
  EXPECT_EQ(result.fault, "none");
  EXPECT_LT(result.max_knob_force_n, 1.0);
  EXPECT_FALSE(result.checks.ramped_in);
  EXPECT_FALSE(result.checks.passed());
  EXPECT_NE(failed_check_message(result.checks).find("before the soft start"), std::string::npos)
      << failed_check_message(result.checks);
  EXPECT_FALSE(to_json(result)["checks"]["rendered_force"]["passed"].get<bool>());

  options.duration_s = 1.0;  // long enough for the 0.3 s ramp
  EXPECT_TRUE(run_simulation(options).checks.ramped_in);
}

TEST(SessionChecks, TheWeakerPresetOverpoweredAtItsLimitIsNotAFailedInterlock) {
  // thesis-dc gives 42 N per axis: a brisk shift pushes through C635's walls
  // and end stops, always with the device at its force limit.
  SimulationOptions options;
  options.device = "thesis-dc";
  options.gearbox = "c635";
  const SimulationResult result = run_simulation(options);
  EXPECT_GT(result.violations.wall_penetration, 0u);
  EXPECT_EQ(result.checks.wall_penetration_below_limit, 0u);
  EXPECT_TRUE(result.checks.passed()) << failed_check_message(result.checks);
}

TEST(SessionChecks, WallsTooSoftToHoldAHandFailTheInterlock) {
  // 1 N/mm: inside the range, but the hand pushes the knob 3 mm into a wall
  // with 3 N while the device could give 136 N.
  const std::string soft =
      with_all(gearshift::testing_support::shipped_text(io::embedded_gearboxes(), "c635"),
               "wall_stiffness_n_per_m = 60000.0", "wall_stiffness_n_per_m = 1000");
  SimulationOptions options;
  options.gearbox = write_file("soft.toml", soft);
  const SimulationResult result = run_simulation(options);
  EXPECT_GT(result.checks.wall_penetration_below_limit, 0u);
  EXPECT_FALSE(result.checks.interlock);
  EXPECT_NE(failed_check_message(result.checks).find("check interlock failed"), std::string::npos);
}

TEST(SessionChecks, ADeviceThatCannotPushFailsRenderedForce) {
  // Each value in its range and the device loads, but it gives 1.5 N at the
  // knob against C635's 93 N.
  std::string weak = gearshift::testing_support::shipped_text(io::embedded_presets(), "thesis-akd");
  weak = with_all(weak, "torque_constant_nm_per_a = 0.56", "torque_constant_nm_per_a = 0.01");
  weak = with_all(weak, "command_lsb_nm = 0.0012", "command_lsb_nm = 0");
  weak = with_all(weak, "ratio = 10.0", "ratio = 5");
  SimulationOptions options;
  options.device = write_file("weak.toml", weak);
  options.gearbox = "c635";
  options.ripple_compensation = "model";  // the calibration sweeps cannot move it
  const SimulationResult result = run_simulation(options);
  EXPECT_FALSE(result.checks.rendered_force);
  EXPECT_LT(result.checks.delivered_force_n, 2.0);
  EXPECT_FALSE(result.checks.passed());
}

TEST(SessionChecks, TheLiveSessionRefusesAFixedDampingOf1e4AndKeepsItsMethod) {
  LiveOptions options;
  options.gearbox = "c635";
  options.stability = "tdpa";
  options.realtime = false;
  LiveSession session(options);
  const CommandResult refused = session.set_stability("fixed:b=1e4");
  EXPECT_FALSE(refused.ok);
  EXPECT_NE(refused.error.find("b: expected a number in [0, 200] N s/m, got 10000"),
            std::string::npos)
      << refused.error;
  EXPECT_EQ(session.stability(), "tdpa");
}

}  // namespace
}  // namespace gearshift::session
