// `gearshift run`: what the user gave is checked before any frame is sent;
// each bad argument is one line naming the option and exit status 2, an
// interface that does not exist too (no root needed).
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cli_process.hpp"
#include "scratch_directory.hpp"

namespace gearshift::app::run_cli_test {

using testing_support::CliResult;

CliResult run_gearshift(const std::vector<std::string>& args, const std::filesystem::path& dir) {
  testing_support::CliOptions options;
  options.timeout_s = 30.0;
  return testing_support::run_process(GEARSHIFT_CLI_PATH, args, dir, options);
}

class RunCli : public ::testing::Test {
 protected:
  testing_support::ScratchDirectory scratch_{"gearshift_run_cli"};
};

TEST_F(RunCli, BadArgumentsExitTwoWithOneLineNamingTheOptionBeforeTheBusIsOpened) {
  // nope0 does not exist: every option is checked before it would be opened.
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--device", "thesis-akd"},
       "gearshift: error: --device: expected ethercat:IFNAME (a network interface with the "
       "drives behind it), got 'thesis-akd'\n"},
      {{"--torque-limit", "2"},
       "gearshift: error: --torque-limit: expected a fraction of the drives' peak torque in "
       "[0.01, 1], got 2\n"},
      {{"--ripple-compensation", "identify"},
       "gearshift: error: --ripple-compensation: expected off, model, calibration or auto on a "
       "bus device (identification runs on the simulated lever only), got 'identify'\n"},
      {{"--duration", "0"},
       "gearshift: error: --duration: expected a duration in (0, 86400] seconds, got 0\n"},
      {{"--communication-timeout", "0.0001"},
       "gearshift: error: --communication-timeout: expected a time in [0.002, 1] s (two "
       "periods at 1000 Hz up to 1 s), got 0.0001\n"},
      {{"--gearbox", "c999"},
       "gearshift: error: --gearbox: unknown gearbox 'c999': expected one of c510, c514, c635, "
       "rd6 or a path to a .toml file\n"},
  };
  for (const auto& [options, message] : cases) {
    std::vector<std::string> args{"run"};
    for (const char* given : {"--device", "--gearbox"}) {
      if (options[0] != given) {
        args.insert(args.end(),
                    {given, given == std::string("--device") ? "ethercat:nope0" : "c635"});
      }
    }
    args.insert(args.end(), options.begin(), options.end());
    const CliResult run = run_gearshift(args, scratch_.path());
    EXPECT_EQ(run.status, 2) << options[0];
    EXPECT_EQ(run.err, message);
    EXPECT_EQ(run.out, "");
  }
  const CliResult rate =
      run_gearshift({"run", "--device", "ethercat:nope0", "--gearbox", "c635", "--rate", "3000"},
                    scratch_.path());
  EXPECT_EQ(rate.status, 2);
  EXPECT_EQ(testing_support::count_lines(rate.err), 1);
  EXPECT_EQ(rate.err.rfind("gearshift: error: --rate: ", 0), 0U) << rate.err;
  const CliResult no_gearbox =
      run_gearshift({"run", "--device", "ethercat:nope0"}, scratch_.path());
  EXPECT_EQ(no_gearbox.status, 2);
  EXPECT_EQ(testing_support::count_lines(no_gearbox.err), 1) << no_gearbox.err;
}

TEST_F(RunCli, AnUnknownInterfaceExitsTwoNamingIt) {
  const CliResult run =
      run_gearshift({"run", "--device", "ethercat:nope0", "--gearbox", "c635", "--duration", "1"},
                    scratch_.path());
  EXPECT_EQ(run.status, 2);
  EXPECT_EQ(run.err, "gearshift: error: no network interface 'nope0'\n");
  EXPECT_EQ(run.out, "");
}

}  // namespace gearshift::app::run_cli_test
