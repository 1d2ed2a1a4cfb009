// Gearbox profile loader (docs/gearbox-format.md): TOML -> gearbox::GearboxProfile.
//
// Same house style as io/device_preset.cpp, through the shared helpers of
// io/toml_input.hpp: every table is read through a Section that knows its
// allowed keys, so a typo is reported as an unknown key before the (then
// missing) required key; every error names the file and the full key path on
// one line, and the first error wins. Reading checks each value on its own; the cross checks (grid
// order, slots, coverage, reverse crossing) follow in file order.
#include "gearshift/io/gearbox_loader.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/value_range.hpp"
#include "gearshift/gearbox/curve.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/io/embedded_presets.hpp"
#include "gearshift/io/toml_input.hpp"

namespace gearshift::io {
namespace {

using namespace toml_input;  // NOLINT(google-build-using-namespace): io-internal helpers

using gearbox::Curve;
using gearbox::GearboxProfile;
using gearbox::GearProfile;
using gearbox::Interpolation;
using gearbox::Plane;

constexpr std::string_view kFormatTag = "gearshift-gearbox";
// Version 2 adds per-gear `across` curves and grid.lane_detent; version 1
// files load as before (docs/gearbox-format.md).
constexpr std::int64_t kOldestFormatVersion = 1;
constexpr std::int64_t kFormatVersion = 2;
// Crossgate and reverse curves must meet at the boundary within this force,
// or the knob would feel a step there (docs/gearbox-format.md).
constexpr double kMaxBoundaryStepN = 0.5;
constexpr std::string_view kReverseGear = "R";

// The plausible range of every numeric key of a car gearbox at the knob
// (docs/gearbox-format.md lists them with these reasons; assumptions unless a
// source is named).
constexpr ValueRange kStroke = positive_up_to(0.1, "m");
// Gate walls 30-150 N/mm, end stops 20-200 N/mm (typical): 500 N/mm leaves
// 2.5x margin; a wall softer than 1 N/mm does not stop a hand.
constexpr ValueRange kWallStiffness{.min = 1e3, .max = 5e5, .unit = "N/m"};
constexpr ValueRange kWallDamping{.min = 0.0, .max = 500.0, .unit = "N*s/m"};
// Viscous damping along an axis: identified 5-30 N*s/m on the shipped boxes
// (docs/stability.md); 200 N*s/m already takes 100 N at a 0.5 m/s shift.
constexpr ValueRange kAxisDamping{.min = 0.0, .max = 200.0, .unit = "N*s/m"};
// Lanes, gates and strokes: selection +-20-45 mm, engagement 45-60 mm, lanes
// and free play of a few mm (typical); 0.1 m is twice the longest.
constexpr ValueRange kPosition{.min = -0.1, .max = 0.1, .unit = "m"};
constexpr ValueRange kSmallLength{.min = 0.0, .max = 0.01, .unit = "m"};
constexpr KeyRange kGearboxRanges[] = {
    {"grid.neutral_lane_half_width_m", positive_up_to(0.02, "m")},
    {"grid.gate_half_width_m", positive_up_to(0.01, "m")},
    {"grid.plane_hysteresis_m", kSmallLength},
    {"grid.branch_hysteresis_m", kSmallLength},
    {"grid.wall_stiffness_n_per_m", kWallStiffness},
    {"grid.wall_damping_n_s_per_m", kWallDamping},
    {"grid.allowed_penetration_m", positive_up_to(0.01, "m")},
    {"grid.selection_min_m", kPosition},
    {"grid.selection_max_m", kPosition},
    {"planes.selection_m", kPosition},
    {"gears.engaged_m", kStroke},
    {"gears.engage_threshold_m", kStroke},
    {"gears.disengage_threshold_m", kStroke},
    {"gears.sync_start_m", kStroke},
    {"gears.sync_end_m", kStroke},
    {"gears.end_stop_m", kStroke},
    {"gears.end_stop_stiffness_n_per_m", kWallStiffness},
    {"gears.end_stop_damping_n_s_per_m", kWallDamping},
    {"gears.damping_n_s_per_m", kAxisDamping},
    {"gears.backlash_m", kSmallLength},
    // The blocker ring's impulse is 5-14 N*s in the shipped models
    // (docs/recorder.md); 100 N*s is a 300 N push held for 0.3 s.
    {"gears.sync_impulse_n_s", {.min = 0.0, .max = 100.0, .unit = "N*s"}},
    {"selection.damping_n_s_per_m", kAxisDamping},
    {"reverse.boundary_m", kPosition},
    // Curve knots: positions as above; a hand pushes a gear lever with up to
    // ~150-200 N (assumption), so 300 N covers a recording's peaks.
    {"x_m", kPosition},
    {"force_n", {.min = -300.0, .max = 300.0, .unit = "N"}},
};

std::vector<double> number_array(const Section& section, std::string_view key) {
  const toml::array* items = section.array(key, "of numbers");
  if (items == nullptr) {
    section.fail(key, "missing (expected an array of numbers, each " +
                          describe(section.range_of(key)) + ")");
  }
  std::vector<double> values;
  values.reserve(items->size());
  for (std::size_t i = 0; i < items->size(); ++i) {
    values.push_back(
        section.checked_number(*items->get(i), fmt::format("{}[{}]", section.key_path(key), i)));
  }
  return values;
}

// A knot curve table {x_m, force_n} plus any extra keys the caller reads.
Curve read_curve(const Section& curve, Interpolation interpolation) {
  std::vector<double> x = number_array(curve, "x_m");
  std::vector<double> force = number_array(curve, "force_n");
  // The curve checks knot order and counts; its key gets the file (and the
  // line of its knots) in front.
  return Curve(std::move(x), std::move(force), interpolation,
               location(curve.origin(), curve.find("x_m"), curve.path()));
}

// Fails unless the curve's knots span [from, to].
void require_coverage(const Section& curve_section, const Curve& curve, double from, double to,
                      const std::string& what) {
  if (curve.min_x() > from || curve.max_x() < to) {
    curve_section.fail("x_m", fmt::format("knots span [{}, {}] m, expected them to cover {} = "
                                          "[{}, {}] m",
                                          number_text(curve.min_x()), number_text(curve.max_x()),
                                          what, number_text(from), number_text(to)));
  }
}

Interpolation read_interpolation(const Section& root) {
  const std::string text = root.string("interpolation", false, "linear or monotone-cubic");
  if (text.empty() && root.find("interpolation") == nullptr) {
    return Interpolation::Linear;
  }
  for (const Interpolation candidate : {Interpolation::Linear, Interpolation::MonotoneCubic}) {
    if (text == gearbox::to_string(candidate)) {
      return candidate;
    }
  }
  root.fail("interpolation", "expected \"linear\" or \"monotone-cubic\", got " + in_quotes(text));
}

struct GridKeys {
  gearbox::VirtualGrid grid;
  std::string rest_plane;
};

// A version 2 key in a version 1 file.
void require_version_2(const Section& section, std::string_view key, std::int64_t version) {
  if (version < 2) {
    section.fail(key, "needs format version 2 (the file says version = 1)");
  }
}

GridKeys read_grid(const Section& root, std::int64_t version) {
  const Section section = root.child(
      "grid", "the virtual grid",
      {"neutral_lane_half_width_m", "gate_half_width_m", "plane_hysteresis_m",
       "branch_hysteresis_m", "wall_stiffness_n_per_m", "wall_damping_n_s_per_m",
       "allowed_penetration_m", "selection_min_m", "selection_max_m", "rest_plane", "lane_detent"});
  GridKeys keys;
  gearbox::VirtualGrid& grid = keys.grid;
  grid.neutral_lane_half_width_m = section.number("neutral_lane_half_width_m");
  grid.gate_half_width_m = section.number("gate_half_width_m");
  grid.plane_hysteresis_m = section.number("plane_hysteresis_m");
  grid.branch_hysteresis_m = section.number("branch_hysteresis_m");
  grid.wall_stiffness_n_per_m = section.number("wall_stiffness_n_per_m");
  grid.wall_damping_n_s_per_m = section.number("wall_damping_n_s_per_m");
  grid.allowed_penetration_m = section.number("allowed_penetration_m");
  grid.selection_min_m = section.number("selection_min_m");
  grid.selection_max_m = section.number("selection_max_m");
  if (!(grid.selection_max_m > grid.selection_min_m)) {
    section.fail("selection_max_m",
                 fmt::format("expected more than selection_min_m ({}), got {}",
                             metres(grid.selection_min_m), metres(grid.selection_max_m)));
  }
  keys.rest_plane = section.string("rest_plane", true, "name of the plane the knob rests on");
  const std::string lane_detent =
      section.string("lane_detent", false, "where the neutral detents act: gate or lane");
  if (!lane_detent.empty()) {
    require_version_2(section, "lane_detent", version);
    if (lane_detent == "lane") {
      grid.lane_detent = gearbox::LaneDetent::Lane;
    } else if (lane_detent != "gate") {
      section.fail("lane_detent", "expected \"gate\" or \"lane\", got " + in_quotes(lane_detent));
    }
  }
  return keys;
}

// Planes as read, with their index in the file for messages.
struct PlaneEntry {
  Plane plane;
  std::size_t file_index{0};
};

std::vector<PlaneEntry> read_planes(const Section& root, const gearbox::VirtualGrid& grid) {
  const std::vector<const toml::table*> tables =
      table_array(root, "planes", "one per gate: name, selection_m");
  std::vector<PlaneEntry> planes;
  for (std::size_t i = 0; i < tables.size(); ++i) {
    const Section section =
        root.nested(*tables[i], fmt::format("planes[{}]", i), {"name", "selection_m"});
    PlaneEntry entry;
    entry.file_index = i;
    entry.plane.name = section.string("name", true, "e.g. \"1-2\" or \"R\"");
    if (entry.plane.name.empty()) {
      section.fail("name", "expected a non-empty string");
    }
    for (const PlaneEntry& earlier : planes) {
      if (earlier.plane.name == entry.plane.name) {
        section.fail("name", fmt::format("plane {} is defined twice (also planes[{}])",
                                         in_quotes(entry.plane.name), earlier.file_index));
      }
    }
    entry.plane.selection_m = section.number("selection_m");
    const double low = entry.plane.selection_m - grid.gate_half_width_m;
    const double high = entry.plane.selection_m + grid.gate_half_width_m;
    if (low < grid.selection_min_m || high > grid.selection_max_m) {
      section.fail(
          "selection_m",
          fmt::format("{}: the gate [{}, {}] m reaches outside the lane [{}, {}] m "
                      "(grid.selection_min_m, grid.selection_max_m)",
                      metres(entry.plane.selection_m), number_text(low), number_text(high),
                      number_text(grid.selection_min_m), number_text(grid.selection_max_m)));
    }
    for (const PlaneEntry& earlier : planes) {
      const double gap = std::abs(entry.plane.selection_m - earlier.plane.selection_m);
      if (gap < 2.0 * grid.gate_half_width_m) {
        section.fail("selection_m", fmt::format("{} is {} from plane {} (expected at least 2 * "
                                                "grid.gate_half_width_m = {})",
                                                metres(entry.plane.selection_m), metres(gap),
                                                in_quotes(earlier.plane.name),
                                                metres(2.0 * grid.gate_half_width_m)));
      }
    }
    planes.push_back(std::move(entry));
  }
  std::stable_sort(planes.begin(), planes.end(), [](const PlaneEntry& a, const PlaneEntry& b) {
    return a.plane.selection_m < b.plane.selection_m;
  });
  return planes;
}

std::string plane_names(const std::vector<PlaneEntry>& planes) {
  std::vector<std::string> names;
  names.reserve(planes.size());
  for (const PlaneEntry& entry : planes) {
    names.push_back(entry.plane.name);
  }
  return join(names, ", ");
}

std::size_t find_plane(const Section& section, std::string_view key,
                       const std::vector<PlaneEntry>& planes, const std::string& name) {
  for (std::size_t i = 0; i < planes.size(); ++i) {
    if (planes[i].plane.name == name) {
      return i;
    }
  }
  section.fail(
      key, "no plane named " + in_quotes(name) + " (expected one of " + plane_names(planes) + ")");
}

GearProfile read_gear(const Section& section, const std::vector<PlaneEntry>& planes,
                      const gearbox::VirtualGrid& grid, Interpolation interpolation,
                      std::int64_t version) {
  GearProfile gear;
  gear.name = section.string("name", true, "e.g. \"1\" or \"R\"");
  if (gear.name.empty()) {
    section.fail("name", "expected a non-empty string");
  }
  gear.plane = find_plane(section, "plane", planes,
                          section.string("plane", true, "name of the gear's plane"));
  gear.direction = section.direction("direction", "the sign of engagement toward the gear");

  gear.engaged_m = section.number("engaged_m");
  gear.engage_threshold_m = section.number("engage_threshold_m");
  gear.disengage_threshold_m = section.number("disengage_threshold_m");
  gear.sync_start_m = section.number("sync_start_m");
  gear.sync_end_m = section.number("sync_end_m");
  gear.end_stop_m = section.number("end_stop_m");
  gear.end_stop_stiffness_n_per_m = section.number("end_stop_stiffness_n_per_m");
  gear.end_stop_damping_n_s_per_m = section.number("end_stop_damping_n_s_per_m");
  gear.damping_n_s_per_m = section.number("damping_n_s_per_m");
  gear.backlash_m = section.number("backlash_m");
  // The gate funnels from its mouth down to the backlash, never wider.
  if (!(gear.backlash_m <= grid.gate_half_width_m)) {
    section.fail("backlash_m",
                 fmt::format("expected at most grid.gate_half_width_m ({}), got {}",
                             metres(grid.gate_half_width_m), metres(gear.backlash_m)));
  }
  gear.sync_impulse_n_s = section.number_or("sync_impulse_n_s", 0.0);

  // 0 < neutral lane < disengage < engage <= engaged < end stop.
  require_above(section, "disengage_threshold_m", gear.disengage_threshold_m,
                grid.neutral_lane_half_width_m, "grid.neutral_lane_half_width_m");
  require_above(section, "engage_threshold_m", gear.engage_threshold_m, gear.disengage_threshold_m,
                "disengage_threshold_m");
  require_above(section, "engaged_m", gear.engaged_m, gear.engage_threshold_m, "engage_threshold_m",
                true);
  require_above(section, "end_stop_m", gear.end_stop_m, gear.engaged_m, "engaged_m");
  // sync_start < sync_end < engage threshold.
  require_above(section, "sync_end_m", gear.sync_end_m, gear.sync_start_m, "sync_start_m");
  require_above(section, "engage_threshold_m", gear.engage_threshold_m, gear.sync_end_m,
                "sync_end_m");

  for (const std::string_view branch : {"push", "pull"}) {
    const Section curve =
        section.child(branch,
                      branch == "push" ? "operator force toward the gear: x_m, force_n"
                                       : "operator force on the way back: x_m, force_n",
                      {"x_m", "force_n"});
    Curve knots = read_curve(curve, interpolation);
    require_coverage(curve, knots, 0.0, gear.end_stop_m, "[0, end_stop_m]");
    (branch == "push" ? gear.push : gear.pull) = std::move(knots);
  }
  if (section.find("across") != nullptr) {
    require_version_2(section, "across", version);
    const Section curve = section.child(
        "across", "operator force along +selection in the gate against s: x_m, force_n",
        {"x_m", "force_n"});
    gear.across = read_curve(curve, interpolation);
    require_coverage(curve, gear.across, grid.neutral_lane_half_width_m, gear.end_stop_m,
                     "[grid.neutral_lane_half_width_m, end_stop_m]");
  }
  return gear;
}

std::vector<GearProfile> read_gears(const Section& root, const std::vector<PlaneEntry>& planes,
                                    const gearbox::VirtualGrid& grid, Interpolation interpolation,
                                    std::int64_t version) {
  const std::vector<const toml::table*> tables =
      table_array(root, "gears", "one per gear: name, plane, direction, strokes, profiles");
  std::vector<GearProfile> gears;
  gears.reserve(tables.size());
  for (std::size_t i = 0; i < tables.size(); ++i) {
    const Section section = root.nested(
        *tables[i], fmt::format("gears[{}]", i),
        {"name", "plane", "direction", "engaged_m", "engage_threshold_m", "disengage_threshold_m",
         "sync_start_m", "sync_end_m", "end_stop_m", "end_stop_stiffness_n_per_m",
         "end_stop_damping_n_s_per_m", "damping_n_s_per_m", "backlash_m", "sync_impulse_n_s",
         "push", "pull", "across"});
    GearProfile gear = read_gear(section, planes, grid, interpolation, version);
    for (std::size_t j = 0; j < gears.size(); ++j) {
      if (gears[j].name == gear.name) {
        section.fail("name", fmt::format("gear {} is defined twice (also gears[{}])",
                                         in_quotes(gear.name), j));
      }
      if (gears[j].plane == gear.plane && gears[j].direction == gear.direction) {
        section.fail("direction",
                     fmt::format("plane {} already has gear {} in direction {:+d} (gears[{}]); "
                                 "expected at most one gear per plane and direction",
                                 in_quotes(planes[gear.plane].plane.name), in_quotes(gears[j].name),
                                 gear.direction, j));
      }
    }
    gears.push_back(std::move(gear));
  }
  for (std::size_t p = 0; p < planes.size(); ++p) {
    const bool used = std::any_of(gears.begin(), gears.end(),
                                  [p](const GearProfile& gear) { return gear.plane == p; });
    if (!used) {
      throw InputError(fmt::format("{}: planes[{}].name", root.origin(), planes[p].file_index),
                       "plane " + in_quotes(planes[p].plane.name) +
                           " has no gear (expected at least one gear in every plane)");
    }
  }
  return gears;
}

gearbox::SelectionProfiles read_selection(const Section& root, const GearboxProfile& profile) {
  const gearbox::VirtualGrid& grid = profile.grid;
  const Section section = root.child("selection", "crossgate and reverse profiles",
                                     {"damping_n_s_per_m", "crossgate", "reverse"});
  gearbox::SelectionProfiles selection;
  selection.damping_n_s_per_m = section.number("damping_n_s_per_m");
  const Section crossgate = section.child(
      "crossgate", "operator force along +selection in the neutral lane", {"x_m", "force_n"});
  selection.crossgate = read_curve(crossgate, profile.interpolation);

  const GearProfile* reverse_gear = profile.find_gear(kReverseGear);
  if (reverse_gear == nullptr) {
    if (section.find("reverse") != nullptr) {
      section.fail("reverse", "there is no gear \"R\" (expected this table only with a gear R)");
    }
    require_coverage(crossgate, selection.crossgate, grid.selection_min_m, grid.selection_max_m,
                     "the lane [grid.selection_min_m, grid.selection_max_m]");
    return selection;
  }

  const Section reverse = section.child("reverse",
                                        "the crossing into R: boundary_m, side, x_m, "
                                        "force_n (required because gear R exists)",
                                        {"boundary_m", "side", "x_m", "force_n"});
  selection.reverse_boundary_m = reverse.number("boundary_m");
  selection.reverse_side = reverse.direction("side", "the side of boundary_m where R lies");
  selection.reverse = read_curve(reverse, profile.interpolation);

  const double boundary = selection.reverse_boundary_m;
  if (!(boundary > grid.selection_min_m && boundary < grid.selection_max_m)) {
    reverse.fail("boundary_m",
                 fmt::format("{} is outside the lane ({}, {}) m", metres(boundary),
                             number_text(grid.selection_min_m), number_text(grid.selection_max_m)));
  }
  const Plane& reverse_plane = profile.planes[reverse_gear->plane];
  const int reverse_plane_side = reverse_plane.selection_m < boundary ? -1 : 1;
  if (reverse_plane_side != selection.reverse_side) {
    reverse.fail(
        "side",
        fmt::format("R's plane {} at {} lies on the {} side of boundary_m {}, "
                    "expected side = {:+d}",
                    in_quotes(reverse_plane.name), metres(reverse_plane.selection_m),
                    reverse_plane_side < 0 ? "-" : "+", metres(boundary), reverse_plane_side));
  }
  for (const Plane& plane : profile.planes) {
    const bool on_reverse_side = (plane.selection_m - boundary) * selection.reverse_side > 0.0;
    if (on_reverse_side != (&plane == &reverse_plane)) {
      reverse.fail(
          "boundary_m",
          fmt::format("{} puts plane {} on the {} side (expected exactly R's plane {} "
                      "beyond the boundary)",
                      metres(boundary), in_quotes(plane.name),
                      on_reverse_side ? "reverse" : "crossgate", in_quotes(reverse_plane.name)));
    }
    if (std::abs(plane.selection_m - boundary) < grid.gate_half_width_m) {
      reverse.fail(
          "boundary_m",
          fmt::format("{} lies inside the gate of plane {} (expected at least "
                      "grid.gate_half_width_m = {} from every plane)",
                      metres(boundary), in_quotes(plane.name), metres(grid.gate_half_width_m)));
    }
  }
  const bool reverse_below = selection.reverse_side < 0;
  require_coverage(crossgate, selection.crossgate, reverse_below ? boundary : grid.selection_min_m,
                   reverse_below ? grid.selection_max_m : boundary,
                   "the lane outside the reverse crossing");
  require_coverage(reverse, selection.reverse, reverse_below ? grid.selection_min_m : boundary,
                   reverse_below ? boundary : grid.selection_max_m,
                   "the reverse crossing from boundary_m to the lane end");
  const double crossgate_at = selection.crossgate(boundary);
  const double reverse_at = selection.reverse(boundary);
  if (!(std::abs(crossgate_at - reverse_at) <= kMaxBoundaryStepN)) {
    reverse.fail(
        "force_n",
        fmt::format("gives {:.3f} N at boundary_m = {} but crossgate gives {:.3f} N "
                    "(expected them to agree within {} N)",
                    reverse_at, metres(boundary), crossgate_at, number_text(kMaxBoundaryStepN)));
  }
  return selection;
}

GearboxProfile read_profile(const toml::table& document, const std::string& origin) {
  const std::int64_t version =
      read_header(document, origin, kFormatTag, kOldestFormatVersion, kFormatVersion);
  const Section root(document, "", origin, kGearboxRanges,
                     {"format", "version", "name", "description", "notes", "interpolation", "grid",
                      "planes", "gears", "selection"});
  GearboxProfile profile;
  profile.origin = origin;
  profile.name = root.string("name", true, "the gearbox's name");
  if (profile.name.empty()) {
    root.fail("name", "expected a non-empty string");
  }
  profile.description = root.string("description", false, "one line about the gearbox");
  profile.notes = string_array(root, "notes", "an assumption or a source");
  profile.interpolation = read_interpolation(root);
  GridKeys grid = read_grid(root, version);
  profile.grid = grid.grid;
  const std::vector<PlaneEntry> planes = read_planes(root, profile.grid);
  for (const PlaneEntry& entry : planes) {
    profile.planes.push_back(entry.plane);
  }
  profile.gears = read_gears(root, planes, profile.grid, profile.interpolation, version);
  profile.rest_plane = find_plane(root, "grid.rest_plane", planes, grid.rest_plane);
  profile.selection = read_selection(root, profile);
  return profile;
}

}  // namespace

GearboxProfile parse_gearbox_profile(std::string_view toml_text, const std::string& origin) {
  return read_profile(parse_document(toml_text, origin), origin);
}

GearboxProfile load_gearbox_profile(const std::string& name_or_path, const std::string& option) {
  return load_named(name_or_path, embedded_gearboxes(), kMaxTomlFileBytes, "gearbox",
                    "gearbox profile", parse_gearbox_profile, option);
}

std::vector<std::string> embedded_gearbox_names() { return sorted_names(embedded_gearboxes()); }

RangeTable gearbox_profile_ranges() { return kGearboxRanges; }

void check_gearbox_fits_workspace(const GearboxProfile& profile, double max_selection_m,
                                  double max_engagement_m) {
  const auto where = [&profile](const std::string& key) {
    return profile.origin.empty() ? key : profile.origin + ": " + key;
  };
  const auto check_selection = [&](const std::string& key, double selection_m) {
    if (!(std::abs(selection_m) <= max_selection_m)) {
      throw InputError(where(key),
                       fmt::format("{} is outside the device's selection workspace of {}",
                                   metres(selection_m), metres(max_selection_m)));
    }
  };
  check_selection("grid.selection_min_m", profile.grid.selection_min_m);
  check_selection("grid.selection_max_m", profile.grid.selection_max_m);
  // Loaded profiles keep their planes inside the lane; a profile built in
  // code may not, so the planes are checked too (named, as they are sorted).
  for (const Plane& plane : profile.planes) {
    check_selection("plane " + in_quotes(plane.name) + " selection_m", plane.selection_m);
  }
  for (std::size_t i = 0; i < profile.gears.size(); ++i) {
    const double end_stop_m = profile.gears[i].end_stop_m;
    if (!(std::abs(end_stop_m) <= max_engagement_m)) {
      throw InputError(where(fmt::format("gears[{}].end_stop_m", i)),
                       fmt::format("{} is outside the device's engagement workspace of {}",
                                   metres(end_stop_m), metres(max_engagement_m)));
    }
  }
}

}  // namespace gearshift::io
