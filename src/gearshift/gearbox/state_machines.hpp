// The gearbox's logical state, advanced once per control tick from the
// measured knob position (thesis 6.3.1-6.3.3):
//  - the selected-plane method: which gate the knob is in, with hysteresis
//    between neighbouring planes, frozen outside the neutral lane;
//  - the selection-axis machine: FreeInLane (inside a plane's window in the
//    lane), Crossgate (in the lane between planes), InGate (in a gate, no gear
//    engaged), Locked (a gear engaged);
//  - the engagement-axis machine for the gear being moved: Neutral, Engaging,
//    Synchronizing, Engaged, Disengaging;
//  - the travel direction along the gear coordinate with a rate-independent
//    hysteresis, and a push/return branch blend that moves with travel so a
//    reversal never steps the force.
// Interlock is expressed as contact flags the force structure turns into
// walls: no engagement outside a plane's window (lane walls), no selection
// movement while engaged or inside a gate (gate/backlash walls). noexcept,
// no allocation, O(number of planes) per update.
#pragma once

#include <cstddef>
#include <cstdint>

#include "gearshift/core/vec.hpp"
#include "gearshift/gearbox/branch_play.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"

namespace gearshift::gearbox {

enum class SelectionState : std::uint8_t { FreeInLane, Crossgate, InGate, Locked };
enum class EngagementState : std::uint8_t {
  Neutral,
  Engaging,
  Synchronizing,
  Engaged,
  Disengaging
};

const char* to_string(SelectionState state) noexcept;
const char* to_string(EngagementState state) noexcept;

inline constexpr int kNoGear = -1;

// The selection free play around the plane while `gear` is being moved, at
// s = gear_position_m along it: the gate funnels from the lane's window
// (grid.gate_half_width_m at s = neutral_lane_half_width_m) linearly down to
// the gear's backlash_m at s = disengage_threshold_m and keeps the backlash
// beyond. A real selector narrows the same way: the shift finger's rail
// slides out of line with its neighbours' notches as it travels, so the
// interlock closes in progressively instead of snapping shut when the gear
// engages. Since Engaged holds only at s >= disengage_threshold_m, an engaged
// gear always has exactly its backlash, and the walls never step when the
// state machine engages or disengages. docs/gearbox-rendering.md, "Gate
// funnel".
struct GateFreePlay {
  double half_width_m{0.0};  // free play each side of the plane
  double slope{0.0};         // d(half_width_m)/ds (<= 0 while the gate narrows)
};
GateFreePlay gate_free_play(const VirtualGrid& grid, const GearProfile& gear, double s_m) noexcept;

struct GearboxState {
  std::size_t selected_plane{0};
  SelectionState selection{SelectionState::FreeInLane};
  EngagementState engagement{EngagementState::Neutral};
  int gear{kNoGear};              // index into GearboxProfile::gears being moved / engaged
  int engaged_gear{kNoGear};      // index of the engaged gear, kNoGear if none
  double gear_position_m{0.0};    // s of `gear` (d * engagement), 0 without a gear
  int travel{+1};                 // +1 moving toward the gear, -1 back toward neutral
  double return_blend{0.0};       // 0: push branch, 1: return branch
  bool lane_wall_contact{false};  // engagement attempted outside a plane's window
  bool gate_wall_contact{false};  // selection beyond the gate / backlash free play
  std::uint32_t transitions{0};   // count of state changes since reset (diagnostics)
};

class GearboxStateMachine {
 public:
  explicit GearboxStateMachine(const GearboxProfile& profile) noexcept : profile_(profile) {}

  // Start from a knob position (normally neutral at rest).
  void reset(Vec2 knob_m) noexcept;
  // One tick: knob {selection, engagement} in metres.
  const GearboxState& update(Vec2 knob_m) noexcept;
  const GearboxState& state() const noexcept { return state_; }
  const GearboxProfile& profile() const noexcept { return profile_; }

 private:
  void step(Vec2 knob_m) noexcept;
  void update_selected_plane(double selection_m) noexcept;
  void step_neutral(Vec2 knob_m) noexcept;
  void step_gear(Vec2 knob_m) noexcept;
  void update_travel(double s_m) noexcept;
  void update_selection(double selection_m) noexcept;

  const GearboxProfile& profile_;
  GearboxState state_{};
  BranchPlay play_{};  // direction of travel and push/return blend of the gear
};

}  // namespace gearshift::gearbox
