// gearshift stability: the stability experiments of docs/stability.md.
//   wall     the simulated operator presses into a virtual wall, holds, releases
//   compare  the thesis's methods on the same wall contact, as a table
//   zwidth   largest stable (or passive) stiffness per virtual damping
//   check    Colgate's condition and the quantization/friction bound
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/extract/damping_from_recordings.hpp"
#include "gearshift/io/command_files.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/io/recording.hpp"
#include "gearshift/session/simulation_session.hpp"
#include "gearshift/session/stability_experiments.hpp"
#include "gearshift/sim/hand.hpp"
#include "gearshift/stability/method_factory.hpp"
#include "gearshift/stability/passivity_check.hpp"
#include "gearshift/stability/port_energy.hpp"

namespace gearshift::app {
namespace {

// Plausible ranges of the options the session's experiments do not check
// themselves. The stiffness and damping of a wall as the wall experiment
// bounds them (session/stability_experiments.cpp): 1e7 N/m is 50 times the
// stiffest gearbox wall (200 N/mm, assumption); the check's B may be
// negative (Colgate's |B|).
constexpr ValueRange kCheckStiffness{.min = 0.0, .max = 1e7, .unit = "N/m"};
constexpr ValueRange kCheckDamping{.min = -1e4, .max = 1e4, .unit = "N s/m"};
constexpr ValueRange kSearchStiffness = positive_up_to(1e7, "N/m");
// A device's own damping at the knob: 0.38-0.57 N s/m on the presets; 1e4 N s/m
// is what a wall's damping may be.
constexpr ValueRange kDeviceDamping{.min = 0.0, .max = 1e4, .unit = "N s/m"};
constexpr ValueRange kZwidthDeviceDamping = positive_up_to(1e4, "N s/m");

struct WallArgs {
  session::WallExperimentOptions options;
  double rate_hz{0.0};
  bool json{false};
  bool force{false};
};

// Before the experiments run: the device's file is no output, --log is not
// an input and replaces a file only with --force. Ctrl-C stops the runs.
void prepare(WallArgs& args) {
  io::CommandFiles files;
  files.named_input(args.options.device);
  args.options.command_line = command_line();
  files.output_file(args.options.log_path, "--log");
  files.check(args.force);
  args.options.stop = &g_stop_requested;
}

void add_wall_options(CLI::App* cmd, WallArgs& args, bool with_method) {
  if (with_method) {
    cmd->add_option("--method", args.options.method,
                    "Stability method: none, fixed, adaptive, tdpa, mbpa, mmbpa "
                    "(NAME[:key=value,...], docs/stability.md)")
        ->default_str("none");
  }
  cmd->add_option("--stiffness", args.options.stiffness_n_per_m, "Wall stiffness K, N/m")
      ->required();
  cmd->add_option("--damping", args.options.damping_n_s_per_m, "Wall damping B, N s/m")
      ->default_str("0");
  cmd->add_option("--rate", args.rate_hz, "Control rate, Hz (default: the device's)");
  cmd->add_option("--grip", args.options.grip, "Grip preset of the simulated operator")
      ->default_str("firm");
  cmd->add_option("--device", args.options.device, "Device preset name or TOML file");
  cmd->add_option("--estimator", args.options.estimator,
                  "Velocity estimator (bd, foaw-end, foaw-best, foaw-anchored, antispike+...)")
      ->default_str("bd");
  cmd->add_option("--push-force", args.options.push_force_n, "Push into the wall, N")
      ->default_str("20");
  cmd->add_option("--hold", args.options.hold_s, "Hold time (half still, half dithered), s")
      ->default_str("2");
  cmd->add_option("--approach-speed", args.options.approach_speed_m_s,
                  "Set-point speed on reaching the wall, m/s")
      ->default_str("0.1");
  cmd->add_option("--seed", args.options.seed, "Noise seed")->default_str("1");
  cmd->add_option("--log", args.options.log_path, "Write the per-cycle telemetry CSV here");
  add_force_flag(cmd, args.force);
  cmd->add_option("--contact", args.options.contact_steps,
                  "Replace the press/hold/release with these maneuver steps once the knob is at "
                  "the wall (e.g. 'push:engagement:10:0.2;push:engagement:4:0.1'; "
                  "docs/maneuvers.md); `stable` is then not judged");
  cmd->add_flag("--json", args.json, "Print JSON instead of the summary");
}

void print_wall(const session::WallExperimentResult& r) {
  fmt::print("wall contact: {} at {:.0f} Hz, K = {:.0f} N/m, B = {:.2f} N s/m, grip {}\n", r.method,
             r.rate_hz, r.stiffness_n_per_m, r.damping_n_s_per_m, r.grip);
  fmt::print(
      "  stable               {} (end of the still hold: {:.1f} counts back and forth, limit "
      "{:.0f}; whole window {:.1f})\n",
      r.stable ? "yes" : "no", r.hold_final_peak_to_peak_counts, r.stability_threshold_counts,
      r.hold_peak_to_peak_counts);
  fmt::print("  dithered hold        {:.1f} counts peak-to-peak, energy generated {:+.3e} J\n",
             r.dither_peak_to_peak_counts, r.dither_energy_generated_j);
  fmt::print("  energy generated     {:+.3e} J (one sample's work {:.3e} J)\n",
             r.energy_generated_j, r.one_sample_work_j);
  fmt::print("  max force            {:.2f} N, max penetration {:.2f} mm\n", r.max_force_n,
             r.max_penetration_m * 1e3);
  fmt::print("  release deficit      {:.1f} %, press change {:.1f} %\n",
             100.0 * r.release_force_deficit, 100.0 * r.press_force_change);
  fmt::print("  largest force step   {:.1f} % of the peak per sample\n",
             100.0 * r.max_force_step_ratio);
  fmt::print("  fault                {}\n", r.fault);
}

void add_wall(CLI::App* parent, Action& action) {
  auto args = std::make_shared<WallArgs>();
  CLI::App* cmd = parent->add_subcommand(
      "wall",
      "Press into a virtual wall with the simulated operator, hold with a dither across a count "
      "boundary, release; report stability, energy and forces");
  add_wall_options(cmd, *args, true);
  cmd->callback([cmd, args, &action]() {
    if (cmd->count("--rate") > 0) {
      args->options.rate_hz = args->rate_hz;
    }
    action = [args]() {
      prepare(*args);
      const session::WallExperimentResult r = session::run_wall_experiment(args->options);
      if (args->json) {
        std::puts(session::to_json(r).dump(2).c_str());
      } else {
        print_wall(r);
      }
      std::fflush(stdout);
      return r.fault == "none" ? kExitOk : kExitFault;
    };
  });
}

void add_compare(CLI::App* parent, Action& action) {
  auto args = std::make_shared<WallArgs>();
  auto fixed = std::make_shared<double>(5.0);
  CLI::App* cmd = parent->add_subcommand(
      "compare",
      "The thesis's comparison on one wall contact: virtual coupling, fixed damping, adaptive "
      "damping, TDPA, modified MBPA");
  add_wall_options(cmd, *args, false);
  cmd->add_option("--fixed-damping", *fixed, "B of the fixed-damping method, N s/m")
      ->default_str("5");
  cmd->callback([cmd, args, fixed, &action]() {
    if (cmd->count("--rate") > 0) {
      args->options.rate_hz = args->rate_hz;
    }
    action = [args, fixed]() {
      require_in_range("--fixed-damping", *fixed,
                       *find_key_range(stability::method_parameter_ranges(), "fixed:b"));
      prepare(*args);
      const auto rows = session::run_comparison(args->options, *fixed);
      if (args->json) {
        nlohmann::json out = nlohmann::json::array();
        for (const auto& row : rows) {
          nlohmann::json j = session::to_json(row.result);
          j["label"] = row.label;
          out.push_back(j);
        }
        std::puts(out.dump(2).c_str());
      } else {
        const auto& first = rows.front().result;
        fmt::print("wall contact at {:.0f} Hz, K = {:.0f} N/m, B = {:.2f} N s/m, grip {}\n\n",
                   first.rate_hz, first.stiffness_n_per_m, first.damping_n_s_per_m, first.grip);
        fmt::print("  {:<18} {:<7} {:>12} {:>10} {:>9} {:>9} {:>9} {:>8}\n", "method", "stable",
                   "energy [J]", "hold p-p", "max F", "release", "press", "step");
        fmt::print("  {:<18} {:<7} {:>12} {:>10} {:>9} {:>9} {:>9} {:>8}\n", "", "", "", "[counts]",
                   "[N]", "deficit", "change", "[%]");
        for (const auto& row : rows) {
          const auto& r = row.result;
          fmt::print("  {:<18} {:<7} {:>+12.3e} {:>10.1f} {:>9.2f} {:>8.1f}% {:>8.1f}% {:>8.1f}\n",
                     row.label, r.stable ? "yes" : "no", r.energy_generated_j,
                     r.hold_peak_to_peak_counts, r.max_force_n, 100.0 * r.release_force_deficit,
                     100.0 * r.press_force_change, 100.0 * r.max_force_step_ratio);
        }
      }
      std::fflush(stdout);
      return kExitOk;
    };
  });
}

void add_limit(CLI::App* parent, Action& action) {
  auto args = std::make_shared<WallArgs>();
  auto range = std::make_shared<std::pair<double, double>>(100.0, 1.0e6);
  CLI::App* cmd = parent->add_subcommand(
      "limit", "Largest wall stiffness a method renders stably (bisection over wall runs)");
  cmd->add_option("--method", args->options.method, "Stability method")->default_str("none");
  cmd->add_option("--from", range->first, "Lower end of the search, N/m (must be stable)")
      ->default_str("100");
  cmd->add_option("--to", range->second, "Upper end of the search, N/m")->default_str("1e6");
  cmd->add_option("--rate", args->rate_hz, "Control rate, Hz (default: the device's)");
  cmd->add_option("--grip", args->options.grip, "Grip preset")->default_str("firm");
  cmd->add_option("--device", args->options.device, "Device preset name or TOML file");
  cmd->add_option("--seed", args->options.seed, "Noise seed")->default_str("1");
  cmd->add_flag("--json", args->json, "Print JSON instead of the summary");
  cmd->callback([cmd, args, range, &action]() {
    if (cmd->count("--rate") > 0) {
      args->options.rate_hz = args->rate_hz;
    }
    action = [args, range]() {
      require_in_range("--from", range->first, kSearchStiffness);
      require_in_range("--to", range->second, kSearchStiffness);
      prepare(*args);
      const session::StiffnessSearch s =
          session::max_stable_wall_stiffness(args->options, range->first, range->second);
      const double colgate =
          session::colgate_stiffness_n_per_m(args->options.device, args->options.rate_hz);
      if (args->json) {
        const nlohmann::json j = {{"method", args->options.method},
                                  {"grip", args->options.grip},
                                  {"max_stable_stiffness", s.max_stable_stiffness_n_per_m},
                                  {"bounded", s.bounded},
                                  {"runs", s.runs},
                                  {"colgate_stiffness", colgate}};
        std::puts(j.dump(2).c_str());
      } else {
        fmt::print(
            "{} with grip {}: largest stable wall {}{:.0f} N/m ({:.1f} x Colgate's 2b/T "
            "= {:.0f} N/m; {} runs)\n",
            args->options.method, args->options.grip,
            s.bounded ? "" : ">= ", s.max_stable_stiffness_n_per_m,
            s.max_stable_stiffness_n_per_m / colgate, colgate, s.runs);
      }
      std::fflush(stdout);
      return kExitOk;
    };
  });
}

// The device facts of the analytic and port-energy tests: the preset's
// knob-equivalent damping, friction and count on the engagement axis.
struct PortDevice {
  double damping_n_s_per_m{0.0};
  double coulomb_n{0.0};
  double resolution_m{0.0};
  double rate_hz{1000.0};
};

PortDevice port_device(const std::string& device, std::optional<double> rate_hz) {
  const sim::LeverModel model =
      io::load_device_preset(device.empty() ? std::string(io::kDefaultDevicePreset) : device);
  const double rate = session::resolve_control_rate(model, rate_hz);
  const device::DeviceCapabilities caps = model.capabilities();
  const auto contexts = session::stability_axis_contexts(caps, rate);
  return {contexts[1].device_damping_n_s_per_m,
          caps.axes[1].coulomb_friction_nm / caps.geometry.radius_m(), contexts[1].resolution_m,
          rate};
}

// The device side of the analytic and port-energy tests, shared by zwidth
// and check.
struct PortOptions {
  std::string device;
  double rate_hz{0.0};
  std::optional<double> device_damping;
  int delay_cycles{0};
};

void add_port_options(CLI::App* cmd, PortOptions& port) {
  cmd->add_option("--rate", port.rate_hz, "Control rate, Hz (default: the device's)");
  cmd->add_option(
      "--device", port.device,
      "Device preset whose knob-equivalent b, f_c and count (engagement axis) are used");
  cmd->add_option("--device-damping", port.device_damping, "Override b, N s/m");
  cmd->add_option("--delay", port.delay_cycles, "Command delay, whole cycles")
      ->default_str("0")
      ->check(integer_range(0, 16))
      ->type_name(integer_range_name(0, 16));
}

struct ZwidthArgs {
  std::string method{"none"};
  std::string criterion{"stability"};
  std::string csv{"zwidth.csv"};
  PortOptions port;
  double band{0.1};
  int points{16};
  bool json{false};
  bool force{false};
};

void add_zwidth(CLI::App* parent, Action& action) {
  auto args = std::make_shared<ZwidthArgs>();
  CLI::App* cmd = parent->add_subcommand(
      "zwidth",
      "Largest stable (or passive) wall stiffness K for each virtual damping B, port-energy "
      "test with an ideal position source, next to the analytic line; writes CSV");
  cmd->add_option("--method", args->method, "Stability method")->default_str("none");
  add_port_options(cmd, args->port);
  cmd->add_option("--criterion", args->criterion,
                  "stability (smooth sinusoids, the line 2(b+B)/T) or passivity (constant "
                  "velocity within each sample, the worst case, 2(b-|B|)/T)")
      ->default_str("stability");
  cmd->add_option("--band", args->band,
                  "Stability criterion: highest excitation frequency as a fraction of Nyquist")
      ->default_str("0.1");
  cmd->add_option("--points", args->points, "Number of damping values (>= 15)")
      ->default_str("16")
      ->check(integer_range(15, 200))
      ->type_name(integer_range_name(15, 200));
  cmd->add_option("--csv", args->csv, "CSV for plotting (boundary and a 10 x B grid)")
      ->default_str("zwidth.csv");
  add_force_flag(cmd, args->force);
  cmd->add_flag("--json", args->json, "Print JSON instead of the table");
  cmd->callback([cmd, args, &action]() {
    const bool rate_given = cmd->count("--rate") > 0;
    action = [args, rate_given]() {
      io::CommandFiles files;
      files.named_input(args->port.device);
      files.output_file(args->csv, "--csv");
      files.check(args->force);
      const PortDevice device =
          port_device(args->port.device, rate_given ? std::optional<double>(args->port.rate_hz)
                                                    : std::optional<double>());
      const stability::ZWidthCriterion criterion =
          stability::parse_criterion(args->criterion, "--criterion");
      if (!(args->band > 0.0 && args->band <= 0.98)) {
        throw InputError("--band", "expected a fraction of Nyquist in (0, 0.98]");
      }
      stability::PortEnergyConfig config;
      config.device_damping_n_s_per_m =
          args->port.device_damping.value_or(device.damping_n_s_per_m);
      require_in_range("--device-damping", config.device_damping_n_s_per_m, kZwidthDeviceDamping);
      config.rate_hz = device.rate_hz;
      config.delay_cycles = args->port.delay_cycles;
      config.max_fraction_of_nyquist =
          criterion == stability::ZWidthCriterion::Stability ? args->band : 0.98;
      const stability::MethodSpec spec = stability::parse_method_spec(args->method, "--method");
      // Observer-based methods learn a sample's work only after it is done:
      // judge them passive up to one sample's work (docs/stability.md).
      config.work_allowance_samples = spec.kind == stability::MethodKind::None ||
                                              spec.kind == stability::MethodKind::Fixed ||
                                              spec.kind == stability::MethodKind::Adaptive
                                          ? 0.0
                                          : 1.0;
      stability::AxisContext axis;
      axis.rate_hz = config.rate_hz;
      axis.command_delay_cycles = config.delay_cycles;
      axis.device_damping_n_s_per_m = config.device_damping_n_s_per_m;
      const stability::PortEnergyHarness harness(
          config, [spec, axis]() { return stability::make_axis_method(spec, axis); });
      stability::ZWidthOptions options;
      options.criterion = criterion;
      options.damping_values_n_s_per_m =
          stability::default_damping_grid(config.device_damping_n_s_per_m, args->points);
      stability::ZWidthTable table;
      table.method = harness.method_name();
      table.criterion = criterion;
      table.config = config;
      table.boundary = harness.zwidth(options);
      const double colgate = 2.0 * config.device_damping_n_s_per_m * config.rate_hz;
      table.grid =
          harness.classify_grid(criterion, stability::log_spaced(0.2 * colgate, 3.0 * colgate, 10),
                                options.damping_values_n_s_per_m);
      stability::write_zwidth_csv(args->csv, table);
      if (args->json) {
        nlohmann::json points = nlohmann::json::array();
        for (const stability::ZWidthPoint& p : table.boundary) {
          points.push_back({{"damping", p.damping_n_s_per_m},
                            {"max_stable_stiffness", p.max_stiffness_n_per_m},
                            {"bounded", p.bounded},
                            {"analytic_stiffness", p.analytic_stiffness_n_per_m},
                            {"passivity_line", p.passivity_line_n_per_m},
                            {"stability_line", p.stability_line_n_per_m}});
        }
        const nlohmann::json out = {{"method", table.method},
                                    {"criterion", stability::criterion_name(criterion)},
                                    {"rate_hz", config.rate_hz},
                                    {"device_damping_n_s_per_m", config.device_damping_n_s_per_m},
                                    {"delay_cycles", config.delay_cycles},
                                    {"band_fraction_of_nyquist", config.max_fraction_of_nyquist},
                                    {"csv", args->csv},
                                    {"points", points}};
        std::puts(out.dump(2).c_str());
      } else {
        fmt::print("Z-width of {} at {:.0f} Hz, b = {:.3f} N s/m, delay {} cycles, criterion {}\n",
                   table.method, config.rate_hz, config.device_damping_n_s_per_m,
                   config.delay_cycles, stability::criterion_name(criterion));
        fmt::print("  {:>12} {:>16} {:>16} {:>8}\n", "B [N s/m]", "max K [N/m]", "analytic [N/m]",
                   "ratio");
        for (const stability::ZWidthPoint& p : table.boundary) {
          fmt::print("  {:>12.4f} {:>15.1f}{} {:>16.1f} {:>8.3f}\n", p.damping_n_s_per_m,
                     p.max_stiffness_n_per_m, p.bounded ? " " : "+", p.analytic_stiffness_n_per_m,
                     p.analytic_stiffness_n_per_m > 0.0
                         ? p.max_stiffness_n_per_m / p.analytic_stiffness_n_per_m
                         : 0.0);
        }
        fmt::print("  (+: passive up to the search ceiling)\n  CSV: {}\n", args->csv);
      }
      std::fflush(stdout);
      return kExitOk;
    };
  });
}

struct CheckArgs {
  PortOptions port;
  double stiffness{0.0};
  double damping{0.0};
  bool json{false};
};

void add_check(CLI::App* parent, Action& action) {
  auto args = std::make_shared<CheckArgs>();
  CLI::App* cmd = parent->add_subcommand(
      "check",
      "Colgate's condition b > KT/2 + |B|, the quantization/friction bound 2 f_c / Delta, the "
      "stability line and a delay rule of thumb for one wall on one device");
  cmd->add_option("--stiffness", args->stiffness, "Wall stiffness K, N/m")->required();
  cmd->add_option("--damping", args->damping, "Wall damping B, N s/m")->default_str("0");
  add_port_options(cmd, args->port);
  cmd->add_flag("--json", args->json, "Print JSON");
  cmd->callback([cmd, args, &action]() {
    const bool rate_given = cmd->count("--rate") > 0;
    action = [args, rate_given]() {
      const PortDevice device =
          port_device(args->port.device, rate_given ? std::optional<double>(args->port.rate_hz)
                                                    : std::optional<double>());
      require_in_range("--stiffness", args->stiffness, kCheckStiffness);
      require_in_range("--damping", args->damping, kCheckDamping);
      const std::optional<double>& override_b = args->port.device_damping;
      if (override_b) {
        require_in_range("--device-damping", *override_b, kDeviceDamping);
      }
      stability::PassivityQuery q;
      q.device_damping_n_s_per_m = override_b.value_or(device.damping_n_s_per_m);
      q.rate_hz = device.rate_hz;
      q.stiffness_n_per_m = args->stiffness;
      q.damping_n_s_per_m = args->damping;
      q.coulomb_friction_n = device.coulomb_n;
      q.resolution_m = device.resolution_m;
      q.delay_cycles = args->port.delay_cycles;
      const stability::PassivityReport r = stability::check_passivity(q);
      if (args->json) {
        const nlohmann::json j = {
            {"device_damping_n_s_per_m", q.device_damping_n_s_per_m},
            {"rate_hz", q.rate_hz},
            {"stiffness_n_per_m", q.stiffness_n_per_m},
            {"damping_n_s_per_m", q.damping_n_s_per_m},
            {"colgate_holds", r.colgate_holds},
            {"colgate_max_stiffness", r.colgate_max_stiffness_n_per_m},
            {"stability_holds", r.stability_holds},
            {"stability_max_stiffness", r.stability_max_stiffness_n_per_m},
            {"quantization_holds", r.quantization_holds},
            {"quantization_max_stiffness", r.quantization_max_stiffness_n_per_m},
            {"delay_holds", r.delay_holds},
            {"delay_max_stiffness", r.delay_max_stiffness_n_per_m},
            {"binding_limit", r.binding_limit_name},
            {"binding_max_stiffness", r.binding_max_stiffness_n_per_m},
            {"passive", r.passive}};
        std::puts(j.dump(2).c_str());
      } else {
        const auto yes = [](bool b) { return b ? "holds" : "violated"; };
        fmt::print("wall K = {:.0f} N/m, B = {:.3f} N s/m on b = {:.3f} N s/m at {:.0f} Hz\n",
                   q.stiffness_n_per_m, q.damping_n_s_per_m, q.device_damping_n_s_per_m, q.rate_hz);
        fmt::print("  Colgate b > KT/2 + |B|        {:<9} (K < {:.0f} N/m)\n", yes(r.colgate_holds),
                   r.colgate_max_stiffness_n_per_m);
        fmt::print("  quantization K < 2 f_c/Delta  {:<9} (K < {:.4g} N/m)\n",
                   yes(r.quantization_holds), r.quantization_max_stiffness_n_per_m);
        fmt::print("  delay ({} cycles, rule of thumb) {:<9} (K < {:.0f} N/m)\n", q.delay_cycles,
                   yes(r.delay_holds), r.delay_max_stiffness_n_per_m);
        fmt::print("  stability line K < 2(b+B)/T  {:<9} (K < {:.0f} N/m)\n",
                   yes(r.stability_holds), r.stability_max_stiffness_n_per_m);
        fmt::print("  passive: {} (binding: {})\n", r.passive ? "yes" : "no", r.binding_limit_name);
      }
      std::fflush(stdout);
      return r.passive ? kExitOk : kExitFault;
    };
  });
}

// stability identify --recording: the per-gear damping fitted from
// recordings (extract/damping_from_recordings.hpp).
int identify_from_recordings(const std::vector<std::string>& paths, const std::string& gearbox,
                             bool json) {
  io::CommandFiles files;
  for (const std::string& path : paths) {
    files.input(path);
  }
  files.named_input(gearbox);
  files.check(false);
  const gearbox::GearboxProfile pattern = io::load_gearbox_profile(gearbox, "--gearbox");
  std::vector<io::Recording> recordings;
  recordings.reserve(paths.size());
  for (const std::string& path : paths) {
    recordings.push_back(io::read_recording(path, &g_stop_requested));
  }
  const std::vector<extract::RecordedGearDamping> gears =
      extract::identify_damping_from_recordings(recordings, pattern, {}, &g_stop_requested);
  std::string spec = "adaptive";
  char separator = ':';
  for (const extract::RecordedGearDamping& g : gears) {
    spec += fmt::format("{}g{}={}", separator, g.index, std::max(0.0, g.fit.damping_n_s_per_m));
    separator = ',';
  }
  if (json) {
    nlohmann::json list = nlohmann::json::array();
    for (const extract::RecordedGearDamping& g : gears) {
      list.push_back({{"gear", g.gear},
                      {"context", g.index},
                      {"damping_n_s_per_m", g.fit.damping_n_s_per_m},
                      {"mass_kg", g.fit.mass_kg},
                      {"r_squared", g.fit.r_squared},
                      {"samples", g.fit.samples},
                      {"engagements", g.repetitions}});
    }
    std::puts(
        nlohmann::json{{"gears", list}, {"method", spec}, {"recordings", paths}}.dump(2).c_str());
  } else {
    fmt::print("  {:<4} {:>7} {:>14} {:>10} {:>10} {:>9} {:>12}\n", "gear", "context", "B [N s/m]",
               "mass [kg]", "r^2", "samples", "engagements");
    for (const extract::RecordedGearDamping& g : gears) {
      fmt::print("  {:<4} {:>7} {:>14.2f} {:>10.3f} {:>10.3f} {:>9} {:>12}\n", g.gear, g.index,
                 g.fit.damping_n_s_per_m, g.fit.mass_kg, g.fit.r_squared, g.fit.samples,
                 g.repetitions);
    }
    fmt::print("\n  --method {}\n", spec);
  }
  std::fflush(stdout);
  return kExitOk;
}

void add_identify(CLI::App* parent, Action& action) {
  auto options = std::make_shared<session::SimulationOptions>();
  auto json = std::make_shared<bool>(false);
  CLI::App* cmd = parent->add_subcommand(
      "identify",
      "Per-gear damping for the adaptive method (thesis table 5.5): the simulated operator "
      "shifts through the gearbox, the fit of force against velocity differences per gear");
  cmd->add_option("--gearbox", options->gearbox, "Gearbox profile name or TOML file")->required();
  cmd->add_option("--grip", options->grip, "Grip preset")->default_str("firm");
  cmd->add_option("--device", options->device, "Device preset name or TOML file");
  cmd->add_option("--seed", options->seed, "Noise seed")->default_str("1");
  auto recordings = std::make_shared<std::vector<std::string>>();
  cmd->add_option("--recording", *recordings,
                  "Fit from recordings of the real gearbox instead (repeatable; "
                  "docs/recording-format.md): its engagements, segmented as extract does "
                  "with --gearbox as the pattern, at the speeds they were shifted");
  cmd->add_flag("--json", *json, "Print JSON");
  options->grip = "firm";
  cmd->callback([options, json, recordings, &action]() {
    if (!recordings->empty()) {
      action = [options, json, recordings]() {
        return identify_from_recordings(*recordings, options->gearbox, *json);
      };
      return;
    }
    action = [options, json]() {
      const std::vector<session::GearDamping> gears =
          session::identify_gear_damping(*options, &g_stop_requested);
      const std::string spec = session::adaptive_spec(gears);
      if (*json) {
        nlohmann::json list = nlohmann::json::array();
        for (const session::GearDamping& g : gears) {
          list.push_back({{"gear", g.gear},
                          {"context", g.index},
                          {"damping_n_s_per_m", g.damping_n_s_per_m},
                          {"mass_kg", g.mass_kg},
                          {"r_squared", g.r_squared},
                          {"samples", g.samples},
                          {"profile_damping_n_s_per_m", g.profile_damping_n_s_per_m}});
        }
        std::puts(nlohmann::json{{"gears", list}, {"method", spec}}.dump(2).c_str());
      } else {
        fmt::print("  {:<4} {:>7} {:>14} {:>10} {:>10} {:>9} {:>17}\n", "gear", "context",
                   "B [N s/m]", "mass [kg]", "r^2", "samples", "profile B [N s/m]");
        for (const session::GearDamping& g : gears) {
          fmt::print("  {:<4} {:>7} {:>14.2f} {:>10.3f} {:>10.3f} {:>9} {:>17.1f}\n", g.gear,
                     g.index, g.damping_n_s_per_m, g.mass_kg, g.r_squared, g.samples,
                     g.profile_damping_n_s_per_m);
        }
        fmt::print("\n  --method {}\n", spec);
      }
      std::fflush(stdout);
      return kExitOk;
    };
  });
}

}  // namespace

void add_stability_command(CLI::App& parent, Action& action) {
  CLI::App* cmd = parent.add_subcommand(
      "stability", "Stable contact: wall experiments, method comparison, Z-width, passivity check");
  cmd->require_subcommand(1, 1);
  add_wall(cmd, action);
  add_compare(cmd, action);
  add_limit(cmd, action);
  add_zwidth(cmd, action);
  add_check(cmd, action);
  add_identify(cmd, action);
}

}  // namespace gearshift::app
