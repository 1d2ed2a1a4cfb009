// `gearshift rig`: bad arguments end in one line naming the option and exit
// status 2 before the interface is opened. The rig on a veth pair is
// tests/app/rig_session_test.cpp's.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cli_process.hpp"
#include "scratch_directory.hpp"

namespace gearshift::app::rig_cli_test {

using testing_support::CliResult;

constexpr double kDeadlineS = 30.0;

CliResult run_gearshift(const std::vector<std::string>& args, const std::filesystem::path& dir) {
  testing_support::CliOptions options;
  options.timeout_s = kDeadlineS;
  return testing_support::run_process(GEARSHIFT_CLI_PATH, args, dir, options);
}

class RigCli : public ::testing::Test {
 protected:
  testing_support::ScratchDirectory scratch_{"gearshift_rig_cli"};
};

TEST_F(RigCli, BadArgumentsExitTwoWithOneLineNamingTheOptionBeforeTheInterfaceIsOpened) {
  // nope0 does not exist: each option is checked first.
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--fault", "sto:selection"},
       "gearshift: error: --fault: fault 'sto:selection': expected "
       "KIND[:AXIS[:CODE]]@START[+LENGTH] with a start time after '@'\n"},
      {{"--fault", "drive-fault:clutch@1"},
       "gearshift: error: --fault: fault 'drive-fault:clutch@1': expected AXIS selection or "
       "engagement, got 'clutch'\n"},
      {{"--duration", "-1"},
       "gearshift: error: --duration: expected a number in (0, 86400] s, "
       "got -1\n"},
      {{"--grip", "steel"},
       "gearshift: error: --grip: unknown grip 'steel': expected one of fingertip, relaxed, "
       "firm, co-contracted\n"},
      {{"--gearbox", "c999"},
       "gearshift: error: --gearbox: unknown gearbox 'c999': expected one of c510, c514, c635, "
       "rd6 or a path to a .toml file\n"},
  };
  for (const auto& [options, message] : cases) {
    std::vector<std::string> args{"rig", "nope0"};
    args.insert(args.end(), options.begin(), options.end());
    const CliResult run = run_gearshift(args, scratch_.path());
    EXPECT_EQ(run.status, 2) << options[0];
    EXPECT_EQ(run.err, message);
    EXPECT_EQ(run.out, "");
  }
  const CliResult device = run_gearshift({"rig", "nope0", "--device", "nope"}, scratch_.path());
  EXPECT_EQ(device.status, 2);
  EXPECT_EQ(testing_support::count_lines(device.err), 1);
  EXPECT_EQ(device.err.rfind("gearshift: error: --device: ", 0), 0U) << device.err;
}

TEST_F(RigCli, AnUnknownInterfaceExitsTwoNamingIt) {
  const CliResult run = run_gearshift({"rig", "nope0", "--duration", "1"}, scratch_.path());
  EXPECT_EQ(run.status, 2);
  EXPECT_EQ(run.err, "gearshift: error: no network interface 'nope0'\n");
}

}  // namespace gearshift::app::rig_cli_test
