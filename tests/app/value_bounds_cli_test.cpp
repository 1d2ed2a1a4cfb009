// The CLI on values outside their plausible ranges (exit status 2 and one
// line naming the file, its line and the key, or the option), and on sessions
// that fail their own checks (exit status 1 and one line naming the check).
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "cli_process.hpp"
#include "gearshift/io/embedded_presets.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "input_error_text.hpp"
#include "shipped_files.hpp"

namespace gearshift::app_value_bounds {

namespace fs = std::filesystem;
using testing_support::CliResult;

fs::path bounds_scratch() {
  const fs::path dir = fs::path(::testing::TempDir()) /
                       ("gearshift_bounds_" + std::to_string(::getpid()) + "_" +
                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::create_directories(dir);
  return dir;
}

CliResult gearshift(const std::vector<std::string>& args) {
  return testing_support::run_process(GEARSHIFT_CLI_PATH, args, bounds_scratch());
}

// `text` with the first occurrence of `from` replaced by `to`.
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? text : text.replace(at, from.size(), to);
}

std::string written(const std::string& name, const std::string& text) {
  const fs::path path = bounds_scratch() / name;
  std::ofstream(path) << text;
  return path.string();
}

// Exit status 2, one line "gearshift: error: <expected>".
void expect_refused(const CliResult& r, const std::string& expected) {
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(r.err, "gearshift: error: " + expected + "\n");
}

TEST(CliValueBounds, ARatioOf1e308IsRefusedByDeviceShowAndSimulateWithFileLineAndKey) {
  const std::string text =
      replaced(testing_support::shipped_text(io::embedded_presets(), "thesis-akd"), "ratio = 10.0",
               "ratio = 1e308");
  const std::string file = written("rig.toml", text);
  const std::string expected =
      file + ":" + std::to_string(testing_support::line_of(text, "ratio = 1e308")) +
      ": axis.selection.transmission.ratio: expected a number in [1, 100] motor rad per joint rad, "
      "got 1e+308";
  expect_refused(gearshift({"device", "show", file}), expected);
  const CliResult simulate = gearshift({"simulate", "--device", file, "--gearbox", "c635"});
  expect_refused(simulate, expected);
  EXPECT_TRUE(simulate.out.empty()) << simulate.out;
  EXPECT_FALSE(fs::exists(bounds_scratch() / "gearshift-fault.csv")) << "nothing written";
}

TEST(CliValueBounds, ATorqueConstantOrPeakCurrentOf1e308IsRefusedBySimulate) {
  const std::string akd = testing_support::shipped_text(io::embedded_presets(), "thesis-akd");
  for (const auto& [from, to] :
       {std::pair<std::string, std::string>{"torque_constant_nm_per_a = 0.56",
                                            "torque_constant_nm_per_a = 1e308"},
        {"peak_current_a = 7.0", "peak_current_a = 1e308"}}) {
    const std::string text = replaced(akd, from, to);
    const std::string file = written("rig.toml", text);
    const CliResult r = gearshift({"simulate", "--device", file, "--gearbox", "c635"});
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_EQ(
        r.err.rfind("gearshift: error: " + file + ":" +
                        std::to_string(testing_support::line_of(text, to)) + ": axis.selection.",
                    0),
        0u)
        << r.err;
    EXPECT_NE(r.err.find("got 1e+308\n"), std::string::npos) << r.err;
    EXPECT_EQ(testing_support::count_lines(r.err), 1) << r.err;
  }
}

TEST(CliValueBounds, GearboxCheckRefusesAWallOf1e308AndForceKnotsOf1e101) {
  const std::string c635 = testing_support::shipped_text(io::embedded_gearboxes(), "c635");
  const std::string wall =
      replaced(c635, "wall_stiffness_n_per_m = 60000.0", "wall_stiffness_n_per_m = 1e308");
  const std::string wall_file = written("wall.toml", wall);
  expect_refused(
      gearshift({"gearbox", "check", wall_file}),
      wall_file + ":" +
          std::to_string(testing_support::line_of(wall, "wall_stiffness_n_per_m = 1e308")) +
          ": grid.wall_stiffness_n_per_m: expected a number in [1000, 500000] N/m, got "
          "1e+308");
  const std::string knots = replaced(c635, "93.0, 93.0", "1.5e101, 1.5e101");
  const std::string knots_file = written("knots.toml", knots);
  expect_refused(
      gearshift({"gearbox", "check", knots_file}),
      knots_file + ":" + std::to_string(testing_support::line_of(knots, "1.5e101")) +
          ": gears[0].push.force_n[6]: expected a number in [-300, 300] N, got 1.5e+101");
}

TEST(CliValueBounds, AFixedDampingOf1e4IsRefusedBySimulate) {
  expect_refused(gearshift({"simulate", "--gearbox", "c635", "--method", "fixed:b=1e4"}),
                 "--method: 'fixed:b=1e4': b: expected a number in [0, 200] N s/m, got 10000");
}

TEST(CliValueBounds, NumericOptionsOutsideTheirRangesAreRefusedNamingTheOption) {
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"stability", "check", "--stiffness", "1e308"},
       "--stiffness: expected a number in [0, 10000000] N/m, got 1e+308"},
      {{"stability", "check", "--stiffness", "1000", "--damping", "-1e308"},
       "--damping: expected a number in [-10000, 10000] N s/m, got -1e+308"},
      {{"stability", "check", "--stiffness", "1000", "--device-damping", "1e308"},
       "--device-damping: expected a number in [0, 10000] N s/m, got 1e+308"},
      {{"stability", "zwidth", "--device-damping", "1e308"},
       "--device-damping: expected a number in (0, 10000] N s/m, got 1e+308"},
      {{"stability", "compare", "--stiffness", "1000", "--fixed-damping", "1e308"},
       "--fixed-damping: expected a number in [0, 200] N s/m, got 1e+308"},
      {{"stability", "limit", "--to", "1e308"},
       "--to: expected a number in (0, 10000000] N/m, got 1e+308"},
      {{"validate", "--profile", "c635", "--recording", "none.csv", "--max-rms-percent", "1e308"},
       "--max-rms-percent: expected a number in (0, 100] % (e.g. 3.2), got 1e+308"},
      {{"serve", "--duration", "1e308"},
       "--duration: expected a number in (0, 86400] s, got 1e+308"},
      {{"serve", "--rate", "3000"},
       "--rate: 3000 Hz is not supported by device 'thesis-akd': expected one of 250, 500, "
       "1000, 2000, 4000 Hz"},
  };
  for (const auto& [args, expected] : cases) {
    SCOPED_TRACE(args[0] + " " + args[1]);
    expect_refused(gearshift(args), expected);
  }
}

TEST(CliValueBounds, ASessionWhoseWallsLetTheKnobThroughExitsOneNamingTheCheck) {
  const std::string soft =
      replaced(testing_support::shipped_text(io::embedded_gearboxes(), "c635"),
               "wall_stiffness_n_per_m = 60000.0", "wall_stiffness_n_per_m = 1000");
  const std::string file = written("soft.toml", soft);
  // The unpaced hand: its plan runs on into the walls (a paced one waits at
  // them, as a driver would, and a wall of 1 N/mm then holds it).
  const CliResult r = gearshift(
      {"simulate", "--gearbox", file, "--no-wait-for-knob", "--json", "--fault-dump", "none"});
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_EQ(testing_support::count_lines(r.err), 1) << r.err;
  EXPECT_EQ(r.err.rfind("gearshift: simulate: check interlock failed: ", 0), 0u) << r.err;
  const nlohmann::json json = nlohmann::json::parse(r.out);
  EXPECT_FALSE(json["checks"]["passed"].get<bool>());
  EXPECT_FALSE(json["checks"]["interlock"]["passed"].get<bool>());
  EXPECT_GT(json["checks"]["interlock"]["wall_penetration_below_limit"].get<int>(), 0);
  EXPECT_TRUE(json["checks"]["rendered_force"]["passed"].get<bool>());
}

TEST(CliValueBounds, GearboxCheckNamesEachGearTheWeakerPresetCannotRenderAndFails) {
  const gearshift::gearbox::GearboxProfile c635 = gearshift::io::load_gearbox_profile("c635");
  const CliResult check = gearshift({"gearbox", "check", "c635", "--device", "thesis-dc"});
  EXPECT_EQ(check.status, 1) << check.err;
  EXPECT_EQ(testing_support::count_lines(check.err), 1) << check.err;
  EXPECT_EQ(check.err.rfind("gearshift: c635 cannot be rendered on thesis-dc: ", 0), 0u)
      << check.err;
  // Each gear whose curves go above the 41.9 N budget is named with its peak,
  // and no gear within it is.
  int named = 0;
  for (const auto& gear : c635.gears) {
    const double peak_n = std::max({gear.push.peak_abs(), gear.pull.peak_abs()});
    const std::string line = fmt::format("c635: gear {} needs {:.1f} N", gear.name, peak_n);
    EXPECT_EQ(check.out.find(line) != std::string::npos, peak_n > 41.9) << line << check.out;
    named += peak_n > 41.9 ? 1 : 0;
  }
  EXPECT_GT(named, 0);
  EXPECT_NE(check.out.find("thesis-dc gives at most 41.9 N per knob axis"), std::string::npos)
      << check.out;
  const CliResult akd = gearshift({"gearbox", "check", "c635", "--device", "thesis-akd"});
  EXPECT_EQ(akd.status, 0) << akd.err;
  EXPECT_EQ(akd.err, "");
  const CliResult simulate = gearshift(
      {"simulate", "--device", "thesis-dc", "--gearbox", "c635", "--json", "--fault-dump", "none"});
  EXPECT_EQ(simulate.status, 0) << simulate.err;
  const nlohmann::json json = nlohmann::json::parse(simulate.out);
  EXPECT_TRUE(json["checks"]["passed"].get<bool>());
  EXPECT_GT(json["violation_counts"]["wall_penetration"].get<int>(), 0);
}

}  // namespace gearshift::app_value_bounds
