// gearshift simulate: a closed-loop session on the simulated lever.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gearshift/core/text.hpp"
#include "gearshift/io/command_files.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/realtime/realtime_thread.hpp"
#include "gearshift/session/simulation_session.hpp"
#include "gearshift/sim/hand.hpp"
#include "gearshift/sim/shift_pattern.hpp"

namespace gearshift::app {
namespace {

struct SimulateArgs {
  session::SimulationOptions options;
  double rate_hz{0.0};
  double duration_s{0.0};
  double shift_speed_m_s{0.0};
  std::string fault_dump;  // --fault-dump as given (empty: the default)
  bool json{false};
  bool force{false};
};

std::string mm(Vec2 v) {
  return fmt::format("({:+6.1f}, {:+6.1f})", printable(v.x * 1e3, 1), printable(v.y * 1e3, 1));
}

// The measured knob path over the shift pattern, looking down on the knob:
// selection across (left: R side), engagement up (odd gears at the top).
void print_knob_map(const session::SimulationResult& r) {
  constexpr int kColumns = 49;  // selection -60 .. +60 mm, 2.5 mm per column
  constexpr int kRows = 25;     // engagement +60 .. -60 mm, 5 mm per row
  constexpr double kColumnM = 0.0025;
  constexpr double kRowM = 0.005;
  std::vector<std::string> grid(kRows, std::string(kColumns, ' '));
  auto cell = [&](Vec2 p, char mark) {
    const long col = std::lround(p.x / kColumnM) + kColumns / 2;
    const long row = kRows / 2 - std::lround(p.y / kRowM);
    if (col >= 0 && col < kColumns && row >= 0 && row < kRows) {
      grid[static_cast<std::size_t>(row)][static_cast<std::size_t>(col)] = mark;
    }
  };
  const render::SpringWallParams wall = session::default_renderer_params();
  if (wall.wall_enabled && !wall.wall_on_engagement_axis) {
    constexpr int kCenterRow = kRows / 2;
    for (int row = 0; row < kRows; ++row) {
      const int rows_above_center = kCenterRow - row;
      cell({wall.wall_position_m, rows_above_center * kRowM}, '|');
    }
  }
  for (const Vec2& p : r.knob_path_m) {
    cell(p, '.');
  }
  cell({0.0, 0.0}, '+');
  for (const sim::GearSlot& gear : sim::default_shift_pattern().gears) {
    cell({gear.selection_m, gear.engagement_m}, gear.name.front());
  }
  fmt::print(
      "\n  knob path, looking down (selection -> right, engagement ^ up; gears of the generic "
      "H, | = wall):\n");
  fmt::print("  +{}+\n", std::string(kColumns, '-'));
  for (const std::string& line : grid) {
    fmt::print("  |{}|\n", line);
  }
  fmt::print("  +{}+\n", std::string(kColumns, '-'));
}

void print_gearbox_summary(const session::SimulationResult& r) {
  fmt::print("\n  gearbox {}: gears reached in order: {}\n", r.gearbox,
             r.gears_reached.empty() ? std::string("none")
                                     : fmt::format("{}", fmt::join(r.gears_reached, " ")));
  std::string peaks;
  for (const session::GearPeak& peak : r.peak_engagement_force_n) {
    peaks += fmt::format("  {} {:.1f} N", peak.gear, peak.peak_engagement_force_n);
  }
  fmt::print("  peak engagement force:{}\n", peaks);
  fmt::print(
      "  violations: {} (two gears {}, gate crossing while engaged {}, wall penetration "
      "{})\n",
      r.violations.total(), r.violations.two_gears, r.violations.gate_crossing_engaged,
      r.violations.wall_penetration);
}

void print_checks(const session::SessionChecks& c) {
  fmt::print("checks: rendered force {} ({:.1f} N of {:.1f} N asked",
             c.rendered_force ? "ok" : "FAILED", c.delivered_force_n, c.requested_force_n);
  if (c.has_gearbox) {
    fmt::print("), interlock {} (wall penetrations below the force limits {})\n",
               c.interlock ? "ok" : "FAILED", c.wall_penetration_below_limit);
  } else {
    fmt::print(")\n");
  }
}

void print_summary(const session::SimulationResult& r) {
  fmt::print("gearshift simulate: device {} | {:.0f} Hz control, {} physics sub-steps | {} time\n",
             r.device, r.control_rate_hz, r.physics_substeps,
             r.realtime ? "wall-clock" : "simulated");
  fmt::print("operator: {} grip, seed {} | stability ", r.grip, r.seed);
  if (r.selection_stability == r.engagement_stability) {
    fmt::print("{}\n\n", r.selection_stability);
  } else {
    fmt::print("selection {}, engagement {}\n\n", r.selection_stability, r.engagement_stability);
  }
  fmt::print("  {:<32} {:>13}  {:>16}  {:>16}  {:>9}  {:>9}\n", "step", "time [s]", "target [mm]",
             "reached [mm]", "cmd [N]", "hand [N]");
  fmt::print("  {:<32} {:>13}  {:>16}  {:>16}  {:>9}  {:>9}\n", "", "", "(sel, eng)", "(sel, eng)",
             "peak", "peak");
  for (const session::StepSummary& s : r.steps) {
    std::string text = s.text.size() > 32 ? s.text.substr(0, 29) + "..." : s.text;
    fmt::print("  {:<32} {:6.2f}-{:6.2f}  {:>16}  {:>16}  {:9.1f}  {:9.1f}\n", text, s.start_s,
               s.end_s, mm(s.target_m), mm(s.final_knob_position_m), s.peak_commanded_force_n,
               s.peak_operator_force_n);
  }
  if (r.gearbox.empty()) {
    print_knob_map(r);
  } else {
    print_gearbox_summary(r);
  }
  fmt::print(
      "\n{} ticks, {:.2f} s simulated in {:.3f} s wall ({:.0f}x real time), overruns {}, {}\n",
      r.ticks, r.sim_time_s, r.wall_time_s, r.realtime_factor, r.overruns,
      r.log_path.empty() ? std::string("no telemetry log")
                         : fmt::format("telemetry dropped {}", r.telemetry_dropped));
  fmt::print("max knob force {:.1f} N (hand {:.1f} N), final knob {} mm, fault: {}\n",
             r.max_knob_force_n, r.max_operator_force_n, mm(r.final_knob_position_m), r.fault);
  print_checks(r.checks);
  if (!r.log_path.empty()) {
    fmt::print("log: {} ({} rows)\n", r.log_path, r.samples_logged);
  }
  if (!r.fault_dump_path.empty()) {
    fmt::print("fault dump: {} (the last cycles up to the fault, docs/safety.md)\n",
               r.fault_dump_path);
  }
}

}  // namespace

void add_simulate_command(CLI::App& parent, Action& action) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* cmd = parent.add_subcommand(
      "simulate",
      "Run a closed-loop session: a simulated operator moves the simulated lever under control.");
  cmd->add_option("--device", args->options.device,
                  "Device preset name (" +
                      fmt::format("{}", fmt::join(io::embedded_preset_names(), ", ")) +
                      ") or a preset TOML file")
      ->default_str(std::string(io::kDefaultDevicePreset));
  cmd->add_option("--rate", args->rate_hz,
                  "Control rate in Hz (must be a cycle time the device supports)");
  cmd->add_option("--duration", args->duration_s,
                  "Simulated seconds to run (default: the maneuver plus 0.5 s)");
  cmd->add_option("--maneuver", args->options.maneuver,
                  "Maneuver steps, e.g. 'move:0,0.03;hold:0.5' or 'sequence:N,1,2,R'; "
                  "repeatable (docs/maneuvers.md). Default: a shift sequence, a wall press "
                  "and an engagement sweep");
  std::string grips;
  for (const sim::GripPreset& g : sim::grip_presets()) {
    grips += (grips.empty() ? "" : ", ") + g.name;
  }
  cmd->add_option("--grip", args->options.grip, "Operator grip preset: " + grips)
      ->default_str(args->options.grip);
  cmd->add_option("--seed", args->options.seed, "Seed for sensor noise (same seed, same log)")
      ->check(non_negative_integer())
      ->default_str("1");
  cmd->add_option("--log", args->options.log_path, "Write the per-cycle telemetry CSV here");
  cmd->add_option("--fault-dump", args->fault_dump,
                  "Where the last 512 cycles go if a fault latches (a stop included); default "
                  "LOG.fault.csv with --log, else gearshift-fault.csv; 'none' for no dump "
                  "(docs/safety.md)");
  cmd->add_option("--gearbox", args->options.gearbox,
                  "Render a gearbox profile (" +
                      fmt::format("{}", fmt::join(io::embedded_gearbox_names(), ", ")) +
                      " or a TOML file) instead of the spring-and-wall demo scene; the default "
                      "maneuver then shifts through every gear");
  cmd->add_option("--ripple-compensation", args->options.ripple_compensation,
                  "Motor ripple and cogging feed-forward: off, identify (calibration sweeps "
                  "first), model (the plant's own map), calibration (the --calibration file's "
                  "map), auto (the calibration's map if it has one, else identify with "
                  "--gearbox)")
      ->default_str("auto");
  // The CLI's operator paces itself to the knob by default (SimulationOptions
  // says why the library's does not).
  args->options.wait_for_knob = true;
  cmd->add_flag("--wait-for-knob,!--no-wait-for-knob", args->options.wait_for_knob,
                "The operator's plan pauses while the knob lags it by more than a few mm "
                "(default; --no-wait-for-knob: the plan runs on its own clock)")
      ->default_str("true");
  cmd->add_option("--shift-speed", args->shift_speed_m_s,
                  "Peak speed of the operator's moves and shifts, m/s (default 0.5)");
  cmd->add_option("--method", args->options.stability,
                  "Stability method on both knob axes: none, fixed, adaptive, tdpa, mbpa, mmbpa "
                  "(NAME[:key=value,...], docs/stability.md), or auto: tdpa with --gearbox "
                  "(its walls and end stops), none without")
      ->default_str("auto");
  cmd->add_option("--selection-method", args->options.selection_stability,
                  "Stability method on the selection axis only (overrides --method)");
  cmd->add_option("--engagement-method", args->options.engagement_stability,
                  "Stability method on the engagement axis only (overrides --method)");
  cmd->add_option(
         "--estimator", args->options.estimator,
         "Velocity estimator: [antispike+]bd|foaw-end|foaw-best|foaw-anchored[:key=value,...] "
         "(docs/stability.md)")
      ->default_str("bd");
  CLI::Option* realtime_flag =
      cmd->add_flag("--realtime", args->options.realtime,
                    "Run on the wall clock with absolute deadlines instead of simulated time, on "
                    "a real-time control thread (docs/realtime.md)");
  cmd->add_option("--priority", args->options.realtime_priority,
                  "SCHED_FIFO priority of the real-time control thread, 1..99")
      ->default_str("80")
      ->needs(realtime_flag);
  cmd->add_option("--cpu", args->options.realtime_cpu,
                  "Pin the real-time control thread to this CPU (default: any)")
      ->needs(realtime_flag);
  cmd->add_option("--stall-limit", args->options.stall_limit_s,
                  "A command held longer than this many seconds latches control_stall; 0: never "
                  "(docs/safety.md)")
      ->default_str("0.01")
      ->needs(realtime_flag);
  add_calibration_option(cmd, args->options.calibration_path);
  cmd->add_option("--plant", args->options.plant,
                  "The lever the simulation runs when the preset is not its truth (a test of a "
                  "wrong preset and its calibration; the drives take the preset's torque "
                  "constant)");
  cmd->add_flag("--json", args->json, "Print one JSON object on stdout instead of the summary");
  add_force_flag(cmd, args->force);

  cmd->callback([cmd, args, &action]() {
    if (cmd->count("--rate") > 0) {
      args->options.rate_hz = args->rate_hz;
    }
    if (cmd->count("--duration") > 0) {
      args->options.duration_s = args->duration_s;
    }
    if (cmd->count("--shift-speed") > 0) {
      args->options.shift_speed_m_s = args->shift_speed_m_s;
    }
    args->options.command_line = command_line();
    args->options.fault_dump_path = fault_dump_path(args->fault_dump, args->options.log_path);
    action = [args]() {
      io::CommandFiles files;
      files.named_input(args->options.device);
      files.named_input(args->options.gearbox);
      files.named_input(args->options.plant);
      if (!args->options.calibration_path.empty()) {
        files.input(args->options.calibration_path);
      }
      files.output_file(args->options.log_path, "--log");
      files.output_file(args->options.fault_dump_path, "--fault-dump");
      files.check(args->force);
      if (args->options.realtime) {
        // Before anything is set up or written.
        realtime::RealtimeSettings realtime{};
        realtime.priority = args->options.realtime_priority;
        realtime.cpu = args->options.realtime_cpu;
        realtime::validate(realtime);
      }
      args->options.calibration = load_calibration_option(args->options.calibration_path);
      const session::SimulationResult result =
          session::run_simulation(args->options, &g_stop_requested);
      if (args->json) {
        std::puts(session::to_json(result).dump(2).c_str());
      } else {
        print_summary(result);
      }
      std::fflush(stdout);
      if (result.stopped_early) {
        return kExitInterrupted;
      }
      // A session that rendered nothing or broke its interlock is no success.
      if (!result.checks.passed()) {
        std::fprintf(stderr, "gearshift: simulate: %s\n",
                     session::failed_check_message(result.checks).c_str());
        return kExitFault;
      }
      return result.fault == "none" ? kExitOk : kExitFault;
    };
  });
}

}  // namespace gearshift::app
