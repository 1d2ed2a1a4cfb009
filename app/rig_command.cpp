// gearshift rig: the simulated rig on a network interface. Two simulated
// AKD drives on EtherCAT whose motors are the axes of the simulated lever,
// with the simulated operator's hand on the knob, answer the master on the
// other end of the wire as the real rig would (docs/rig.md). Serves until
// Ctrl-C, SIGTERM or --duration, then prints what happened. Exit statuses:
// 0 served and stopped; 2 bad arguments, an unknown interface or a missing
// capability.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gearshift/ethercat/raw_socket_transport.hpp"
#include "gearshift/ethercat/transport.hpp"
#include "gearshift/ethercat_sim/wire_runner.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/realtime/realtime_thread.hpp"
#include "gearshift/rig/rig_fault.hpp"
#include "gearshift/rig/rig_session.hpp"
#include "gearshift/sim/hand.hpp"

namespace gearshift::app {
namespace {

namespace ec = gearshift::ethercat;

// Plausible: a rig serves for at most a day at a time.
constexpr ValueRange kDurationRange{0.0, 86'400.0, "s", true};
// How often the serving command looks at the clock and the stop signal.
constexpr auto kWatchInterval = std::chrono::milliseconds(10);

struct RigArgs {
  std::string interface_name;
  rig::RigOptions options;
  double duration_s{0.0};
  bool has_duration{false};
  bool json{false};
  int priority{80};
  bool no_realtime{false};
};

int run_rig(const RigArgs& args) {
  if (args.has_duration) {
    require_in_range("--duration", args.duration_s, kDurationRange);
  }
  realtime::RealtimeSettings realtime;
  realtime.enabled = !args.no_realtime;
  realtime.priority = args.priority;
  realtime::validate(realtime);
  rig::RigSession session(args.options);  // every option checked before the wire is opened

  std::unique_ptr<ec::RawSocketTransport> transport;
  try {
    transport = std::make_unique<ec::RawSocketTransport>(args.interface_name,
                                                         ec::RawSocketTransport::Role::slaves);
  } catch (const ec::TransportError& e) {
    std::fprintf(stderr, "gearshift: error: %s\n", e.what());
    return kExitBadInput;
  }
  ec::sim::WireRunner runner(*transport, session.rig());
  std::atomic<bool> stop_serving{false};
  ec::sim::WireRunnerCounts counts{};
  // The rig answers from its own thread, SCHED_FIFO with locked memory when
  // the process may (real drives answer in hardware); this thread watches
  // the clock and the stop signal meanwhile.
  realtime::run_on_realtime_thread(
      realtime, [&] { counts = runner.run(stop_serving); },
      [&](const realtime::RealtimeReport& report) {
        for (const std::string& message : report.messages) {
          std::fprintf(stderr, "gearshift: warning: %s\n", message.c_str());
        }
        std::fprintf(stderr,
                     "serving the simulated rig on %s: 2 AKD drives (selection, engagement), "
                     "device %s, %s grip%s (Ctrl-C stops)\n",
                     args.interface_name.c_str(), session.device_name().c_str(),
                     args.options.grip.c_str(),
                     session.gearbox_name().empty()
                         ? ""
                         : fmt::format(", gearbox {}", session.gearbox_name()).c_str());
        for (const rig::FaultRecord& record : session.rig().faults()) {
          std::fprintf(stderr, "  fault: %s\n", rig::describe(record.fault).c_str());
        }
        const auto start = std::chrono::steady_clock::now();
        const auto limit = std::chrono::duration<double>(args.duration_s);
        while (!g_stop_requested.load(std::memory_order_relaxed) &&
               (!args.has_duration || std::chrono::steady_clock::now() - start < limit)) {
          std::this_thread::sleep_for(kWatchInterval);
        }
        stop_serving.store(true, std::memory_order_relaxed);
      });
  const rig::RigSummary summary = rig::summarize(session, args.interface_name, counts);
  if (args.json) {
    std::printf("%s\n", rig::to_json(summary).dump(2).c_str());
  } else {
    std::fputs(rig::format_summary(summary).c_str(), stdout);
  }
  return kExitOk;
}

}  // namespace

void add_rig_command(CLI::App& parent, Action& action) {
  auto args = std::make_shared<RigArgs>();
  CLI::App* cmd = parent.add_subcommand(
      "rig",
      "Serve the simulated rig on a network interface: two simulated AKD drives on EtherCAT "
      "driving the simulated lever, with the simulated operator at the knob (docs/rig.md)");
  cmd->add_option("IFNAME", args->interface_name,
                  "Network interface the master's bus is on (e.g. ecs0, one end of a veth pair)")
      ->required();
  cmd->add_option("--device", args->options.device,
                  "Device preset name (" +
                      fmt::format("{}", fmt::join(io::embedded_preset_names(), ", ")) +
                      ") or a preset TOML file")
      ->default_str(std::string(io::kDefaultDevicePreset));
  std::string grips;
  for (const sim::GripPreset& g : sim::grip_presets()) {
    grips += (grips.empty() ? "" : ", ") + g.name;
  }
  cmd->add_option("--grip", args->options.grip, "Operator grip preset: " + grips)
      ->default_str(args->options.grip);
  cmd->add_option("--maneuver", args->options.maneuver,
                  "Maneuver steps, as for simulate (docs/maneuvers.md); repeatable. Default: "
                  "simulate's for the same --gearbox");
  cmd->add_option("--gearbox", args->options.gearbox,
                  "The gearbox the operator knows (" +
                      fmt::format("{}", fmt::join(io::embedded_gearbox_names(), ", ")) +
                      " or a TOML file): its gear names for --maneuver and its forces to "
                      "anticipate. Default: the generic H, no anticipation");
  cmd->add_option("--seed", args->options.seed, "Seed for the lever's sensor noise")
      ->check(non_negative_integer())
      ->default_str("1");
  cmd->add_option(
      "--fault", args->options.faults,
      std::string("Inject a fault (repeatable): ") + std::string(rig::rig_fault_help()));
  // Paced by default, as `simulate`'s operator (SimulationOptions::wait_for_knob).
  args->options.wait_for_knob = true;
  cmd->add_flag("--wait-for-knob,!--no-wait-for-knob", args->options.wait_for_knob,
                "The hand's plan pauses while the knob lags it by more than a few mm "
                "(default; --no-wait-for-knob: the plan runs on its own clock)")
      ->default_str("true");
  cmd->add_option("--duration", args->duration_s, "Serve this many seconds, then stop");
  cmd->add_option("--priority", args->priority, "SCHED_FIFO priority of the serving thread")
      ->check(integer_range(1, 99))
      ->type_name(integer_range_name(1, 99))
      ->capture_default_str();
  cmd->add_flag("--no-realtime", args->no_realtime,
                "Serve with normal scheduling and unlocked memory");
  cmd->add_flag("--json", args->json, "Print one JSON object on stdout instead of the summary");
  cmd->callback([cmd, args, &action] {
    args->has_duration = cmd->count("--duration") > 0;
    action = [args] { return run_rig(*args); };
  });
}

}  // namespace gearshift::app
