// Sub-commands of the gearshift CLI. Each registers its options on the parent
// app and returns the action to run after a successful parse.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "gearshift/calibration/calibration.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/core/value_range.hpp"

namespace gearshift::app {

using Action = std::function<int()>;

// Set by SIGINT/SIGTERM; long-running commands poll it.
extern std::atomic<bool> g_stop_requested;

// This process's command line, quoted for a POSIX shell where a word needs
// it: what a telemetry log's provenance says made it.
const std::string& command_line();

void add_simulate_command(CLI::App& parent, Action& action);
void add_device_command(CLI::App& parent, Action& action);
void add_gearbox_command(CLI::App& parent, Action& action);
void add_stability_command(CLI::App& parent, Action& action);
void add_record_command(CLI::App& parent, Action& action);
void add_fit_command(CLI::App& parent, Action& action);
void add_extract_command(CLI::App& parent, Action& action);
void add_validate_command(CLI::App& parent, Action& action);
void add_latency_command(CLI::App& parent, Action& action);
void add_serve_command(CLI::App& parent, Action& action);
void add_report_command(CLI::App& parent, Action& action);
void add_ethercat_command(CLI::App& parent, Action& action);
void add_rig_command(CLI::App& parent, Action& action);
void add_run_command(CLI::App& parent, Action& action);
void add_calibrate_command(CLI::App& parent, Action& action);

// Runs a command's work on a bus: what the bus answered (ethercat::master::
// Error, a corrupt SII) is one line "gearshift: bus error: ..." and exit
// status 1; a transport that cannot open (no such interface, no
// CAP_NET_RAW) is a usage error, status 2.
int run_on_bus(const std::function<int()>& body);

// Accepts a non-negative decimal integer (seeds): CLI11's own unsigned parse
// would take "-1" or "0x10".
inline CLI::Validator non_negative_integer() {
  return CLI::Validator(
      [](std::string& text) {
        return text.find_first_not_of("0123456789") == std::string::npos && !text.empty()
                   ? std::string()
                   : "expected a non-negative integer, got '" + text + "'";
      },
      // No name of its own: CLI11 would print the type twice, "UINT:UINT".
      "");
}

// An integer option limited to [low, high]: CLI11's Range without a name of
// its own (it would print the type twice, "INT:INT in [0 - 20]"), and the
// range in the option's type instead, "INT in [0, 20]".
template <typename T>
CLI::Validator integer_range(T low, T high) {
  return CLI::Range(low, high).description("");
}
template <typename T>
std::string integer_range_name(T low, T high) {
  return fmt::format("INT in [{}, {}]", low, high);
}

// A numeric option's value inside its plausible range, else the one line
// "--option: expected a number in [LO, HI] UNIT, got VALUE" (exit status 2).
inline double require_in_range(const char* option, double value, const ValueRange& range) {
  if (!range.contains(value)) {
    throw InputError(option, out_of_range(range, value));
  }
  return value;
}

// --force on every command that writes files: an output that exists is
// replaced only with it (io/command_files.hpp; an input, never).
inline CLI::Option* add_force_flag(CLI::App* cmd, bool& force) {
  return cmd->add_flag("--force", force,
                       "Replace output files that exist (never one of this command's inputs)");
}

// Where a session's fault dump goes, from --fault-dump as given: 'none' is
// none, a path is that path, nothing is LOG.fault.csv with a --log, else
// gearshift-fault.csv.
inline std::string fault_dump_path(const std::string& given, const std::string& log_path) {
  if (given == "none") {
    return {};
  }
  if (!given.empty()) {
    return given;
  }
  return log_path.empty() ? std::string("gearshift-fault.csv") : log_path + ".fault.csv";
}

// --calibration FILE on the commands that run a session (simulate, run,
// serve): the device's calibration (docs/calibration.md).
inline CLI::Option* add_calibration_option(CLI::App* cmd, std::string& path) {
  return cmd->add_option("--calibration", path,
                         "A calibration file of this device (gearshift calibrate): the rendering "
                         "uses its torque coefficient, gravity, damping, friction and ripple map");
}
// The calibration at `path` (empty: none); InputError naming the file.
std::shared_ptr<const calibration::Calibration> load_calibration_option(const std::string& path);

// Exit statuses shared by all commands.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFault = 1;          // a latched fault, or a failed session check
inline constexpr int kExitBadInput = 2;       // bad arguments or input files, an output refused
inline constexpr int kExitInterrupted = 130;  // stopped by SIGINT or SIGTERM

}  // namespace gearshift::app
