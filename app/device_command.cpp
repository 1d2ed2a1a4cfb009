// gearshift device list | show NAME|FILE: the device presets and what they can do.
#include <algorithm>
#include <array>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gearshift/core/constants.hpp"
#include "gearshift/io/command_files.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/session/simulation_session.hpp"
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

// One preset's figures of the comparison, at the knob.
struct Compared {
  sim::LeverModel model;
  std::array<double, device::kAxisCount> peak_force_n{};
  std::array<double, device::kAxisCount> resolution_um{};
  std::array<double, device::kAxisCount> apparent_mass_kg{};
  std::array<double, device::kAxisCount> coulomb_n{};
  std::array<double, device::kAxisCount> damping_n_s_per_m{};
  // Per supported rate (ascending), per axis: the stiffest passive wall.
  std::vector<double> rates_hz;
  std::vector<std::array<double, device::kAxisCount>> passive_wall_n_per_m;
  std::vector<std::array<std::string, device::kAxisCount>> passive_wall_limit;
};

Compared compare_figures(const std::string& name) {
  Compared c{io::load_device_preset(name), {}, {}, {}, {}, {}, {}, {}, {}};
  const device::DeviceCapabilities caps = c.model.capabilities();
  const double radius = caps.geometry.radius_m();
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    c.peak_force_n[i] = caps.axes[i].peak_joint_torque_nm() / radius;
    c.resolution_um[i] = caps.axes[i].joint_resolution_rad() * radius * 1e6;
    c.apparent_mass_kg[i] = c.model.axes[i].joint_inertia_kg_m2() / (radius * radius);
    c.coulomb_n[i] = caps.axes[i].coulomb_friction_nm / radius;
    c.damping_n_s_per_m[i] = caps.axes[i].viscous_damping_nm_s_per_rad / (radius * radius);
  }
  std::vector<double> periods = caps.supported_cycle_times_s;
  std::sort(periods.rbegin(), periods.rend());
  for (const double period : periods) {
    const double rate = 1.0 / period;
    const auto assumed = session::device_assumptions(caps, nullptr, rate);
    c.rates_hz.push_back(rate);
    c.passive_wall_n_per_m.push_back(
        {assumed[0].largest_passive_wall_n_per_m, assumed[1].largest_passive_wall_n_per_m});
    c.passive_wall_limit.push_back({assumed[0].passive_wall_limit, assumed[1].passive_wall_limit});
  }
  return c;
}

// gearshift device compare A B: the thesis's comparison of its two
// simulators (4.1.2.1) as a table.
int compare(const std::string& a_name, const std::string& b_name, bool json) {
  const std::array<Compared, 2> c{compare_figures(a_name), compare_figures(b_name)};
  const char* axes[device::kAxisCount] = {"selection", "engagement"};
  if (json) {
    nlohmann::json out = nlohmann::json::array();
    for (const Compared& d : c) {
      nlohmann::json walls = nlohmann::json::array();
      for (std::size_t r = 0; r < d.rates_hz.size(); ++r) {
        walls.push_back({{"rate_hz", d.rates_hz[r]},
                         {"selection_n_per_m", d.passive_wall_n_per_m[r][0]},
                         {"engagement_n_per_m", d.passive_wall_n_per_m[r][1]},
                         {"selection_limit", d.passive_wall_limit[r][0]},
                         {"engagement_limit", d.passive_wall_limit[r][1]}});
      }
      nlohmann::json device = {{"device", d.model.name}, {"largest_passive_wall", walls}};
      for (std::size_t i = 0; i < device::kAxisCount; ++i) {
        device[axes[i]] = {{"peak_knob_force_n", d.peak_force_n[i]},
                           {"resolution_um", d.resolution_um[i]},
                           {"apparent_mass_kg", d.apparent_mass_kg[i]},
                           {"coulomb_friction_n", d.coulomb_n[i]},
                           {"damping_n_s_per_m", d.damping_n_s_per_m[i]}};
      }
      out.push_back(device);
    }
    std::puts(nlohmann::json{{"devices", out}}.dump(2).c_str());
    return kExitOk;
  }
  fmt::print("{:<34} {:>22} {:>22}\n", "at the knob, selection / engagement", c[0].model.name,
             c[1].model.name);
  const auto row = [&](const char* label, const std::array<double, 2>& a,
                       const std::array<double, 2>& b, const char* format) {
    const auto pair = [&](const std::array<double, 2>& v) {
      return fmt::format(fmt::runtime(std::string(format) + " / " + format), v[0], v[1]);
    };
    fmt::print("{:<34} {:>22} {:>22}\n", label, pair(a), pair(b));
  };
  row("peak force [N]", c[0].peak_force_n, c[1].peak_force_n, "{:.1f}");
  row("resolution [um]", c[0].resolution_um, c[1].resolution_um, "{:.3f}");
  row("apparent mass [kg]", c[0].apparent_mass_kg, c[1].apparent_mass_kg, "{:.3f}");
  row("Coulomb friction [N]", c[0].coulomb_n, c[1].coulomb_n, "{:.3f}");
  row("damping [N s/m]", c[0].damping_n_s_per_m, c[1].damping_n_s_per_m, "{:.3f}");
  std::vector<double> rates = c[0].rates_hz;
  rates.insert(rates.end(), c[1].rates_hz.begin(), c[1].rates_hz.end());
  std::sort(rates.begin(), rates.end());
  rates.erase(std::unique(rates.begin(), rates.end()), rates.end());
  for (const double rate : rates) {
    std::array<std::string, 2> cells;
    for (std::size_t d = 0; d < 2; ++d) {
      const auto at = std::find(c[d].rates_hz.begin(), c[d].rates_hz.end(), rate);
      if (at == c[d].rates_hz.end()) {
        cells[d] = "(rate not supported)";
        continue;
      }
      const auto& wall =
          c[d].passive_wall_n_per_m[static_cast<std::size_t>(at - c[d].rates_hz.begin())];
      cells[d] = fmt::format("{:.0f} / {:.0f}", wall[0], wall[1]);
    }
    fmt::print("{:<34} {:>22} {:>22}\n", fmt::format("passive wall at {:g} Hz [N/m]", rate),
               cells[0], cells[1]);
  }
  fmt::print(
      "(passive wall: the stiffest virtual wall with no damping that the device's own "
      "damping, friction and encoder keep passive: stability::check_passivity, "
      "docs/stability.md)\n");
  return kExitOk;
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
  auto pair = std::make_shared<std::vector<std::string>>();
  auto json = std::make_shared<bool>(false);
  CLI::App* compare_cmd = cmd->add_subcommand(
      "compare",
      "Compare two presets at the knob (the thesis's comparison of its simulators, 4.1.2.1): "
      "peak force, resolution, apparent mass, friction, the largest passive wall per rate");
  compare_cmd->add_option("presets", *pair, "Two preset names or TOML files")
      ->required()
      ->expected(2);
  compare_cmd->add_flag("--json", *json, "Print JSON");
  compare_cmd->callback([pair, json, &action]() {
    action = [pair, json]() {
      io::CommandFiles files;
      files.named_input((*pair)[0]);
      files.named_input((*pair)[1]);
      files.check(false);
      return compare((*pair)[0], (*pair)[1], *json);
    };
  });
  show_cmd->callback([target, &action]() {
    action = [target]() {
      show(io::load_device_preset(*target));
      return kExitOk;
    };
  });
}

}  // namespace gearshift::app
