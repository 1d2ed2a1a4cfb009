// gearshift gearbox list | show NAME|FILE | check FILE [--device PRESET]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "commands.hpp"
#include "gearshift/core/text.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/io/device_preset.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/session/simulation_session.hpp"
#include "gearshift/sim/lever_model.hpp"

namespace gearshift::app {
namespace {

constexpr int kColumnWidth = 6;

// Shift pattern as an ASCII H: gears with direction +1 above the neutral
// lane, -1 below, one column per plane, the rest plane marked N.
void print_pattern(const gearbox::GearboxProfile& profile) {
  const std::size_t planes = profile.planes.size();
  const auto width = static_cast<std::size_t>(kColumnWidth) * planes + 1;
  std::string top(width, ' ');
  std::string stem_top(width, ' ');
  std::string lane(width, ' ');
  std::string stem_bottom(width, ' ');
  std::string bottom(width, ' ');
  for (std::size_t p = 0; p < planes; ++p) {
    const std::size_t column = static_cast<std::size_t>(kColumnWidth) * p + 3;
    const gearbox::GearProfile* up = profile.gear_in(p, +1);
    const gearbox::GearProfile* down = profile.gear_in(p, -1);
    if (up != nullptr) {
      top.replace(column, up->name.size(), up->name);
      stem_top[column] = '|';
    }
    if (down != nullptr) {
      bottom.replace(column, down->name.size(), down->name);
      stem_bottom[column] = '|';
    }
    lane[column] = p == profile.rest_plane ? 'N' : '+';
  }
  const std::size_t first = 3;
  const std::size_t last = static_cast<std::size_t>(kColumnWidth) * (planes - 1) + 3;
  for (std::size_t c = first; c <= last; ++c) {
    if (lane[c] == ' ') {
      lane[c] = '-';
    }
  }
  fmt::print("  {}\n  {}\n  {}   neutral lane\n  {}\n  {}\n", top, stem_top, lane, stem_bottom,
             bottom);
  std::string positions;
  for (const gearbox::Plane& plane : profile.planes) {
    positions += fmt::format(
        "{:>{}}", fmt::format("{:+.0f}", printable(plane.selection_m * 1e3, 0)), kColumnWidth);
  }
  fmt::print(" {}   plane selection [mm]\n", positions);
}

// Largest (sign = +1) or smallest (sign = -1) value of a curve on [from, to].
double extreme_over(const gearbox::Curve& curve, double from_m, double to_m, double sign) {
  constexpr int kSamples = 400;
  double best = -1e300;
  for (int i = 0; i <= kSamples; ++i) {
    best = std::max(best, sign * curve(from_m + (to_m - from_m) * i / kSamples));
  }
  return sign * best;
}

double max_over(const gearbox::Curve& curve, double from_m, double to_m) {
  return extreme_over(curve, from_m, to_m, +1.0);
}

double min_over(const gearbox::Curve& curve, double from_m, double to_m) {
  return extreme_over(curve, from_m, to_m, -1.0);
}

// The dog-teeth bump: the largest force after the first valley that follows
// the synchronizer's drop (so the tail of the plateau does not count).
double second_bump(const gearbox::GearProfile& gear) {
  constexpr int kSamples = 400;
  const double from = gear.sync_end_m;
  const double to = gear.engage_threshold_m;
  double previous = gear.push(from);
  bool past_valley = false;
  double bump = 0.0;
  for (int i = 1; i <= kSamples; ++i) {
    const double value = gear.push(from + (to - from) * i / kSamples);
    if (!past_valley && value > previous) {
      past_valley = true;
    }
    if (past_valley) {
      bump = std::max(bump, value);
    }
    previous = value;
  }
  return bump;
}

double mean_hysteresis(const gearbox::GearProfile& gear) {
  constexpr int kSamples = 400;
  double sum = 0.0;
  for (int i = 0; i <= kSamples; ++i) {
    const double s = gear.engaged_m * i / kSamples;
    sum += gear.push(s) - gear.pull(s);
  }
  return sum / (kSamples + 1);
}

void print_gears(const gearbox::GearboxProfile& profile) {
  fmt::print("\n  {:<4} {:<6} {:>3} {:>9} {:>11} {:>10} {:>12} {:>10} {:>10} {:>10} {:>9}\n",
             "gear", "plane", "dir", "engaged", "sync", "sync peak", "ring release", "2nd bump",
             "pull-out", "hysteresis", "damping");
  fmt::print("  {:<4} {:<6} {:>3} {:>9} {:>11} {:>10} {:>12} {:>10} {:>10} {:>10} {:>9}\n", "", "",
             "", "[mm]", "[mm]", "[N]", "", "[N]", "[N]", "[N]", "[N s/m]");
  for (const gearbox::GearProfile& gear : profile.gears) {
    const double sync_peak = max_over(gear.push, gear.sync_start_m, gear.sync_end_m);
    const double bump = second_bump(gear);
    const double pull_out = min_over(gear.pull, gear.disengage_threshold_m, gear.engaged_m);
    // The ring lets go after an impulse (gearbox::SyncRelease) or where the
    // push branch drops.
    const std::string release = gear.sync_impulse_n_s > 0.0
                                    ? fmt::format("{:.2f} N s", gear.sync_impulse_n_s)
                                    : std::string("position");
    fmt::print(
        "  {:<4} {:<6} {:>3} {:9.1f} {:>11} {:10.1f} {:>12} {:10.1f} {:10.1f} {:10.1f} {:9.1f}\n",
        gear.name, profile.planes[gear.plane].name, gear.direction > 0 ? "+" : "-",
        gear.engaged_m * 1e3,
        fmt::format("{:.0f}-{:.0f}", gear.sync_start_m * 1e3, gear.sync_end_m * 1e3), sync_peak,
        release, bump, pull_out, mean_hysteresis(gear), gear.damping_n_s_per_m);
  }
}

void print_selection(const gearbox::GearboxProfile& profile) {
  const gearbox::SelectionProfiles& s = profile.selection;
  const gearbox::Plane& rest = profile.planes[profile.rest_plane];
  fmt::print(
      "\n  crossgate from the rest plane {}: up to {:.1f} N toward +selection, {:.1f} N "
      "toward -selection; peak {:.1f} N\n",
      rest.name, max_over(s.crossgate, rest.selection_m, profile.grid.selection_max_m),
      min_over(s.crossgate, profile.grid.selection_min_m, rest.selection_m),
      s.crossgate.peak_abs());
  fmt::print("  reverse crossing beyond {:+.1f} mm: peak {:.1f} N (inhibitor)\n",
             s.reverse_boundary_m * 1e3, s.reverse.peak_abs());
  fmt::print(
      "  walls {:.0f} N/mm, {:.0f} N s/m; lane half-width {:.1f} mm, gate free play "
      "+-{:.1f} mm\n",
      profile.grid.wall_stiffness_n_per_m * 1e-3, profile.grid.wall_damping_n_s_per_m,
      profile.grid.neutral_lane_half_width_m * 1e3, profile.grid.gate_half_width_m * 1e3);
}

// The profile against the device: its strokes must fit the workspace (an
// InputError otherwise), and every part's force the device's budget at the
// knob. Returns the exit status: 1 when a part cannot be rendered, naming it.
int check_against_device(const std::string& file, const gearbox::GearboxProfile& profile,
                         const std::string& device) {
  const sim::LeverModel model = io::load_device_preset(device);
  session::check_gearbox_fits_device(profile, model);
  const std::vector<session::ForceShortfall> shortfalls = session::force_shortfalls(profile, model);
  const double budget_n = session::knob_force_budget_n(model.capabilities());
  if (shortfalls.empty()) {
    fmt::print(
        "{}: ok ({}, {} gears in {} planes, fits {}: strokes in its workspace, peak "
        "{:.1f} N within its {:.1f} N per knob axis)\n",
        file, profile.name, profile.gears.size(), profile.planes.size(), device,
        session::profile_peak_force_n(profile), budget_n);
    return kExitOk;
  }
  for (const session::ForceShortfall& s : shortfalls) {
    fmt::print("{}: {} needs {:.1f} N ({}), {} gives at most {:.1f} N per knob axis\n", file,
               s.part, s.peak_n, s.where, device, budget_n);
  }
  fmt::print(stderr,
             "gearshift: {} cannot be rendered on {}: {} of its parts need more force than the "
             "device gives (clipped, and a hand pushes through the walls)\n",
             file, device, shortfalls.size());
  return kExitFault;
}

}  // namespace

void add_gearbox_command(CLI::App& parent, Action& action) {
  CLI::App* cmd = parent.add_subcommand("gearbox", "List, show and check gearbox profiles.");
  cmd->require_subcommand(1, 1);

  CLI::App* list = cmd->add_subcommand("list", "List the built-in gearbox profiles.");
  list->callback([&action]() {
    action = []() {
      for (const std::string& name : io::embedded_gearbox_names()) {
        fmt::print("{:<8} {}\n", name, io::load_gearbox_profile(name).description);
      }
      return kExitOk;
    };
  });

  auto target = std::make_shared<std::string>();
  CLI::App* show = cmd->add_subcommand(
      "show", "Print a profile's shift pattern as an ASCII H and its key figures per gear.");
  show->add_option("gearbox", *target, "Gearbox name or path to a TOML file")->required();
  show->callback([target, &action]() {
    action = [target]() {
      const gearbox::GearboxProfile profile = io::load_gearbox_profile(*target);
      fmt::print("{}: {}\n\n", profile.name, profile.description);
      print_pattern(profile);
      print_gears(profile);
      print_selection(profile);
      return kExitOk;
    };
  });

  auto file = std::make_shared<std::string>();
  auto device = std::make_shared<std::string>(io::kDefaultDevicePreset);
  CLI::App* check = cmd->add_subcommand(
      "check",
      "Validate a gearbox profile, that it fits the device's workspace and that the device "
      "gives its forces (exit status 1 naming each part it cannot render).");
  check->add_option("gearbox", *file, "Gearbox name or path to a TOML file")->required();
  check->add_option("--device", *device, "Device whose workspace and force the profile must fit")
      ->default_str(std::string(io::kDefaultDevicePreset));
  check->callback([file, device, &action]() {
    action = [file, device]() {
      const gearbox::GearboxProfile profile = io::load_gearbox_profile(*file);
      return check_against_device(*file, profile, *device);
    };
  });
}

}  // namespace gearshift::app
