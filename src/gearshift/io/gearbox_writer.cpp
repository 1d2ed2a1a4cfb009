// Gearbox profile writer: gearbox::GearboxProfile -> TOML in the layout of the
// shipped files (docs/gearbox-format.md), read back exactly by the loader.
#include "gearshift/io/gearbox_writer.hpp"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "gearshift/gearbox/curve.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/io/csv_table.hpp"
#include "gearshift/io/gearbox_loader.hpp"
#include "gearshift/io/toml_output.hpp"

namespace gearshift::io {
namespace {

using toml_output::number;
using toml_output::number_list;
using toml_output::quoted;

void append_curve(std::string& out, const gearbox::Curve& curve) {
  out += "x_m = " + number_list(curve.x()) + "\n";
  out += "force_n = " + number_list(curve.y()) + "\n";
}

void append_key(std::string& out, std::string_view key, double value) {
  out += fmt::format("{} = {}\n", key, number(value));
}

}  // namespace

std::string format_gearbox_profile(const gearbox::GearboxProfile& profile) {
  std::string out;
  out += "# Gearbox profile, format: docs/gearbox-format.md\n";
  // The oldest version that holds the profile: version 1 readers keep
  // reading what has no version 2 feature.
  out += fmt::format("format = \"gearshift-gearbox\"\nversion = {}\n", profile.format_version());
  out += "name = " + quoted(profile.name) + "\n";
  if (!profile.description.empty()) {
    out += "description = " + quoted(profile.description) + "\n";
  }
  if (!profile.notes.empty()) {
    out += "notes = [\n";
    for (const std::string& note : profile.notes) {
      out += "  " + quoted(note) + ",\n";
    }
    out += "]\n";
  }
  out += "interpolation = " + quoted(gearbox::to_string(profile.interpolation)) + "\n";

  const gearbox::VirtualGrid& grid = profile.grid;
  out += "\n[grid]\n";
  append_key(out, "neutral_lane_half_width_m", grid.neutral_lane_half_width_m);
  append_key(out, "gate_half_width_m", grid.gate_half_width_m);
  append_key(out, "plane_hysteresis_m", grid.plane_hysteresis_m);
  append_key(out, "branch_hysteresis_m", grid.branch_hysteresis_m);
  append_key(out, "wall_stiffness_n_per_m", grid.wall_stiffness_n_per_m);
  append_key(out, "wall_damping_n_s_per_m", grid.wall_damping_n_s_per_m);
  append_key(out, "allowed_penetration_m", grid.allowed_penetration_m);
  append_key(out, "selection_min_m", grid.selection_min_m);
  append_key(out, "selection_max_m", grid.selection_max_m);
  const std::string rest_plane =
      profile.rest_plane < profile.planes.size() ? profile.planes[profile.rest_plane].name : "";
  out += "rest_plane = " + quoted(rest_plane) + "\n";
  if (grid.lane_detent == gearbox::LaneDetent::Lane) {
    out += "lane_detent = \"lane\"\n";
  }

  for (const gearbox::Plane& plane : profile.planes) {
    out += "\n[[planes]]\n";
    out += "name = " + quoted(plane.name) + "\n";
    append_key(out, "selection_m", plane.selection_m);
  }

  for (const gearbox::GearProfile& gear : profile.gears) {
    out += "\n[[gears]]\n";
    out += "name = " + quoted(gear.name) + "\n";
    const std::string plane =
        gear.plane < profile.planes.size() ? profile.planes[gear.plane].name : "";
    out += "plane = " + quoted(plane) + "\n";
    out += fmt::format("direction = {:+d}\n", gear.direction);
    append_key(out, "engaged_m", gear.engaged_m);
    append_key(out, "engage_threshold_m", gear.engage_threshold_m);
    append_key(out, "disengage_threshold_m", gear.disengage_threshold_m);
    append_key(out, "sync_start_m", gear.sync_start_m);
    append_key(out, "sync_end_m", gear.sync_end_m);
    append_key(out, "end_stop_m", gear.end_stop_m);
    append_key(out, "end_stop_stiffness_n_per_m", gear.end_stop_stiffness_n_per_m);
    append_key(out, "end_stop_damping_n_s_per_m", gear.end_stop_damping_n_s_per_m);
    append_key(out, "damping_n_s_per_m", gear.damping_n_s_per_m);
    append_key(out, "backlash_m", gear.backlash_m);
    if (gear.sync_impulse_n_s > 0.0) {
      append_key(out, "sync_impulse_n_s", gear.sync_impulse_n_s);
    }
    out += "[gears.push]\n";
    append_curve(out, gear.push);
    out += "[gears.pull]\n";
    append_curve(out, gear.pull);
    if (!gear.across.empty()) {
      out += "[gears.across]\n";
      append_curve(out, gear.across);
    }
  }

  const gearbox::SelectionProfiles& selection = profile.selection;
  out += "\n[selection]\n";
  append_key(out, "damping_n_s_per_m", selection.damping_n_s_per_m);
  out += "\n[selection.crossgate]\n";
  append_curve(out, selection.crossgate);
  if (profile.find_gear("R") != nullptr) {
    out += "\n[selection.reverse]\n";
    append_key(out, "boundary_m", selection.reverse_boundary_m);
    out += fmt::format("side = {:+d}\n", selection.reverse_side);
    append_curve(out, selection.reverse);
  }
  return out;
}

void write_gearbox_profile(const std::string& path, const gearbox::GearboxProfile& profile) {
  const std::string text = format_gearbox_profile(profile);
  // Throws the loader's message (naming `path` and the key) for a profile
  // that would not load, before anything is written.
  static_cast<void>(parse_gearbox_profile(text, path));
  write_file_atomically(path, text);
}

std::string gearbox_profile_fingerprint(const gearbox::GearboxProfile& profile) {
  // FNV-1a, 64 bits: offset basis and prime of draft-eastlake-fnv, section 2.
  std::uint64_t hash = 14695981039346656037ULL;
  for (const char c : format_gearbox_profile(profile)) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 1099511628211ULL;
  }
  return fmt::format("fnv1a64:{:016x}", hash);
}

}  // namespace gearshift::io
