// gearshift validate --profile NAME|FILE --recording REC.csv [--json] [--seed S]
//                    [--max-rms-percent P] [--max-travel-rms-percent P]
//                    [--device PRESET] [--method SPEC] [--rendered OUT.csv]
// Replays the recording on the rendered profile and compares rendered with
// recorded force per gear and phase, with the shift-quality metrics side by
// side (docs/validation.md).
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/io/command_files.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/io/recording.hpp"
#include "gearshift/validation/replay.hpp"
#include "progress_bar.hpp"

namespace gearshift::app {
namespace {

struct ValidateArgs {
  std::string profile;
  std::string recording;
  std::string rendered_path;
  validation::ReplayOptions options;
  double max_rms_percent{0.0};
  double max_travel_rms_percent{0.0};
  bool json{false};
  bool progress{false};
  bool force{false};
};

std::string value_or_dash(const std::optional<double>& value, double scale, int decimals) {
  return value ? fmt::format("{:.{}f}", *value * scale, decimals) : std::string("-");
}

void print_metric(const char* name, const std::optional<double>& recorded,
                  const std::optional<double>& rendered, double scale, int decimals) {
  fmt::print("    {:<28} {:>10} {:>10}\n", name, value_or_dash(recorded, scale, decimals),
             value_or_dash(rendered, scale, decimals));
}

// A gear metric with its difference in percent, marked "*" above what a
// driver can tell apart (validation::kDiscriminationThresholdPercent).
void print_metric(const validation::MetricComparison& m) {
  const bool millimetres = m.key == "free_play_m";
  const int decimals = m.key == "sync_impulse_n_s" || m.key == "effort_j" ? 3
                       : m.key == "second_bump_ratio" || millimetres      ? 2
                                                                          : 1;
  const double scale = millimetres ? 1e3 : 1.0;
  const std::string error =
      m.error_percent
          ? fmt::format("{:.1f}{}", *m.error_percent,
                        *m.error_percent > validation::kDiscriminationThresholdPercent ? " *" : "")
          : std::string("-");
  fmt::print("    {:<28} {:>10} {:>10} {:>10}\n", m.name,
             value_or_dash(m.recorded, scale, decimals), value_or_dash(m.rendered, scale, decimals),
             error);
}

void print_report(const validation::Validation& v, const ValidateArgs& args) {
  const validation::ValidationReport& r = v.report;
  const validation::ReplayResult& replay = v.replay;
  fmt::print("validate: profile {} against {} ({} samples)\n", r.profile, r.recording, r.samples);
  fmt::print(
      "  replay on {} at {:g} Hz, stability {}, grip {} ({:.0f} N/mm, {:.0f} N s/m), seed {}\n",
      replay.device, replay.control_rate_hz, replay.stability, replay.grip,
      args.options.grip.value_or(validation::replay_grip()).stiffness_n_per_m * 1e-3,
      args.options.grip.value_or(validation::replay_grip()).damping_n_s_per_m, replay.seed);
  fmt::print("  knob vs recorded path: RMS {:.3f} mm, max {:.3f} mm; fault {}; violations {}\n",
             replay.rms_tracking_error_m * 1e3, replay.max_tracking_error_m * 1e3, replay.fault,
             replay.violations.total());
  fmt::print(
      "  recorded force noise (estimated, removed from the RMS): selection {:.2f} N, "
      "engagement {:.2f} N\n",
      r.force_noise_n[0], r.force_noise_n[1]);
  for (const validation::GearComparison& g : r.gears) {
    fmt::print(
        "\ngear {}: {} engagement{}, peak {:.1f} N, RMS {:.2f} N = {:.2f} % of peak, "
        "along the travel {:.2f} N = {:.2f} %\n"
        "    the recorded force changed at a standstill by {:.2f} N = {:.2f} % (a profile along "
        "the recorded path cannot follow that part)\n"
        "    across the gate (selection axis, not in the figure above): RMS {:.2f} N = {:.2f} %\n",
        g.gear, g.engagements, g.engagements == 1 ? "" : "s", g.peak_force_n, g.error.rms_n,
        g.error.rms_percent, g.travel_error.rms_n, g.travel_error.rms_percent, g.standstill.rms_n,
        g.standstill.rms_percent, g.across_gate.rms_n, g.across_gate.rms_percent);
    fmt::print("    force-travel curves along the travel: push {:.2f} %, pull {:.2f} % of peak\n",
               g.branch_travel_error[0].rms_percent, g.branch_travel_error[1].rms_percent);
    fmt::print("    {:<18} {:<6} {:>8} {:>9} {:>9} {:>11} {:>9}\n", "phase", "stroke", "samples",
               "RMS [N]", "[% peak]", "travel [N]", "[% peak]");
    for (const validation::PhaseComparison& p : g.phases) {
      fmt::print("    {:<18} {:<6} {:>8} {:9.2f} {:9.2f} {:11.2f} {:9.2f}\n",
                 validation::to_string(p.phase), validation::to_string(p.stroke), p.error.samples,
                 p.error.rms_n, p.error.rms_percent, p.travel_error.rms_n,
                 p.travel_error.rms_percent);
    }
    fmt::print("    {:<28} {:>10} {:>10} {:>10}\n", "metric", "recorded", "rendered", "error [%]");
    for (const validation::MetricComparison& m : g.metrics) {
      print_metric(m);
    }
  }
  const validation::CrossgateComparison& c = r.crossgate;
  fmt::print(
      "\ncrossgate (neutral lane): {} samples, peak {:.1f} N, RMS {:.2f} N = {:.2f} %, along the "
      "travel {:.2f} N = {:.2f} %\n",
      c.error.samples, c.peak_force_n, c.error.rms_n, c.error.rms_percent, c.travel_error.rms_n,
      c.travel_error.rms_percent);
  fmt::print("    {:<28} {:>10} {:>10}\n", "metric", "recorded", "rendered");
  print_metric("peak toward +selection [N]", c.recorded.peak_toward_positive_n,
               c.rendered.peak_toward_positive_n, 1.0, 1);
  print_metric("peak toward -selection [N]", c.recorded.peak_toward_negative_n,
               c.rendered.peak_toward_negative_n, 1.0, 1);
  if (r.worst_rms_percent) {
    fmt::print("\nworst gear RMS: {:.2f} % of the gear's peak force; along the travel {:.2f} %\n",
               *r.worst_rms_percent, r.worst_travel_rms_percent.value_or(0.0));
    // The headline: what a driver feels, against what a driver can tell apart.
    const double threshold = validation::kDiscriminationThresholdPercent;
    fmt::print(
        "what a driver feels (differences under {:g} % go unnoticed, Giacomin and Mackenzie "
        "2001):\n  force-travel curves: worst {:.2f} % ({}), {}\n",
        threshold, r.worst_branch_travel_percent.value_or(0.0), r.worst_branch,
        r.worst_branch_travel_percent.value_or(0.0) <= threshold ? "within the threshold"
                                                                 : "noticeable");
    if (r.metrics_compared > 0) {
      fmt::print("  shift-quality metrics: {} of {} within {:g} %; worst {:.1f} % ({})\n",
                 r.metrics_within_threshold, r.metrics_compared, threshold,
                 r.worst_metric_percent.value_or(0.0), r.worst_metric);
    }
  } else {
    fmt::print("\nno engagement of any gear of {} found in the recording\n", r.profile);
  }
}

}  // namespace

void add_validate_command(CLI::App& parent, Action& action) {
  auto args = std::make_shared<ValidateArgs>();
  CLI::App* cmd = parent.add_subcommand(
      "validate",
      "Replay a recording on a rendered gearbox profile and compare rendered with recorded "
      "force: RMS per gear and phase, and shift-quality metrics side by side.");
  cmd->add_option("--profile", args->profile,
                  "Gearbox profile: a built-in name (" +
                      fmt::format("{}", fmt::join(io::embedded_gearbox_names(), ", ")) +
                      ") or a TOML file")
      ->required();
  cmd->add_option("--recording", args->recording,
                  "Recording CSV (docs/recording-format.md) to replay")
      ->required();
  cmd->add_flag("--json", args->json, "Print one JSON object on stdout instead of the tables");
  cmd->add_option("--seed", args->options.seed, "Seed for the simulated device's sensor noise")
      ->check(non_negative_integer())
      ->default_str("1");
  cmd->add_option("--max-rms-percent", args->max_rms_percent,
                  "Exit with status 1 if any gear's RMS error exceeds this % of its peak force "
                  "(acceptance: 3.2)");
  cmd->add_option("--max-travel-rms-percent", args->max_travel_rms_percent,
                  "Exit with status 1 if any gear's error along the travel (force-travel "
                  "characteristics, docs/validation.md) exceeds this % of its peak force");
  cmd->add_option("--device", args->options.device, "Device preset name or TOML file to replay on")
      ->default_str(std::string(io::kDefaultDevicePreset));
  cmd->add_option("--method", args->options.stability,
                  "Stability method on the stiff part (docs/stability.md)")
      ->default_str(args->options.stability);
  cmd->add_option("--rendered", args->rendered_path,
                  "Also write the rendered recording (same format and time base) here");
  cmd->add_flag("--progress", args->progress,
                "Show the progress bar on stderr even when it is not a terminal");
  add_force_flag(cmd, args->force);

  cmd->callback([cmd, args, &action]() {
    const bool has_limit = cmd->count("--max-rms-percent") > 0;
    const bool has_travel_limit = cmd->count("--max-travel-rms-percent") > 0;
    action = [args, has_limit, has_travel_limit]() {
      // A limit beyond 100 % of the peak force accepts any profile.
      constexpr ValueRange kPercent = positive_up_to(100.0, "% (e.g. 3.2)");
      const auto check_limit = [&](bool given, double percent, const char* option) {
        if (given) {
          require_in_range(option, percent, kPercent);
        }
      };
      check_limit(has_limit, args->max_rms_percent, "--max-rms-percent");
      check_limit(has_travel_limit, args->max_travel_rms_percent, "--max-travel-rms-percent");
      io::CommandFiles files;
      files.named_input(args->profile);
      files.input(args->recording);
      files.named_input(args->options.device);
      files.output_file(args->rendered_path, "--rendered");
      files.check(args->force);
      ProgressBar bar(args->progress);
      bar.update(0.0, "reading " + args->recording);
      const gearbox::GearboxProfile profile = io::load_gearbox_profile(args->profile, "--profile");
      const io::Recording recording = io::read_recording(args->recording, &g_stop_requested);
      const validation::Validation v = validation::validate_profile(
          profile, recording, args->options,
          [&bar](double fraction, std::string_view stage) { bar.update(fraction, stage); },
          &g_stop_requested);
      bar.finish();
      if (!args->rendered_path.empty()) {
        io::write_recording(args->rendered_path, v.replay.rendered);
      }
      const bool exceeded_time = has_limit && v.report.worst_rms_percent &&
                                 *v.report.worst_rms_percent > args->max_rms_percent;
      const bool exceeded_travel =
          has_travel_limit && v.report.worst_travel_rms_percent &&
          *v.report.worst_travel_rms_percent > args->max_travel_rms_percent;
      const bool exceeded = exceeded_time || exceeded_travel;
      if (args->json) {
        nlohmann::json j = validation::to_json(v);
        j["max_rms_percent"] = has_limit ? nlohmann::json(args->max_rms_percent) : nullptr;
        j["max_travel_rms_percent"] =
            has_travel_limit ? nlohmann::json(args->max_travel_rms_percent) : nullptr;
        j["within_limit"] = !exceeded;
        std::puts(j.dump(2).c_str());
      } else {
        print_report(v, *args);
        if (has_limit) {
          fmt::print("limit {:g} %: {}\n", args->max_rms_percent,
                     exceeded_time ? "EXCEEDED" : "ok");
        }
        if (has_travel_limit) {
          fmt::print("limit along the travel {:g} %: {}\n", args->max_travel_rms_percent,
                     exceeded_travel ? "EXCEEDED" : "ok");
        }
      }
      for (const std::string& warning : validation::validation_warnings(v, profile)) {
        std::fprintf(stderr, "gearshift: warning: %s\n", warning.c_str());
      }
      std::fflush(stdout);
      return exceeded ? kExitFault : kExitOk;
    };
  });
}

}  // namespace gearshift::app
