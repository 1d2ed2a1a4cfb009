// gearshift serve: the control loop on the wall clock until it is stopped,
// with the live dashboard on 127.0.0.1 (docs/dashboard.md).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <future>
#include <memory>
#include <string>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gearshift/control/stop_signal.hpp"
#include "gearshift/control/timing_stats.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/io/command_files.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/realtime/realtime_thread.hpp"
#include "gearshift/serve/dashboard_server.hpp"
#include "gearshift/serve/host_policy.hpp"
#include "gearshift/session/device_session.hpp"
#include "gearshift/session/live_session.hpp"
#include "gearshift/session/simulation_session.hpp"
#include "gearshift/sim/hand.hpp"

namespace gearshift::app {
namespace {

constexpr auto kStopPollInterval = std::chrono::milliseconds(50);
constexpr std::size_t kMaxTokenBytes = 256;
// Once the control loop has stopped, the dashboard server gets this long to
// close its connections; past it the process exits without waiting for it.
constexpr auto kServerStopLimit = std::chrono::seconds(2);
constexpr const char* kDefaultFaultDump = "gearshift-fault.csv";

struct ServeArgs {
  session::LiveOptions options;
  serve::DashboardServerOptions server;
  double duration_s{0.0};
  double rate_hz{0.0};
  bool no_realtime{false};
  std::string summary_json;                   // empty: none
  std::string fault_dump{kDefaultFaultDump};  // "none": no dumps
  std::string log;                            // serve --log: the whole session; empty: none
  bool force{false};
};

// The stop that ended the run: which signal, and how long after it the
// control thread wrote zero torque (both from CLOCK_MONOTONIC).
struct StopFigures {
  int signal_number{0};  // 0: not a signal (--duration)
  double signal_to_zero_torque_s{0.0};
};

StopFigures stop_figures(const session::LiveSession& live) {
  StopFigures figures;
  figures.signal_number = control::stop_signal_number();
  const std::int64_t signal_ns = control::stop_signal_time_ns();
  const std::int64_t zero_ns = live.stopped_at_ns();
  if (figures.signal_number != 0 && signal_ns > 0 && zero_ns > 0) {
    figures.signal_to_zero_torque_s = static_cast<double>(zero_ns - signal_ns) * 1e-9;
  }
  return figures;
}

// The run's figures for scripts (scripts/bench-dashboard.sh), written whole
// (FILE.partial, then renamed).
void write_summary_json(const std::string& path, session::LiveSession& live,
                        const session::LiveFrame& last, const StopFigures& stop) {
  const control::CycleTimingSummary timing = live.timing_summary();
  const realtime::RealtimeReport realtime = live.realtime_report();
  nlohmann::json dumps = nlohmann::json::array();
  for (const session::FaultDumpRecord& dump : live.fault_dumps()) {
    dumps.push_back(
        {{"path", dump.path},
         {"fault", control::to_string(dump.cause)},
         {"error", dump.error.empty() ? nlohmann::json(nullptr) : nlohmann::json(dump.error)}});
  }
  const nlohmann::json summary = {
      {"ticks", live.ticks()},
      {"time_s", last.time_s},
      {"overruns", timing.overruns},
      {"missed_deadlines", timing.missed_deadlines},
      {"stalls", timing.stalls},
      {"first_stall_detected_monotonic_ns", timing.first_stall_detected_ns},
      {"fault", last.fault != nullptr ? last.fault : "none"},
      {"fault_dumps", dumps},
      {"stop",
       {{"signal", stop.signal_number != 0
                       ? nlohmann::json(control::stop_signal_name(stop.signal_number))
                       : nlohmann::json(nullptr)},
        {"signal_to_zero_torque_s", stop.signal_number != 0
                                        ? nlohmann::json(stop.signal_to_zero_torque_s)
                                        : nlohmann::json(nullptr)}}},
      {"realtime_description", realtime.requested ? realtime::describe(realtime)
                                                  : std::string("ordinary thread (--no-realtime)")},
      {"realtime", session::to_json(realtime)},
      {"timing", session::to_json(timing)}};
  const std::string partial = path + ".partial";
  {
    std::ofstream out(partial, std::ios::trunc);
    out << summary.dump(2) << '\n';
    if (!out.flush()) {
      std::remove(partial.c_str());
      throw InputError("--summary-json", "could not write '" + path + "'");
    }
  }
  if (std::rename(partial.c_str(), path.c_str()) != 0) {
    std::remove(partial.c_str());
    throw InputError("--summary-json", "could not write '" + path + "'");
  }
}

// Before anything runs: the summary's folder must take a file.
void check_writable(const std::string& path) {
  const std::string probe = path + ".partial";
  std::ofstream out(probe, std::ios::trunc);
  if (!out) {
    throw InputError("--summary-json", "cannot write '" + path + "'");
  }
  out.close();
  std::remove(probe.c_str());
}

// The token travels in a URL and an HTTP header: URL-safe characters only.
void check_token(const std::string& token) {
  const bool url_safe = std::all_of(token.begin(), token.end(), [](char c) {
    return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '-' ||
           c == '_' || c == '.' || c == '~';
  });
  if (token.empty() || token.size() > kMaxTokenBytes || !url_safe) {
    throw InputError(
        "--token", fmt::format("expected 1..{} characters of A-Z a-z 0-9 - _ . ~", kMaxTokenBytes));
  }
}

std::string url_host(const std::string& address) {
  return address.find(':') != std::string::npos ? "[" + address + "]" : address;
}

// Stops the server on a thread of its own and waits at most `limit` for it.
// False: it is still stopping (its thread is left running, detached).
bool stop_within(serve::DashboardServer& server, std::chrono::milliseconds limit) {
  auto done = std::make_shared<std::promise<void>>();
  std::future<void> stopped = done->get_future();
  std::thread([&server, done] {
    server.stop();
    done->set_value();
  }).detach();
  return stopped.wait_for(limit) == std::future_status::ready;
}

int run_serve(ServeArgs& args, bool duration_given, bool token_given) {
  // At most a day on the wall clock; without --duration it runs until Ctrl-C.
  constexpr ValueRange kServeDuration = positive_up_to(86400.0, "s");
  if (duration_given) {
    require_in_range("--duration", args.duration_s, kServeDuration);
  }
  if (token_given) {
    check_token(args.server.token);
  }
  if (args.options.max_consecutive_overruns < 0) {
    throw InputError("--overrun-limit", "expected 0 (never) or a positive number of overruns");
  }
  const std::string fault_dump = args.fault_dump == "none" ? std::string() : args.fault_dump;
  io::CommandFiles files;
  if (!session::ethercat_interface(args.options.device)) {
    files.named_input(args.options.device);
  } else if (!args.options.preset.empty()) {
    files.named_input(args.options.preset);
  }
  files.named_input(args.options.gearbox);
  if (!args.options.calibration_path.empty()) {
    files.input(args.options.calibration_path);
  }
  files.output_file(args.summary_json, "--summary-json");
  // The first fault's dump; later ones are numbered and never replace a
  // file that exists unless --force (LiveOptions::replace_fault_dumps).
  files.output_file(fault_dump, "--fault-dump");
  files.output_file(args.log, "--log");
  files.check(args.force);
  if (!args.summary_json.empty()) {
    check_writable(args.summary_json);
  }
  // LiveSession checks the rest (--device, --gearbox, --method, --grip,
  // --priority, --cpu), each as an InputError naming its option.
  args.options.realtime = !args.no_realtime;
  args.options.test_hooks = args.server.test_hooks;
  // The control thread watches the signal flag itself: a stop reaches the
  // motors within a cycle, whatever the other threads are doing.
  args.options.stop_signal = &g_stop_requested;
  args.options.fault_dump_path = fault_dump;
  args.options.replace_fault_dumps = args.force;
  args.options.fault_dump_origin = "serve";
  args.options.command_line = command_line();
  args.options.calibration = load_calibration_option(args.options.calibration_path);

  session::LiveSession live(args.options);
  if (!args.log.empty()) {
    // From the first cycle to the last (the stop's zero torque).
    const session::CommandResult recording = live.record_to(args.log);
    if (!recording.ok) {
      throw InputError("--log", recording.error);
    }
  }
  // With --cpu the control thread gets that CPU to itself: this thread, and
  // the pump and HTTP threads it starts, stay on the others.
  if (args.options.realtime && args.options.realtime_cpu >= 0 &&
      !realtime::keep_current_thread_off_cpu(args.options.realtime_cpu)) {
    std::fprintf(stderr,
                 "gearshift: warning: could not keep the other threads off CPU %d (no other CPU "
                 "allowed?); they may share it with the control thread\n",
                 args.options.realtime_cpu);
  }
  live.start();
  serve::DashboardServer server(live, args.server);
  server.start();
  std::printf("serve: http://%s:%d/?token=%s (Ctrl-C stops)\n",
              url_host(args.server.bind_address).c_str(), server.port(), server.token().c_str());
  std::fflush(stdout);

  const auto started = std::chrono::steady_clock::now();
  const auto duration = std::chrono::duration<double>(args.duration_s);
  // What the control thread could not get of its real-time settings is said
  // once it has tried, on stderr (stdout carries the address line only).
  bool realtime_reported = !args.options.realtime;
  const auto report_realtime = [&live, &realtime_reported] {
    const realtime::RealtimeReport report = live.realtime_report();
    if (realtime_reported || !report.requested) {
      return;
    }
    for (const std::string& message : report.messages) {
      std::fprintf(stderr, "gearshift: warning: %s\n", message.c_str());
    }
    realtime_reported = true;
  };
  std::size_t dumps_reported = 0;
  const auto report_dumps = [&live, &dumps_reported] {
    const std::vector<session::FaultDumpRecord> dumps = live.fault_dumps();
    for (; dumps_reported < dumps.size(); ++dumps_reported) {
      const session::FaultDumpRecord& dump = dumps[dumps_reported];
      if (dump.error.empty()) {
        std::fprintf(stderr, "serve: fault %s latched: the last cycles are in %s\n",
                     control::to_string(dump.cause), dump.path.c_str());
      } else {
        std::fprintf(stderr, "gearshift: warning: fault %s latched, but its dump failed: %s\n",
                     control::to_string(dump.cause), dump.error.c_str());
      }
    }
  };
  while (!g_stop_requested.load()) {
    report_realtime();
    report_dumps();
    if (duration_given && std::chrono::steady_clock::now() - started >= duration) {
      break;
    }
    std::this_thread::sleep_for(kStopPollInterval);
  }

  // The motors first: on a signal the control thread has already written
  // zero torque by itself; stop() makes sure of it (--duration) and joins
  // it. Only then the dashboard, with a bound on the time it may take.
  live.stop();
  const bool server_stopped = stop_within(server, kServerStopLimit);
  report_realtime();
  report_dumps();
  const control::CycleTimingSummary timing = live.timing_summary();
  const session::LiveFrame last = live.latest();
  const StopFigures stop = stop_figures(live);
  std::string stop_text;
  if (stop.signal_number != 0) {
    stop_text = fmt::format(", zero torque {:.3f} ms after {}", stop.signal_to_zero_torque_s * 1e3,
                            control::stop_signal_name(stop.signal_number));
  }
  std::printf(
      "serve: stopped after %llu ticks (%.1f s)%s, wake-up latency p99 %.0f us max %.0f us, "
      "overruns %llu, missed deadlines %llu, fault: %s\n",
      static_cast<unsigned long long>(live.ticks()), last.time_s, stop_text.c_str(),
      timing.wakeup_latency.p99_us, timing.wakeup_latency.max_us,
      static_cast<unsigned long long>(timing.overruns),
      static_cast<unsigned long long>(timing.missed_deadlines),
      last.fault != nullptr ? last.fault : "none");
  std::fflush(stdout);
  const session::RecordingStatus recording = live.recording();
  if (!recording.path.empty()) {
    // The session's stop ended the last recording (--log, or the dashboard's).
    if (recording.error.empty()) {
      std::printf("serve: recorded %llu cycles to %s%s\n",
                  static_cast<unsigned long long>(recording.rows), recording.path.c_str(),
                  recording.dropped > 0
                      ? fmt::format(" ({} samples could not be kept)", recording.dropped).c_str()
                      : "");
    } else {
      std::fprintf(stderr, "gearshift: warning: %s\n", recording.error.c_str());
    }
    std::fflush(stdout);
  }
  if (!args.summary_json.empty()) {
    write_summary_json(args.summary_json, live, last, stop);
  }
  if (!server_stopped) {
    std::fprintf(stderr,
                 "gearshift: warning: the dashboard server did not close its connections within "
                 "%lld s after the control loop stopped; exiting without it\n",
                 static_cast<long long>(kServerStopLimit.count()));
    std::fflush(stderr);
    // Its threads still hold the server: leave without running destructors.
    std::_Exit(kExitOk);
  }
  return kExitOk;
}

}  // namespace

void add_serve_command(CLI::App& parent, Action& action) {
  auto args = std::make_shared<ServeArgs>();
  args->server.port = 8765;
  CLI::App* cmd = parent.add_subcommand(
      "serve",
      "Run the control loop on the wall clock until stopped, with a live dashboard in the "
      "browser (docs/dashboard.md).");
  cmd->add_option("--device", args->options.device,
                  "Device preset name (" +
                      fmt::format("{}", fmt::join(io::embedded_preset_names(), ", ")) +
                      ") or a preset TOML file: the built-in simulated lever; or "
                      "ethercat:IFNAME: drives on a bus with --preset (docs/hardware.md)")
      ->default_str(std::string(io::kDefaultDevicePreset));
  add_calibration_option(cmd, args->options.calibration_path);
  cmd->add_option("--preset", args->options.preset,
                  "With --device ethercat:IFNAME: the lever's preset (geometry, transmission, "
                  "limits); default thesis-akd");
  cmd->add_option("--gearbox", args->options.gearbox,
                  "Gearbox profile (" +
                      fmt::format("{}", fmt::join(io::embedded_gearbox_names(), ", ")) +
                      " or a TOML file)")
      ->default_str(args->options.gearbox);
  cmd->add_option("--method", args->options.stability,
                  "Stability method on both knob axes (NAME[:key=value,...], docs/stability.md)")
      ->default_str(args->options.stability);
  std::string grips;
  for (const sim::GripPreset& g : sim::grip_presets()) {
    grips += (grips.empty() ? "" : ", ") + g.name;
  }
  cmd->add_option("--grip", args->options.grip, "The simulated operator's grip: " + grips)
      ->default_str(args->options.grip);
  cmd->add_option("--port", args->server.port, "TCP port of the dashboard; 0 takes a free one")
      ->check(integer_range(0, 65535))
      ->type_name(integer_range_name(0, 65535))
      ->default_str("8765");
  cmd->add_option("--bind", args->server.bind_address,
                  "Address to listen on (only this machine unless another is asked for)")
      ->default_str(args->server.bind_address);
  cmd->add_option("--allow-host", args->server.allowed_hosts,
                  "Also answer requests for this host name (NAME or NAME:PORT; repeatable), "
                  "e.g. the name of this machine or a tunnel's local end; by default only the "
                  "bound address and, on loopback, localhost")
      ->check(CLI::Validator(
          [](std::string& name) {
            try {
              serve::check_allowed_host(name);
              return std::string();
            } catch (const InputError& e) {
              return std::string(e.what()).substr(e.where().size() + 2);
            }
          },
          "HOST[:PORT]"));
  cmd->add_option("--gearbox-dir", args->options.gearbox_dir,
                  "Directory whose .toml files the dashboard may switch to by file name "
                  "(default: the shipped gearboxes only)");
  cmd->add_option("--token", args->server.token,
                  "Token every write must carry (default: 128 random bits, new at every start)");
  cmd->add_option("--duration", args->duration_s,
                  "Stop after this many seconds (default: until Ctrl-C or SIGTERM)");
  cmd->add_option("--rate", args->rate_hz,
                  "Control rate in Hz, a cycle time the device supports (default: the preset's; "
                  "on drives on a bus, also the bus cycle)");
  cmd->add_flag("--test-hooks", args->server.test_hooks,
                "Enable POST /api/test/fault (fault injection for the browser tests)");
  cmd->add_option("--seed", args->options.seed, "Seed for sensor noise")
      ->check(non_negative_integer())
      ->default_str("1");
  CLI::Option* no_realtime =
      cmd->add_flag("--no-realtime", args->no_realtime,
                    "Run the control loop on an ordinary thread (no SCHED_FIFO, no mlockall)");
  cmd->add_option("--priority", args->options.realtime_priority,
                  "SCHED_FIFO priority of the real-time control thread, 1..99")
      ->default_str("80")
      ->excludes(no_realtime);
  cmd->add_option("--cpu", args->options.realtime_cpu,
                  "Pin the real-time control thread to this CPU and keep every other thread of "
                  "the process off it (default: any CPU)")
      ->excludes(no_realtime);

  cmd->add_option("--overrun-limit", args->options.max_consecutive_overruns,
                  "Overruns in a row that latch overrun_burst; 0: never (tests on a loaded "
                  "machine without real-time scheduling)")
      ->default_str("5");
  cmd->add_option("--communication-timeout", args->options.communication_timeout_s,
                  "With --device ethercat:IFNAME: no fresh reading from the drives for longer "
                  "than this many seconds latches device_timeout")
      ->default_str("0.01");
  cmd->add_option("--stall-limit", args->options.stall_limit_s,
                  "A command held longer than this many seconds latches control_stall; 0: never "
                  "(tests on a loaded machine without real-time scheduling; docs/safety.md)")
      ->default_str("0.01");
  cmd->add_option("--summary-json", args->summary_json,
                  "Write the run's cycle timing and counts as JSON to this file at the end");
  cmd->add_option("--log", args->log,
                  "Record every control cycle of the session to this telemetry CSV, from start to "
                  "stop (docs/telemetry.md); complete once serve has stopped");
  cmd->add_option("--record-dir", args->options.record_dir,
                  "Directory the dashboard's Record button writes its recordings to "
                  "(gearshift-session-DATE-TIME.csv, never replacing a file; default: the "
                  "current directory)");
  cmd->add_option("--fault-dump", args->fault_dump,
                  "Where the last 512 cycles go when a fault latches (later faults: FILE-2.csv, "
                  "FILE-3.csv, ...); 'none' for none")
      ->default_str(kDefaultFaultDump);
  add_force_flag(cmd, args->force);

  cmd->callback([cmd, args, &action]() {
    const bool duration_given = cmd->count("--duration") > 0;
    const bool token_given = cmd->count("--token") > 0;
    if (cmd->count("--rate") > 0) {
      args->options.rate_hz = args->rate_hz;
    }
    action = [args, duration_given, token_given]() {
      return run_on_bus([&] { return run_serve(*args, duration_given, token_given); });
    };
  });
}

}  // namespace gearshift::app
