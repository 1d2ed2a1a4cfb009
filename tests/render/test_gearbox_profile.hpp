// A 6 + R gearbox profile built in code for the renderer tests, with real
// curves built from knots (the render tests do not depend on io). The values
// are test values shaped like the shipped profiles (docs/gearbox-format.md),
// not a model of any gearbox.
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "gearshift/gearbox/curve.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/gearbox/state_machines.hpp"

namespace gearshift::render::test {

// Plane selection positions (metres): R | 1-2 | 3-4 | 5-6.
inline constexpr double kPlaneR_m = -0.04;
inline constexpr double kPlane12_m = -0.02;
inline constexpr double kPlane34_m = 0.0;
inline constexpr double kPlane56_m = 0.02;

// Gear indices in six_plus_reverse().
inline constexpr int kGear1 = 0;
inline constexpr int kGear2 = 1;
inline constexpr int kGear3 = 2;
inline constexpr int kGearR = 6;

inline gearbox::Curve curve(std::vector<double> x_mm, std::vector<double> force_n,
                            const std::string& key) {
  for (double& x : x_mm) {
    x *= 1e-3;
  }
  return gearbox::Curve(std::move(x_mm), std::move(force_n), gearbox::Interpolation::Linear, key);
}

// Push branch: neutral detent (crest 12 N at 2.5 mm), free travel, sync
// plateau at 16-16.8 mm, second bump at 31 mm, pull-in, 0 N at the engaged
// position (50 mm), rising into the end stop (54 mm).
inline gearbox::Curve test_push() {
  return curve({0, 2.5, 6, 8, 14, 15.5, 16, 16.8, 18, 19, 30, 31, 32, 34, 46, 50, 54},
               {0, 12, 3, 4, 4, 15, 60, 60, 18, 4, 4, 12, 4, -8, -8, 0, 30}, "push");
}

// Return branch: 5 N below the push branch over the engaged region, in-gear
// detent at 48 mm, 0 N at neutral.
inline gearbox::Curve test_pull() {
  return curve({0, 2.5, 6, 8, 30, 34, 46, 48, 50, 54}, {0, 7, -2, -1, -1, -13, -13, -15, -5, 25},
               "pull");
}

inline gearbox::GearProfile make_gear(std::string name, std::size_t plane, int direction) {
  gearbox::GearProfile gear;
  gear.name = std::move(name);
  gear.plane = plane;
  gear.direction = direction;
  gear.engaged_m = 0.050;
  gear.engage_threshold_m = 0.042;
  gear.disengage_threshold_m = 0.032;
  gear.sync_start_m = 0.015;
  gear.sync_end_m = 0.017;
  gear.end_stop_m = 0.054;
  gear.end_stop_stiffness_n_per_m = 80000.0;
  gear.end_stop_damping_n_s_per_m = 50.0;
  gear.damping_n_s_per_m = 20.0;
  gear.backlash_m = 0.001;
  gear.push = test_push();
  gear.pull = test_pull();
  return gear;
}

// 6 + R: odd gears and R at +engagement, even gears at -engagement; rest
// plane 3-4; R beyond the reverse boundary at -0.03 (side -1).
inline gearbox::GearboxProfile six_plus_reverse() {
  gearbox::GearboxProfile profile;
  profile.name = "render-test-6R";
  profile.planes = {
      {"R", kPlaneR_m}, {"1-2", kPlane12_m}, {"3-4", kPlane34_m}, {"5-6", kPlane56_m}};
  profile.rest_plane = 2;
  profile.gears = {make_gear("1", 1, +1), make_gear("2", 1, -1), make_gear("3", 2, +1),
                   make_gear("4", 2, -1), make_gear("5", 3, +1), make_gear("6", 3, -1),
                   make_gear("R", 0, +1)};
  gearbox::VirtualGrid& grid = profile.grid;
  grid.neutral_lane_half_width_m = 0.006;
  grid.gate_half_width_m = 0.004;
  grid.plane_hysteresis_m = 0.002;
  grid.branch_hysteresis_m = 0.0005;
  grid.wall_stiffness_n_per_m = 60000.0;
  grid.wall_damping_n_s_per_m = 30.0;
  grid.allowed_penetration_m = 0.003;
  grid.selection_min_m = -0.046;
  grid.selection_max_m = 0.026;
  gearbox::SelectionProfiles& selection = profile.selection;
  // Bias toward the rest plane (x = 0) with a crossgate detent between 1-2
  // and 3-4.
  selection.crossgate = curve({-30, -20, -12, -10, -8, 0, 10, 20, 26},
                              {-9, -6, -3, -6, -2, 0, 4, 6, 8}, "selection.crossgate");
  // The crossing into R: the bias continues plus a 31 N inhibitor.
  selection.reverse =
      curve({-46, -40, -36, -33, -30}, {-14, -12, -40, -40, -9}, "selection.reverse");
  selection.reverse_boundary_m = -0.03;
  selection.reverse_side = -1;
  selection.damping_n_s_per_m = 3.0;
  return profile;
}

}  // namespace gearshift::render::test
