// gearshift record: synthetic recordings from the lumped gearbox model.
//   gearshift record --model FILE|NAME --maneuver SPEC --repetitions N -o rec.csv
//                    [--seed S] [--rate HZ] [--grip NAME] [--json]
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <string_view>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/io/command_files.hpp"
#include "gearshift/io/recording.hpp"
#include "gearshift/session/recorder.hpp"
#include "gearshift/sim/hand.hpp"
#include "progress_bar.hpp"

namespace gearshift::app {
namespace {

struct RecordArgs {
  session::RecorderOptions options;
  std::string output;
  bool json{false};
  bool progress{false};
  bool force{false};
};

std::size_t count_synchronized(const session::RecordingTruth& truth) {
  std::size_t count = 0;
  for (const session::EngagementTruth& e : truth.engagements) {
    count += e.synchronized ? 1 : 0;
  }
  return count;
}

}  // namespace

void add_record_command(CLI::App& parent, Action& action) {
  auto args = std::make_shared<RecordArgs>();
  CLI::App* cmd = parent.add_subcommand(
      "record",
      "Record a synthetic gearshift measurement from the lumped physics model (docs/recorder.md).");
  cmd->add_option("--model", args->options.model,
                  "Gearbox model: a shipped model's name (c635, c514: data/models, compiled "
                  "in) or a path to a model TOML file")
      ->required();
  cmd->add_option("--maneuver", args->options.maneuver,
                  "Steps separated by ';': static:G1,G2,... | dynamic:G1,G2,... (G a gear or all) "
                  "| crossgate")
      ->required();
  cmd->add_option("--repetitions", args->options.repetitions,
                  "Engagements per gear (sweeps for crossgate), 1-100")
      ->default_str("1");
  cmd->add_option("-o,--output", args->output, "Recording CSV to write (atomically)")->required();
  cmd->add_option("--seed", args->options.seed,
                  "Seed for the trial variability and the sensor noise (same seed, same file)")
      ->check(non_negative_integer())
      ->default_str("1");
  cmd->add_option("--rate", args->options.rate_hz, "Sample rate of the recording in Hz (50-20000)")
      ->default_str("1000");
  std::string grips;
  for (const sim::GripPreset& g : sim::grip_presets()) {
    grips += (grips.empty() ? "" : ", ") + g.name;
  }
  cmd->add_option("--grip", args->options.grip, "Operator grip preset: " + grips)
      ->default_str(args->options.grip);
  cmd->add_option("--speed-variation", args->options.speed_variation,
                  "Trial-to-trial spread of the operator's move speeds, a relative half range "
                  "in [0, 0.9] (passes at different speeds are what stability identify "
                  "--recording fits the damping from)")
      ->default_str("0.15");
  cmd->add_option("--force-noise-n", args->options.force_noise_n,
                  "Load cell noise: Gaussian standard deviation per axis, N (0: none)")
      ->default_str("1.5");
  cmd->add_option("--position-noise-m", args->options.position_noise_m,
                  "Position sensor noise: Gaussian standard deviation per axis, m (0: none)")
      ->default_str("5e-05");
  cmd->add_flag("--json", args->json, "Print one JSON object (summary and truth) on stdout");
  cmd->add_flag("--progress", args->progress,
                "Show the progress bar on stderr even when it is not a terminal");
  add_force_flag(cmd, args->force);

  cmd->callback([args, &action]() {
    action = [args]() {
      const auto check_noise = [](double value, double max, const char* option) {
        if (!std::isfinite(value) || value < 0.0 || value > max) {
          throw InputError(option, "expected a standard deviation in [0, " +
                                       fmt::format("{:g}", max) + "], got " +
                                       fmt::format("{:g}", value));
        }
      };
      check_noise(args->options.force_noise_n, 50.0, "--force-noise-n");
      check_noise(args->options.position_noise_m, 0.005, "--position-noise-m");
      if (args->output.empty()) {
        throw InputError("--output", "expected a file name for the recording");
      }
      io::CommandFiles files;
      files.named_input(args->options.model);
      files.output_file(args->output, "-o");
      files.check(args->force);
      ProgressBar bar(args->progress);
      bar.update(0.0, "loading " + args->options.model);
      const session::RecordResult result = session::record(
          args->options,
          [&bar](double fraction, std::string_view stage) { bar.update(fraction, stage); },
          &g_stop_requested);
      bar.finish();
      io::write_recording(args->output, result.recording);
      const std::size_t samples = result.recording.size();
      if (args->json) {
        const nlohmann::json out = {{"output", args->output},
                                    {"samples", samples},
                                    {"duration_s", result.duration_s},
                                    {"rate_hz", args->options.rate_hz},
                                    {"seed", args->options.seed},
                                    {"engagements", result.truth.engagements.size()},
                                    {"truth", session::to_json(result.truth)}};
        std::puts(out.dump(2).c_str());
      } else {
        fmt::print(
            "gearshift record: {} samples, {:.2f} s at {} Hz, {} engagements ({} synchronized) "
            "-> {}\n",
            samples, result.duration_s, args->options.rate_hz, result.truth.engagements.size(),
            count_synchronized(result.truth), args->output);
      }
      std::fflush(stdout);
      return kExitOk;
    };
  });
}

}  // namespace gearshift::app
