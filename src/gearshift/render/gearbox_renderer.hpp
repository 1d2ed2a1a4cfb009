// Renders a gearbox profile: the force structure per axis (thesis 6.3.4-6.3.5)
// combining the engagement profile of the gear being moved (push and return
// branches blended by the state machine), the crossgate and reverse-crossing
// selection profiles, detents (part of the profiles), gate, lane, backlash and
// end-stop walls, and damping, into the knob force the device displays:
//   F = -profile(x, direction, state) + walls - damping(v)          (thesis 5.6)
// Profiles hold the operator's quasi-static force; the device renders the
// reaction. Runs in the tick: noexcept, no allocation; the profile is owned
// elsewhere, preprocessed off the tick, and must outlive the renderer.
#pragma once

#include <cstddef>
#include <cstdint>

#include "gearshift/gearbox/branch_play.hpp"
#include "gearshift/gearbox/gearbox_profile.hpp"
#include "gearshift/gearbox/state_machines.hpp"
#include "gearshift/gearbox/sync_release.hpp"
#include "gearshift/render/renderer.hpp"

namespace gearshift::render {

// Where a gear's curve across its gate takes over from the selection springs:
// their offset from the curve at the lane's edge fades out over this depth
// (assumption: about the gate funnel's, a few millimetres; so the selection
// force does not step where an off-centre knob enters or leaves the gate).
inline constexpr double kAcrossBlendM = 0.002;

struct GearboxViolations {
  std::uint32_t two_gears{0};              // more than one gear engaged (must never happen)
  std::uint32_t gate_crossing_engaged{0};  // selected plane changed while a gear was engaged
  std::uint32_t wall_penetration{0};       // ticks with a wall penetrated beyond allowed depth
  std::uint32_t total() const noexcept {
    return two_gears + gate_crossing_engaged + wall_penetration;
  }
};

// What the renderer did this tick, for telemetry and session statistics.
struct GearboxRenderInfo {
  Vec2 profile_force_n{};  // device force from the profiles (knob space)
  Vec2 wall_force_n{};     // device force from walls and end stops
  Vec2 damping_force_n{};
  double deepest_penetration_m{0.0};
  // The blocker ring of the gear under way (gearbox::SyncRelease): impulse
  // pushed on it so far, and whether it has indexed.
  double sync_impulse_n_s{0.0};
  bool sync_released{false};
};

class GearboxRenderer final : public Renderer {
 public:
  explicit GearboxRenderer(const gearbox::GearboxProfile& profile) noexcept;

  // Place the state machines at a knob position (normally neutral at rest).
  void reset(Vec2 knob_m) noexcept;
  Vec2 render(const KnobState& knob) noexcept override;
  const char* name() const noexcept override { return "gearbox"; }
  // The gear whose gate the knob is in (being engaged, engaged or being
  // left), -1 in the neutral lane: adaptive damping's context.
  int context() const noexcept override {
    return machine_.state().gear == gearbox::kNoGear ? -1 : machine_.state().gear;
  }

  bool has_stiff_part() const noexcept override { return true; }
  Vec2 stiff_force_n() const noexcept override { return last_.wall_force_n; }

  const gearbox::GearboxState& state() const noexcept { return machine_.state(); }
  const GearboxViolations& violations() const noexcept { return violations_; }
  const GearboxRenderInfo& last() const noexcept { return last_; }
  const gearbox::GearboxProfile& profile() const noexcept { return profile_; }

 private:
  // The state this tick leaves for the next one's lane detent and counters.
  void remember(const gearbox::GearboxState& state) noexcept;

  // Play operator for the neutral detent inside the lane (the same rule as the
  // state machine's branch blend, docs/gearbox-rendering.md "Force structure").
  struct LaneDetent {
    const gearbox::GearProfile* gear{nullptr};  // gear whose detent is rendered, null if none
    gearbox::BranchPlay play{};                 // direction of travel and its extremum
    double blend{0.0};                          // 0: push branch, 1: return branch
  };

  // Each writes its axis of last_ (profile, wall, damping) and records wall
  // penetrations in deepest_m; selection_force runs second and adds the
  // funnelling gate wall's component along the gate to last_.wall_force_n.y.
  void engagement_force(const gearbox::GearboxState& state, const KnobState& knob,
                        double& deepest_m) noexcept;
  void selection_force(const gearbox::GearboxState& state, const KnobState& knob,
                       double& deepest_m) noexcept;
  const gearbox::GearProfile* nearest_gear_on_side(double selection_m, int side) const noexcept;
  void update_lane_detent(const gearbox::GearProfile* gear, double s_m) noexcept;
  void count_violations(const gearbox::GearboxState& state) noexcept;

  const gearbox::GearboxProfile& profile_;
  gearbox::GearboxStateMachine machine_;
  GearboxViolations violations_{};
  GearboxRenderInfo last_{};
  LaneDetent lane_{};
  // The blocker ring of the gear under way, and its line in the push branch
  // (found when the gear under way changes).
  gearbox::SyncRelease sync_{};
  gearbox::BlockerLine blocker_{};
  int sync_gear_{gearbox::kNoGear};
  double previous_time_s_{0.0};
  bool has_previous_time_{false};
  // The previous tick's state (gate-crossing check, hand-over of the blend
  // from a gear leaving to the lane detent).
  std::size_t previous_plane_{0};
  int previous_gear_{gearbox::kNoGear};
  int previous_engaged_gear_{gearbox::kNoGear};
  int previous_travel_{+1};
  double previous_blend_{0.0};
  double previous_gear_position_m_{0.0};
};

}  // namespace gearshift::render
