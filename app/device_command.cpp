// gearshift device list | show NAME|FILE: the device presets and what they can do.
#include <memory>
#include <string>

#include <fmt/format.h>

#include "commands.hpp"
#include "gearshift/core/constants.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/sim/lever_model.hpp"

namespace gearshift::app {
namespace {

void show(const sim::LeverModel& model) {
  const device::DeviceCapabilities caps = model.capabilities();
  const double radius = caps.geometry.radius_m();
  fmt::print("{}: {}\n", model.name, model.description);
  fmt::print(
      "  lever {:.3f} m + knob {:.3f} m (R = {:.3f} m), default {:.0f} Hz, command delay {} "
      "cycle(s), {} physics sub-steps\n",
      caps.geometry.lever_length_m, caps.geometry.knob_height_m, radius, model.default_rate_hz,
      model.command_delay_cycles, model.physics_substeps);
  std::string rates;
  for (const double t : caps.supported_cycle_times_s) {
    rates += fmt::format("{}{:g}", rates.empty() ? "" : ", ", 1.0 / t);
  }
  fmt::print("  supported rates: {} Hz\n", rates);
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const sim::AxisModel& axis = model.axes[i];
    const device::AxisCapabilities& a = caps.axes[i];
    const double inertia = axis.joint_inertia_kg_m2();
    fmt::print("  {} (joint {}): {} | {} | ratio {:g}:1\n", a.name, i + 1, axis.motor.model,
               axis.amplifier.model, a.transmission_ratio);
    fmt::print(
        "    knob force: rated {:.1f} N, peak {:.1f} N; apparent knob mass {:.3f} kg; "
        "knob damping {:.3f} N s/m\n",
        a.rated_joint_torque_nm() / radius, a.peak_joint_torque_nm() / radius,
        inertia / (radius * radius), axis.friction.viscous_nm_s_per_rad / (radius * radius));
    fmt::print(
        "    encoder {:g} counts/motor rev -> {:.2f} um at the knob; joint range [{:+.3f}, "
        "{:+.3f}] rad\n",
        a.encoder_counts_per_motor_rev, a.joint_resolution_rad() * radius * 1e6, a.joint_min_rad,
        a.joint_max_rad);
  }
  for (const std::string& source : model.sources) {
    fmt::print("  source: {}\n", source);
  }
}

}  // namespace

void add_device_command(CLI::App& parent, Action& action) {
  CLI::App* cmd = parent.add_subcommand("device", "List and inspect device presets.");
  cmd->require_subcommand(1, 1);
  CLI::App* list = cmd->add_subcommand("list", "List the built-in device presets.");
  list->callback([&action]() {
    action = []() {
      for (const std::string& name : io::embedded_preset_names()) {
        const sim::LeverModel model = io::load_device_preset(name);
        fmt::print("{:<14} {}\n", name, model.description);
      }
      return kExitOk;
    };
  });
  auto target = std::make_shared<std::string>();
  CLI::App* show_cmd =
      cmd->add_subcommand("show", "Validate a preset (name or TOML file) and print its figures.");
  show_cmd->add_option("preset", *target, "Preset name or path to a TOML file")->required();
  show_cmd->callback([target, &action]() {
    action = [target]() {
      show(io::load_device_preset(*target));
      return kExitOk;
    };
  });
}

}  // namespace gearshift::app
