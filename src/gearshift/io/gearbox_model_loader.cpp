// Gearbox model loader (docs/recorder.md): TOML -> physics::GearboxModelParams,
// in the house style of io/toml_input.hpp: every table is read through a
// Section that knows its allowed keys, every error names the file and the full
// key path on one line, the first error wins. Values are checked on their own
// as they are read; the cross checks (order of the positions along each gate,
// planes and stops, the inhibitor's side) follow in file order.
#include "gearshift/io/gearbox_model_loader.hpp"

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "gearshift/core/constants.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/core/value_range.hpp"
#include "gearshift/io/toml_input.hpp"

namespace gearshift::io {
namespace {

using namespace toml_input;  // NOLINT(google-build-using-namespace): io-internal helpers

using physics::EngagementParams;
using physics::GearboxModelParams;
using physics::ModelGear;
using physics::ModelPlane;
using physics::SelectionParams;
using physics::SynchronizerParams;

constexpr std::int64_t kFormatVersion = 1;

// The plausible range of every numeric key of a lumped gearbox model at the
// knob (docs/recorder.md lists them with these reasons; assumptions unless a
// source is named). The model is integrated at 20 kHz: the stiffness and
// damping bounds keep its contacts stable there with a 0.05 kg knob.
constexpr ValueRange kForce{.min = 0.0, .max = 200.0, .unit = "N"};
constexpr ValueRange kStiffness{.min = 1e3, .max = 1e7, .unit = "N/m"};
constexpr ValueRange kDamping{.min = 0.0, .max = 1000.0, .unit = "N*s/m"};
constexpr ValueRange kPosition{.min = -0.1, .max = 0.1, .unit = "m"};
constexpr ValueRange kStroke = positive_up_to(0.1, "m");
constexpr ValueRange kFeature = positive_up_to(0.02, "m");
constexpr ValueRange kSmall = positive_up_to(0.01, "m");
constexpr KeyRange kModelRanges[] = {
    // Reflected moving mass at the knob 0.3-1.5 kg (assumption).
    {"knob.mass_kg", {.min = 0.05, .max = 5.0, .unit = "kg"}},
    // Cone friction of brass, molybdenum and carbon linings 0.06-0.15, half
    // angles 6-7 degrees, linkage ratios 4-7 (assumptions; docs/recorder.md).
    {"synchronizer.cone_friction", {.min = 0.01, .max = 0.3, .kind = "a friction coefficient"}},
    {"synchronizer.cone_half_angle_deg", {.min = 1.0, .max = 30.0, .unit = "degrees"}},
    {"synchronizer.lever_ratio",
     {.min = 1.0, .max = 20.0, .unit = "knob travel per sleeve travel"}},
    {"synchronizer.linkage_efficiency",
     {.min = 0.0, .max = 1.0, .min_exclusive = true, .kind = "an efficiency"}},
    {"synchronizer.blocker_stiffness_n_per_m", kStiffness},
    // Hunt-Crossley: 5e6 N*s/m^2 is 5000 N*s/m at 1 mm of contact.
    {"synchronizer.blocker_damping_n_s_per_m2", {.min = 0.0, .max = 5e6, .unit = "N*s/m^2"}},
    {"synchronizer.index_force_n", kForce},
    {"synchronizer.index_travel_m", kSmall},
    {"engagement.neutral_detent_peak_n", kForce},
    {"engagement.neutral_detent_half_width_m", kFeature},
    {"engagement.friction_n", kForce},
    {"engagement.friction_stiffness_n_per_m", {.min = 0.0, .max = 1e7, .unit = "N/m"}},
    {"engagement.static_friction_n", kForce},
    // Stribeck velocities of lubricated steel and polymer bushings: 1-50 mm/s.
    {"engagement.stribeck_velocity_m_s", {.min = 0.0, .max = 1.0, .unit = "m/s"}},
    {"selection.static_friction_n", kForce},
    {"selection.stribeck_velocity_m_s", {.min = 0.0, .max = 1.0, .unit = "m/s"}},
    {"selection.spring_release_depth_m", kFeature},
    {"engagement.damping_n_s_per_m", kDamping},
    {"engagement.strut_force_n", kForce},
    {"engagement.strut_ramp_m", kSmall},
    {"engagement.strut_release_m", kSmall},
    {"engagement.dog_stiffness_n_per_m", kStiffness},
    {"engagement.dog_damping_n_s_per_m", kDamping},
    {"engagement.dog_slip_force_n", kForce},
    {"engagement.dog_chamfer_depth_m", {.min = 0.0, .max = 0.01, .unit = "m"}},
    {"engagement.pull_in_force_n", kForce},
    {"engagement.pull_in_length_m", positive_up_to(0.05, "m")},
    {"engagement.in_gear_detent_width_m", kFeature},
    {"engagement.end_stop_stiffness_n_per_m", kStiffness},
    {"engagement.end_stop_damping_n_s_per_m", kDamping},
    {"selection.friction_n", kForce},
    {"selection.damping_n_s_per_m", kDamping},
    {"selection.bias_preload_n", kForce},
    // 1e5 N/m is 100 N over 1 mm past the play; the models have 1 N/mm.
    {"selection.bias_rate_n_per_m", {.min = 0.0, .max = 1e5, .unit = "N/m"}},
    {"selection.neutral_play_m", kSmall},
    {"selection.crossgate_detent_peak_n", kForce},
    {"selection.crossgate_detent_half_width_m", kFeature},
    {"selection.neutral_lane_half_width_m", kFeature},
    {"selection.gate_half_width_m", kSmall},
    {"selection.gate_funnel_width_m", {.min = 0.0, .max = 0.01, .unit = "m"}},
    {"selection.gate_funnel_depth_m", kFeature},
    {"selection.wall_stiffness_n_per_m", kStiffness},
    {"selection.wall_damping_n_s_per_m", kDamping},
    {"selection.stop_min_m", kPosition},
    {"selection.stop_max_m", kPosition},
    {"planes.selection_m", kPosition},
    {"gears.ring_contact_m", kStroke},
    {"gears.blocker_m", kStroke},
    {"gears.dog_m", kStroke},
    {"gears.engaged_m", kStroke},
    {"gears.end_stop_m", kStroke},
    // Gears, shaft and clutch disc a cone brings to speed: 0.005-0.1 kg*m^2.
    {"gears.reflected_inertia_kg_m2", positive_up_to(1.0, "kg*m^2")},
    // An engine at 9500 rpm turns at 1000 rad/s.
    {"gears.speed_difference_dynamic_rad_s", {.min = 0.0, .max = 1000.0, .unit = "rad/s"}},
    {"gears.speed_difference_static_rad_s", {.min = 0.0, .max = 1000.0, .unit = "rad/s"}},
    // Single to triple cones, two faces each.
    {"gears.cone_count", {.min = 1.0, .max = 6.0, .unit = "effective friction faces"}},
    {"gears.cone_radius_m", {.min = 0.01, .max = 0.2, .unit = "m"}},
    {"reverse_inhibitor.from_m", kPosition},
    {"reverse_inhibitor.to_m", kPosition},
    {"reverse_inhibitor.force_n", kForce},
    {"reverse_inhibitor.ramp_m", kSmall},
};

// The optional Stribeck keys of one axis; the breakaway may not be below the
// sliding friction.
physics::FrictionLaw read_friction_law(const Section& s, double friction_n) {
  physics::FrictionLaw law;
  law.static_friction_n = s.number_or("static_friction_n", 0.0);
  law.stribeck_velocity_m_s = s.number_or("stribeck_velocity_m_s", 0.0);
  if (law.static_friction_n > 0.0 && law.static_friction_n < friction_n) {
    s.fail("static_friction_n",
           fmt::format("expected a breakaway of at least friction_n ({} N), got {} N",
                       number_text(friction_n), number_text(law.static_friction_n)));
  }
  return law;
}

SynchronizerParams read_synchronizer(const Section& root) {
  const Section s = root.child("synchronizer", "cone synchronizer constants",
                               {"cone_friction", "cone_half_angle_deg", "lever_ratio",
                                "linkage_efficiency", "blocker_stiffness_n_per_m",
                                "blocker_damping_n_s_per_m2", "index_force_n", "index_travel_m"});
  SynchronizerParams p;
  p.cone_friction = s.number("cone_friction");
  const double angle_deg = s.number("cone_half_angle_deg");
  if (angle_deg >= 45.0) {
    s.fail(
        "cone_half_angle_deg",
        "expected a cone half angle below 45 degrees (typical 6-7), got " + number_text(angle_deg));
  }
  p.cone_half_angle_rad = angle_deg * kPi / 180.0;
  p.lever_ratio = s.number("lever_ratio");
  p.linkage_efficiency = s.number("linkage_efficiency");
  if (p.linkage_efficiency <= 0.0) {
    s.fail("linkage_efficiency", "expected an efficiency in (0, 1], got 0");
  }
  p.blocker_stiffness_n_per_m = s.number("blocker_stiffness_n_per_m");
  p.blocker_damping_n_s_per_m2 = s.number("blocker_damping_n_s_per_m2");
  p.index_force_n = s.number("index_force_n");
  p.index_travel_m = s.number("index_travel_m");
  return p;
}

EngagementParams read_engagement(const Section& root) {
  const Section s = root.child("engagement", "features common to every gate",
                               {"neutral_detent_peak_n",
                                "neutral_detent_half_width_m",
                                "friction_n",
                                "damping_n_s_per_m",
                                "strut_force_n",
                                "strut_ramp_m",
                                "strut_release_m",
                                "dog_stiffness_n_per_m",
                                "dog_damping_n_s_per_m",
                                "dog_slip_force_n",
                                "dog_chamfer_depth_m",
                                "pull_in_force_n",
                                "pull_in_length_m",
                                "in_gear_detent_width_m",
                                "end_stop_stiffness_n_per_m",
                                "end_stop_damping_n_s_per_m",
                                "friction_stiffness_n_per_m",
                                "neutral_detent",
                                "static_friction_n",
                                "stribeck_velocity_m_s"});
  EngagementParams p;
  const std::string detent =
      s.string("neutral_detent", false, "where the neutral detent sits: centre or lane-edge");
  if (detent == "lane-edge") {
    p.neutral_detent = physics::NeutralDetent::LaneEdge;
  } else if (!detent.empty() && detent != "centre") {
    s.fail("neutral_detent", "expected \"centre\" or \"lane-edge\", got " + in_quotes(detent));
  }
  p.neutral_detent_peak_n = s.number("neutral_detent_peak_n");
  p.neutral_detent_half_width_m = s.number("neutral_detent_half_width_m");
  p.friction_n = s.number("friction_n");
  p.friction_stiffness_n_per_m = s.number_or("friction_stiffness_n_per_m", 0.0);
  p.friction_law = read_friction_law(s, p.friction_n);
  if (p.friction_stiffness_n_per_m > 0.0 && p.friction_law.stribeck_velocity_m_s > 0.0) {
    s.fail("stribeck_velocity_m_s",
           "expected either presliding friction (friction_stiffness_n_per_m) or a Stribeck "
           "velocity, not both");
  }
  p.damping_n_s_per_m = s.number("damping_n_s_per_m");
  p.strut_force_n = s.number("strut_force_n");
  p.strut_ramp_m = s.number("strut_ramp_m");
  p.strut_release_m = s.number("strut_release_m");
  p.dog_stiffness_n_per_m = s.number("dog_stiffness_n_per_m");
  p.dog_damping_n_s_per_m = s.number("dog_damping_n_s_per_m");
  p.dog_slip_force_n = s.number("dog_slip_force_n");
  p.dog_chamfer_depth_m = s.number("dog_chamfer_depth_m");
  p.pull_in_force_n = s.number("pull_in_force_n");
  p.pull_in_length_m = s.number("pull_in_length_m");
  p.in_gear_detent_width_m = s.number("in_gear_detent_width_m");
  if (!(p.in_gear_detent_width_m < 0.5 * p.pull_in_length_m)) {
    s.fail("in_gear_detent_width_m",
           fmt::format("expected less than half of pull_in_length_m ({}), got {}",
                       metres(0.5 * p.pull_in_length_m), metres(p.in_gear_detent_width_m)));
  }
  p.end_stop_stiffness_n_per_m = s.number("end_stop_stiffness_n_per_m");
  p.end_stop_damping_n_s_per_m = s.number("end_stop_damping_n_s_per_m");
  return p;
}

// `s` is the [selection] table.
SelectionParams read_selection(const Section& s, std::string& rest_plane_name) {
  SelectionParams p;
  rest_plane_name = s.string("rest_plane", true, "name of the plane the knob rests on");
  p.friction_n = s.number("friction_n");
  p.friction_law = read_friction_law(s, p.friction_n);
  p.springs_in_gates = s.boolean_or("springs_in_gates", true);
  p.spring_release_depth_m = s.number_or("spring_release_depth_m", p.spring_release_depth_m);
  p.damping_n_s_per_m = s.number("damping_n_s_per_m");
  p.bias_preload_n = s.number("bias_preload_n");
  p.bias_rate_n_per_m = s.number("bias_rate_n_per_m");
  p.neutral_play_m = s.number("neutral_play_m");
  p.crossgate_detent_peak_n = s.number("crossgate_detent_peak_n");
  p.crossgate_detent_half_width_m = s.number("crossgate_detent_half_width_m");
  p.neutral_lane_half_width_m = s.number("neutral_lane_half_width_m");
  p.gate_half_width_m = s.number("gate_half_width_m");
  p.gate_funnel_width_m = s.number("gate_funnel_width_m");
  p.gate_funnel_depth_m = s.number("gate_funnel_depth_m");
  p.wall_stiffness_n_per_m = s.number("wall_stiffness_n_per_m");
  p.wall_damping_n_s_per_m = s.number("wall_damping_n_s_per_m");
  p.stop_min_m = s.number("stop_min_m");
  p.stop_max_m = s.number("stop_max_m");
  require_above(s, "stop_max_m", p.stop_max_m, p.stop_min_m, "stop_min_m");
  return p;
}

std::vector<ModelPlane> read_planes(const Section& root, const SelectionParams& selection) {
  const std::vector<const toml::table*> tables =
      table_array(root, "planes", "one per gate: name, selection_m");
  std::vector<ModelPlane> planes;
  // Neighbouring gates must leave their funnels apart.
  const double min_gap = 2.0 * (selection.gate_half_width_m + selection.gate_funnel_width_m);
  for (std::size_t i = 0; i < tables.size(); ++i) {
    const Section s =
        root.nested(*tables[i], fmt::format("planes[{}]", i), {"name", "selection_m"});
    ModelPlane plane;
    plane.name = s.string("name", true, "e.g. \"1-2\" or \"R\"");
    if (plane.name.empty()) {
      s.fail("name", "expected a non-empty string");
    }
    plane.selection_m = s.number("selection_m");
    for (std::size_t j = 0; j < planes.size(); ++j) {
      if (planes[j].name == plane.name) {
        s.fail("name", fmt::format("plane {} is defined twice (also planes[{}])",
                                   in_quotes(plane.name), j));
      }
      const double gap = std::abs(planes[j].selection_m - plane.selection_m);
      if (gap < min_gap) {
        s.fail("selection_m",
               fmt::format("{} is {} from plane {} (expected at least 2 * (selection."
                           "gate_half_width_m + selection.gate_funnel_width_m) = {})",
                           metres(plane.selection_m), metres(gap), in_quotes(planes[j].name),
                           metres(min_gap)));
      }
    }
    if (plane.selection_m - selection.gate_half_width_m <= selection.stop_min_m ||
        plane.selection_m + selection.gate_half_width_m >= selection.stop_max_m) {
      s.fail("selection_m",
             fmt::format("{}: the gate reaches outside the selection stops [{}, "
                         "{}] m (selection.stop_min_m, selection.stop_max_m)",
                         metres(plane.selection_m), number_text(selection.stop_min_m),
                         number_text(selection.stop_max_m)));
    }
    planes.push_back(std::move(plane));
  }
  return planes;
}

std::size_t plane_index(const Section& s, std::string_view key,
                        const std::vector<ModelPlane>& planes, const std::string& name) {
  std::vector<std::string> names;
  for (std::size_t p = 0; p < planes.size(); ++p) {
    if (planes[p].name == name) {
      return p;
    }
    names.push_back(planes[p].name);
  }
  s.fail(key, "no plane named " + in_quotes(name) + " (expected one of " + join(names, ", ") + ")");
}

ModelGear read_gear(const Section& s, const GearboxModelParams& model) {
  const EngagementParams& eng = model.engagement;
  ModelGear gear;
  gear.name = s.string("name", true, "e.g. \"1\" or \"R\"");
  if (gear.name.empty()) {
    s.fail("name", "expected a non-empty string");
  }
  gear.plane = plane_index(s, "plane", model.planes, s.string("plane", true, "the gear's plane"));
  gear.direction = s.direction("direction", "the sign of engagement toward the gear");
  gear.ring_contact_m = s.number("ring_contact_m");
  gear.blocker_m = s.number("blocker_m");
  gear.dog_m = s.number("dog_m");
  gear.engaged_m = s.number("engaged_m");
  gear.end_stop_m = s.number("end_stop_m");
  gear.reflected_inertia_kg_m2 = s.number("reflected_inertia_kg_m2");
  gear.speed_difference_dynamic_rad_s = s.number("speed_difference_dynamic_rad_s");
  gear.speed_difference_static_rad_s = s.number("speed_difference_static_rad_s");
  gear.cone_count = s.number("cone_count");
  gear.cone_radius_m = s.number("cone_radius_m");

  // lane < ring contact < blocker < dog < engaged < end stop, with room for
  // the strut ramp and release and the in-gear pull-in.
  require_above(s, "ring_contact_m", gear.ring_contact_m, model.selection.neutral_lane_half_width_m,
                "selection.neutral_lane_half_width_m");
  require_above(s, "blocker_m", gear.blocker_m + 1e-12, gear.ring_contact_m + eng.strut_ramp_m,
                "ring_contact_m + engagement.strut_ramp_m");
  require_above(s, "dog_m", gear.dog_m, gear.blocker_m + eng.strut_release_m + eng.strut_ramp_m,
                "blocker_m + engagement.strut_release_m + engagement.strut_ramp_m");
  require_above(s, "engaged_m", gear.engaged_m, gear.dog_m, "dog_m");
  require_above(s, "engaged_m", gear.engaged_m - eng.pull_in_length_m,
                gear.blocker_m + eng.strut_release_m,
                "the pull-in (engaged_m - engagement.pull_in_length_m) to start after blocker_m + "
                "engagement.strut_release_m; engaged_m - pull_in_length_m");
  require_above(s, "end_stop_m", gear.end_stop_m, gear.engaged_m, "engaged_m");
  return gear;
}

std::vector<ModelGear> read_gears(const Section& root, const GearboxModelParams& model) {
  const std::vector<const toml::table*> tables =
      table_array(root, "gears", "one per gear: name, plane, direction, positions, synchronizer");
  std::vector<ModelGear> gears;
  for (std::size_t i = 0; i < tables.size(); ++i) {
    const Section s = root.nested(
        *tables[i], fmt::format("gears[{}]", i),
        {"name", "plane", "direction", "ring_contact_m", "blocker_m", "dog_m", "engaged_m",
         "end_stop_m", "reflected_inertia_kg_m2", "speed_difference_dynamic_rad_s",
         "speed_difference_static_rad_s", "cone_count", "cone_radius_m"});
    ModelGear gear = read_gear(s, model);
    for (std::size_t j = 0; j < gears.size(); ++j) {
      if (gears[j].name == gear.name) {
        s.fail("name",
               fmt::format("gear {} is defined twice (also gears[{}])", in_quotes(gear.name), j));
      }
      if (gears[j].plane == gear.plane && gears[j].direction == gear.direction) {
        s.fail("direction", fmt::format("plane {} already has gear {} in direction {:+d} "
                                        "(gears[{}]); expected one gear per plane and direction",
                                        in_quotes(model.planes[gear.plane].name),
                                        in_quotes(gears[j].name), gear.direction, j));
      }
    }
    gears.push_back(std::move(gear));
  }
  return gears;
}

void read_reverse_inhibitor(const Section& root, GearboxModelParams& model) {
  if (root.find("reverse_inhibitor") == nullptr) {
    return;
  }
  const Section s = root.child("reverse_inhibitor", "the one-way gate before R",
                               {"from_m", "to_m", "force_n", "ramp_m"});
  physics::ReverseInhibitorParams& p = model.reverse_inhibitor;
  p.present = true;
  p.from_m = s.number("from_m");
  p.to_m = s.number("to_m");
  p.force_n = s.number("force_n");
  p.ramp_m = s.number("ramp_m");
  if (!(std::abs(p.to_m - p.from_m) > 2.0 * p.ramp_m)) {
    s.fail("to_m", fmt::format("expected the band |to_m - from_m| to be longer than 2 * ramp_m "
                               "({}), got {}",
                               metres(2.0 * p.ramp_m), metres(std::abs(p.to_m - p.from_m))));
  }
  const std::size_t reverse = model.find_gear("R");
  if (reverse == model.gears.size()) {
    s.fail("from_m", "a reverse inhibitor needs a gear named \"R\"");
  }
  const double r = model.planes[model.gears[reverse].plane].selection_m;
  if ((p.to_m - p.from_m) * (r - p.from_m) <= 0.0 ||
      std::abs(r - p.from_m) < std::abs(p.to_m - p.from_m)) {
    s.fail("to_m", fmt::format("expected the band from_m -> to_m to lead toward the R plane "
                               "({}) and end before it, got {} -> {}",
                               metres(r), metres(p.from_m), metres(p.to_m)));
  }
}

GearboxModelParams parse(const toml::table& document, const std::string& origin) {
  read_header(document, origin, kGearboxModelFormat, kFormatVersion);
  const Section root(
      document, "", origin, kModelRanges,
      {"format", "version", "name", "gearbox", "description", "notes", "knob", "synchronizer",
       "engagement", "selection", "reverse_inhibitor", "planes", "gears"});
  GearboxModelParams model;
  model.origin = origin;
  model.name = root.string("name", true, "the model's name, e.g. \"C635\"");
  model.gearbox = root.string("gearbox", true, "the gearbox profile it models, e.g. \"c635\"");
  model.description = root.string("description", false, "one line");
  model.notes = string_array(root, "notes", "an assumption or a source");
  const Section knob = root.child("knob", "mass_kg", {"mass_kg"});
  model.knob_mass_kg = knob.number("mass_kg");
  model.synchronizer = read_synchronizer(root);
  model.engagement = read_engagement(root);
  const Section selection = root.child("selection", "the selection axis",
                                       {"rest_plane",
                                        "friction_n",
                                        "damping_n_s_per_m",
                                        "bias_preload_n",
                                        "bias_rate_n_per_m",
                                        "neutral_play_m",
                                        "crossgate_detent_peak_n",
                                        "crossgate_detent_half_width_m",
                                        "neutral_lane_half_width_m",
                                        "gate_half_width_m",
                                        "gate_funnel_width_m",
                                        "gate_funnel_depth_m",
                                        "wall_stiffness_n_per_m",
                                        "wall_damping_n_s_per_m",
                                        "stop_min_m",
                                        "stop_max_m",
                                        "static_friction_n",
                                        "stribeck_velocity_m_s",
                                        "springs_in_gates",
                                        "spring_release_depth_m"});
  std::string rest_plane;
  model.selection = read_selection(selection, rest_plane);
  if (model.engagement.neutral_detent == physics::NeutralDetent::Centre) {
    require_above(selection, "neutral_lane_half_width_m", model.selection.neutral_lane_half_width_m,
                  0.5 * model.engagement.neutral_detent_half_width_m,
                  "half of engagement.neutral_detent_half_width_m");
  } else {
    require_above(selection, "neutral_lane_half_width_m", model.selection.neutral_lane_half_width_m,
                  2.0 * model.engagement.neutral_detent_half_width_m,
                  "twice engagement.neutral_detent_half_width_m (the lane-edge ridge)");
  }
  model.planes = read_planes(root, model.selection);
  model.selection.rest_plane = plane_index(selection, "rest_plane", model.planes, rest_plane);
  if (std::abs(model.planes[model.selection.rest_plane].selection_m) > 1e-12) {
    selection.fail("rest_plane",
                   fmt::format("plane {} is at {}: expected the rest plane at selection 0 "
                               "(positions are measured from the neutral rest point)",
                               in_quotes(rest_plane),
                               metres(model.planes[model.selection.rest_plane].selection_m)));
  }
  model.gears = read_gears(root, model);
  read_reverse_inhibitor(root, model);
  // Last line of defence: the model's own consistency checks.
  try {
    const physics::GearboxModel check(model);
  } catch (const std::invalid_argument& error) {
    throw InputError(origin, error.what());
  }
  return model;
}

}  // namespace

GearboxModelParams parse_gearbox_model(std::string_view toml_text, const std::string& origin) {
  return parse(parse_document(toml_text, origin), origin);
}

GearboxModelParams load_gearbox_model(const std::string& name_or_path, const std::string& option) {
  if (name_or_path.empty()) {
    throw InputError(option, "expected a model name (e.g. c635) or a path to a .toml file");
  }
  try {
    return load_named(name_or_path, embedded_gearbox_models(), kMaxTomlFileBytes, "gearbox model",
                      "gearbox model", parse_gearbox_model);
  } catch (const InputError& error) {
    if (!error.where().empty()) {
      throw;
    }
    throw InputError(option, error.what());
  }
}

std::vector<std::string> embedded_gearbox_model_names() {
  return sorted_names(embedded_gearbox_models());
}

RangeTable gearbox_model_ranges() { return kModelRanges; }

}  // namespace gearshift::io
