// gearshift report LOG.csv [--recording REC.csv] [--profile NAME|FILE] -o DIR
// A self-contained HTML report with figures (PNG, for papers) of a telemetry
// log: force vs position per gear, the knob path over the shift pattern,
// force and position over time, the stability experiments on the log's
// device and the shift-quality metrics, next to a recording if given
// (docs/report.md). The data is computed here (src/gearshift/report/report_data.hpp);
// Debian's python3 with matplotlib draws it.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gearshift/calibration/calibration_file.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/core/stopped.hpp"
#include "gearshift/io/command_files.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/report/calibration_report.hpp"
#include "gearshift/report/report_data.hpp"
#include "gearshift/report/report_writer.hpp"
#include "gearshift/sim/hand.hpp"
#include "gearshift/stability/method_factory.hpp"

namespace gearshift::app {
namespace {

struct ReportArgs {
  report::ReportOptions options;
  std::string calibration;
  std::string zwidth_methods{"none,tdpa,mmbpa"};
  bool no_stability{false};
  bool force{false};
};

// "none,tdpa:amax=200,vmin=0.001,mmbpa" -> none | tdpa:amax=200,vmin=0.001 |
// mmbpa: a piece with '=' but no ':' continues the previous spec's keys
// (stability/method_factory.hpp grammar), so specs with several keys survive
// the comma list.
std::vector<std::string> split_method_list(const std::string& text) {
  std::vector<std::string> methods;
  std::size_t begin = 0;
  while (begin <= text.size()) {
    const std::size_t end = std::min(text.find(',', begin), text.size());
    const std::string piece = text.substr(begin, end - begin);
    const bool continues = piece.find('=') != std::string::npos &&
                           piece.find(':') == std::string::npos && !methods.empty();
    if (continues) {
      methods.back() += "," + piece;
    } else if (!piece.empty()) {
      methods.push_back(piece);
    }
    begin = end + 1;
  }
  return methods;
}

constexpr int kMaxZwidthDampings = 20;

void check_stability_options(const report::StabilityGrid& grid) {
  bool known = false;
  std::string grips;
  for (const sim::GripPreset& g : sim::grip_presets()) {
    known = known || g.name == grid.grip;
    grips += (grips.empty() ? "" : ", ") + g.name;
  }
  if (!known) {
    throw InputError("--stability-grip",
                     fmt::format("unknown grip '{}'; expected one of {}", grid.grip, grips));
  }
  if (grid.zwidth_dampings > 0 && grid.zwidth_methods.empty()) {
    throw InputError("--zwidth-methods", "expected at least one method, e.g. none,tdpa,mmbpa");
  }
  for (const std::string& method : grid.zwidth_methods) {
    (void)stability::parse_method_spec(method, "--zwidth-methods");
  }
}

// report --calibration: a calibration file's figures and plots.
int run_calibration_report(const ReportArgs& args) {
  io::CommandFiles files;
  files.input(args.calibration);
  files.output_directory(args.options.output_dir, "-o", report::report_file_patterns());
  files.check(args.force);
  const calibration::Calibration calibration = calibration::load_calibration(args.calibration);
  const std::string python = report::python_interpreter();
  report::check_python(python);
  const nlohmann::json data = report::build_calibration_report_data(calibration, args.calibration);
  const report::WrittenReport written =
      report::write_report(data, args.options.output_dir, python, args.force, &g_stop_requested);
  fmt::print("report: {} figures of the calibration of {} ({:.1f} s)\n", data["figures"].size(),
             calibration.device, written.script_s);
  for (const nlohmann::json& note : data["notes"]) {
    fmt::print("  note: {}\n", note.get<std::string>());
  }
  fmt::print("report: {}\n", written.html_path);
  std::fflush(stdout);
  return kExitOk;
}

int run_report(const ReportArgs& args) {
  const auto start = std::chrono::steady_clock::now();
  report::ReportOptions options = args.options;
  options.stability.enabled = !args.no_stability;
  options.stability.zwidth_methods = split_method_list(args.zwidth_methods);
  // Cheap checks first: a refused directory or a missing tool is said before
  // the simulations run.
  io::CommandFiles files;
  files.input(options.log_path);
  files.input(options.recording_path);
  files.named_input(options.profile);
  files.named_input(options.device);
  files.output_directory(options.output_dir, "-o", report::report_file_patterns());
  files.check(args.force);
  check_stability_options(options.stability);
  const report::ReportInputs inputs = report::load_report_inputs(options, &g_stop_requested);
  const std::string python = report::python_interpreter();
  report::check_python(python);
  const nlohmann::json data = report::build_report_data(inputs, options, &g_stop_requested);
  throw_if_stopped(&g_stop_requested);  // the experiments stopped short: no report of that
  const report::WrittenReport written =
      report::write_report(data, options.output_dir, python, args.force, &g_stop_requested);
  const double total_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::size_t pngs = 0;
  for (const std::string& file : written.files) {
    pngs += file.size() > 4 && file.compare(file.size() - 4, 4, ".png") == 0 ? 1 : 0;
  }
  const nlohmann::json& gears = data["gears"];
  fmt::print("report: {} figures ({} gears), {} in {:.1f} s (plots {:.1f} s)\n", pngs,
             gears.is_object() ? gears["gears"].size() : 0,
             data["stability"].is_object() && data["stability"]["zwidth"].is_object()
                 ? fmt::format("stability {} wall runs",
                               data["stability"]["zwidth"]["runs"].get<int>() +
                                   static_cast<int>(data["stability"]["comparison"]["rows"].size()))
                 : std::string("no Z-width"),
             total_s, written.script_s);
  for (const nlohmann::json& note : data["notes"]) {
    fmt::print("  note: {}\n", note.get<std::string>());
  }
  fmt::print("report: {}\n", written.html_path);
  std::fflush(stdout);
  return kExitOk;
}

}  // namespace

void add_report_command(CLI::App& parent, Action& action) {
  auto args = std::make_shared<ReportArgs>();
  CLI::App* cmd = parent.add_subcommand(
      "report",
      "Write a self-contained HTML report with PNG figures of a telemetry log: force vs "
      "position per gear, the knob path over the shift pattern, force and position over time, "
      "the stability experiments and the shift-quality metrics, next to a recording "
      "(docs/report.md)");
  CLI::Option* log =
      cmd->add_option("log", args->options.log_path,
                      "Telemetry log CSV of gearshift simulate --log (docs/telemetry.md)");
  CLI::Option* calibration =
      cmd->add_option("--calibration", args->calibration,
                      "Instead of a log: a calibration file's figures and plots (gearshift "
                      "calibrate, docs/calibration.md)");
  log->excludes(calibration);
  cmd->add_option("-o,--output", args->options.output_dir,
                  "Report directory (created; one that holds anything needs --force, and then "
                  "only the report's files in it are replaced)")
      ->required();
  add_force_flag(cmd, args->force);
  cmd->add_option("--recording", args->options.recording_path,
                  "Recording CSV to show next to the log (docs/recording-format.md)");
  cmd->add_option("--profile", args->options.profile,
                  "Gearbox profile: a built-in name (" +
                      fmt::format("{}", fmt::join(io::embedded_gearbox_names(), ", ")) +
                      ") or a TOML file; default: the inputs' 'gearbox:' metadata");
  cmd->add_option("--device", args->options.device,
                  "Device preset of the log, for the stability experiments (default: the log's "
                  "'device:' metadata, else " +
                      std::string(io::kDefaultDevicePreset) + ")");
  cmd->add_option("--stability-grip", args->options.stability.grip,
                  "Grip of the simulated operator in the wall experiments")
      ->default_str(args->options.stability.grip);
  cmd->add_option("--zwidth-dampings", args->options.stability.zwidth_dampings,
                  "Wall dampings of the Z-width figure, 0 to 4 b (0: no Z-width)")
      ->default_str(std::to_string(args->options.stability.zwidth_dampings))
      ->check(integer_range(0, kMaxZwidthDampings))
      ->type_name(integer_range_name(0, kMaxZwidthDampings));
  cmd->add_option("--zwidth-methods", args->zwidth_methods,
                  "Stability methods of the Z-width figure, comma-separated (docs/stability.md)")
      ->default_str(args->zwidth_methods);
  cmd->add_flag("--no-stability", args->no_stability,
                "Leave out the stability experiments (comparison and Z-width)");
  cmd->callback([args, &action]() {
    action = [args]() {
      if (args->options.log_path.empty() && args->calibration.empty()) {
        throw InputError("log", "expected a telemetry log (LOG.csv) or --calibration CAL.toml");
      }
      try {
        return args->calibration.empty() ? run_report(*args) : run_calibration_report(*args);
      } catch (const report::ToolError& e) {
        std::fprintf(stderr, "gearshift: error: %s\n", e.what());
        return kExitFault;
      }
    };
  });
}

}  // namespace gearshift::app
