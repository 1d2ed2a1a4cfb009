// End-to-end tests of the gearshift binary: exit statuses, one-line errors,
// JSON output, deterministic logs, clean stop on SIGINT.
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <sstream>
#include <string>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

#include <fcntl.h>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cli_process.hpp"
#include "gearshift/control/fault.hpp"
#include "gearshift/core/statistics.hpp"
#include "gearshift/io/csv_table.hpp"
#include "gearshift/io/fault_dump.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/io/recording.hpp"
#include "gearshift/sim/hand.hpp"
#include "source_tree.hpp"

namespace {

namespace fs = std::filesystem;

using gearshift::testing_support::CliResult;

std::string slurp(const fs::path& path) { return gearshift::testing_support::read_text(path); }

using gearshift::testing_support::source_dir;

fs::path scratch_path(const char* test_name) {
  return fs::path(::testing::TempDir()) /
         ("gearshift_cli_" + std::to_string(::getpid()) + "_" + test_name);
}

fs::path scratch_dir() {
  const fs::path dir =
      scratch_path(::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::create_directories(dir);
  return dir;
}

// A passing test's scratch folder is removed; a failing one's stays for a look.
class RemoveScratchOfPassingTests : public ::testing::EmptyTestEventListener {
  void OnTestEnd(const ::testing::TestInfo& info) override {
    if (info.result() != nullptr && info.result()->Passed()) {
      std::error_code ignored;
      fs::remove_all(scratch_path(info.name()), ignored);
    }
  }
};

[[maybe_unused]] const bool kScratchCleanupRegistered = [] {
  ::testing::UnitTest::GetInstance()->listeners().Append(new RemoveScratchOfPassingTests);
  return true;
}();

// Starts the CLI with stdout/stderr in files; optionally sends a signal (SIGINT
// unless told otherwise) after a delay. With `wait_for_log`, the delay starts
// once that log (still LOG.partial while the run lasts) holds 200 rows, so a
// slow start (sanitizer builds, a loaded machine) cannot starve the run.
CliResult run_cli(const std::vector<std::string>& args, double sigint_after_s = -1.0,
                  int signal_number = SIGINT, const fs::path& wait_for_log = {}) {
  gearshift::testing_support::CliOptions options;
  options.signal_after_s = sigint_after_s;
  options.signal_number = signal_number;
  options.wait_for_log = wait_for_log;
  return gearshift::testing_support::run_process(GEARSHIFT_CLI_PATH, args, scratch_dir(), options);
}

// The same with every option of testing_support::CliOptions (a deadline, a
// signal once stderr shows the command at work).
CliResult run_cli_with(const std::vector<std::string>& args,
                       const gearshift::testing_support::CliOptions& options) {
  return gearshift::testing_support::run_process(GEARSHIFT_CLI_PATH, args, scratch_dir(), options);
}

int line_count(const std::string& text) { return gearshift::testing_support::count_lines(text); }

void expect_one_line_error(const CliResult& r, const std::string& needle) {
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(line_count(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  EXPECT_EQ(r.err.rfind("gearshift: error: ", 0), 0U) << r.err;
}

TEST(Cli, AnArgumentErrorPointsAtTheHelpOfItsOwnSubcommand) {
  const CliResult simulate = run_cli({"simulate", "--no-such-flag"});
  expect_one_line_error(simulate, "(see 'gearshift simulate --help')");
  const CliResult wall = run_cli({"stability", "wall"});  // --stiffness is required
  expect_one_line_error(wall, "(see 'gearshift stability wall --help')");
  const CliResult top = run_cli({"no-such-command"});
  expect_one_line_error(top, "(see 'gearshift --help')");
}

// The subcommands a help text lists (the lines under "Subcommands:").
std::vector<std::string> listed_subcommands(const std::string& help) {
  std::vector<std::string> names;
  const std::size_t start = help.find("\nSubcommands:\n");
  if (start == std::string::npos) {
    return names;
  }
  std::istringstream lines(help.substr(start + 14));
  std::string line;
  while (std::getline(lines, line) && line.rfind("  ", 0) == 0) {
    std::istringstream words(line);
    std::string name;
    words >> name;
    names.push_back(name);
  }
  return names;
}

TEST(Cli, HelpShowsEachOptionsTypeOnceInEverySubcommand) {
  const CliResult simulate = run_cli({"simulate", "--help"});
  EXPECT_NE(simulate.out.find("--seed UINT"), std::string::npos) << simulate.out;
  const CliResult serve = run_cli({"serve", "--help"});
  EXPECT_NE(serve.out.find("--port INT in [0, 65535]"), std::string::npos) << serve.out;
  // Every help text of the command tree, none with a type printed twice
  // ("UINT:UINT", "INT:INT in [0 - 20]").
  const std::regex doubled(R"(\b([A-Z]+):\1\b)");
  std::vector<std::vector<std::string>> queue{{}};
  std::size_t visited = 0;
  while (!queue.empty()) {
    std::vector<std::string> command = queue.back();
    queue.pop_back();
    std::vector<std::string> args = command;
    args.emplace_back("--help");
    const CliResult r = run_cli(args);
    EXPECT_EQ(r.status, 0) << fmt::format("{}", fmt::join(args, " "));
    std::smatch match;
    EXPECT_FALSE(std::regex_search(r.out, match, doubled))
        << fmt::format("gearshift {}: '{}'", fmt::join(args, " "), match.str());
    ++visited;
    for (const std::string& sub : listed_subcommands(r.out)) {
      std::vector<std::string> deeper = command;
      deeper.push_back(sub);
      queue.push_back(std::move(deeper));
    }
  }
  EXPECT_GE(visited, 30U);  // the tree was walked, not just the top
}

TEST(Cli, HelpListsCommandsAndExitsZero) {
  const CliResult r = run_cli({"--help"});
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("simulate"), std::string::npos);
  EXPECT_NE(r.out.find("device"), std::string::npos);
}

TEST(Cli, SimulateHelpDescribesItsOptions) {
  const CliResult r = run_cli({"simulate", "--help"});
  EXPECT_EQ(r.status, 0);
  for (const char* option : {"--device", "--rate", "--duration", "--maneuver", "--grip", "--seed",
                             "--log", "--json", "--realtime"}) {
    EXPECT_NE(r.out.find(option), std::string::npos) << option;
  }
}

TEST(Cli, MissingCommandIsOneLineErrorWithStatusTwo) {
  expect_one_line_error(run_cli({}), "subcommand");
}

TEST(Cli, UnknownOptionIsOneLineErrorWithStatusTwo) {
  expect_one_line_error(run_cli({"simulate", "--frobnicate"}), "--frobnicate");
}

TEST(Cli, NonNumericRateIsRejected) {
  expect_one_line_error(run_cli({"simulate", "--rate", "fast"}), "--rate");
}

TEST(Cli, RateTheDeviceDoesNotSupportIsRejectedWithTheSupportedRates) {
  const CliResult r = run_cli({"simulate", "--rate", "3000", "--duration", "0.1"});
  expect_one_line_error(r, "--rate");
  EXPECT_NE(r.err.find("1000"), std::string::npos) << r.err;
}

TEST(Cli, SeedMustBeANonNegativeInteger) {
  expect_one_line_error(run_cli({"simulate", "--seed", "abc"}), "--seed");
  expect_one_line_error(run_cli({"simulate", "--seed", "-1"}), "--seed");
}

TEST(Cli, DeviceShowNeedsAPreset) { expect_one_line_error(run_cli({"device", "show"}), "preset"); }

TEST(Cli, NonPositiveDurationIsRejected) {
  expect_one_line_error(run_cli({"simulate", "--duration", "-1"}), "--duration");
}

TEST(Cli, BadManeuverNamesTheStep) {
  expect_one_line_error(run_cli({"simulate", "--maneuver", "move:0.1"}), "move:0.1");
}

TEST(Cli, UnknownGripListsTheGrips) {
  const CliResult r = run_cli({"simulate", "--grip", "iron"});
  expect_one_line_error(r, "iron");
  EXPECT_NE(r.err.find("fingertip"), std::string::npos);
}

TEST(Cli, UnknownDevicePresetListsThePresets) {
  const CliResult r = run_cli({"simulate", "--device", "nonesuch"});
  expect_one_line_error(r, "nonesuch");
  EXPECT_NE(r.err.find("thesis-akd"), std::string::npos);
}

TEST(Cli, MalformedDeviceFileNamesTheFile) {
  const fs::path file = scratch_dir() / "broken.toml";
  std::ofstream(file) << "format = \"gearshift-device\"\nversion = 1\nname = [unterminated\n";
  expect_one_line_error(run_cli({"simulate", "--device", file.string()}), file.string());
  expect_one_line_error(run_cli({"device", "show", file.string()}), file.string());
}

TEST(Cli, UnwritableLogPathIsRejectedAndLeavesNothing) {
  const CliResult r =
      run_cli({"simulate", "--duration", "0.1", "--log", "/proc/gearshift-no-such-dir/log.csv"});
  expect_one_line_error(r, "--log");
  EXPECT_FALSE(fs::exists("/proc/gearshift-no-such-dir/log.csv.partial"));
}

TEST(Cli, DeviceListShowsBothThesisSimulators) {
  const CliResult r = run_cli({"device", "list"});
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("thesis-dc"), std::string::npos);
  EXPECT_NE(r.out.find("thesis-akd"), std::string::npos);
}

TEST(Cli, GearboxListShowsTheThreeShippedGearboxes) {
  const CliResult r = run_cli({"gearbox", "list"});
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* name : {"c510", "c514", "c635"}) {
    EXPECT_NE(r.out.find(name), std::string::npos) << name;
  }
}

TEST(Cli, GearboxShowDrawsThePatternAndEveryGear) {
  const CliResult r = run_cli({"gearbox", "show", "c635"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("neutral lane"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("sync peak"), std::string::npos) << r.out;
  // The shipped profiles' rings let go where the push branch drops.
  EXPECT_NE(r.out.find("ring release"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" position "), std::string::npos) << r.out;
  for (const char* gear : {"\n  1 ", "\n  6 ", "\n  R "}) {
    EXPECT_NE(r.out.find(gear), std::string::npos) << gear << r.out;
  }
}

TEST(Cli, GearboxCheckAcceptsEveryShippedFileOnTheAkdRig) {
  const std::string source = source_dir();
  for (const char* name : {"c510", "c514", "c635", "rd6"}) {
    const CliResult r = run_cli({"gearbox", "check", source + "/data/gearboxes/" + name + ".toml",
                                 "--device", "thesis-akd"});
    EXPECT_EQ(r.status, 0) << name << ": " << r.err;
    EXPECT_NE(r.out.find(": ok ("), std::string::npos) << r.out;
    EXPECT_EQ(r.err, "");
  }
}

TEST(Cli, GearboxCheckNamesTheBadKey) {
  const fs::path file = scratch_dir() / "bad.toml";
  const std::string source = source_dir();
  std::string text = slurp(fs::path(source) / "data/gearboxes/c635.toml");
  const auto at = text.find("format = \"gearshift-gearbox\"");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 28, "format = \"gearshift-gearbox\"\nbogus_key = 1");
  std::ofstream(file) << text;
  const CliResult r = run_cli({"gearbox", "check", file.string()});
  expect_one_line_error(r, "bogus_key");
  EXPECT_NE(r.err.find(file.string()), std::string::npos) << r.err;
}

TEST(Cli, UnknownGearboxListsTheShippedOnes) {
  const CliResult r = run_cli({"gearbox", "show", "c999"});
  expect_one_line_error(r, "c999");
  EXPECT_NE(r.err.find("c635"), std::string::npos) << r.err;
}

// `auto` is the default and a valid value, so an unknown method's one line
// lists it with the methods; `auto` on one axis resolves as on both.
TEST(Cli, SimulateUnknownMethodListsAutoAndAutoOnOneAxisResolves) {
  const CliResult bad = run_cli({"simulate", "--method", "bogus", "--duration", "0.1"});
  expect_one_line_error(bad, "--method: unknown stability method 'bogus'");
  EXPECT_NE(bad.err.find("or auto"), std::string::npos) << bad.err;
  // 0.5 s: past the soft start's ramp, or the session renders nothing and fails its check.
  const CliResult axis = run_cli({"simulate", "--gearbox", "c635", "--engagement-method", "auto",
                                  "--method", "none", "--duration", "0.5", "--json"});
  ASSERT_EQ(axis.status, 0) << axis.err;
  const nlohmann::json j = nlohmann::json::parse(axis.out);
  EXPECT_EQ(j["stability"]["selection"], "none");
  EXPECT_EQ(j["stability"]["engagement"], "tdpa");
}

TEST(Cli, SimulateWithAGearboxReportsGearsAndViolations) {
  const CliResult r = run_cli(
      {"simulate", "--gearbox", "c635", "--grip", "co-contracted", "--json", "--duration", "3"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("\"gearbox\": \"C635\""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"gears_reached\": ["), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"violations\": "), std::string::npos) << r.out;
  for (const char* gear : {"\"1\": ", "\"6\": ", "\"R\": "}) {
    EXPECT_NE(r.out.find(gear), std::string::npos) << gear;  // peak_engagement_force_n keys
  }
  // Some gear became engaged (the list is not empty).
  EXPECT_EQ(r.out.find("\"gears_reached\": []"), std::string::npos) << r.out;
  // A gearbox's walls run through TDPA unless --method says otherwise.
  EXPECT_NE(r.out.find("\"engagement\": \"tdpa\""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"selection\": \"tdpa\""), std::string::npos) << r.out;
}

// Every gear of every shipped gearbox in closed loop, for the grip that brings enough
// physical damping for the 60 N/mm walls under plain coupling (the lighter
// grips need the stability methods).
TEST(Cli, CoContractedGripShiftsThroughEveryGearOfEveryShippedGearboxWithoutViolations) {
  const std::pair<const char*, const char*> boxes[] = {
      {"c635",
       "\"gears_reached\": [\n    \"1\",\n    \"2\",\n    \"3\",\n    \"4\",\n    "
       "\"5\",\n    \"6\",\n    \"R\"\n  ]"},
      {"c514",
       "\"gears_reached\": [\n    \"1\",\n    \"2\",\n    \"3\",\n    \"4\",\n    "
       "\"5\",\n    \"R\"\n  ]"},
      {"c510",
       "\"gears_reached\": [\n    \"1\",\n    \"2\",\n    \"3\",\n    \"4\",\n    "
       "\"5\",\n    \"R\"\n  ]"},
  };
  for (const auto& [box, expected] : boxes) {
    const CliResult r = run_cli(
        {"simulate", "--gearbox", box, "--grip", "co-contracted", "--method", "none", "--json"});
    ASSERT_EQ(r.status, 0) << box << ": " << r.err;
    EXPECT_NE(r.out.find("\"engagement\": \"none\""), std::string::npos) << box;
    EXPECT_NE(r.out.find(expected), std::string::npos) << box << "\n" << r.out;
    EXPECT_NE(r.out.find("\"violations\": 0,"), std::string::npos) << box << "\n" << r.out;
    EXPECT_NE(r.out.find("\"fault\": \"none\""), std::string::npos) << box;
  }
}

// The default operator waits for a knob the synchronizer holds (as a driver
// does): with every grip it reaches every gear of every shipped gearbox, in
// the profile's order. Before pacing was the default, C635 with the relaxed
// grip reached 1 2 5 6 R, and the fingertip grip three or four gears of
// C510, C514, C635 and RD6.
TEST(Cli, DefaultOptionsReachEveryGearInOrderWithEveryGripOnEveryShippedGearbox) {
  for (const std::string& box : gearshift::io::embedded_gearbox_names()) {
    const gearshift::gearbox::GearboxProfile profile = gearshift::io::load_gearbox_profile(box);
    std::vector<std::string> every_gear;
    for (const auto& gear : profile.gears) {
      every_gear.push_back(gear.name);
    }
    for (const gearshift::sim::GripPreset& grip : gearshift::sim::grip_presets()) {
      SCOPED_TRACE(box + " with the " + grip.name + " grip");
      // Sixteen full sequences: an outcome check, on the optimized binary
      // where the build names one (testing_support::optimized_cli_or).
      const CliResult r = gearshift::testing_support::run_process(
          gearshift::testing_support::optimized_cli_or(GEARSHIFT_CLI_PATH),
          {"simulate", "--gearbox", box, "--grip", grip.name, "--json", "--fault-dump", "none"},
          scratch_dir());
      ASSERT_EQ(r.status, 0) << r.err;
      const nlohmann::json summary = nlohmann::json::parse(r.out);
      EXPECT_EQ(summary.at("gears_reached").get<std::vector<std::string>>(), every_gear);
      EXPECT_EQ(summary.at("violations").get<int>(), 0) << summary.at("violation_counts");
      EXPECT_EQ(summary.at("fault"), "none");
    }
  }
}

TEST(Cli, UnknownGearboxForSimulateIsRejected) {
  const CliResult r = run_cli({"simulate", "--gearbox", "c999"});
  expect_one_line_error(r, "--gearbox: unknown gearbox 'c999'");
}

TEST(Cli, UnknownNamesAreErrorsNamingTheOptionThatGaveThem) {
  const std::string rec = source_dir() + "/data/recordings/c635-crossgate.csv";
  expect_one_line_error(run_cli({"validate", "--profile", "c999", "--recording", rec}),
                        "--profile: unknown gearbox 'c999'");
  expect_one_line_error(
      run_cli({"extract", rec, "--pattern", "c999", "-o", (scratch_dir() / "x.toml").string()}),
      "--pattern: unknown gearbox 'c999'");
  expect_one_line_error(run_cli({"simulate", "--device", "akd-9000"}),
                        "--device: unknown device preset 'akd-9000'");
  expect_one_line_error(
      run_cli({"validate", "--profile", "c635", "--recording", rec, "--device", "akd-9000"}),
      "--device: unknown device preset 'akd-9000'");
}

TEST(Cli, JsonSummaryHasTheDocumentedFields) {
  const CliResult r =
      run_cli({"simulate", "--json", "--duration", "0.4", "--maneuver", "move:0,0.02"});
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* field : {"\"ticks\"", "\"control_rate_hz\"", "\"sim_time_s\"", "\"wall_time_s\"",
                            "\"realtime_factor\"", "\"overruns\"", "\"max_knob_force_n\"",
                            "\"final_knob_position_m\""}) {
    EXPECT_NE(r.out.find(field), std::string::npos) << field << "\n" << r.out;
  }
  EXPECT_NE(r.out.find("\"ticks\": 400"), std::string::npos) << r.out;
  // Without a gearbox the default is plain coupling.
  EXPECT_NE(r.out.find("\"selection\": \"none\""), std::string::npos) << r.out;
  EXPECT_EQ(r.out.front(), '{');
}

TEST(Cli, HumanSummaryShowsEveryStepAndTheKnobMap) {
  const CliResult r =
      run_cli({"simulate", "--maneuver", "sequence:N,1,2", "--maneuver", "hold:0.2"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("sequence:N,1,2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("hold:0.2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("knob path"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("fault: none"), std::string::npos) << r.out;
  EXPECT_TRUE(r.err.empty()) << r.err;
}

TEST(Cli, SameSeedGivesByteIdenticalLogsAndAnotherSeedDoesNot) {
  const fs::path dir = scratch_dir();
  const std::vector<std::string> common = {"simulate", "--duration", "1.5", "--maneuver",
                                           "move:0.02,0.03;press:engagement:20:0.3"};
  auto with = [&](const std::string& seed, const fs::path& log) {
    std::vector<std::string> args = common;
    args.insert(args.end(), {"--seed", seed, "--log", log.string()});
    return run_cli(args);
  };
  ASSERT_EQ(with("11", dir / "a.csv").status, 0);
  ASSERT_EQ(with("11", dir / "b.csv").status, 0);
  ASSERT_EQ(with("12", dir / "c.csv").status, 0);
  // The provenance's command line names each run's own log; all else is equal.
  const auto without_command = [](const fs::path& log) {
    std::string text = slurp(log);
    const std::string expected =
        "# command: gearshift simulate --duration 1.5 --maneuver "
        "'move:0.02,0.03;press:engagement:20:0.3' --seed ";
    const std::size_t at = text.find(expected);
    EXPECT_NE(at, std::string::npos) << text.substr(0, 400);
    if (at != std::string::npos) {
      text.erase(at, text.find('\n', at) - at);
    }
    return text;
  };
  const std::string a = without_command(dir / "a.csv");
  EXPECT_GT(line_count(a), 1500);
  EXPECT_EQ(a, without_command(dir / "b.csv"));
  EXPECT_NE(a, without_command(dir / "c.csv"));  // thesis-akd's encoder noise follows the seed
}

// These runs are about the stop: on a loaded 2-core machine even a SCHED_FIFO
// thread is held off its CPU past the 10 ms stall limit now and then, and a
// control_stall latched first would take the stop's place (the stall has
// tests of its own: drivers_test.cpp, serve_safety_test.cpp), hence
// --stall-limit 0 in them.

TEST(Cli, SigintStopsWithZeroTorqueAndAFlushedLog) {
  const fs::path log = scratch_dir() / "interrupted.csv";
  const CliResult r = run_cli({"simulate", "--realtime", "--stall-limit", "0", "--duration", "30",
                               "--json", "--log", log.string()},
                              /*sigint_after_s=*/0.1, SIGINT, log);
  EXPECT_EQ(r.status, 130) << r.err;
  ASSERT_TRUE(fs::exists(log));
  EXPECT_FALSE(fs::exists(log.string() + ".partial"));
  EXPECT_NE(r.out.find("\"stopped_early\": true"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("stop_requested"), std::string::npos) << r.out;
  // Every tick that ran is in the log (header + one row per tick), and after
  // them the row of the stop: zero torque, fault stop_requested.
  const std::string text = slurp(log);
  const auto ticks_at = r.out.find("\"ticks\": ");
  ASSERT_NE(ticks_at, std::string::npos);
  const long ticks = std::strtol(r.out.c_str() + ticks_at + 9, nullptr, 10);
  EXPECT_GT(ticks, 100);
  // (the provenance's '#' lines before the header are not rows)
  long provenance_lines = 0;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line) && line.rfind('#', 0) == 0;) {
    ++provenance_lines;
  }
  EXPECT_GT(provenance_lines, 5);
  EXPECT_EQ(line_count(text), ticks + 2 + provenance_lines);
  const gearshift::io::CsvTable table = gearshift::io::read_numeric_csv(log.string());
  const auto column = [&table](const char* name) {
    const auto it = std::find(table.header.begin(), table.header.end(), name);
    return static_cast<std::size_t>(it - table.header.begin());
  };
  ASSERT_LT(column("flags"), table.header.size());
  const std::size_t last = table.rows() - 1;
  EXPECT_EQ(table.columns[column("tick")][last], static_cast<double>(ticks));
  EXPECT_EQ(table.columns[column("joint_torque_1_nm")][last], 0.0);
  EXPECT_EQ(table.columns[column("joint_torque_2_nm")][last], 0.0);
  EXPECT_EQ(table.columns[column("fault")][last],
            static_cast<double>(gearshift::control::FaultCause::StopRequested));
  EXPECT_EQ(table.columns[column("fault")][last - 1], 0.0);  // the last cycle ran unfaulted
}

TEST(Cli, SigtermStopsWithZeroTorqueAFlushedLogAndAFaultDumpThatParses) {
  const fs::path log = scratch_dir() / "terminated.csv";
  const fs::path dump = scratch_dir() / "terminated.csv.fault.csv";
  fs::remove(dump);
  const CliResult r = run_cli({"simulate", "--realtime", "--stall-limit", "0", "--duration", "30",
                               "--json", "--log", log.string()},
                              /*sigint_after_s=*/0.1, SIGTERM, log);
  EXPECT_EQ(r.status, 130) << r.err;
  ASSERT_TRUE(fs::exists(log));
  EXPECT_FALSE(fs::exists(log.string() + ".partial"));
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["fault"], "stop_requested");
  EXPECT_EQ(j["fault_dump"], dump.string());
  ASSERT_TRUE(fs::exists(dump));
  const gearshift::io::FaultDump parsed = gearshift::io::read_fault_dump(dump.string());
  EXPECT_EQ(parsed.cause, gearshift::control::FaultCause::StopRequested);
  EXPECT_GT(parsed.rows.size(), 100U);
}

TEST(Cli, FaultDumpNoneWritesNoDump) {
  const CliResult r = run_cli({"simulate", "--realtime", "--stall-limit", "0", "--duration", "30",
                               "--json", "--fault-dump", "none"},
                              /*sigint_after_s=*/0.4);
  EXPECT_EQ(r.status, 130) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["fault_dump"].is_null());
}

// ------------------------------------------------------------- stability

TEST(Cli, StabilityWallReportsTheIssuesJsonFields) {
  const CliResult r = run_cli(
      {"stability", "wall", "--method", "tdpa", "--stiffness", "3780", "--grip", "firm", "--json"});
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  for (const char* key : {"stable", "energy_generated_j", "hold_peak_to_peak_counts", "max_force_n",
                          "release_force_deficit", "method", "rate_hz"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["method"], "tdpa");
  EXPECT_EQ(j["rate_hz"], 1000.0);
  EXPECT_TRUE(j["stable"].get<bool>());
  EXPECT_GT(j["max_force_n"].get<double>(), 10.0);
}

TEST(Cli, StabilityWallRejectsBadValuesWithOneLine) {
  expect_one_line_error(run_cli({"stability", "wall", "--stiffness", "-5"}), "--stiffness");
  expect_one_line_error(run_cli({"stability", "wall", "--stiffness", "1000", "--method", "magic"}),
                        "--method");
  expect_one_line_error(
      run_cli({"stability", "wall", "--stiffness", "1000", "--method", "tdpa:amax=-1"}), "amax");
  expect_one_line_error(run_cli({"stability", "wall", "--stiffness", "1000", "--grip", "iron"}),
                        "--grip");
  expect_one_line_error(
      run_cli({"stability", "wall", "--stiffness", "1000", "--estimator", "foaw-best:n=99"}),
      "--estimator");
  expect_one_line_error(run_cli({"stability", "wall"}), "--stiffness");
  // The same rate check as `simulate`: only the device's cycle times.
  const CliResult rate = run_cli({"stability", "wall", "--stiffness", "1000", "--rate", "3000"});
  expect_one_line_error(rate, "--rate");
  EXPECT_NE(rate.err.find("1000, 2000, 4000"), std::string::npos) << rate.err;
  expect_one_line_error(run_cli({"stability", "zwidth", "--rate", "3000"}), "--rate");
}

TEST(Cli, StabilityZwidthListsAtLeastFifteenDampingsWithTheAnalyticLineAndWritesCsv) {
  const fs::path csv = scratch_dir() / "zwidth.csv";
  const CliResult r = run_cli({"stability", "zwidth", "--json", "--csv", csv.string()});
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_GE(j["points"].size(), 15U);
  EXPECT_EQ(j["points"][0]["damping"], 0.0);
  for (const auto& p : j["points"]) {
    const double k = p["max_stable_stiffness"];
    const double line = p["analytic_stiffness"];
    EXPECT_NEAR(k, line, 0.05 * line) << p.dump();
  }
  ASSERT_TRUE(fs::exists(csv));
  EXPECT_GT(line_count(slurp(csv)), 15 + 150);  // boundary rows and the 10 x 16 grid
  EXPECT_FALSE(fs::exists(csv.string() + ".partial"));
}

TEST(Cli, StabilityZwidthPassivityCriterionFollowsColgatesLine) {
  const CliResult r = run_cli({"stability", "zwidth", "--criterion", "passivity", "--json", "--csv",
                               (scratch_dir() / "z.csv").string()});
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["criterion"], "passivity");
  const double b = j["device_damping_n_s_per_m"];
  for (const auto& p : j["points"]) {
    const double damping = p["damping"];
    if (damping < 0.9 * b) {
      EXPECT_NEAR(p["max_stable_stiffness"].get<double>(), 2.0 * (b - damping) * 1000.0,
                  0.05 * 2.0 * (b - damping) * 1000.0)
          << p.dump();
    }
  }
}

TEST(Cli, StabilityZwidthRejectsAnUnknownCriterionAndAnUnwritableCsv) {
  expect_one_line_error(run_cli({"stability", "zwidth", "--criterion", "comfort"}), "--criterion");
  expect_one_line_error(
      run_cli({"stability", "zwidth", "--csv", "/proc/gearshift-no-such-dir/z.csv"}),
      "/proc/gearshift-no-such-dir/z.csv");
}

TEST(Cli, StabilityCheckExitsZeroOnlyWhenColgatesConditionHolds) {
  const CliResult ok = run_cli({"stability", "check", "--stiffness", "500", "--json"});
  EXPECT_EQ(ok.status, 0) << ok.err;
  EXPECT_TRUE(nlohmann::json::parse(ok.out)["colgate_holds"].get<bool>());
  const CliResult bad = run_cli({"stability", "check", "--stiffness", "5000", "--json"});
  EXPECT_EQ(bad.status, 1) << bad.err;
  const nlohmann::json j = nlohmann::json::parse(bad.out);
  EXPECT_FALSE(j["colgate_holds"].get<bool>());
  EXPECT_EQ(j["binding_limit"], "colgate");
  expect_one_line_error(run_cli({"stability", "check", "--stiffness", "nan"}), "--stiffness");
}

TEST(Cli, StabilityCompareTabulatesTheFiveMethods) {
  const CliResult r = run_cli({"stability", "compare", "--stiffness", "3780", "--grip", "firm"});
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* label :
       {"virtual coupling", "fixed damping", "adaptive damping", "TDPA", "modified MBPA"}) {
    EXPECT_NE(r.out.find(label), std::string::npos) << label << "\n" << r.out;
  }
}

TEST(Cli, StabilityIdentifyPrintsTheAdaptiveMethodForEveryGear) {
  const CliResult r = run_cli({"stability", "identify", "--gearbox", "c514", "--json"});
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["gears"].size(), 6U);
  for (const auto& gear : j["gears"]) {
    for (const char* field : {"gear", "context", "damping_n_s_per_m", "mass_kg", "r_squared",
                              "samples", "profile_damping_n_s_per_m"}) {
      EXPECT_TRUE(gear.contains(field)) << field;
    }
  }
  const std::string method = j["method"];
  EXPECT_EQ(method.rfind("adaptive:g0=", 0), 0U) << method;
  // The printed method runs as it is.
  const CliResult wall = run_cli({"simulate", "--gearbox", "c514", "--grip", "co-contracted",
                                  "--method", method, "--duration", "0.5"});
  EXPECT_EQ(wall.status, 0) << wall.err;
  expect_one_line_error(run_cli({"stability", "identify"}), "--gearbox");
}

// ---------------------------------------------------------------------------
// From recordings to profiles: record, fit, validate.

TEST(Cli, RecordWritesASyntheticRecordingWithItsTruth) {
  const fs::path rec = scratch_dir() / "rec.csv";
  const CliResult r = run_cli({"record", "--model", "c635", "--maneuver", "dynamic:3",
                               "--repetitions", "1", "-o", rec.string(), "--json"});
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string text = slurp(rec);
  EXPECT_EQ(text.rfind("# gearbox: c635\n", 0), 0U);
  EXPECT_NE(text.find("\ntime_s,selection_m,engagement_m,force_selection_n,force_engagement_n\n"),
            std::string::npos);
  EXPECT_NE(text.find("# synthetic:"), std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.contains("truth")) << r.out;
  EXPECT_FALSE(fs::exists(rec.string() + ".partial"));
}

TEST(Cli, RecordSensorNoiseIsWhatTheOptionsSay) {
  const auto noise_of = [](const fs::path& path) {
    const gearshift::io::Recording rec = gearshift::io::read_recording(path.string());
    return gearshift::noise_standard_deviation(rec.force_engagement_n);
  };
  const fs::path quiet = scratch_dir() / "quiet.csv";
  const fs::path loud = scratch_dir() / "loud.csv";
  ASSERT_EQ(run_cli({"record", "--model", "c635", "--maneuver", "static:1", "-o", quiet.string(),
                     "--force-noise-n", "0", "--position-noise-m", "0"})
                .status,
            0);
  ASSERT_EQ(run_cli({"record", "--model", "c635", "--maneuver", "static:1", "-o", loud.string(),
                     "--force-noise-n", "3"})
                .status,
            0);
  EXPECT_LT(noise_of(quiet), 0.3);
  EXPECT_NEAR(noise_of(loud), 3.0, 0.3);
  EXPECT_NE(slurp(quiet).find("# noise: force 0 N, position 0 mm"), std::string::npos);
  const fs::path bad = scratch_dir() / "bad.csv";
  expect_one_line_error(run_cli({"record", "--model", "c635", "--maneuver", "static:1", "-o",
                                 bad.string(), "--force-noise-n", "-1"}),
                        "--force-noise-n");
  expect_one_line_error(run_cli({"record", "--model", "c635", "--maneuver", "static:1", "-o",
                                 bad.string(), "--position-noise-m", "0.01"}),
                        "--position-noise-m");
  EXPECT_FALSE(fs::exists(bad));
}

TEST(Cli, RecordWithABadManeuverExitsTwoAndWritesNothing) {
  const fs::path rec = scratch_dir() / "rec.csv";
  expect_one_line_error(
      run_cli({"record", "--model", "c635", "--maneuver", "static:9", "-o", rec.string()}),
      "--maneuver");
  EXPECT_FALSE(fs::exists(rec));
  EXPECT_FALSE(fs::exists(rec.string() + ".partial"));
}

TEST(Cli, FitPrintsEverySegmentCountAndChoosesTheTrueOne) {
  const fs::path csv = scratch_dir() / "xy.csv";
  {
    std::ofstream out(csv);
    out << "# three segments, no noise\nposition_m,force_n\n";
    for (int i = 0; i <= 300; ++i) {
      const double x = i * 1e-4;  // 0..30 mm
      const double y = x < 0.01
                           ? 1000.0 * x
                           : (x < 0.02 ? 10.0 - 500.0 * (x - 0.01) : 5.0 + 2000.0 * (x - 0.02));
      out << x << "," << y << "\n";
    }
  }
  const CliResult r = run_cli(
      {"fit", csv.string(), "--x", "position_m", "--y", "force_n", "--segments", "1..6", "--json"});
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["fits"].size(), 6U);
  EXPECT_EQ(j["chosen_segments"], 3);
  const nlohmann::json& three = j["fits"][2];
  EXPECT_EQ(three["segments"], 3);
  EXPECT_EQ(three["knots_x"].size(), 4U);
  EXPECT_NEAR(three["knots_x"][1].get<double>(), 0.01, 2e-4);
  EXPECT_NEAR(three["knots_x"][2].get<double>(), 0.02, 2e-4);
  EXPECT_LT(three["sse"].get<double>(), 1e-6);
  const CliResult text = run_cli({"fit", csv.string(), "--x", "position_m", "--y", "force_n"});
  ASSERT_EQ(text.status, 0) << text.err;
  EXPECT_NE(text.out.find("chosen"), std::string::npos) << text.out;
}

TEST(Cli, FitUnknownColumnOrBadSegmentsIsOneLineError) {
  const fs::path csv = scratch_dir() / "xy.csv";
  {
    std::ofstream out(csv);
    out << "a,b\n0,0\n1,1\n2,4\n3,9\n";
  }
  const CliResult r = run_cli({"fit", csv.string(), "--x", "a", "--y", "c"});
  expect_one_line_error(r, "no column 'c'");
  EXPECT_NE(r.err.find("columns: a, b"), std::string::npos) << r.err;
  expect_one_line_error(
      run_cli({"fit", csv.string(), "--x", "a", "--y", "b", "--segments", "5..2"}), "--segments");
}

TEST(Cli, FitOnAFileWithABadRowNamesItsLine) {
  const fs::path csv = scratch_dir() / "xy.csv";
  {
    std::ofstream out(csv);
    out << "a,b\n0,0\n1,oops\n";
  }
  expect_one_line_error(run_cli({"fit", csv.string(), "--x", "a", "--y", "b"}), "xy.csv:3");
}

TEST(Cli, ValidateReportsEveryGearOfTheRecording) {
  const fs::path rec = scratch_dir() / "rec.csv";
  ASSERT_EQ(
      run_cli({"record", "--model", "c514", "--maneuver", "static:1,R", "-o", rec.string()}).status,
      0);
  const CliResult r =
      run_cli({"validate", "--profile", "c514", "--recording", rec.string(), "--json"});
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  std::vector<std::string> gears;
  for (const nlohmann::json& g : j["gears"]) {
    gears.push_back(g["gear"]);
    EXPECT_GE(g["rms_percent"].get<double>(), 0.0);
  }
  EXPECT_EQ(gears, (std::vector<std::string>{"1", "R"}));
  ASSERT_TRUE(j.contains("worst_rms_percent"));
  EXPECT_EQ(r.err.find("another gearbox"), std::string::npos) << r.err;
  // On C635's profile, C514's R is read as C635's gear 6 (same plane and
  // direction): a warning naming it, and still exit 0 without a limit.
  const CliResult other = run_cli({"validate", "--profile", "c635", "--recording", rec.string()});
  EXPECT_EQ(other.status, 0) << other.err;
  EXPECT_NE(other.err.find("rec.csv: the recording looks like another gearbox than C635: along "
                           "the travel, gear 6 "),
            std::string::npos)
      << other.err;
  // A bound it cannot meet is a failed measurement: exit 1, not a crash.
  const CliResult strict = run_cli(
      {"validate", "--profile", "c514", "--recording", rec.string(), "--max-rms-percent", "0.001"});
  EXPECT_EQ(strict.status, 1) << strict.err;
  const CliResult strict_travel = run_cli({"validate", "--profile", "c514", "--recording",
                                           rec.string(), "--max-travel-rms-percent", "0.001"});
  EXPECT_EQ(strict_travel.status, 1) << strict_travel.err;
  // A bound it meets: exit 0, and the JSON says which limits were asked for.
  const CliResult lenient = run_cli({"validate", "--profile", "c514", "--recording", rec.string(),
                                     "--max-travel-rms-percent", "100", "--json"});
  ASSERT_EQ(lenient.status, 0) << lenient.err;
  const nlohmann::json lj = nlohmann::json::parse(lenient.out);
  EXPECT_TRUE(lj["max_rms_percent"].is_null());
  EXPECT_EQ(lj["max_travel_rms_percent"].get<double>(), 100.0);
  EXPECT_TRUE(lj["within_limit"].get<bool>());
  EXPECT_LE(lj["worst_travel_rms_percent"].get<double>(), 100.0);
  expect_one_line_error(run_cli({"validate", "--profile", "c514", "--recording", rec.string(),
                                 "--max-travel-rms-percent", "-1"}),
                        "--max-travel-rms-percent");
}

TEST(Cli, ValidateBadRecordingIsOneLineErrorNamingTheLine) {
  const fs::path rec = scratch_dir() / "bad.csv";
  {
    std::ofstream out(rec);
    out << "time_s,selection_m,engagement_m,force_selection_n,force_engagement_n\n"
           "0,0,0,0,0\n0.002,0,0,0,0\n0.001,0,0,0,0\n";
  }
  expect_one_line_error(run_cli({"validate", "--profile", "c635", "--recording", rec.string()}),
                        "bad.csv:4: time_s");
  expect_one_line_error(run_cli({"validate", "--profile", "c635", "--recording",
                                 (scratch_dir() / "none.csv").string()}),
                        "none.csv");
}

// Without --log nothing drains the telemetry ring; its overflow is not a loss
// and was reported as thousands of "dropped" samples.
TEST(Cli, WithoutALogNoTelemetryCountsAsDropped) {
  // The default scene runs longer than the ring holds (8192 samples).
  const CliResult json_run = run_cli({"simulate", "--json"});
  ASSERT_EQ(json_run.status, 0) << json_run.err;
  const nlohmann::json summary = nlohmann::json::parse(json_run.out);
  ASSERT_GT(summary.at("ticks").get<int>(), 8192);
  EXPECT_EQ(summary.at("telemetry_dropped"), 0);
  const CliResult text_run = run_cli({"simulate"});
  ASSERT_EQ(text_run.status, 0) << text_run.err;
  EXPECT_NE(text_run.out.find("overruns 0, no telemetry log\n"), std::string::npos) << text_run.out;
}

TEST(Cli, AnOutputUnderAFileFailsOnOneLineBeforeTheWork) {
  const fs::path dir = scratch_dir();
  const fs::path file = dir / "plain-file";
  std::ofstream(file) << "not a directory\n";
  // A recording that would fail when read: the output is refused first, so
  // the command never gets to it (before, the write failed after the whole
  // extraction).
  const fs::path rec = dir / "unreadable-recording.csv";
  std::ofstream(rec) << "time_s,nonsense\n1,2\n";
  const fs::path under = file / "out" / "profile.toml";
  const CliResult r = run_cli({"extract", rec.string(), "--pattern", "c635", "-o", under.string()});
  expect_one_line_error(r, "-o: cannot write '" + under.string() + "': '" + file.string() +
                               "' is a regular file, not a directory");
  EXPECT_FALSE(fs::exists(under));
}

TEST(Cli, ExtractWritesAProfileThatLoadsAndRenders) {
  const fs::path dir = scratch_dir();
  // Both outputs into directories that do not exist yet: the writers make them.
  fs::remove_all(dir / "recordings");
  fs::remove_all(dir / "profiles");
  const fs::path rec = dir / "recordings" / "rec.csv";
  const fs::path profile = dir / "profiles" / "c514" / "extracted.toml";
  ASSERT_EQ(run_cli({"record", "--model", "c514", "--maneuver", "dynamic:all;crossgate", "-o",
                     rec.string()})
                .status,
            0);
  const CliResult r =
      run_cli({"extract", rec.string(), "--pattern", "c514", "-o", profile.string(), "--json"});
  ASSERT_EQ(r.status, 0) << r.err;
  ASSERT_TRUE(fs::exists(profile));
  EXPECT_FALSE(fs::exists(profile.string() + ".partial"));
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.contains("gears")) << r.out;
  EXPECT_EQ(j["gears"].size(), 6U);
  const CliResult check = run_cli({"gearbox", "check", profile.string()});
  EXPECT_EQ(check.status, 0) << check.err;
  const CliResult simulate =
      run_cli({"simulate", "--gearbox", profile.string(), "--maneuver", "sequence:N,1,N",
               "--method", "tdpa", "--wait-for-knob", "--json"});
  ASSERT_EQ(simulate.status, 0) << simulate.err;
  const nlohmann::json s = nlohmann::json::parse(simulate.out);
  EXPECT_EQ(s["gears_reached"], nlohmann::json::array({"1"}));
}

TEST(Cli, ExtractWithAGearMissingFailsAndWritesNothing) {
  const fs::path dir = scratch_dir();
  const fs::path rec = dir / "rec.csv";
  const fs::path profile = dir / "extracted.toml";
  ASSERT_EQ(
      run_cli({"record", "--model", "c514", "--maneuver", "static:1", "-o", rec.string()}).status,
      0);
  const CliResult r =
      run_cli({"extract", rec.string(), "--pattern", "c514", "-o", profile.string()});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_FALSE(fs::exists(profile));
  EXPECT_FALSE(fs::exists(profile.string() + ".partial"));
}

// ---------------------------------------------------------------------------
// Special files as inputs: refused at once, whatever the option.

// Generous: the refusal takes milliseconds; a read blocked on a FIFO or
// draining /dev/zero never ends (the child is killed then).
constexpr double kInputDeadlineS = 20.0;

CliResult run_with_deadline(const std::vector<std::string>& args) {
  gearshift::testing_support::CliOptions options;
  options.timeout_s = kInputDeadlineS;
  return run_cli_with(args, options);
}

TEST(CliInputs, AFifoGivenAsAnyInputIsRefusedAtOnceWithOneLine) {
  const fs::path dir = scratch_dir();
  const fs::path toml = dir / "pipe.toml";
  const fs::path csv = dir / "pipe.csv";
  ASSERT_EQ(::mkfifo(toml.c_str(), 0600), 0);
  ASSERT_EQ(::mkfifo(csv.c_str(), 0600), 0);
  const std::string rec = source_dir() + "/data/recordings/c635-crossgate.csv";
  const std::string out = (dir / "out.toml").string();
  const std::vector<std::pair<std::vector<std::string>, fs::path>> cases = {
      {{"simulate", "--gearbox", toml.string(), "--duration", "0.1"}, toml},
      {{"simulate", "--device", toml.string(), "--duration", "0.1"}, toml},
      {{"gearbox", "check", toml.string()}, toml},
      {{"device", "show", toml.string()}, toml},
      {{"record", "--model", toml.string(), "--maneuver", "static:1", "-o", out}, toml},
      {{"validate", "--profile", "c635", "--recording", csv.string()}, csv},
      {{"extract", csv.string(), "--pattern", "c635", "-o", out}, csv},
      {{"extract", rec, "--pattern", toml.string(), "-o", out}, toml},
      {{"fit", csv.string(), "--x", "a", "--y", "b"}, csv},
      {{"report", csv.string(), "--no-stability", "-o", (dir / "report").string()}, csv},
  };
  for (const auto& [args, fifo] : cases) {
    const CliResult r = run_with_deadline(args);
    EXPECT_FALSE(r.timed_out) << args[0] << " " << args[1] << ": blocked on the FIFO";
    expect_one_line_error(r,
                          fifo.string() + ": cannot read file (it is a FIFO, not a regular file)");
  }
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(dir / "report"));
}

TEST(CliInputs, DevZeroADirectoryAndAnOversizeFileAreRefusedUnread) {
  const fs::path dir = scratch_dir();
  const CliResult zero = run_with_deadline({"gearbox", "check", "/dev/zero"});
  EXPECT_FALSE(zero.timed_out);
  expect_one_line_error(zero, "/dev/zero: cannot read file (it is a character device");
  const CliResult folder =
      run_with_deadline({"validate", "--profile", "c635", "--recording", dir.string()});
  expect_one_line_error(folder, dir.string() + ": cannot read file (it is a directory)");
  // Sparse: the size says too much before anything is read.
  const fs::path huge = dir / "huge.toml";
  std::ofstream(huge).close();
  fs::resize_file(huge, (1U << 20) + 1);
  const CliResult large = run_with_deadline({"simulate", "--gearbox", huge.string()});
  expect_one_line_error(large, huge.string() + ": cannot read file (larger than 1048576 bytes");
}

// ---------------------------------------------------------------------------
// Outputs: never over an input, an existing file only with --force.

TEST(CliOutputs, ExtractNeverWritesOverItsRecordingOrItsPatternEvenWithForce) {
  const fs::path dir = scratch_dir();
  const fs::path rec = dir / "rec.csv";
  const fs::path pattern = dir / "pattern.toml";
  fs::copy_file(source_dir() + "/data/recordings/c635-crossgate.csv", rec);
  fs::copy_file(source_dir() + "/data/gearboxes/c635.toml", pattern);
  const std::string rec_before = slurp(rec);
  const std::string pattern_before = slurp(pattern);
  const CliResult over_recording =
      run_cli({"extract", rec.string(), "--pattern", "c635", "-o", rec.string(), "--force"});
  expect_one_line_error(over_recording,
                        "-o: '" + rec.string() + "' is an input of this command: choose another");
  const CliResult over_pattern = run_cli({"extract", rec.string(), "--pattern", pattern.string(),
                                          "-o", (dir / "." / "pattern.toml").string(), "--force"});
  expect_one_line_error(over_pattern, "is an input of this command");
  EXPECT_EQ(slurp(rec), rec_before);
  EXPECT_EQ(slurp(pattern), pattern_before);
  EXPECT_FALSE(fs::exists(rec.string() + ".partial"));
}

TEST(CliOutputs, AnExistingOutputIsReplacedOnlyWithForce) {
  const fs::path dir = scratch_dir();
  const fs::path rec = dir / "rec.csv";
  std::ofstream(rec) << "mine\n";
  const std::vector<std::string> args = {"record",   "--model", "c635",      "--maneuver",
                                         "static:1", "-o",      rec.string()};
  expect_one_line_error(run_cli(args), "-o: '" + rec.string() + "' exists: pass --force");
  EXPECT_EQ(slurp(rec), "mine\n");
  std::vector<std::string> forced = args;
  forced.push_back("--force");
  const CliResult replaced = run_cli(forced);
  ASSERT_EQ(replaced.status, 0) << replaced.err;
  EXPECT_EQ(slurp(rec).rfind("# gearbox: c635\n", 0), 0U);
  // The same for the other commands' outputs, before any work.
  const fs::path log = dir / "log.csv";
  std::ofstream(log) << "mine\n";
  expect_one_line_error(run_cli({"simulate", "--duration", "0.1", "--log", log.string()}),
                        "--log: '" + log.string() + "' exists: pass --force");
  expect_one_line_error(run_cli({"validate", "--profile", "c635", "--recording", rec.string(),
                                 "--rendered", log.string()}),
                        "--rendered: '" + log.string() + "' exists: pass --force");
  expect_one_line_error(run_cli({"stability", "zwidth", "--csv", log.string()}),
                        "--csv: '" + log.string() + "' exists: pass --force");
  EXPECT_EQ(slurp(log), "mine\n");
}

TEST(CliOutputs, TheLogAndTheFaultDumpMustBeTwoFiles) {
  const fs::path log = scratch_dir() / "run.csv";
  expect_one_line_error(
      run_cli(
          {"simulate", "--duration", "0.1", "--log", log.string(), "--fault-dump", log.string()}),
      "--fault-dump: '" + log.string() + "' is the same file as the output of --log");
  EXPECT_FALSE(fs::exists(log));
}

// ---------------------------------------------------------------------------
// Ctrl-C and SIGTERM stop the long off-line commands: exit 130, one line,
// nothing written, the inputs as they were.

// Four copies of a shipped recording one after the other (a replay of about
// three minutes): long enough that no command finishes before the signal.
fs::path long_recording(const fs::path& dir) {
  gearshift::io::Recording once =
      gearshift::io::read_recording(source_dir() + "/data/recordings/c635-static.csv");
  gearshift::io::Recording four = once;
  for (int copy = 1; copy < 4; ++copy) {
    const double offset = four.time_s.back() + (once.time_s[1] - once.time_s[0]) - once.time_s[0];
    for (std::size_t i = 0; i < once.size(); ++i) {
      four.push_back(once.time_s[i] + offset, once.selection_m[i], once.engagement_m[i],
                     once.force_selection_n[i], once.force_engagement_n[i]);
    }
  }
  four.line_of_row.clear();
  const fs::path path = dir / "long.csv";
  gearshift::io::write_recording(path.string(), four);
  return path;
}

struct StopCase {
  const char* name;
  std::vector<std::string> args;  // the output is appended
  const char* stage;              // on stderr (--progress) once the work runs
  int signal_number;
};

TEST(CliStop, ExtractValidateAndRecordStopPromptlyAt130AndWriteNothing) {
  const fs::path dir = scratch_dir();
  const fs::path rec = long_recording(dir);
  const std::string rec_before = slurp(rec);
  const std::string shipped = source_dir() + "/data/recordings/c635-";
  const std::vector<StopCase> cases = {
      {"extract",
       {"extract", shipped + "static.csv", shipped + "dynamic.csv", shipped + "crossgate.csv",
        rec.string(), "--pattern", "c635", "--progress", "-o"},
       "reading",
       SIGINT},
      {"validate",
       {"validate", "--profile", "c635", "--recording", rec.string(), "--progress", "--rendered"},
       "replaying",
       SIGINT},
      {"record",
       {"record", "--model", "c635", "--maneuver", "dynamic:all", "--repetitions", "100",
        "--progress", "-o"},
       "recording",
       SIGINT},
      {"record",
       {"record", "--model", "c514", "--maneuver", "static:all", "--repetitions", "100",
        "--progress", "-o"},
       "recording",
       SIGTERM},
  };
  for (const StopCase& c : cases) {
    const fs::path out = dir / (std::string(c.name) + std::to_string(c.signal_number) + ".out");
    std::vector<std::string> args = c.args;
    args.push_back(out.string());
    gearshift::testing_support::CliOptions options;
    options.wait_for_stderr = c.stage;
    options.signal_after_s = 0.0;
    options.signal_number = c.signal_number;
    options.timeout_s = 60.0;  // the old code ran on for minutes
    const CliResult r = run_cli_with(args, options);
    EXPECT_FALSE(r.timed_out) << c.name;
    EXPECT_EQ(r.status, 130) << c.name << ": " << r.err;
    const std::string signal = c.signal_number == SIGINT ? "SIGINT" : "SIGTERM";
    EXPECT_NE(r.err.find("\ngearshift: stopped by " + signal + ": nothing written\n"),
              std::string::npos)
        << c.name << ": " << r.err;
    EXPECT_FALSE(fs::exists(out)) << c.name;
    EXPECT_FALSE(fs::exists(out.string() + ".partial")) << c.name;
  }
  EXPECT_EQ(slurp(rec), rec_before);
}

}  // namespace
