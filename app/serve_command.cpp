// gearshift serve: the control loop on the wall clock until it is stopped,
// with the live dashboard on 127.0.0.1 (docs/dashboard.md).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "control/realtime.hpp"
#include "control/timing_stats.hpp"
#include "core/input_error.hpp"
#include "io/device_preset.hpp"
#include "io/gearbox_loader.hpp"
#include "serve/dashboard_server.hpp"
#include "serve/host_policy.hpp"
#include "session/live_session.hpp"
#include "session/simulation_session.hpp"
#include "sim/hand.hpp"

namespace gearshift::app {
namespace {

constexpr auto kStopPollInterval = std::chrono::milliseconds(50);
constexpr std::size_t kMaxTokenBytes = 256;

struct ServeArgs {
  session::LiveOptions options;
  serve::DashboardServerOptions server;
  double duration_s{0.0};
  bool no_realtime{false};
  std::string summary_json;  // empty: none
};

// The run's figures for scripts (scripts/bench-dashboard.sh), written whole
// (FILE.partial, then renamed).
void write_summary_json(const std::string& path, session::LiveSession& live,
                        const session::LiveFrame& last) {
  const control::CycleTimingSummary timing = live.timing_summary();
  const control::RealtimeReport realtime = live.realtime_report();
  const nlohmann::json summary = {
      {"ticks", live.ticks()},
      {"time_s", last.time_s},
      {"overruns", timing.overruns},
      {"missed_deadlines", timing.missed_deadlines},
      {"fault", last.fault != nullptr ? last.fault : "none"},
      {"realtime_description", realtime.requested ? control::describe(realtime)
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

int run_serve(ServeArgs& args, bool duration_given, bool token_given) {
  if (duration_given && !(std::isfinite(args.duration_s) && args.duration_s > 0.0)) {
    throw InputError("--duration",
                     fmt::format("expected a positive number of seconds, got {}", args.duration_s));
  }
  if (token_given) {
    check_token(args.server.token);
  }
  if (args.options.max_consecutive_overruns < 0) {
    throw InputError("--overrun-limit", "expected 0 (never) or a positive number of overruns");
  }
  if (!args.summary_json.empty()) {
    check_writable(args.summary_json);
  }
  // LiveSession checks the rest (--device, --gearbox, --method, --grip,
  // --priority, --cpu), each as an InputError naming its option.
  args.options.realtime = !args.no_realtime;
  args.options.test_hooks = args.server.test_hooks;

  session::LiveSession live(args.options);
  // With --cpu the control thread gets that CPU to itself: this thread, and
  // the pump and HTTP threads it starts, stay on the others.
  if (args.options.realtime && args.options.realtime_cpu >= 0 &&
      !control::keep_current_thread_off_cpu(args.options.realtime_cpu)) {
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
    const control::RealtimeReport report = live.realtime_report();
    if (realtime_reported || !report.requested) {
      return;
    }
    for (const std::string& message : report.messages) {
      std::fprintf(stderr, "gearshift: warning: %s\n", message.c_str());
    }
    realtime_reported = true;
  };
  while (!g_stop_requested.load()) {
    report_realtime();
    if (duration_given && std::chrono::steady_clock::now() - started >= duration) {
      break;
    }
    std::this_thread::sleep_for(kStopPollInterval);
  }

  server.stop();
  live.stop();
  report_realtime();
  const control::CycleTimingSummary timing = live.timing_summary();
  const session::LiveFrame last = live.latest();
  std::printf(
      "serve: stopped after %llu ticks (%.1f s), wake-up latency p99 %.0f us max %.0f us, "
      "overruns %llu, missed deadlines %llu, fault: %s\n",
      static_cast<unsigned long long>(live.ticks()), last.time_s, timing.wakeup_latency.p99_us,
      timing.wakeup_latency.max_us, static_cast<unsigned long long>(timing.overruns),
      static_cast<unsigned long long>(timing.missed_deadlines),
      last.fault != nullptr ? last.fault : "none");
  std::fflush(stdout);
  if (!args.summary_json.empty()) {
    write_summary_json(args.summary_json, live, last);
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
                      ") or a preset TOML file")
      ->default_str(std::string(io::kDefaultDevicePreset));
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
      ->check(CLI::Range(0, 65535))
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
  cmd->add_option("--summary-json", args->summary_json,
                  "Write the run's cycle timing and counts as JSON to this file at the end");

  cmd->callback([cmd, args, &action]() {
    const bool duration_given = cmd->count("--duration") > 0;
    const bool token_given = cmd->count("--token") > 0;
    action = [args, duration_given, token_given]() {
      return run_serve(*args, duration_given, token_given);
    };
  });
}

}  // namespace gearshift::app
