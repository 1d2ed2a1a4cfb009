// gearshift extract REC.csv [MORE.csv ...] --pattern NAME|FILE -o PROFILE.toml
//                  [--allow-missing] [--progress] [--json]
// Recordings -> a complete gearbox profile (docs/extraction.md): segments
// the recordings, measures the gates, engaged positions and synchronization,
// fits the branches and selection curves, and writes the profile only at the
// end, atomically, after it has been parsed back.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/core/text.hpp"
#include "gearshift/extract/extraction.hpp"
#include "gearshift/extract/segmentation.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/io/command_files.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/io/gearbox_writer.hpp"
#include "gearshift/io/recording.hpp"
#include "progress_bar.hpp"

namespace gearshift::app {
namespace {

struct ExtractArgs {
  std::vector<std::string> recordings;
  std::string pattern;
  std::string output;
  bool allow_missing{false};
  bool progress{false};
  bool json{false};
  bool force{false};
};

nlohmann::json to_json(const extract::ExtractionResult& result, const ExtractArgs& args) {
  nlohmann::json out{
      {"pattern", args.pattern}, {"output", args.output}, {"recordings", args.recordings}};
  out.update(extract::to_json(result));
  return out;
}

void print_summary(const extract::ExtractionResult& result, const ExtractArgs& args) {
  fmt::print("{}: {} recording(s), {} samples, pattern {} -> {}\n\n", result.profile.name,
             args.recordings.size(), result.samples, args.pattern, args.output);
  fmt::print("  {:<6} {:>10}  {:<12} {:>11}\n", "plane", "selection", "from", "engagements");
  for (const extract::PlaneResult& plane : result.planes) {
    fmt::print("  {:<6} {:>+7.2f} mm  {:<12} {:>11}\n", plane.name,
               printable(plane.selection_m * 1e3, 2), extract::to_string(plane.source),
               plane.engagements);
  }
  fmt::print("\n  {:<4} {:<6} {:>3} {:>5} {:>9} {:>8} {:>10} {:>12} {:>8} {:>10}\n", "gear",
             "plane", "dir", "reps", "engaged", "dynamic", "sync peak", "sync impulse", "blocker",
             "knots");
  fmt::print("  {:<4} {:<6} {:>3} {:>5} {:>9} {:>8} {:>10} {:>12} {:>8} {:>10}\n", "", "", "",
             "used", "[mm]", "reps", "[N]", "[N s]", "[N/mm]", "push/pull");
  for (const extract::GearResult& gear : result.gears) {
    const std::string reps =
        gear.from_pattern ? "-"
                          : fmt::format("{}/{}", gear.used_repetitions, gear.repetitions.size());
    fmt::print("  {:<4} {:<6} {:>3} {:>5} {:>9.2f} {:>8} {:>10} {:>12} {:>8} {:>10}{}\n", gear.name,
               gear.plane, gear.direction > 0 ? "+" : "-", reps, gear.engaged_m * 1e3,
               gear.dynamic_repetitions,
               gear.sync_peak_n ? fmt::format("{:.1f}", *gear.sync_peak_n) : "-",
               gear.sync_impulse_n_s ? fmt::format("{:.3f}", *gear.sync_impulse_n_s) : "-",
               gear.blocker_stiffness_n_per_m
                   ? fmt::format("{:.0f}", *gear.blocker_stiffness_n_per_m * 1e-3)
                   : "-",
               fmt::format("{}/{}", gear.push_knots, gear.pull_knots),
               gear.from_pattern ? "  (pattern: no data)" : "");
  }
  if (result.crossgate_measured) {
    fmt::print("\n  selection: crossgate fitted to {} samples, {} knots", result.crossgate_samples,
               result.crossgate_knots);
  } else {
    fmt::print("\n  selection: the pattern's curves (no crossgate registrations), {} knots",
               result.crossgate_knots);
  }
  if (result.reverse_knots > 0) {
    fmt::print(", reverse crossing {} knots", result.reverse_knots);
  }
  fmt::print("\n");
}

}  // namespace

void add_extract_command(CLI::App& parent, Action& action) {
  auto args = std::make_shared<ExtractArgs>();
  CLI::App* cmd = parent.add_subcommand(
      "extract",
      "Extract a complete gearbox profile from recordings (docs/extraction.md): gates, engaged "
      "positions, synchronization, fitted branches and selection curves.");
  cmd->add_option("recordings", args->recordings,
                  "Recording files (docs/recording-format.md), any number")
      ->required();
  cmd->add_option("--pattern", args->pattern,
                  "Shift pattern: a gearbox name (c635, c514, c510) or profile file; gives the "
                  "gears and every value the recordings cannot measure")
      ->required();
  cmd->add_option("-o,--output", args->output, "Profile file to write (TOML)")->required();
  cmd->add_flag("--allow-missing", args->allow_missing,
                "Take the pattern's values for a gear without data (warning) instead of failing");
  cmd->add_flag("--progress", args->progress,
                "Show the progress bar on stderr even when it is not a terminal");
  cmd->add_flag("--json", args->json, "Print one JSON object on stdout instead of the summary");
  add_force_flag(cmd, args->force);
  cmd->callback([args, &action]() {
    action = [args]() {
      io::CommandFiles files;
      for (const std::string& recording : args->recordings) {
        files.input(recording);
      }
      files.named_input(args->pattern);
      files.output_file(args->output, "-o");
      files.check(args->force);
      const gearbox::GearboxProfile pattern = io::load_gearbox_profile(args->pattern, "--pattern");
      ProgressBar bar(args->progress);
      std::vector<io::Recording> recordings;
      recordings.reserve(args->recordings.size());
      for (std::size_t i = 0; i < args->recordings.size(); ++i) {
        bar.update(0.05 * static_cast<double>(i) / static_cast<double>(args->recordings.size()),
                   "reading " + args->recordings[i]);
        recordings.push_back(io::read_recording(args->recordings[i], &g_stop_requested));
      }
      extract::ExtractionOptions options;
      options.allow_missing_gears = args->allow_missing;
      const extract::ExtractionResult result = extract::extract_profile(
          recordings, pattern, options,
          [&bar](double fraction, std::string_view stage) {
            bar.update(0.05 + 0.95 * fraction, stage);
          },
          &g_stop_requested);
      bar.update(1.0, "writing " + args->output);
      bar.finish();
      io::write_gearbox_profile(args->output, result.profile);
      for (const std::string& warning : result.warnings) {
        std::fprintf(stderr, "gearshift: warning: %s\n", warning.c_str());
      }
      if (args->json) {
        std::puts(to_json(result, *args).dump(2).c_str());
      } else {
        print_summary(result, *args);
      }
      return kExitOk;
    };
  });
}

}  // namespace gearshift::app
