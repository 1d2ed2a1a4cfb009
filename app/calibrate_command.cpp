// gearshift calibrate ripple|torque|gravity|friction|bode|all: the
// procedures of calibration/ on a device, their figures with uncertainties,
// and the calibration file simulate, run and serve load (docs/calibration.md).
#include <algorithm>
#include <cstdio>
#include <ctime>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gearshift/calibration/bench.hpp"
#include "gearshift/calibration/calibration_file.hpp"
#include "gearshift/calibration/procedures.hpp"
#include "gearshift/io/command_files.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/report/calibration_report.hpp"
#include "gearshift/session/device_session.hpp"
#include "gearshift/session/simulation_session.hpp"

namespace gearshift::app {
namespace {

struct CalibrateArgs {
  std::string procedure;
  std::string device{io::kDefaultDevicePreset};
  std::string plant;
  std::string prior;
  std::string output;
  double rate_hz{0.0};
  double mass_kg{0.05};
  double torque_fraction{0.3};
  std::uint64_t seed{0x5eed};
  bool yes{false};
  bool json{false};
  bool force{false};
};

// The joint torque a procedure's loop may use: a fraction of the peak
// (assumption: enough for the ripple weights at half the rated torque and
// the loop, far below what hurts a hand).
constexpr ValueRange kTorqueFraction{.min = 0.05, .max = 0.5};
constexpr ValueRange kRate{.min = 100.0, .max = 10000.0, .unit = "Hz"};
// A string and a pulley hold grams to kilograms at a knob (assumption).
constexpr ValueRange kMass{.min = 0.005, .max = 5.0, .unit = "kg"};

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

// The header and report::calibration_json's sections (the report's data).
nlohmann::json to_json(const calibration::Calibration& c) {
  nlohmann::json out = report::calibration_json(c);
  out["date"] = c.date;
  out["device"] = c.device;
  out["rate_hz"] = c.rate_hz;
  out["plant"] = c.plant;
  out["gearshift_version"] = c.gearshift_version;
  return out;
}

// "0.0599 +- 4.1e-05": the figure and its standard uncertainty.
std::string pm(const calibration::Estimate& e, const char* format) {
  return fmt::format(fmt::runtime(std::string(format) + " +- {:.2g}"), e.value, e.uncertainty);
}

void print(const calibration::Calibration& c, const std::vector<calibration::Procedure>& ran) {
  const char* names[device::kAxisCount] = {"selection", "engagement"};
  fmt::print("calibration of {} at {:g} Hz{}\n", c.device, c.rate_hz,
             c.plant.empty() ? "" : " (simulated plant: " + c.plant + ")");
  const auto did = [&](calibration::Procedure p) {
    return std::find(ran.begin(), ran.end(), p) != ran.end();
  };
  if (did(calibration::Procedure::Torque) && c.torque) {
    fmt::print("  torque coefficient (applied / commanded, {:g} kg at the knob):\n",
               c.torque->mass_kg);
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      fmt::print("    {:<10} {}\n", names[i], pm(c.torque->coefficient[i], "{:.4f}"));
    }
  }
  if (did(calibration::Procedure::Ripple) && c.ripple) {
    fmt::print("  ripple and cogging (residual after compensation / before):\n");
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      fmt::print("    {:<10} cogging {:.4f} N*m rms, ripple {:.2f} % rms, residual {:.2f} %\n",
                 names[i], c.ripple->map.axes[i].cogging_nm.rms(),
                 100.0 * c.ripple->map.axes[i].ripple.rms(),
                 100.0 * c.ripple->residual_fraction[i]);
    }
  }
  if (did(calibration::Procedure::Gravity) && c.gravity) {
    fmt::print("  gravity (lever mass x centre-of-mass distance): {} kg*m\n",
               pm(c.gravity->mass_times_com_kg_m, "{:.5f}"));
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      fmt::print("    {:<10} {} kg*m\n", names[i], pm(c.gravity->per_axis[i], "{:.5f}"));
    }
  }
  if (did(calibration::Procedure::Friction) && c.friction) {
    fmt::print("  friction at the joints (passes at {} rad/s):\n",
               fmt::join(c.friction->speeds_rad_s, ", "));
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      const calibration::AxisFriction& f = c.friction->axes[i];
      fmt::print("    {:<10} Coulomb {} N*m, viscous {} N*m*s/rad\n", names[i],
                 pm(f.coulomb_nm, "{:.4f}"), pm(f.viscous_nm_s_per_rad, "{:.5f}"));
    }
  }
  if (did(calibration::Procedure::Bode) && c.bode) {
    fmt::print("  frequency response (carrier {:g} rad/s, delay {:.2f} ms):\n",
               c.bode->carrier_speed_rad_s, 1e3 * c.bode->delay_s);
    if (!c.ripple) {
      fmt::print(
          "    note: measured without a ripple map: the motors' cogging disturbs the response; "
          "run ripple first (calibrate all does, or --calibration with a [ripple] map)\n");
    }
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      const calibration::AxisBode& b = c.bode->axes[i];
      fmt::print("    {:<10} inertia {} kg*m^2, damping {} N*m*s/rad, stiffness {} N*m/rad\n",
                 names[i], pm(b.inertia_kg_m2, "{:.5f}"), pm(b.damping_nm_s_per_rad, "{:.5f}"),
                 pm(b.stiffness_nm_per_rad, "{:.3f}"));
      std::string row;
      for (std::size_t k = 0; k < b.frequency_hz.size(); ++k) {
        row += fmt::format("{}{:g} Hz {:.1f} dB {:.0f} deg", k == 0 ? "" : "; ", b.frequency_hz[k],
                           b.magnitude_db[k], b.phase_deg[k]);
      }
      fmt::print("      {}\n", row);
    }
  }
}

}  // namespace

std::shared_ptr<const calibration::Calibration> load_calibration_option(const std::string& path) {
  if (path.empty()) {
    return nullptr;
  }
  return std::make_shared<const calibration::Calibration>(calibration::load_calibration(path));
}

void add_calibrate_command(CLI::App& parent, Action& action) {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* cmd = parent.add_subcommand(
      "calibrate",
      "Measure the device: torque coefficient, ripple map, gravity, friction, frequency response "
      "(docs/calibration.md); writes the calibration file simulate, run and serve load");
  cmd->add_option("procedure", args->procedure,
                  "ripple, torque, gravity, friction, bode, or all (in that order: torque, "
                  "ripple, gravity, friction, bode)")
      ->required();
  cmd->add_option("--device", args->device,
                  "The device preset (" +
                      fmt::format("{}", fmt::join(io::embedded_preset_names(), ", ")) +
                      " or a TOML file); the simulated lever runs it")
      ->default_str(std::string(io::kDefaultDevicePreset));
  cmd->add_option("--plant", args->plant,
                  "Simulated only: the lever the simulation runs when the preset is not its truth "
                  "(a test of a wrong preset; its drives take the preset's torque constant)");
  cmd->add_option("--calibration", args->prior,
                  "An earlier calibration of this device: its results are used (torque "
                  "coefficient, ripple map) and kept beside the new ones in -o");
  cmd->add_option("-o,--output", args->output, "Write the calibration file here (TOML)");
  cmd->add_option("--rate", args->rate_hz,
                  "Control rate of the procedures, Hz (default: the "
                  "preset's)");
  cmd->add_option("--mass", args->mass_kg,
                  "torque: the mass hung at the knob, kg (the thesis's 50 g)")
      ->default_str("0.05");
  cmd->add_option("--torque-limit", args->torque_fraction,
                  "The procedures' torque limit, a fraction of each joint's peak torque")
      ->default_str("0.3");
  cmd->add_option("--seed", args->seed, "Noise seed of the simulated lever")
      ->check(non_negative_integer());
  cmd->add_flag("--yes", args->yes,
                "Confirm that the device may move by itself (required for a device that is not "
                "simulated)");
  cmd->add_flag("--json", args->json, "Print one JSON object instead of the summary");
  add_force_flag(cmd, args->force);
  cmd->callback([cmd, args, &action]() {
    const bool rate_given = cmd->count("--rate") > 0;
    action = [args, rate_given]() {
      const std::vector<calibration::Procedure> procedures =
          calibration::parse_procedures(args->procedure, "procedure");
      if (session::ethercat_interface(args->device)) {
        // The procedures run on device::Device; a bench for the bus (the
        // drives' own wall-clock cycle, the operator fitting the mass when
        // asked) is not built yet.
        if (!args->yes) {
          throw InputError("--yes", "the device '" + args->device +
                                        "' is not simulated and moves by itself during "
                                        "calibration: keep hands off the knob and confirm with "
                                        "--yes");
        }
        throw InputError("--device",
                         "calibration runs on the simulated lever only in this "
                         "version; a bus device is not supported yet");
      }
      if (rate_given) {
        require_in_range("--rate", args->rate_hz, kRate);
      }
      require_in_range("--torque-limit", args->torque_fraction, kTorqueFraction);
      require_in_range("--mass", args->mass_kg, kMass);
      io::CommandFiles files;
      files.named_input(args->device);
      files.named_input(args->plant);
      if (!args->prior.empty()) {
        files.input(args->prior);
      }
      files.output_file(args->output, "--output");
      files.check(args->force);

      const sim::LeverModel preset = io::load_device_preset(args->device, "--device");
      const sim::LeverModel plant =
          args->plant.empty()
              ? preset
              : calibration::plant_with_preset_drives(
                    io::load_device_preset(args->plant, "--plant"), preset, "--plant");
      std::optional<calibration::Calibration> prior;
      if (!args->prior.empty()) {
        prior = calibration::load_calibration(args->prior);
        calibration::require_device(*prior, preset.name, args->prior);
      }
      calibration::ProcedureSettings settings;
      // A rate the device runs at (the sessions' own check), else its default.
      settings.rate_hz = session::resolve_control_rate(
          preset, rate_given ? std::optional<double>(args->rate_hz) : std::nullopt);
      settings.torque.mass_kg = args->mass_kg;
      settings.safety.torque_fraction = args->torque_fraction;
      calibration::SimulatedBench bench(preset, plant, args->seed);
      calibration::Calibration result;
      try {
        result = calibration::run_procedures(bench, procedures, settings, prior ? &*prior : nullptr,
                                             &g_stop_requested);
      } catch (const calibration::Aborted& aborted) {
        // The device is at zero torque and disabled; nothing was written.
        std::fprintf(stderr, "gearshift: calibrate: %s\n", aborted.what());
        return aborted.cause() == calibration::AbortCause::StopRequested ? kExitInterrupted
                                                                         : kExitFault;
      }
      result.date = utc_now();
      result.device = preset.name;
      result.device_description = preset.description;
      result.plant = args->plant.empty() ? "" : plant.name;
      result.gearshift_version = GEARSHIFT_VERSION;
      result.command_line = command_line();
      if (!args->output.empty()) {
        calibration::write_calibration(args->output, result);
      }
      if (args->json) {
        nlohmann::json out = to_json(result);
        out["output"] = args->output;
        std::puts(out.dump(2).c_str());
      } else {
        print(result, procedures);
        if (!args->output.empty()) {
          fmt::print("  written: {}\n", args->output);
        }
      }
      std::fflush(stdout);
      return kExitOk;
    };
  });
}

}  // namespace gearshift::app
