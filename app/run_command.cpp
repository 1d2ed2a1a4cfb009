// gearshift run: a haptic session on a device behind a fieldbus (the
// EtherCAT drives of a real rig, or a simulated rig on the other end of a
// network interface), with a person at the knob.
#include <cstdio>
#include <memory>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gearshift/core/text.hpp"
#include "gearshift/io/command_files.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/session/device_session.hpp"

namespace gearshift::app {
namespace {

struct RunArgs {
  session::DeviceSessionOptions options;
  double rate_hz{0.0};
  double duration_s{0.0};
  std::string fault_dump;
  bool json{false};
  bool force{false};
};

std::string knob_mm(Vec2 v) {
  return fmt::format("({:+.1f}, {:+.1f})", printable(v.x * 1e3, 1), printable(v.y * 1e3, 1));
}

void print_summary(const session::DeviceSessionResult& r) {
  fmt::print("gearshift run: {} with preset {} | {:g} Hz, torque limit {:g} of peak | stability {}",
             r.device, r.preset, r.control_rate_hz, r.torque_limit, r.selection_stability);
  if (r.engagement_stability != r.selection_stability) {
    fmt::print(" / {}", r.engagement_stability);
  }
  fmt::print("\n\n  gearbox {}: gears reached in order: {}\n", r.gearbox,
             r.gears_reached.empty() ? std::string("none")
                                     : fmt::format("{}", fmt::join(r.gears_reached, " ")));
  std::string peaks;
  for (const session::GearPeak& peak : r.peak_engagement_force_n) {
    peaks += fmt::format("  {} {:.1f} N", peak.gear, peak.peak_engagement_force_n);
  }
  fmt::print("  peak engagement force:{}\n", peaks);
  if (!r.gears_with_missed_readings.empty()) {
    fmt::print("  readings missed while shifting into: {} (their peaks are partly the silence's)\n",
               fmt::join(r.gears_with_missed_readings, " "));
  }
  fmt::print(
      "  violations: {} (two gears {}, gate crossing while engaged {}, wall penetration {}, of "
      "which {} during or just after missed readings)\n",
      r.violations.total(), r.violations.two_gears, r.violations.gate_crossing_engaged,
      r.violations.wall_penetration, r.checks.wall_penetration_after_missed_readings);
  fmt::print(
      "\n  bus: {} cycles, frames lost {}, late {}, working counter mismatches {}, round "
      "trip p50 {:.0f} us, p99 {:.0f} us, max {:.0f} us, fault {}\n",
      r.bus.cycles, r.bus.frames_lost, r.bus.frames_late, r.bus.wkc_mismatches,
      r.bus.round_trip_p50_us, r.bus.round_trip_p99_us, r.bus.round_trip_max_us, r.bus.bus_fault);
  for (std::size_t i = 0; i < r.bus_after_shutdown.drives.size(); ++i) {
    const session::DriveReport& end = r.bus_after_shutdown.drives[i];
    const session::DriveReport& during =
        i < r.bus.drives.size() ? r.bus.drives[i] : r.bus_after_shutdown.drives[i];
    fmt::print(
        "  {} drive: {} ({}) at the end of the session, {} after shutdown; 0x603F = "
        "0x{:04X}\n",
        end.axis, during.state, during.condition, end.state, during.error_code);
  }
  fmt::print(
      "\n{} ticks in {:.2f} s, overruns {}, missed readings {}, {:.1f} us CPU per cycle "
      "(tick and bus exchange)\n",
      r.ticks, r.wall_time_s, r.overruns, r.missed_readings, r.cpu_time_per_cycle_us);
  fmt::print("max knob force {:.1f} N, final knob {} mm, fault: {}{}\n", r.max_knob_force_n,
             knob_mm(r.final_knob_position_m), r.fault,
             r.fault_detail.empty() ? std::string() : " (" + r.fault_detail + ")");
  if (!r.log_path.empty()) {
    fmt::print("log: {} ({} rows)\n", r.log_path, r.samples_logged);
  }
  if (!r.fault_dump_path.empty()) {
    fmt::print("fault dump: {} (the last cycles up to the fault, docs/safety.md)\n",
               r.fault_dump_path);
  }
}

}  // namespace

void add_run_command(CLI::App& parent, Action& action) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = parent.add_subcommand(
      "run",
      "Run a haptic session on drives behind a fieldbus (ethercat:IFNAME) with a person, or a "
      "simulated rig, at the knob (docs/hardware.md).");
  cmd->add_option("--device", args->options.device,
                  "ethercat:IFNAME: two Kollmorgen AKD drives (CiA 402) on that network "
                  "interface, position 0 the selection axis, 1 the engagement axis")
      ->required();
  cmd->add_option("--preset", args->options.preset,
                  "The lever's preset (" +
                      fmt::format("{}", fmt::join(io::embedded_preset_names(), ", ")) +
                      " or a TOML file): geometry, transmission, limits, the encoder's zero")
      ->default_str(session::kDefaultBusPreset);
  cmd->add_option("--gearbox", args->options.gearbox,
                  "The gearbox profile to render (" +
                      fmt::format("{}", fmt::join(io::embedded_gearbox_names(), ", ")) +
                      " or a TOML file)")
      ->required();
  cmd->add_option("--rate", args->rate_hz,
                  "Control and bus rate in Hz: a cycle time of the preset within the AKD's "
                  "250 us to 4 ms (default: the preset's)");
  cmd->add_option("--duration", args->duration_s, "Seconds to run (default: until Ctrl-C)");
  cmd->add_option("--log", args->options.log_path, "Write the per-cycle telemetry CSV here");
  cmd->add_option("--fault-dump", args->fault_dump,
                  "Where the last 512 cycles go if a fault latches; default LOG.fault.csv with "
                  "--log, else gearshift-fault.csv; 'none' for no dump (docs/safety.md)");
  cmd->add_option("--torque-limit", args->options.torque_limit,
                  "The drives' torque limit (0x6072) and the envelope's, as a fraction of the "
                  "preset's peak torque, 0.01..1; 0.1 for a first enable")
      ->default_str("1");
  cmd->add_option("--method", args->options.stability,
                  "Stability method on both knob axes (docs/stability.md); auto: tdpa")
      ->default_str("auto");
  cmd->add_option("--selection-method", args->options.selection_stability,
                  "Stability method on the selection axis only (overrides --method)");
  cmd->add_option("--engagement-method", args->options.engagement_stability,
                  "Stability method on the engagement axis only (overrides --method)");
  cmd->add_option("--estimator", args->options.estimator, "Velocity estimator (docs/stability.md)")
      ->default_str("bd");
  cmd->add_option("--ripple-compensation", args->options.ripple_compensation,
                  "Motor ripple and cogging feed-forward: off, model (the preset's map), "
                  "calibration (the --calibration file's), auto (the calibration's if it has "
                  "one, else off)")
      ->default_str("auto");
  add_calibration_option(cmd, args->options.calibration_path);
  cmd->add_option("--priority", args->options.realtime_priority,
                  "SCHED_FIFO priority of the control thread, 1..99")
      ->default_str("80");
  cmd->add_option("--cpu", args->options.realtime_cpu,
                  "Pin the control thread to this CPU (default: any)");
  cmd->add_option("--stall-limit", args->options.stall_limit_s,
                  "A command held longer than this many seconds latches control_stall; 0: never")
      ->default_str("0.01");
  cmd->add_option("--communication-timeout", args->options.communication_timeout_s,
                  "No fresh reading from the drives for longer than this many seconds latches "
                  "device_timeout (zero torque is written in every cycle without one)")
      ->default_str("0.01");
  cmd->add_option("--overrun-limit", args->options.max_consecutive_overruns,
                  "This many control cycles in a row past their deadline latch overrun_burst; "
                  "0: never")
      ->default_str("5");
  cmd->add_flag("--json", args->json, "Print one JSON object on stdout instead of the summary");
  add_force_flag(cmd, args->force);
  cmd->callback([cmd, args, &action]() {
    if (cmd->count("--rate") > 0) {
      args->options.rate_hz = args->rate_hz;
    }
    if (cmd->count("--duration") > 0) {
      args->options.duration_s = args->duration_s;
    }
    args->options.command_line = command_line();
    args->options.fault_dump_path = fault_dump_path(args->fault_dump, args->options.log_path);
    action = [args]() {
      io::CommandFiles files;
      files.named_input(args->options.preset);
      files.named_input(args->options.gearbox);
      if (!args->options.calibration_path.empty()) {
        files.input(args->options.calibration_path);
      }
      files.output_file(args->options.log_path, "--log");
      files.output_file(args->options.fault_dump_path, "--fault-dump");
      files.check(args->force);
      args->options.calibration = load_calibration_option(args->options.calibration_path);
      return run_on_bus([&] {
        const session::DeviceSessionResult result =
            session::run_device_session(args->options, &g_stop_requested);
        if (args->json) {
          std::puts(session::to_json(result).dump(2).c_str());
        } else {
          print_summary(result);
        }
        std::fflush(stdout);
        if (result.stopped_early) {
          return kExitInterrupted;
        }
        return result.fault == "none" ? kExitOk : kExitFault;
      });
    };
  });
}

}  // namespace gearshift::app
