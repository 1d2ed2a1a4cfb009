// `gearshift serve` as a process, where the safety of a stop and of a
// stalled control thread is decided: a SIGTERM puts zero torque on the
// device within a cycle and the process ends in bounded time whatever its
// HTTP clients do; a process that could not run for a while latches
// control_stall the moment it runs again and leaves a fault dump.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/socket.h>
#include <unistd.h>

#include "cli_process.hpp"
#include "gearshift/control/fault.hpp"
#include "gearshift/io/fault_dump.hpp"
#include "gearshift/report/telemetry_log.hpp"
#include "serve/raw_client.hpp"

namespace gearshift::serve_safety_test {
namespace {

namespace fs = std::filesystem;
using gearshift::testing_support::SpawnedProcess;
using namespace std::chrono_literals;

fs::path scratch_dir() {
  const fs::path dir = fs::path(::testing::TempDir()) /
                       ("gearshift_serve_" + std::to_string(::getpid()) + "_" +
                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// The port of `serve: http://127.0.0.1:PORT/?token=...`.
int port_of(const std::string& address_line) {
  const std::size_t colon = address_line.find(':', address_line.find("//"));
  return colon == std::string::npos ? -1 : std::atoi(address_line.c_str() + colon + 1);
}

// A client that opens a request and never finishes it.
int open_stalled_client(int port) {
  const int sock = serve::testing::connect_loopback(port);
  if (sock >= 0) {
    (void)serve::testing::send_all(sock,
                                   "POST /api/disable HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ");
  }
  return sock;
}

std::vector<std::string> serve_args(const fs::path& dir) {
  return {"serve",
          "--port",
          "0",
          "--no-realtime",
          "--overrun-limit",
          "0",
          "--summary-json",
          (dir / "summary.json").string(),
          "--fault-dump",
          (dir / "dump.csv").string()};
}

nlohmann::json read_json(const fs::path& path) {
  return nlohmann::json::parse(gearshift::testing_support::read_text(path), nullptr, false);
}

TEST(ServeSafety, SigtermWithEightStalledClientsStopsTheMotorsWithinACycleAndExitsInBoundedTime) {
  const fs::path dir = scratch_dir();
  std::vector<std::string> args = serve_args(dir);
  args.insert(args.end(), {"--stall-limit", "0"});  // a loaded machine must not latch a stall
  SpawnedProcess serve(GEARSHIFT_CLI_PATH, args, dir);
  const int port = port_of(serve.wait_for_line("serve: http://", 20s));
  ASSERT_GT(port, 0) << serve.err();
  std::vector<int> clients;
  for (int i = 0; i < 8; ++i) {
    clients.push_back(open_stalled_client(port));
    ASSERT_GE(clients.back(), 0);
  }
  // They keep trickling a byte at a time, each well inside any per-read
  // timeout, so that no deadline on single reads ends them.
  std::atomic<bool> trickling{true};
  std::thread trickle([&] {
    while (trickling.load()) {
      for (const int sock : clients) {
        (void)::send(sock, "x", 1, MSG_NOSIGNAL);
      }
      std::this_thread::sleep_for(300ms);
    }
  });
  std::this_thread::sleep_for(500ms);  // every client is being served

  const auto signalled = std::chrono::steady_clock::now();
  serve.signal(SIGTERM);
  const std::optional<int> status = serve.wait(6s);
  const double exit_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - signalled).count();
  trickling.store(false);
  trickle.join();
  for (const int sock : clients) {
    ::close(sock);
  }
  ASSERT_TRUE(status.has_value()) << "still running 6 s after SIGTERM";
  EXPECT_EQ(*status, 0) << serve.err();
  EXPECT_LT(exit_s, 4.0);  // the server gets 2 s once the motors are off

  const nlohmann::json summary = read_json(dir / "summary.json");
  ASSERT_TRUE(summary.is_object()) << serve.out() << serve.err();
  EXPECT_EQ(summary["stop"]["signal"], "SIGTERM");
  const double to_zero_s = summary["stop"]["signal_to_zero_torque_s"].get<double>();
  EXPECT_GE(to_zero_s, 0.0);
  // Goal: one cycle (1 ms) plus the thread's wake-up; bound generous for a
  // loaded machine without real-time scheduling.
  EXPECT_LT(to_zero_s, 0.05);
  EXPECT_NE(serve.out().find("zero torque"), std::string::npos) << serve.out();
}

TEST(ServeSafety, AProcessThatCouldNotRunLatchesControlStallWhenItResumesAndLeavesADump) {
  const fs::path dir = scratch_dir();
  std::vector<std::string> args = serve_args(dir);
  // 150 ms: far below the 300 ms the process is stopped for, far above what
  // the scheduler of a loaded machine holds an ordinary thread off (the
  // suite runs other tests' SCHED_FIFO threads beside it: a 16 ms hold-off
  // once latched the 10 ms default before the SIGSTOP).
  args.insert(args.end(), {"--stall-limit", "0.15"});
  SpawnedProcess serve(GEARSHIFT_CLI_PATH, args, dir);
  ASSERT_GT(port_of(serve.wait_for_line("serve: http://", 20s)), 0) << serve.err();
  std::this_thread::sleep_for(500ms);  // past the soft start: forces on
  serve.signal(SIGSTOP);
  std::this_thread::sleep_for(300ms);
  serve.signal(SIGCONT);
  // The pump writes the dump once the loop has frozen its history.
  const fs::path dump = dir / "dump.csv";
  const auto give_up = std::chrono::steady_clock::now() + 5s;
  while (!fs::exists(dump) && std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(20ms);
  }
  serve.signal(SIGTERM);
  ASSERT_TRUE(serve.wait(6s).has_value());
  ASSERT_TRUE(fs::exists(dump)) << serve.err();
  const gearshift::io::FaultDump parsed = gearshift::io::read_fault_dump(dump.string());
  EXPECT_EQ(parsed.cause, gearshift::control::FaultCause::ControlStall);
  ASSERT_FALSE(parsed.rows.empty());
  const auto column = [&parsed](const char* name) {
    return static_cast<std::size_t>(std::find(parsed.header.begin(), parsed.header.end(), name) -
                                    parsed.header.begin());
  };
  EXPECT_EQ(parsed.rows.back()[column("joint_torque_1_nm")], 0.0);
  EXPECT_EQ(parsed.rows.back()[column("joint_torque_2_nm")], 0.0);
  EXPECT_NE(serve.err().find("fault control_stall latched"), std::string::npos) << serve.err();

  const nlohmann::json summary = read_json(dir / "summary.json");
  ASSERT_TRUE(summary.is_object());
  EXPECT_GE(summary["stalls"].get<int>(), 1);
  EXPECT_GE(summary["timing"]["longest_stall_s"].get<double>(), 0.25);
  ASSERT_FALSE(summary["fault_dumps"].empty());
  EXPECT_EQ(summary["fault_dumps"][0]["fault"], "control_stall");
}

// serve --log: every control cycle of the session, from the first to the
// zero torque of the stop, even when the stop is a Ctrl-C.
TEST(ServeSafety, ALogHoldsEveryCycleFromTheFirstToTheZeroTorqueOfASigint) {
  const fs::path dir = scratch_dir();
  std::vector<std::string> args = serve_args(dir);
  const fs::path log_path = dir / "session.csv";
  args.insert(args.end(), {"--stall-limit", "0", "--log", log_path.string()});
  SpawnedProcess serve(GEARSHIFT_CLI_PATH, args, dir);
  ASSERT_GT(port_of(serve.wait_for_line("serve: http://", 20s)), 0) << serve.err();
  std::this_thread::sleep_for(700ms);
  serve.signal(SIGINT);
  const std::optional<int> status = serve.wait(6s);
  ASSERT_TRUE(status.has_value()) << "still running 6 s after SIGINT";
  ASSERT_EQ(*status, 0) << serve.err();
  EXPECT_FALSE(fs::exists(log_path.string() + ".partial"));

  const report::TelemetryLog log = report::read_telemetry_log(log_path.string());
  const nlohmann::json summary = read_json(dir / "summary.json");
  ASSERT_TRUE(summary.is_object()) << serve.out() << serve.err();
  // Every cycle the loop ran, then the row of how it ended (docs/telemetry.md).
  EXPECT_EQ(log.size(), summary["ticks"].get<std::uint64_t>() + 1);
  EXPECT_DOUBLE_EQ(log.time_s.front(), 0.0);
  // A step longer than the period is a deadline the loop missed (no cycle
  // ran then; a loaded machine without real-time scheduling misses some),
  // never a row left out: whole periods, as many as the summary counts
  // (the log is the whole run).
  std::uint64_t skipped_periods = 0;
  for (std::size_t i = 1; i < log.size(); ++i) {
    const double periods = (log.time_s[i] - log.time_s[i - 1]) / 0.001;
    ASSERT_GE(std::llround(periods), 1) << "row " << i;
    ASSERT_NEAR(periods, std::round(periods), 1e-6) << "row " << i;
    skipped_periods += static_cast<std::uint64_t>(std::llround(periods)) - 1;
  }
  EXPECT_EQ(skipped_periods, summary["missed_deadlines"].get<std::uint64_t>());
  EXPECT_EQ(log.commanded_force_selection_n.back(), 0.0);
  EXPECT_EQ(log.commanded_force_engagement_n.back(), 0.0);
  EXPECT_EQ(log.meta("device"), "thesis-akd");
  EXPECT_EQ(log.meta("gearbox"), "c635");
  EXPECT_EQ(log.meta("recording"), "serve --log");
  ASSERT_TRUE(log.meta("command").has_value());
  EXPECT_NE(log.meta("command")->find("serve"), std::string::npos);
  EXPECT_NE(serve.out().find(
                fmt::format("serve: recorded {} cycles to {}", log.size(), log_path.string())),
            std::string::npos)
      << serve.out();
}

TEST(ServeSafety, ALogThatExistsIsRefusedBeforeAnythingRunsUnlessForced) {
  const fs::path dir = scratch_dir();
  const fs::path log_path = dir / "kept.csv";
  std::ofstream(log_path) << "mine\n";
  std::vector<std::string> args = serve_args(dir);
  args.insert(args.end(), {"--log", log_path.string(), "--duration", "0.2"});
  SpawnedProcess serve(GEARSHIFT_CLI_PATH, args, dir);
  const std::optional<int> status = serve.wait(10s);
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(*status, 2);
  EXPECT_NE(serve.err().find("gearshift: error: --log: "), std::string::npos) << serve.err();
  EXPECT_EQ(gearshift::testing_support::read_text(log_path), "mine\n");
  EXPECT_EQ(serve.out().find("serve: http://"), std::string::npos) << "it started anyway";
}

}  // namespace
}  // namespace gearshift::serve_safety_test
