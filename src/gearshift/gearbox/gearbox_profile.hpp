// A gearbox profile: everything that makes the lever feel like one specific
// gearbox (thesis ch. 5-6; docs/gearbox-format.md). Plain data
// built by io/gearbox_loader from TOML, validated there, and read by the
// renderer (which never modifies it).
//
// Coordinates are knob coordinates in metres: selection across the gates
// (positive toward the higher gears' planes), engagement along a gate. For a
// gear g with direction d (+1: its engaged position is at +engagement), the
// gear coordinate is s = d * engagement, >= 0 toward the gear.
//
// Forces in profiles are the forces the OPERATOR applies to the knob along
// the positive axis (s for engagement profiles, +selection for selection
// profiles) in a quasi-static traverse, as recordings give them. The device
// renders the opposite (the reaction).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "gearshift/gearbox/curve.hpp"

namespace gearshift::gearbox {

struct Plane {
  std::string name;         // e.g. "1-2", "R"
  double selection_m{0.0};  // position of the gate across the lane
};

struct GearProfile {
  std::string name;                    // "1".."6", "R"
  std::size_t plane{0};                // index into GearboxProfile::planes
  int direction{+1};                   // +1: engaged at +engagement, -1: at -engagement
  double engaged_m{0.05};              // engaged rest position along s
  double engage_threshold_m{0.04};     // s above which the gear counts as engaged (moving in)
  double disengage_threshold_m{0.03};  // s below which it is no longer engaged (moving out)
  double sync_start_m{0.015};          // synchronizer window along s (state machine)
  double sync_end_m{0.017};
  // Impulse on the blocker ring after which it indexes (gearbox::SyncRelease);
  // 0: the release is where the push branch drops (timed by position).
  double sync_impulse_n_s{0.0};
  double end_stop_m{0.052};  // elastic end stop beyond the engaged position
  double end_stop_stiffness_n_per_m{60000.0};
  double end_stop_damping_n_s_per_m{30.0};
  double damping_n_s_per_m{5.0};  // viscous term along the gate (per gear)
  double backlash_m{0.0015};      // selection free play (each side) while engaged
  Curve push;                     // operator force along +s vs s, moving toward the gear
  Curve pull;                     // return branch: moving back toward neutral
  // Format version 2: the operator force along +selection in this gear's
  // gate against s (from the lane's edge to the end stop), in place of the
  // selection springs there. Empty (every version 1 profile): the springs
  // act in the gate as in the lane (SelectionProfiles::crossgate).
  Curve across;
};

// Where a gear's branches below the lane's edge (its neutral detent) act:
// only in the gate's window (version 1), or all along the lane's edge on the
// gear's side (version 2, "lane": a detent that is a ridge along the lane,
// met wherever the knob reaches the edge, from the nearest plane's gear).
enum class LaneDetent { Gate, Lane };

struct VirtualGrid {
  double neutral_lane_half_width_m{0.006};  // |engagement| below this: in the neutral lane
  double gate_half_width_m{0.004};          // selection free play inside a gate (each side)
  double plane_hysteresis_m{0.002};         // plane switches at the midpoint +- this
  double branch_hysteresis_m{0.0005};       // travel to switch push <-> return branch
  double wall_stiffness_n_per_m{60000.0};   // gate and lane walls
  double wall_damping_n_s_per_m{30.0};
  double allowed_penetration_m{0.003};  // deeper counts as a violation
  double selection_min_m{-0.06};        // outer lateral stops of the lane
  double selection_max_m{0.06};
  LaneDetent lane_detent{LaneDetent::Gate};  // version 2: "lane"
};

struct SelectionProfiles {
  Curve crossgate;                 // operator force along +selection vs selection (lane and gates)
  Curve reverse;                   // crossing into R (inhibitor), beyond reverse_boundary_m
  double reverse_boundary_m{0.0};  // selection where `reverse` takes over
  int reverse_side{-1};            // -1: R lies toward -selection of the boundary, +1: toward +
  double damping_n_s_per_m{3.0};
};

struct GearboxProfile {
  std::string name;
  std::string description;
  std::vector<std::string> notes;  // assumptions and sources
  std::string origin;              // file or embedded name, for messages
  Interpolation interpolation{Interpolation::Linear};
  std::vector<Plane> planes;  // sorted by selection_m, ascending
  std::size_t rest_plane{0};
  std::vector<GearProfile> gears;
  VirtualGrid grid;
  SelectionProfiles selection;

  // The format version the profile needs: 2 if it uses a version 2 feature.
  int format_version() const noexcept;
  const GearProfile* find_gear(std::string_view name) const noexcept;
  // The gear of `plane` in `direction`, if any.
  const GearProfile* gear_in(std::size_t plane, int direction) const noexcept;
};

}  // namespace gearshift::gearbox
