// End-to-end tests of a haptic session on EtherCAT: `gearshift rig` serves
// two simulated AKD drives on one end of a veth pair in a private network
// namespace (scripts/ethercat-veth.sh --rig), with the simulated operator's
// hand on the simulated lever, and `gearshift run --device ethercat:ecm0` (or
// `serve`) renders a gearbox on the other end, seeing only EtherCAT frames.
// Needs root, unshare and ip; the dashboard's client is Debian's
// /usr/bin/python3, inside the namespace.
//
// On a shared 2-core VM without PREEMPT_RT (and under the sanitizers) the
// control thread, or the rig's, now and then runs 10 ms or more late: the
// sessions allow a 100 ms stall, silence and 50 overruns in a row
// (`--stall-limit`, `--communication-timeout`, `--overrun-limit`), so that
// they judge the bus path, not the VM's scheduler. The fault tests allow
// the same, except the one about lost frames, which keeps the 10 ms
// default: lost frames past it are its subject.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_process.hpp"
#include "ethercat/shell_command.hpp"
#include "gearshift/control/telemetry.hpp"
#include "gearshift/io/fault_dump.hpp"
#include "scratch_directory.hpp"
#include "source_tree.hpp"

namespace gearshift::app::rig_session_test {

namespace fs = std::filesystem;
using nlohmann::json;
using testing_support::CliResult;

constexpr double kDeadlineS = 90.0;
constexpr int kFlagMissedReading = control::kFlagMissedReading;
constexpr const char* kSequence = "sequence:N,1,2,3,4,5,6,N,R,N";
// Tolerances of a loaded test machine (see the header).
constexpr const char* kLoadedMachine = " --stall-limit 0.1 --overrun-limit 50";
constexpr const char* kLoadedMachineSilence = " --communication-timeout 0.1";
// Of the 7 gears' peaks, how many a session must judge (the others fell
// into a silence of the bus), and in how many sessions at most.
constexpr std::size_t kGearsToJudge = 4;
constexpr int kSessionsWhenLoaded = 3;

std::string cli_path() { return GEARSHIFT_CLI_PATH; }

// The binary that serves the rig: the optimized one when the build names it
// (GEARSHIFT_RIG_CLI; `make test-asan` builds it first), else this tree's.
// The rig is the simulated hardware, which answers a frame in hardware
// time: a sanitized rig at 4 kHz answers 1-2 % of the frames after the
// master's receive window on this VM, each a cycle of zero torque that lets
// the hand into a wall. The session under test is this tree's binary.
std::string rig_cli_path() {
#ifdef GEARSHIFT_RIG_CLI_PATH
  std::error_code error;
  if (fs::exists(GEARSHIFT_RIG_CLI_PATH, error)) {
    return GEARSHIFT_RIG_CLI_PATH;
  }
#endif
  return cli_path();
}

json parse_json(const std::string& text) {
  json parsed = json::parse(text, nullptr, false);
  EXPECT_FALSE(parsed.is_discarded()) << "not JSON:\n" << text;
  return parsed.is_discarded() ? json::object() : parsed;
}

// The rows of a telemetry CSV as name -> value maps.
std::vector<std::map<std::string, double>> read_log(const fs::path& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<std::string> header;
  while (std::getline(in, line) && line.rfind('#', 0) == 0) {
    // the log's provenance lines
  }
  if (!line.empty()) {
    std::istringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');) {
      header.push_back(cell);
    }
  }
  std::vector<std::map<std::string, double>> rows;
  while (std::getline(in, line)) {
    std::istringstream cells(line);
    std::map<std::string, double> row;
    std::size_t i = 0;
    for (std::string cell; std::getline(cells, cell, ',') && i < header.size(); ++i) {
      row[header[i]] = std::strtod(cell.c_str(), nullptr);
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

class RigOverVeth : public ::testing::Test {
 public:
  void SetUp() override {
    if (const std::string reason = ethercat::test_support::why_no_network_namespace();
        !reason.empty()) {
      GTEST_SKIP() << reason;
    }
  }
  const fs::path& dir() const { return scratch_.path(); }

  // Runs `command` (bash; $GEARSHIFT the binary, $OUT the scratch
  // directory) on ecm0 while `gearshift rig ecs0 RIG_ARGS` serves ecs0; the
  // rig's output goes to $OUT/rig.txt.
  CliResult on_rig(const std::string& rig_args, const std::string& command) const {
    const std::vector<std::string> args{testing_support::source_dir() + "/scripts/ethercat-veth.sh",
                                        "--gearshift",
                                        rig_cli_path(),
                                        "--rig",
                                        rig_args,
                                        "--rig-log",
                                        (dir() / "rig.txt").string(),
                                        "--",
                                        "bash",
                                        "-c",
                                        command};
    testing_support::CliOptions options;
    options.environment = {{"GEARSHIFT", cli_path()}, {"OUT", dir().string()}};
    options.timeout_s = kDeadlineS;
    options.own_process_group = true;
    CliResult result = testing_support::run_process("/bin/bash", args, dir(), options);
    EXPECT_FALSE(result.timed_out) << "killed after " << kDeadlineS << " s\n" << result.err;
    return result;
  }

  std::string rig_text() const { return testing_support::read_text(dir() / "rig.txt"); }

 private:
  testing_support::ScratchDirectory scratch_{"gearshift_rig_session"};
};

// ---- the sequence through every gear on the bus ----

using RigSession = RigOverVeth;

// One session through the sequence on the bus, checked against `expected`
// (the built-in device's summary); returns how many gears' peaks it judged.
std::size_t expect_one_session_as_on_the_built_in_device(RigSession& test, const json& expected,
                                                         const std::string& rate) {
  // Both hands unpaced: the bus path is compared, not how each hand waited
  // for its knob (the rig's would wait on the wall clock, with its jitter).
  const CliResult run = test.on_rig(
      std::string("--grip firm --gearbox c635 --no-wait-for-knob --maneuver ") + kSequence,
      "exec \"$GEARSHIFT\" run --device ethercat:ecm0 --gearbox c635 --rate " + rate +
          " --duration 6 --fault-dump none --json" + kLoadedMachine + kLoadedMachineSilence);
  // The session's own summary says which check or fault gave a status 1.
  EXPECT_EQ(run.status, 0) << run.err << run.out << test.rig_text();
  if (run.status != 0) {
    return 0;
  }
  const json got = parse_json(run.out);
  EXPECT_EQ(got["fault"], "none") << got.dump(2);
  const std::vector<std::string> gears{"1", "2", "3", "4", "5", "6", "R"};
  EXPECT_EQ(got["gears_reached"].get<std::vector<std::string>>(), gears) << test.rig_text();
  EXPECT_EQ(expected["gears_reached"].get<std::vector<std::string>>(), gears);
  // No wall gives way but where readings went missing: on this VM the rig
  // or the session now and then stalls for milliseconds, and the cycles
  // without a reading write zero torque (by design), in which the hand
  // moves into a wall; every penetration must begin during or just after
  // such a silence (session/penetration_attribution.hpp).
  const json& counts = got["violation_counts"];
  const std::string context = counts.dump() + "\nbus " + got["bus"].dump() + "\nmissed readings " +
                              got["missed_readings"].dump() + ", overruns " +
                              got["overruns"].dump();
  EXPECT_EQ(counts["two_gears"], 0) << context;
  EXPECT_EQ(counts["gate_crossing_engaged"], 0) << context;
  EXPECT_EQ(counts["wall_penetration"], got["wall_penetration_after_missed_readings"]) << context;
  EXPECT_EQ(got["checks"]["interlock"]["wall_penetration_below_limit"], 0) << context;
  // Each gear's peak as on the built-in device, but where a silence of a
  // millisecond and two cycles or more fell into the gear's shift: the hand then pushed on
  // unopposed, and the peak is the silence's as much as the rendering's. On
  // this VM that is 0-2 gears of 7 in a run; see kGearsToJudge.
  const auto silenced = got["gears_with_missed_readings"].get<std::vector<std::string>>();
  std::size_t judged = 0;
  for (const std::string& gear : gears) {
    if (std::find(silenced.begin(), silenced.end(), gear) != silenced.end()) {
      continue;
    }
    ++judged;
    const double built_in = expected["peak_engagement_force_n"][gear].get<double>();
    const double on_bus = got["peak_engagement_force_n"][gear].get<double>();
    EXPECT_NEAR(on_bus, built_in, 0.05 * built_in) << "gear " << gear;
  }
  if (judged < kGearsToJudge) {
    std::cout << "the bus went silent for 1 ms and two cycles or more in the shifts into "
              << got["gears_with_missed_readings"].dump() << ": too loaded to judge\n"
              << context << "\n";
  }
  // The bus figures and the drives' states are in the summary.
  EXPECT_EQ(got["wkc_mismatches"], 0);
  EXPECT_TRUE(got["frames_lost"].is_number());
  EXPECT_GT(got["round_trip_us"]["p50"].get<double>(), 0.0);
  EXPECT_EQ(got["bus"]["drives"].size(), 2U);
  EXPECT_EQ(got["bus"]["after_shutdown"]["drives"].size(), 2U);
  for (const json& drive : got["bus"]["after_shutdown"]["drives"]) {
    EXPECT_EQ(drive["state"], "switch_on_disabled") << drive.dump();
  }
  return judged;
}

void expect_the_sequence_as_on_the_built_in_device(RigSession& test, int rate_hz) {
  const std::string rate = std::to_string(rate_hz);
  // The same session on the built-in device, in simulated time.
  testing_support::CliOptions options;
  options.timeout_s = kDeadlineS;
  const CliResult reference = testing_support::run_process(
      cli_path(),
      {"simulate", "--device", "thesis-akd", "--gearbox", "c635", "--grip", "firm", "--maneuver",
       kSequence, "--no-wait-for-knob", "--rate", rate, "--ripple-compensation", "off",
       "--fault-dump", "none", "--json"},
      test.dir(), options);
  ASSERT_EQ(reference.status, 0) << reference.err;
  const json expected = parse_json(reference.out);
  // A session in which the VM silenced the bus during the shifts into most
  // gears cannot judge their peaks (it still must pass every other check,
  // and each peak it could judge): the test runs another, up to
  // kSessionsWhenLoaded, until one judges kGearsToJudge gears (CI's ASan
  // run at 4 kHz once judged 2 of 7: 83 missed readings in 24 065 cycles).
  std::size_t most_judged = 0;
  for (int session = 0; session < kSessionsWhenLoaded && most_judged < kGearsToJudge; ++session) {
    most_judged =
        std::max(most_judged, expect_one_session_as_on_the_built_in_device(test, expected, rate));
    if (::testing::Test::HasFailure()) {
      return;
    }
  }
  EXPECT_GE(most_judged, kGearsToJudge)
      << "in " << kSessionsWhenLoaded << " sessions: the machine is too loaded to judge";
}

TEST_F(RigSession, EveryGearInOrderAtFourKilohertzWithPeaksWithinFivePercentOfTheBuiltInDevice) {
  expect_the_sequence_as_on_the_built_in_device(*this, 4000);
}

TEST_F(RigSession, EveryGearInOrderAtOneKilohertzWithPeaksWithinFivePercentOfTheBuiltInDevice) {
  expect_the_sequence_as_on_the_built_in_device(*this, 1000);
}

TEST_F(RigSession, SigintPutsZeroTorqueFirstThenDisablesTheDrivesAndTakesTheBusToPreop) {
  const CliResult run = on_rig(std::string("--grip firm --gearbox c635 --maneuver ") + kSequence,
                               "timeout --preserve-status -s INT 1.5 \"$GEARSHIFT\" run --device "
                               "ethercat:ecm0 --gearbox c635 --rate 1000 "
                               "--log \"$OUT/run.csv\" --fault-dump none --json" +
                                   std::string(kLoadedMachine) + kLoadedMachineSilence);
  ASSERT_EQ(run.status, 130) << run.err << rig_text();
  const json got = parse_json(run.out);
  EXPECT_TRUE(got["stopped_early"].get<bool>());
  EXPECT_EQ(got["fault"], "stop_requested");
  for (const json& drive : got["bus"]["after_shutdown"]["drives"]) {
    EXPECT_EQ(drive["state"], "switch_on_disabled") << drive.dump();
  }
  // The log is complete and flushed: it ends with the stop's zero.
  const auto rows = read_log(dir() / "run.csv");
  ASSERT_GT(rows.size(), 500U);
  EXPECT_EQ(static_cast<std::size_t>(got["samples_logged"].get<int>()), rows.size());
  EXPECT_EQ(rows.back().at("joint_torque_1_nm"), 0.0);
  EXPECT_EQ(rows.back().at("joint_torque_2_nm"), 0.0);
  // The rig saw the drives disabled and the bus leave OP for PREOP.
  const std::string rig = rig_text();
  EXPECT_NE(rig.find("selection drive: PREOP, switch_on_disabled"), std::string::npos) << rig;
  EXPECT_NE(rig.find("engagement drive: PREOP, switch_on_disabled"), std::string::npos) << rig;
}

// ---- faults the rig injects ----

using RigFaults = RigOverVeth;

struct FaultRun {
  json summary;
  std::vector<std::map<std::string, double>> log;
  io::FaultDump dump;
};

// A 2.5 s session at 1 kHz against the rig with `fault`; the fault strikes
// at 1 s of the plan, after the soft start.
// `silence`: the communication timeout option (empty: the default 10 ms).
FaultRun run_with_fault(RigFaults& test, const std::string& fault,
                        const std::string& silence = kLoadedMachineSilence) {
  FaultRun out;
  const CliResult run = test.on_rig(
      std::string("--grip firm --gearbox c635 --maneuver sequence:N,1,2 --fault ") + fault,
      "exec \"$GEARSHIFT\" run --device ethercat:ecm0 --gearbox c635 --rate 1000 --duration 2.5 "
      "--log \"$OUT/run.csv\" --fault-dump \"$OUT/dump.csv\" --json" +
          std::string(kLoadedMachine) + silence);
  EXPECT_EQ(run.status, 1) << run.err << test.rig_text();
  out.summary = parse_json(run.out);
  out.log = read_log(test.dir() / "run.csv");
  if (fs::exists(test.dir() / "dump.csv")) {
    out.dump = io::read_fault_dump((test.dir() / "dump.csv").string());
  }
  return out;
}

// The fault's row is the first with a fault; from it on every row commands
// zero torque on both axes, and the row before still commanded torque.
void expect_zero_torque_from_the_fault_on(const FaultRun& run, control::FaultCause expected) {
  const auto cause = static_cast<double>(expected);
  const auto first = std::find_if(run.log.begin(), run.log.end(),
                                  [](const auto& row) { return row.at("fault") != 0.0; });
  ASSERT_NE(first, run.log.end()) << "no fault in the log";
  EXPECT_EQ(first->at("fault"), cause);
  ASSERT_NE(first, run.log.begin());
  // The last cycle before the fault that had fresh data commanded torque (a
  // silence before a timeout has rows of zero: no fresh reading, no command).
  auto before = first - 1;
  while (before != run.log.begin() &&
         (static_cast<int>(before->at("flags")) & kFlagMissedReading) != 0) {
    --before;
  }
  EXPECT_NE(std::abs(before->at("joint_torque_1_nm")) + std::abs(before->at("joint_torque_2_nm")),
            0.0)
      << "the cycle before the fault commanded no torque: the test shows nothing";
  for (auto row = first; row != run.log.end(); ++row) {
    ASSERT_EQ(row->at("joint_torque_1_nm"), 0.0) << "tick " << row->at("tick");
    ASSERT_EQ(row->at("joint_torque_2_nm"), 0.0) << "tick " << row->at("tick");
    // Latched until an explicit reset (`run` has none): the fault's cause
    // cleared on the rig long before the end.
    ASSERT_EQ(row->at("fault"), cause) << "tick " << row->at("tick");
  }
}

std::string metadata(const io::FaultDump& dump, const std::string& key) {
  for (const auto& [name, value] : dump.metadata) {
    if (name == key) {
      return value;
    }
  }
  return {};
}

TEST_F(RigFaults, ADriveFaultZeroesBothAxesAndLatchesDriveFaultWithTheAkdFaultText) {
  const FaultRun run = run_with_fault(*this, "drive-fault:engagement:501@1+0.3");
  EXPECT_EQ(run.summary["fault"], "drive_fault");
  const std::string detail = run.summary["fault_detail"].get<std::string>();
  EXPECT_NE(detail.find("engagement"), std::string::npos) << detail;
  EXPECT_NE(detail.find("501"), std::string::npos) << detail;
  EXPECT_NE(detail.find("Bus over voltage"), std::string::npos) << detail;
  expect_zero_torque_from_the_fault_on(run, control::FaultCause::DriveFault);
  EXPECT_EQ(run.dump.cause, control::FaultCause::DriveFault);
  EXPECT_EQ(metadata(run.dump, "fault_detail"), detail);
  EXPECT_FALSE(run.dump.rows.empty());
}

TEST_F(RigFaults, ADriveLeavingOperationEnabledLatchesDriveDisabled) {
  const FaultRun run = run_with_fault(*this, "sto:selection@1+0.3");
  EXPECT_EQ(run.summary["fault"], "drive_disabled");
  EXPECT_NE(run.summary["fault_detail"].get<std::string>().find("selection"), std::string::npos)
      << run.summary["fault_detail"];
  expect_zero_torque_from_the_fault_on(run, control::FaultCause::DriveDisabled);
  EXPECT_EQ(run.dump.cause, control::FaultCause::DriveDisabled);
}

TEST_F(RigFaults, LostFramesPastTheTimeoutLatchDeviceTimeout) {
  // The default 10 ms timeout: 50 ms of lost frames are far past it.
  const FaultRun run = run_with_fault(*this, "drop-frames@1+0.05", "");
  EXPECT_EQ(run.summary["fault"], "device_timeout");
  EXPECT_GE(run.summary["frames_lost"].get<int>(), 10);
  expect_zero_torque_from_the_fault_on(run, control::FaultCause::DeviceTimeout);
  EXPECT_EQ(run.dump.cause, control::FaultCause::DeviceTimeout);
}

TEST_F(RigFaults, AFrozenPositionLatchesFeedbackFrozen) {
  const FaultRun run = run_with_fault(*this, "freeze-position:engagement@1+0.3");
  EXPECT_EQ(run.summary["fault"], "feedback_frozen");
  expect_zero_torque_from_the_fault_on(run, control::FaultCause::FeedbackFrozen);
  EXPECT_EQ(run.dump.cause, control::FaultCause::FeedbackFrozen);
}

// ---- the dashboard on the bus: serve --device ethercat:ecm0 ----

using RigServe = RigOverVeth;

// The dashboard's client, run in the namespace: starts `serve` (OPTIONS
// after `serve --device ethercat:ecm0 --token T --port 0`), reads its
// address line, asks /api/info, tries a shift and the pointer, polls
// /api/state until a fault shows (remembering whether the loop was active
// and ramped in before), keeps polling for 1 s, posts the reset, polls
// until the loop is active again and ramped in, stops serve with SIGINT and
// prints one JSON object of what it saw.
constexpr const char* kServeClient = R"PY(
import json, os, re, signal, subprocess, sys, time, urllib.error, urllib.request

TOKEN = "e2e-token"
serve = subprocess.Popen(
    [os.environ["GEARSHIFT"], "serve", "--device", "ethercat:ecm0", "--token", TOKEN,
     "--port", "0"] + sys.argv[1].split(),
    stdout=subprocess.PIPE, stderr=open(os.path.join(os.environ["OUT"], "serve.err"), "w"),
    text=True)
report = {"address_line": serve.stdout.readline().strip()}
match = re.search(r"http://[^/]+", report["address_line"])
if not match:
    serve.kill()
    print(json.dumps(report))
    sys.exit(0)
base = match.group(0)

def get(path):
    with urllib.request.urlopen(base + path, timeout=5) as answer:
        return json.load(answer)

def post(path, body, token=TOKEN):
    request = urllib.request.Request(
        base + path, data=json.dumps(body).encode(), method="POST",
        headers={"Content-Type": "application/json", "X-Gearshift-Token": token})
    try:
        with urllib.request.urlopen(request, timeout=5) as answer:
            return answer.status
    except urllib.error.HTTPError as error:
        return error.code

def poll_until(done, limit_s):
    deadline = time.monotonic() + limit_s
    while time.monotonic() < deadline:
        state = get("/api/state")
        if done(state):
            return state
        time.sleep(0.01)
    return None

report["info"] = get("/api/info")
report["shift_status"] = post("/api/operator", {"mode": "shift", "gear": "1"})
report["pointer_status"] = post("/api/operator", {"mode": "pointer", "target_m": [0.0, 0.02]})
report["reset_without_token_status"] = post("/api/reset", {}, token="wrong")
seen = {"ramped_in": False}
def fault_shows(state):
    if state["lifecycle"] == "active" and state["fault"] == "none" and state["ramp"] >= 1.0:
        seen["ramped_in"] = True
    return state["fault"] != "none"
fault = poll_until(fault_shows, 30)
report["ramped_in_before_fault"] = seen["ramped_in"]
report["fault"] = fault["fault"] if fault else None
latched = []
until = time.monotonic() + 1.0
while time.monotonic() < until:
    state = get("/api/state")
    latched.append([state["fault"], state["lifecycle"]] + state["commanded_force_n"])
    time.sleep(0.02)
report["latched"] = latched
report["reset_status"] = post("/api/reset", {})
again = poll_until(lambda s: s["lifecycle"] == "active" and s["fault"] == "none"
                   and s["ramp"] >= 1.0, 10)
report["active_again"] = again is not None
serve.send_signal(signal.SIGINT)
rest, _ = serve.communicate(timeout=30)
report["exit_status"] = serve.returncode
report["stdout"] = rest
print(json.dumps(report))
)PY";

TEST_F(RigServe, TheDashboardShowsADriveFaultLatchedUntilItsResetAndSigintDisablesTheDrives) {
  {
    std::ofstream script(dir() / "serve_client.py");
    script << kServeClient;
  }
  // The rig's hand shifts into first and back; the engagement drive faults
  // at 1.5 s of its clock, in neutral, for 0.3 s (the plan on its own clock:
  // a paced hand would wait for the knob while the drive is faulted).
  const CliResult run = on_rig(
      "--grip firm --gearbox c635 --maneuver sequence:N,1,N --no-wait-for-knob "
      "--fault drive-fault:engagement:501@1.5+0.3",
      std::string("exec /usr/bin/python3 \"$OUT/serve_client.py\" \"--fault-dump "
                  "$OUT/dump.csv") +
          kLoadedMachine + kLoadedMachineSilence + "\"");
  ASSERT_EQ(run.status, 0) << run.err << rig_text();
  const json got = parse_json(run.out);
  ASSERT_TRUE(got.contains("info")) << got.dump(2) << "\n"
                                    << testing_support::read_text(dir() / "serve.err");
  EXPECT_EQ(got["info"]["device"], "ethercat:ecm0");
  EXPECT_FALSE(got["info"]["simulated"].get<bool>());
  EXPECT_FALSE(got["info"]["test_hooks"].get<bool>());
  // No simulated hand on the bus: shifts and the pointer are conflicts; a
  // write without the token changes nothing.
  EXPECT_EQ(got["shift_status"], 409);
  EXPECT_EQ(got["pointer_status"], 409);
  EXPECT_EQ(got["reset_without_token_status"], 403);

  EXPECT_TRUE(got["ramped_in_before_fault"].get<bool>()) << got.dump(2);
  ASSERT_EQ(got["fault"], "drive_fault") << got.dump(2);
  // Latched, with zero force, for the whole second after it showed (the
  // rig's cause ended 0.3 s after it struck).
  ASSERT_GT(got["latched"].size(), 10U);
  for (const json& sample : got["latched"]) {
    EXPECT_EQ(sample[0], "drive_fault") << sample.dump();
    EXPECT_EQ(sample[1], "fault") << sample.dump();
    EXPECT_EQ(sample[2].get<double>(), 0.0) << sample.dump();
    EXPECT_EQ(sample[3].get<double>(), 0.0) << sample.dump();
  }
  EXPECT_EQ(got["reset_status"], 200);
  EXPECT_TRUE(got["active_again"].get<bool>()) << got.dump(2);

  // SIGINT: exit 0, the summary line; the dump names the AKD fault.
  EXPECT_EQ(got["exit_status"], 0) << testing_support::read_text(dir() / "serve.err");
  EXPECT_NE(got["stdout"].get<std::string>().find("serve: stopped after"), std::string::npos)
      << got["stdout"];
  const io::FaultDump dump = io::read_fault_dump((dir() / "dump.csv").string());
  EXPECT_EQ(dump.cause, control::FaultCause::DriveFault);
  EXPECT_NE(metadata(dump, "fault_detail").find("AKD fault 501 Bus over voltage"),
            std::string::npos)
      << metadata(dump, "fault_detail");
  // The rig saw the drives disabled and the bus leave OP for PREOP.
  const std::string rig = rig_text();
  EXPECT_NE(rig.find("selection drive: PREOP, switch_on_disabled"), std::string::npos) << rig;
  EXPECT_NE(rig.find("engagement drive: PREOP, switch_on_disabled"), std::string::npos) << rig;
}

}  // namespace gearshift::app::rig_session_test
