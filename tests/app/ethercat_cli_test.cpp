// End-to-end tests of `gearshift ethercat` over a real network interface:
// scripts/ethercat-veth.sh makes a veth pair ecm0 <-> ecs0 in a private
// network namespace, serves simulated slaves on ecs0 (with the faults asked
// for) and runs the CLI against ecm0. Each run has a deadline after which
// the script and everything it started are killed, so a hang fails. Needs
// root, unshare and ip; tshark for the capture test. The usage tests (and
// `ethercat statusword`, which needs no bus) run without any of them.
#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "cli_process.hpp"
#include "ethercat/shell_command.hpp"
#include "scratch_directory.hpp"
#include "source_tree.hpp"

namespace gearshift::app::ethercat_cli_test {

namespace fs = std::filesystem;
using nlohmann::json;
using testing_support::CliResult;

// Far above any run here (a few seconds under the sanitizers); a run still
// going then hangs.
constexpr double kDeadlineS = 30.0;
// A loose limit of consecutive missed frames for the runs that are not about
// lost frames: the suite runs under the sanitizers on a loaded 2-core VM,
// where a frame is now and then late; none is ever lost.
constexpr const char* kLooseLostFramesLimit = "--lost-frames-limit 50";

// The CLI's lines on stderr other than warnings (a sanitizer build warns
// that it cannot lock its memory).
std::vector<std::string> error_lines(const std::string& err) {
  std::vector<std::string> lines;
  std::istringstream in(err);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("gearshift: warning: ", 0) != 0) {
      lines.push_back(line);
    }
  }
  return lines;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    lines.push_back(line);
  }
  return lines;
}

// The words of `line` (runs of spaces separate them).
std::vector<std::string> words_of(const std::string& line) {
  std::vector<std::string> words;
  std::istringstream in(line);
  for (std::string word; in >> word;) {
    words.push_back(word);
  }
  return words;
}

// True when `text` ends in " (cycle N)", N a number (a fault's description).
bool ends_with_cycle_number(const std::string& text) {
  const std::size_t at = text.rfind(" (cycle ");
  if (at == std::string::npos || !text.ends_with(")")) {
    return false;
  }
  const std::string number = text.substr(at + 8, text.size() - at - 9);
  return !number.empty() &&
         std::all_of(number.begin(), number.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// The number right after `label` in `text` (0 when there is none).
long long number_after(const std::string& text, const std::string& label) {
  const std::size_t at = text.find(label);
  return at == std::string::npos ? 0 : std::atoll(text.c_str() + at + label.size());
}

json parse_json(const std::string& text) {
  json parsed = json::parse(text, nullptr, false);
  EXPECT_FALSE(parsed.is_discarded()) << "not JSON:\n" << text;
  return parsed.is_discarded() ? json::object() : parsed;
}

// Runs the binary directly (no bus needed: usage errors, a missing interface).
CliResult run_gearshift(const std::vector<std::string>& args, const fs::path& dir) {
  testing_support::CliOptions options;
  options.timeout_s = kDeadlineS;
  return testing_support::run_process(GEARSHIFT_CLI_PATH, args, dir, options);
}

struct Bus {
  unsigned count = 2;
  std::vector<std::string> injects{};  // --inject specs
  fs::path capture{};                  // --capture FILE when not empty
};

// One gearshift invocation of a multi-step run: its exit status and output.
struct Step {
  int status = -1;
  std::string out;
  std::string err;
};

class EthercatOverVeth : public ::testing::Test {
 public:
  void SetUp() override {
#if defined(__SANITIZE_THREAD__)
    // The master's threads run under ThreadSanitizer in tests/ethercat_master
    // (in process); over veth these runs test the CLI, which the optimized
    // and ASan trees do (the suite's time budget).
    GTEST_SKIP() << "over veth in the release and ASan trees; the master's threads are "
                    "TSan-tested in process";
#endif
    if (const std::string reason = ethercat::test_support::why_no_network_namespace();
        !reason.empty()) {
      GTEST_SKIP() << reason;
    }
  }

  const fs::path& dir() const { return scratch_.path(); }

  // Runs `command` (bash; $GEARSHIFT is the binary, $OUT the scratch
  // directory) against the simulated `bus` on ecm0; its status and output.
  CliResult on_bus(const std::string& command, const Bus& bus = {}) const {
    std::vector<std::string> args{testing_support::source_dir() + "/scripts/ethercat-veth.sh",
                                  "--count", std::to_string(bus.count), "--gearshift",
                                  GEARSHIFT_CLI_PATH};
    for (const std::string& spec : bus.injects) {
      args.insert(args.end(), {"--inject", spec});
    }
    if (!bus.capture.empty()) {
      args.insert(args.end(), {"--capture", bus.capture.string()});
    }
    args.insert(args.end(), {"--", "bash", "-c", command});
    testing_support::CliOptions options;
    options.environment = {{"GEARSHIFT", GEARSHIFT_CLI_PATH}, {"OUT", dir().string()}};
    options.timeout_s = kDeadlineS;
    options.own_process_group = true;
    CliResult result = testing_support::run_process("/bin/bash", args, dir() / "io", options);
    EXPECT_FALSE(result.timed_out) << "killed after " << kDeadlineS << " s\n" << result.err;
    return result;
  }

  // A run of several gearshift invocations against one bus: each line of
  // `steps` is "NAME ARGS..." (ARGS in shell syntax); step(NAME) gives its
  // result afterwards.
  CliResult on_bus_steps(const std::vector<std::string>& steps, const Bus& bus = {}) const {
    std::string command =
        "step() { local name=$1; shift; \"$GEARSHIFT\" \"$@\" >\"$OUT/$name.out\" "
        "2>\"$OUT/$name.err\"; echo $? >\"$OUT/$name.status\"; }\n";
    for (const std::string& step : steps) {
      command += "step " + step + "\n";
    }
    return on_bus(command, bus);
  }

  Step step(const std::string& name) const {
    Step result;
    const std::string status = testing_support::read_text(dir() / (name + ".status"));
    if (!status.empty()) {
      result.status = std::stoi(status);
    }
    result.out = testing_support::read_text(dir() / (name + ".out"));
    result.err = testing_support::read_text(dir() / (name + ".err"));
    return result;
  }

 private:
  testing_support::ScratchDirectory scratch_{"gearshift_ethercat_cli"};
};

// `gearshift ethercat cycle` on ecm0 with a JSON report.
std::string cycle_args(double rate_hz, double duration_s) {
  std::ostringstream args;
  args << "ethercat cycle ecm0 --rate " << rate_hz << " --duration " << duration_s << " --json "
       << kLooseLostFramesLimit;
  return args.str();
}

std::string cycle_command(double rate_hz, double duration_s) {
  return "exec \"$GEARSHIFT\" " + cycle_args(rate_hz, duration_s);
}

// The index of the bring-up step named `name` in the report, -1 if none.
int step_index(const json& steps, const std::string& name) {
  for (std::size_t i = 0; i < steps.size(); ++i) {
    if (steps[i].value("step", "") == name) {
      return static_cast<int>(i);
    }
  }
  return -1;
}

// ---- scan ----

using EthercatScan = EthercatOverVeth;

TEST_F(EthercatScan, ListsEverySlaveWithItsIdentityStationAddressStateAndCoe) {
  const CliResult run = on_bus_steps({"json ethercat scan ecm0 --json", "text ethercat scan ecm0"});
  const Step as_json = step("json");
  ASSERT_EQ(as_json.status, 0) << as_json.err << run.err;
  json scan = parse_json(as_json.out);
  EXPECT_EQ(scan.value("interface", ""), "ecm0");
  ASSERT_TRUE(scan.contains("slaves") && scan["slaves"].is_array()) << as_json.out;
  ASSERT_EQ(scan["slaves"].size(), 2U);
  for (unsigned position = 0; position < 2; ++position) {
    json& slave = scan["slaves"][position];
    SCOPED_TRACE("slave " + std::to_string(position));
    EXPECT_EQ(slave["position"], position);
    EXPECT_EQ(slave["station_address"], 0x1001 + position);
    EXPECT_EQ(slave["vendor_id"], 0xE0000001U);
    EXPECT_EQ(slave["product_code"], 1);
    EXPECT_EQ(slave["revision"], 1);
    EXPECT_EQ(slave["serial"], 1000 + position);
    EXPECT_EQ(slave["name"], "gearshift simulated slave");
    EXPECT_EQ(slave["state"], "INIT");  // the scan resets the bus
    EXPECT_EQ(slave["mailbox_protocols"], json::array({"CoE"}));
    EXPECT_EQ(slave["distributed_clocks"], true);
  }

  const Step as_text = step("text");
  ASSERT_EQ(as_text.status, 0) << as_text.err;
  const std::vector<std::string> lines = lines_of(as_text.out);
  ASSERT_EQ(lines.size(), 4U) << as_text.out;  // count, header, two slaves
  EXPECT_EQ(lines[0], "ecm0: 2 slaves");
  for (unsigned position = 0; position < 2; ++position) {
    EXPECT_EQ(words_of(lines[2 + position]),
              (std::vector<std::string>{
                  std::to_string(position), "0x100" + std::to_string(position + 1), "0xE0000001",
                  "0x00000001", "0x00000001", "100" + std::to_string(position), "INIT", "CoE",
                  "gearshift", "simulated", "slave", "(DC)"}));
  }
}

// ---- cycle: bring-up and the cyclic exchange ----

using EthercatCycle = EthercatOverVeth;

TEST_F(EthercatCycle, BringsTwoSlavesFromInitToOpInUnderTwoSecondsReportingEveryState) {
  const CliResult run = on_bus(cycle_command(1000, 0.5));
  ASSERT_EQ(run.status, 0) << run.err;
  EXPECT_TRUE(error_lines(run.err).empty()) << run.err;
  json report = parse_json(run.out);
  json& bring_up = report["bring_up"];
  EXPECT_EQ(bring_up.value("reached", ""), "OP");
  EXPECT_GT(bring_up.value("duration_ms", 0.0), 0.0);
  EXPECT_LT(bring_up.value("duration_ms", 1e9), 2000.0);  // INIT to OP within 2 s

  json& steps = bring_up["steps"];
  const int to_preop = step_index(steps, "INIT -> PREOP");
  const int to_safeop = step_index(steps, "PREOP -> SAFEOP");
  const int to_op = step_index(steps, "SAFEOP -> OP");
  ASSERT_GE(to_preop, 0) << steps.dump(2);
  ASSERT_GT(to_safeop, to_preop) << steps.dump(2);
  ASSERT_GT(to_op, to_safeop) << steps.dump(2);
  EXPECT_EQ(steps[to_preop]["detail"], "slave 0 (0x1001) PREOP, slave 1 (0x1002) PREOP");
  EXPECT_EQ(steps[to_safeop]["detail"], "slave 0 (0x1001) SAFEOP, slave 1 (0x1002) SAFEOP");
  EXPECT_EQ(steps[to_op]["detail"], "slave 0 (0x1001) OP, slave 1 (0x1002) OP");

  EXPECT_EQ(report["final_states"], json::array({"OP", "OP"}));
  EXPECT_EQ(report["fault_cause"], "none");
  EXPECT_EQ(report["frames_lost"], 0);
  EXPECT_EQ(report["wkc_mismatches"], 0);
  // 2 x (slaves with outputs) + 1 x (slaves with inputs).
  EXPECT_EQ(report["expected_lrw_working_counter"], 6);
}

TEST_F(EthercatCycle, ThreeSlavesAnswerEveryCycleWithTheExpectedWorkingCounterAndLockedClocks) {
  Bus bus;
  bus.count = 3;
  const CliResult run = on_bus(cycle_command(1000, 1.0), bus);
  ASSERT_EQ(run.status, 0) << run.err;
  json report = parse_json(run.out);
  EXPECT_EQ(report["slaves"], 3);
  EXPECT_EQ(report["final_states"], json::array({"OP", "OP", "OP"}));
  // The runner runs rate x duration cycles, one frame each; every frame
  // sent came back, in time or late (counted apart), none is lost.
  EXPECT_EQ(report["cycles"], 1000);
  EXPECT_EQ(report["frames_sent"], 1000);
  const auto returned = report.value("frames_returned", 0);
  const auto missed = report.value("frames_missed_deadline", -1);
  EXPECT_EQ(returned + missed, 1000);
  EXPECT_EQ(report.value("frames_late", -1) + report.value("frames_lost", -1), missed);
  EXPECT_EQ(report["frames_lost"], 0);
  EXPECT_EQ(report["frames_foreign"], 0);
  EXPECT_EQ(report["wkc_mismatches"], 0);
  EXPECT_EQ(report["expected_lrw_working_counter"], 9);
  EXPECT_GT(report["round_trip_us"].value("p50", 0.0), 0.0);

  // The DC deviation is read for every DC slave but the reference clock
  // (slave 0). The bring-up waits until every |system time difference| is
  // below 1 us; the cycle's FRMW keeps the slaves' loops locked, so the
  // largest deviation is what was left at the start of the cycle (the
  // simulated clocks drift by -40..+39 ppm, and the loop of a 20 ms time
  // constant takes a few tens of ms to pull that in), and after a second
  // of cycles the deviation is down to a few ns.
  json& per_slave = report["dc_per_slave"];
  ASSERT_EQ(per_slave.size(), 2U) << per_slave.dump();
  for (unsigned i = 0; i < 2; ++i) {
    SCOPED_TRACE("dc_per_slave " + std::to_string(i));
    EXPECT_EQ(per_slave[i]["position"], i + 1);
    const auto max_ns = per_slave[i].value("dc_deviation_ns_max", -1);
    EXPECT_GT(max_ns, 0);
    EXPECT_LT(max_ns, 2000);
    const auto last_ns = per_slave[i].value("dc_deviation_ns_last", 1'000'000);
    EXPECT_LT(last_ns < 0 ? -last_ns : last_ns, 100);
  }
  EXPECT_EQ(report["dc_deviation_ns_max"], std::max(per_slave[0].value("dc_deviation_ns_max", 0),
                                                    per_slave[1].value("dc_deviation_ns_max", 0)));
}

// ---- sdo ----

using EthercatSdo = EthercatOverVeth;

// 300 bytes that are not the object's initial zeros.
std::vector<int> scratch_pattern() {
  std::vector<int> bytes(300);
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    bytes[i] = static_cast<int>((i * 37 + 11) & 0xFF);
  }
  return bytes;
}

std::string hex_of(const std::vector<int>& bytes) {
  std::string text;
  for (const int byte : bytes) {
    constexpr const char* kDigits = "0123456789abcdef";
    text += kDigits[byte >> 4];
    text += kDigits[byte & 0x0F];
  }
  return text;
}

TEST_F(EthercatSdo, WrittenValuesReadBackAndObjectsLongerThanTheMailboxTravelSegmented) {
  const std::vector<int> pattern = scratch_pattern();
  on_bus_steps(
      {"write_word ethercat sdo write ecm0 1 0x7000:01 0xBEEF",
       "read_word ethercat sdo read ecm0 1 0x7000:01",
       "read_word_json ethercat sdo read ecm0 1 0x7000:01 --json",
       "other_slave_word ethercat sdo read ecm0 0 0x7000:01",
       "name ethercat sdo read ecm0 0 0x1008:00 --type string --json",
       "download ethercat sdo write ecm0 0 0x2000:00 " + hex_of(pattern) + " --type octets",
       "upload ethercat sdo read ecm0 0 0x2000:00 --json"});

  const Step write_word = step("write_word");
  EXPECT_EQ(write_word.status, 0) << write_word.err;
  EXPECT_EQ(write_word.out, "0x7000:01 := 48879 (0xbeef)  [u16, 2 bytes]\n");
  const Step read_word = step("read_word");
  EXPECT_EQ(read_word.status, 0) << read_word.err;
  EXPECT_EQ(read_word.out, "0x7000:01 = 48879 (0xbeef)  [u16, 2 bytes]\n");
  const Step read_word_json = step("read_word_json");
  EXPECT_EQ(read_word_json.status, 0) << read_word_json.err;
  EXPECT_EQ(parse_json(read_word_json.out), json::parse(R"json({"interface": "ecm0", "position": 1,
      "index": 28672, "subindex": 1, "type": "u16", "size": 2, "bytes": [239, 190],
      "value": "48879 (0xbeef)"})json"));
  // The write went to slave 1 only.
  EXPECT_EQ(step("other_slave_word").out, "0x7000:01 = 0 (0x0000)  [u16, 2 bytes]\n");

  // The device name does not fit one 128-byte mailbox: a segmented upload.
  const Step name = step("name");
  EXPECT_EQ(name.status, 0) << name.err;
  json name_json = parse_json(name.out);
  const std::string text = name_json.value("value", "");
  EXPECT_EQ(text.rfind("gearshift simulated slave (serial 1000): ", 0), 0U) << text;
  EXPECT_GT(name_json.value("size", 0U), 128U);
  EXPECT_EQ(name_json.value("size", 0U), text.size());

  // 300 bytes down (segmented) and back up, equal.
  const Step download = step("download");
  EXPECT_EQ(download.status, 0) << download.err;
  EXPECT_TRUE(download.out.starts_with("0x2000:00 := "));
  EXPECT_TRUE(download.out.ends_with("  [octets, 300 bytes]\n")) << download.out;
  const Step upload = step("upload");
  EXPECT_EQ(upload.status, 0) << upload.err;
  json uploaded = parse_json(upload.out);
  EXPECT_EQ(uploaded["size"], 300);
  EXPECT_EQ(uploaded["bytes"], json(pattern));
}

// ---- one-line errors without a bus ----

class EthercatUsage : public ::testing::Test {
 protected:
  testing_support::ScratchDirectory scratch_{"gearshift_ethercat_usage"};
};

TEST_F(EthercatUsage, AnUnknownInterfaceExitsTwoNamingIt) {
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"ethercat", "scan", "nope0"},
        std::vector<std::string>{"ethercat", "cycle", "nope0", "--rate", "1000", "--duration",
                                 "0.1"},
        std::vector<std::string>{"ethercat", "sdo", "read", "nope0", "0", "0x1018:01"}}) {
    const CliResult run = run_gearshift(args, scratch_.path());
    EXPECT_EQ(run.status, 2) << args[1];
    EXPECT_EQ(run.err, "gearshift: error: no network interface 'nope0'\n") << args[1];
    EXPECT_EQ(run.out, "") << args[1];
  }
}

TEST_F(EthercatUsage, WithoutCapNetRawTheErrorNamesTheCapability) {
  std::vector<std::string> args{"-c", "exec \"$0\" ethercat scan lo", GEARSHIFT_CLI_PATH};
  if (::geteuid() == 0) {
    // Root without CAP_NET_RAW in any of its capability sets.
    if (!ethercat::test_support::on_path("setpriv")) {
      GTEST_SKIP() << "setpriv (util-linux) is missing: cannot drop CAP_NET_RAW";
    }
    args[1] = "exec setpriv --inh-caps=-net_raw --bounding-set=-net_raw \"$0\" ethercat scan lo";
  }
  testing_support::CliOptions options;
  options.timeout_s = kDeadlineS;
  const CliResult run = testing_support::run_process("/bin/bash", args, scratch_.path(), options);
  EXPECT_EQ(run.status, 2);
  EXPECT_EQ(run.err,
            "gearshift: error: opening a raw socket on lo needs CAP_NET_RAW (run as root or "
            "`setcap cap_net_raw+ep`)\n");
}

TEST_F(EthercatUsage, AMalformedObjectAddressExitsTwoBeforeTheBusIsOpened) {
  // The interface does not exist: the address is checked first.
  for (const char* address : {"0x1018", "zz:01", "0x1018:1ff", "0x12345:00"}) {
    const CliResult run =
        run_gearshift({"ethercat", "sdo", "read", "nope0", "0", address}, scratch_.path());
    EXPECT_EQ(run.status, 2) << address;
    EXPECT_EQ(run.err,
              "gearshift: error: INDEX:SUBINDEX: expected INDEX:SUBINDEX in hexadecimal (e.g. "
              "0x1018:01), got '" +
                  std::string(address) + "'\n");
  }
  const CliResult write =
      run_gearshift({"ethercat", "sdo", "write", "nope0", "0", "1018", "5"}, scratch_.path());
  EXPECT_EQ(write.status, 2);
  EXPECT_NE(write.err.find("INDEX:SUBINDEX: expected"), std::string::npos) << write.err;
}

TEST_F(EthercatUsage, ACycleRateAboveEightKilohertzExitsTwo) {
  const CliResult run = run_gearshift(
      {"ethercat", "cycle", "nope0", "--rate", "20000", "--duration", "1"}, scratch_.path());
  EXPECT_EQ(run.status, 2);
  // Checked before the interface is opened (nope0 does not exist).
  EXPECT_EQ(run.err, "gearshift: error: --rate: expected a number in [250, 8000] Hz, got 20000\n");
}

// ---- statusword (no bus) ----

TEST_F(EthercatUsage, StatuswordPrintsTheDriveStateAndEverySetBitFromHexOrDecimal) {
  const CliResult hex = run_gearshift({"ethercat", "statusword", "0x0637"}, scratch_.path());
  EXPECT_EQ(hex.status, 0) << hex.err;
  EXPECT_EQ(hex.err, "");
  EXPECT_EQ(hex.out,
            "0x0637: Operation enabled; set: ready to switch on (0), switched on (1), operation "
            "enabled (2), voltage enabled (4), quick stop not active (5), remote (9), target "
            "reached (10)\n");
  const CliResult decimal = run_gearshift({"ethercat", "statusword", "1591"}, scratch_.path());
  EXPECT_EQ(decimal.status, 0) << decimal.err;
  EXPECT_EQ(decimal.out, hex.out);
  // Manufacturer bits do not hide the state.
  const CliResult fault = run_gearshift({"ethercat", "statusword", "0xC108"}, scratch_.path());
  EXPECT_EQ(fault.out,
            "0xC108: Fault; set: fault (3), manufacturer specific (8), manufacturer specific (14), "
            "manufacturer specific (15)\n");
}

TEST_F(EthercatUsage, StatuswordJsonGivesTheValueTheStateAndTheSetBits) {
  const CliResult run =
      run_gearshift({"ethercat", "statusword", "0x4217", "--json"}, scratch_.path());
  ASSERT_EQ(run.status, 0) << run.err;
  const json result = parse_json(run.out);
  EXPECT_EQ(result.at("statusword"), 0x4217);
  EXPECT_EQ(result.at("hex"), "0x4217");
  EXPECT_EQ(result.at("state"), "quick_stop_active");
  EXPECT_EQ(result.at("state_name"), "Quick stop active");
  std::vector<int> bits;
  for (const json& bit : result.at("bits")) {
    bits.push_back(bit.at("bit").get<int>());
    EXPECT_TRUE(bit.at("name").is_string());
  }
  EXPECT_EQ(bits, (std::vector<int>{0, 1, 2, 4, 9, 14}));
}

TEST_F(EthercatUsage, ABadOrMissingStatuswordExitsTwoWithOneLineSayingWhatIsExpected) {
  const std::string expected =
      "gearshift: error: STATUSWORD: expected a 16-bit statusword, 0x0000 to 0xFFFF or 0 to "
      "65535, got ";
  for (const std::string value : {"0x1FFFF", "abc", "65536", "-1", "0x", ""}) {
    const CliResult run = run_gearshift({"ethercat", "statusword", value}, scratch_.path());
    EXPECT_EQ(run.status, 2) << value;
    EXPECT_EQ(run.err, expected + "'" + value + "'\n") << value;
    EXPECT_EQ(run.out, "") << value;
  }
  const CliResult missing = run_gearshift({"ethercat", "statusword"}, scratch_.path());
  EXPECT_EQ(missing.status, 2);
  EXPECT_EQ(missing.err, expected + "nothing\n");
  EXPECT_EQ(missing.out, "");
}

// ---- one-line errors of a bad bus ----

using EthercatBusErrors = EthercatOverVeth;

TEST_F(EthercatBusErrors, SdoAbortsExitOneWithCodeAndTextAndAPositionBeyondTheBusExitsTwo) {
  Bus bus;
  bus.injects = {"sdo-abort:slave=0,index=0x6000,code=0x08000022"};
  on_bus_steps({"missing ethercat sdo read ecm0 0 0x1018:07",
                "read_only ethercat sdo write ecm0 0 0x1018:01 5",
                "injected ethercat sdo read ecm0 0 0x6000:02",
                "position ethercat sdo read ecm0 5 0x1018:01"},
               bus);
  const struct {
    const char* step;
    int status;
    const char* err;
  } expected[] = {
      {"missing", 1,
       "gearshift: bus error: slave 0 (0x1001): SDO upload 0x1018:07 aborted: 0x06090011 "
       "subindex does not exist\n"},
      {"read_only", 1,
       "gearshift: bus error: slave 0 (0x1001): SDO download 0x1018:01 aborted: 0x06010002 "
       "attempt to write a read only object\n"},
      {"injected", 1,
       "gearshift: bus error: slave 0 (0x1001): SDO upload 0x6000:02 aborted: 0x08000022 data "
       "cannot be transferred or stored to the application because of the present device "
       "state\n"},
      {"position", 2,
       "gearshift: error: POSITION: expected a slave position below 2 (the bus on ecm0 has 2 "
       "slaves), got 5\n"},
  };
  for (const auto& [name, status, err] : expected) {
    const Step failed = step(name);
    EXPECT_EQ(failed.status, status) << name;
    EXPECT_EQ(failed.err, err) << name;
    EXPECT_EQ(failed.out, "") << name;
  }
}

TEST_F(EthercatBusErrors, NoSlaveAnsweringExitsOne) {
  Bus bus;
  bus.injects = {"break-chain"};
  on_bus_steps({"scan ethercat scan ecm0", "cycle " + cycle_args(1000, 0.1),
                "sdo ethercat sdo read ecm0 0 0x1018:01"},
               bus);
  for (const char* name : {"scan", "cycle", "sdo"}) {
    const Step failed = step(name);
    EXPECT_EQ(failed.status, 1) << name;
    EXPECT_EQ(failed.err, "gearshift: bus error: no slave answered on ecm0\n") << name;
    EXPECT_EQ(failed.out, "") << name;
  }
}

TEST_F(EthercatBusErrors, AnSiiChecksumErrorNamesTheSlaveTheWordAndBothChecksums) {
  Bus bus;
  bus.injects = {"corrupt-sii:slave=1"};
  const CliResult run = on_bus("exec \"$GEARSHIFT\" ethercat scan ecm0 --json", bus);
  EXPECT_EQ(run.status, 1);
  EXPECT_EQ(run.err,
            "gearshift: bus error: slave 1 (0x1002): SII checksum 0x30 at word 0x0007 does not "
            "match the computed 0x9F\n");
  EXPECT_EQ(run.out, "");
}

TEST_F(EthercatBusErrors, ARefusedStateChangeNamesTheSlaveTheStepAndTheAlStatusCode) {
  Bus bus;
  bus.injects = {"refuse:slave=1,from=preop,to=safeop,code=0x001D"};
  const CliResult run = on_bus(cycle_command(1000, 0.2), bus);
  EXPECT_EQ(run.status, 1);
  EXPECT_EQ(error_lines(run.err),
            std::vector<std::string>{"gearshift: bus error: slave 1 (0x1002): PREOP -> SAFEOP "
                                     "refused: AL status 0x001D invalid output configuration"});
  EXPECT_EQ(run.out, "");
}

// ---- bus faults during the cycle ----

using EthercatBusFault = EthercatOverVeth;

constexpr double kFaultRunRateHz = 1000;
constexpr double kFaultRunDurationS = 2.0;  // the fault (at 0.5 s) ends the run well before

// A cycle run ended by a fault: status 1, the cause named in the JSON and in
// one line on stderr, the bus in OP before the fault and nothing re-enabled
// after it (the run stops, no slave is left in OP). Returns the report.
json expect_fault_ended_run(const CliResult& run, const std::string& cause,
                            const std::string& fault_start) {
  EXPECT_EQ(run.status, 1) << run.err;
  json report = parse_json(run.out);
  EXPECT_EQ(report["bring_up"].value("reached", ""), "OP") << "the fault came too early";
  EXPECT_EQ(report.value("fault_cause", ""), cause);
  const std::string fault = report.value("fault", "");
  EXPECT_TRUE(fault.starts_with(fault_start)) << fault;
  EXPECT_TRUE(ends_with_cycle_number(fault)) << fault;
  EXPECT_EQ(error_lines(run.err), std::vector<std::string>{"gearshift: bus fault: " + fault});
  const unsigned cycles = report.value("cycles", 1U << 30);
  EXPECT_LT(cycles, kFaultRunRateHz * kFaultRunDurationS);
  // The fault's cycle counts like `cycles` (the run stops a few cycles after it).
  const long long fault_cycle = number_after(fault, " (cycle ");
  EXPECT_GT(fault_cycle, 0) << fault;
  EXPECT_LE(fault_cycle, cycles) << fault;
  json& states = report["final_states"];
  EXPECT_EQ(states.size(), report.value("slaves", 0U)) << states.dump();
  for (const json& state : states) {
    EXPECT_NE(state.get<std::string>().rfind("OP", 0), 0U) << states.dump();
  }
  return report;
}

CliResult fault_run(const EthercatOverVeth& test, const std::string& inject) {
  Bus bus;
  bus.injects = {inject};
  return test.on_bus(cycle_command(kFaultRunRateHz, kFaultRunDurationS), bus);
}

// Runs the cycle in the background; once it cycles (its progress line), runs
// `then` in the namespace and waits for the cycle's end. The report's text
// is on stdout, the progress and the fault on stderr.
std::string cycle_then(const std::string& then) {
  return "\"$GEARSHIFT\" ethercat cycle ecm0 --rate 1000 --duration 2 " +
         std::string(kLooseLostFramesLimit) +
         " 2>\"$OUT/cycle.err\" & cycle=$!\n"
         "until grep -q 'cycling at' \"$OUT/cycle.err\"; do\n"
         "  kill -0 $cycle 2>/dev/null || break; sleep 0.01\n"
         "done\n"
         "sleep 0.1\n" +
         then +
         "\n"
         "wait $cycle; status=$?; cat \"$OUT/cycle.err\" >&2; exit $status";
}

// A text-mode cycle run ended by a fault: status 1, one error line on
// stderr (the last, after the bring-up's progress lines): `fault_line` and
// the cycle that latched it, the run ended before its 2 s of cycles (nothing brought the
// bus back) and the final states as given.
void expect_fault_ended_text_run(const CliResult& run, const std::string& fault_line,
                                 const std::string& final_states) {
  EXPECT_EQ(run.status, 1) << run.err;
  std::vector<std::string> errors;
  for (const std::string& line : error_lines(run.err)) {
    if (line.starts_with("gearshift: ")) {
      errors.push_back(line);
    }
  }
  ASSERT_EQ(errors.size(), 1U) << run.err;
  EXPECT_TRUE(errors[0].starts_with(fault_line + " (cycle ")) << errors[0];
  EXPECT_TRUE(ends_with_cycle_number(errors[0])) << errors[0];
  ASSERT_TRUE(run.out.starts_with("ecm0: ")) << run.out;
  const long long cycles = number_after(run.out, "ecm0: ");
  EXPECT_GT(cycles, 0);
  EXPECT_LT(cycles, 2000);
  EXPECT_NE(run.out.find("\n  final states: " + final_states + "\n"), std::string::npos) << run.out;
}

TEST_F(EthercatBusFault, TheLinkGoingDownLatchesLinkDownAndEndsTheRun) {
  // No slave can be reached: none is reported in OP, none is brought back.
  expect_fault_ended_text_run(on_bus(cycle_then("ip link set ecs0 down")),
                              "gearshift: bus fault: link_down: the link is down",
                              R"(["not answering","not answering"])");
}

TEST_F(EthercatBusFault, ASlaveThatStopsAnsweringIsNamedAndTheOthersAreLeftInSafeop) {
  json report = expect_fault_ended_run(fault_run(*this, "power-off:slave=1@0.5"), "slave_lost",
                                       "slave_lost: slave 1 (0x1002) does not answer");
  EXPECT_EQ(report["final_states"], json::array({"SAFEOP", "not answering"}));
}

TEST_F(EthercatBusFault, AWrongWorkingCounterLatchesWorkingCounterAndLeavesTheSlavesInSafeop) {
  json report =
      expect_fault_ended_run(fault_run(*this, "wkc:delta=1,command=lrw@0.5"), "working_counter",
                             "working_counter: process data working counter 7, expected 6");
  EXPECT_EQ(report["final_states"], json::array({"SAFEOP", "SAFEOP"}));
}

TEST_F(EthercatBusFault, AnExpiredSyncManagerWatchdogOnTheSlaveLatchesSmWatchdog) {
  json report = expect_fault_ended_run(
      fault_run(*this, "freeze-watchdog:slave=0@0.5"), "sm_watchdog",
      "sm_watchdog: slave 0 (0x1001) in SAFEOP+ERR 0x001B sync manager watchdog");
  // Slave 0 dropped on its own; slave 1 was taken to SAFEOP by the master.
  EXPECT_EQ(report["final_states"],
            json::array({"SAFEOP+ERR 0x001B sync manager watchdog", "SAFEOP"}));
}

TEST_F(EthercatBusFault, DcDriftBeyondTheBoundLatchesDcDrift) {
  json report = expect_fault_ended_run(fault_run(*this, "drift:slave=1,ppm=5000@0.5"), "dc_drift",
                                       "dc_drift: slave 1 (0x1002) system time difference ");
  // Latched above the default bound of 10 us.
  EXPECT_GT(std::llabs(number_after(report.value("fault", ""), "difference ")), 10'000);
  EXPECT_EQ(report["final_states"], json::array({"SAFEOP", "SAFEOP"}));
}

// The master process stalls (SIGSTOP) for 300 ms, three times the slaves'
// SyncManager watchdog: the slaves stop getting outputs and drop to
// SAFEOP+ERR 0x001B on their own, every one of them, while the master
// cannot run. Once it runs again, its first frame shows the error state and
// the next one's probe names the first slave with the watchdog code.
TEST_F(EthercatBusFault, AStalledMasterFindsEverySlaveDroppedToSafeopByItsOwnWatchdog) {
  expect_fault_ended_text_run(
      on_bus(cycle_then("kill -STOP $cycle; sleep 0.3; kill -CONT $cycle")),
      "gearshift: bus fault: sm_watchdog: slave 0 (0x1001) in SAFEOP+ERR 0x001B sync manager "
      "watchdog",
      R"(["SAFEOP+ERR 0x001B sync manager watchdog","SAFEOP+ERR 0x001B sync manager watchdog"])");
}

// ---- the capture of a whole bring-up ----

using EthercatCapture = EthercatOverVeth;

// tshark's fields of the frames of `pcap` that pass `filter`: one line per
// frame, the fields separated by tabs, several datagrams' values by commas.
std::vector<std::string> tshark_fields(const fs::path& pcap, const std::string& filter,
                                       const std::string& fields) {
  const ethercat::test_support::CommandResult result =
      ethercat::test_support::run_command("tshark -r '" + pcap.string() + "' -Y '" + filter +
                                          "' -T fields -E separator=/t " + fields + " 2>/dev/null");
  EXPECT_EQ(result.exit_status, 0) << filter;
  return lines_of(result.output);
}

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::istringstream in(text);
  for (std::string part; std::getline(in, part, separator);) {
    parts.push_back(part);
  }
  return parts;
}

// One captured frame as tshark decoded it.
struct CapturedFrame {
  bool from_master = false;              // else a reply: the slaves set bit 1 of the source address
  std::vector<std::string> commands;     // "0x0c", ...
  std::vector<std::string> sdo_indexes;  // "0x1c12", ...
  std::vector<std::string> al_control;   // the states requested, "0x0008", ...
};

std::vector<CapturedFrame> decode_capture(const fs::path& pcap) {
  std::vector<CapturedFrame> frames;
  for (const std::string& line : tshark_fields(pcap, "ecat",
                                               "-e eth.src -e ecat.cmd -e ecat_mailbox.coe.sdoidx "
                                               "-e ecat.reg.alctrl.ctrl")) {
    std::vector<std::string> fields = split(line, '\t');
    fields.resize(4);
    CapturedFrame frame;
    frame.from_master = fields[0] == "04:00:00:00:00:01";
    EXPECT_TRUE(frame.from_master || fields[0] == "06:00:00:00:00:01") << line;
    frame.commands = split(fields[1], ',');
    frame.sdo_indexes = split(fields[2], ',');
    frame.al_control = split(fields[3], ',');
    frames.push_back(frame);
  }
  return frames;
}

TEST_F(EthercatCapture, AWholeBringUpDecodesWithoutMalformedFramesAndHoldsEveryDatagramType) {
  if (!ethercat::test_support::on_path("tshark")) {
    FAIL() << "tshark not found: run scripts/install-deps.sh";
  }
  Bus bus;
  bus.capture = dir() / "bring-up.pcap";
  const CliResult run = on_bus(cycle_command(1000, 0.3), bus);
  ASSERT_EQ(run.status, 0) << run.err;
  json report = parse_json(run.out);
  ASSERT_EQ(report["cycles"], 300);

  // Zero malformed frames, no dissector error.
  EXPECT_EQ(tshark_fields(bus.capture, "_ws.malformed || _ws.expert.severity == error",
                          "-e frame.number"),
            std::vector<std::string>{});

  const std::vector<CapturedFrame> frames = decode_capture(bus.capture);
  std::set<std::string> commands;
  std::set<std::string> sdo_indexes;
  std::size_t requests = 0;
  std::size_t lrw_requests = 0;
  std::vector<std::string> requested;  // AL control requests, repeats merged
  for (const CapturedFrame& frame : frames) {
    commands.insert(frame.commands.begin(), frame.commands.end());
    sdo_indexes.insert(frame.sdo_indexes.begin(), frame.sdo_indexes.end());
    if (!frame.from_master) {
      continue;
    }
    ++requests;
    if (std::find(frame.commands.begin(), frame.commands.end(), "0x0c") != frame.commands.end()) {
      ++lrw_requests;
    }
    for (const std::string& state : frame.al_control) {
      if (requested.empty() || requested.back() != state) {
        requested.push_back(state);
      }
    }
  }

  // Every datagram type of the bring-up and the cycle.
  for (const char* command : {"0x01" /*APRD*/, "0x02" /*APWR*/, "0x04" /*FPRD*/, "0x05" /*FPWR*/,
                              "0x07" /*BRD*/, "0x08" /*BWR*/, "0x0c" /*LRW*/, "0x0e" /*FRMW*/}) {
    EXPECT_EQ(commands.count(command), 1U) << "no datagram of command " << command;
  }
  // The PDO assignment, read by CoE SDO and decoded as such.
  EXPECT_EQ(sdo_indexes.count("0x1c12"), 1U);
  EXPECT_EQ(sdo_indexes.count("0x1c13"), 1U);
  // Every request has its reply, and every cycle's LRW is there.
  EXPECT_EQ(requests * 2, frames.size());
  EXPECT_GE(lrw_requests, 300U);
  // The AL control requests in order: the bring-up INIT -> PREOP -> SAFEOP
  // -> OP and the shutdown back to INIT, whose last frames only a complete
  // capture holds.
  EXPECT_EQ(requested, (std::vector<std::string>{"0x0001", "0x0002", "0x0004", "0x0008", "0x0004",
                                                 "0x0002", "0x0001"}));
}

}  // namespace gearshift::app::ethercat_cli_test
