// The gearbox force structure (thesis 5.6, 6.3.4-6.3.5). The equations and
// which wall applies in which state are in docs/gearbox-rendering.md, section
// "Force structure"; the comments here say why a rule is the way it is.
#include "gearshift/render/gearbox_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <optional>

namespace gearshift::render {

namespace {

using gearbox::GearboxState;
using gearbox::GearProfile;
using gearbox::kNoGear;
using gearbox::SelectionState;

// Push-out magnitude of a unilateral spring-damper wall: `depth_m` is the
// penetration (> 0 inside the wall), `velocity_into_m_s` the velocity into it.
// A wall only pushes out: the damping term may not turn it into a pull
// (max(0, K depth + B v_into)). Records the penetration in `deepest_m`.
double wall_push_n(double depth_m, double velocity_into_m_s, double stiffness_n_per_m,
                   double damping_n_s_per_m, double& deepest_m) noexcept {
  if (!(depth_m > 0.0)) {
    return 0.0;
  }
  deepest_m = std::max(deepest_m, depth_m);
  return std::max(0.0, stiffness_n_per_m * depth_m + damping_n_s_per_m * velocity_into_m_s);
}

// Device force along x of a pair of walls at center +- half_width (a gate or
// the backlash around a plane). Positive result points toward +x.
double two_sided_walls_n(double x_m, double v_m_s, double center_m, double half_width_m,
                         double stiffness_n_per_m, double damping_n_s_per_m,
                         double& deepest_m) noexcept {
  const double offset_m = x_m - center_m;
  if (offset_m > half_width_m) {
    return -wall_push_n(offset_m - half_width_m, v_m_s, stiffness_n_per_m, damping_n_s_per_m,
                        deepest_m);
  }
  if (offset_m < -half_width_m) {
    return wall_push_n(-half_width_m - offset_m, -v_m_s, stiffness_n_per_m, damping_n_s_per_m,
                       deepest_m);
  }
  return 0.0;
}

// Device force of the funnelling gate walls at half width W(s) around the
// plane (gearbox::gate_free_play). The wall is the surface |x - x_k| = W(s):
// its penetration depth = |x - x_k| - W(s) grows when the knob moves in along
// a narrowing gate as well as sideways, and the push acts along the surface's
// normal, -grad(depth) = (-sign, +W'(s) d): across the gate and, where the
// gate narrows, back along it toward neutral (the slanted wall's reaction;
// with it the spring part is the gradient of 0.5 K depth^2, a conservative
// field). `d` is the gear's direction (s = d y).
Vec2 funnel_walls_n(const KnobState& knob, double plane_m, double direction,
                    const gearbox::GateFreePlay& free_play, double stiffness_n_per_m,
                    double damping_n_s_per_m, double& deepest_m) noexcept {
  const double offset_m = knob.position_m.x - plane_m;
  const double side = offset_m > 0.0 ? 1.0 : -1.0;
  const double depth_m = std::abs(offset_m) - free_play.half_width_m;
  // d(depth)/dt = side * vx - W'(s) * ds/dt, with ds/dt = d * vy.
  const double velocity_into_m_s =
      side * knob.velocity_m_s.x - free_play.slope * direction * knob.velocity_m_s.y;
  const double push_n =
      wall_push_n(depth_m, velocity_into_m_s, stiffness_n_per_m, damping_n_s_per_m, deepest_m);
  return {-side * push_n, push_n * free_play.slope * direction};
}

}  // namespace

GearboxRenderer::GearboxRenderer(const gearbox::GearboxProfile& profile) noexcept
    : profile_(profile), machine_(profile) {
  const double rest_selection_m = profile_.rest_plane < profile_.planes.size()
                                      ? profile_.planes[profile_.rest_plane].selection_m
                                      : 0.0;
  reset(Vec2{rest_selection_m, 0.0});
}

void GearboxRenderer::reset(Vec2 knob_m) noexcept {
  machine_.reset(knob_m);
  violations_ = GearboxViolations{};
  last_ = GearboxRenderInfo{};
  lane_ = LaneDetent{};
  sync_.reset();
  sync_gear_ = kNoGear;
  has_previous_time_ = false;
  remember(machine_.state());
}

void GearboxRenderer::remember(const GearboxState& state) noexcept {
  previous_plane_ = state.selected_plane;
  previous_gear_ = state.gear;
  previous_engaged_gear_ = state.engaged_gear;
  previous_travel_ = state.travel;
  previous_blend_ = state.return_blend;
  previous_gear_position_m_ = state.gear_position_m;
}

Vec2 GearboxRenderer::render(const KnobState& knob) noexcept {
  const GearboxState& state = machine_.update(knob.position_m);
  last_ = GearboxRenderInfo{};
  double deepest_m = 0.0;
  if (!profile_.planes.empty()) {
    engagement_force(state, knob, deepest_m);
    selection_force(state, knob, deepest_m);
  }
  last_.deepest_penetration_m = deepest_m;
  count_violations(state);
  remember(state);
  previous_time_s_ = knob.time_s;
  has_previous_time_ = true;

  const Vec2 force_n = last_.profile_force_n + last_.wall_force_n + last_.damping_force_n;
  if (!is_finite(force_n)) {
    // Only non-finite input gets here (every term is finite for finite knob
    // states): display nothing rather than pass NaN to the motors.
    last_.profile_force_n = Vec2{};
    last_.wall_force_n = Vec2{};
    last_.damping_force_n = Vec2{};
    return Vec2{};
  }
  return force_n;
}

void GearboxRenderer::engagement_force(const GearboxState& state, const KnobState& knob,
                                       double& deepest_m) noexcept {
  const gearbox::VirtualGrid& grid = profile_.grid;
  const double y_m = knob.position_m.y;
  const double vy_m_s = knob.velocity_m_s.y;
  double profile_n = 0.0;
  double wall_n = 0.0;
  double damping_n = 0.0;

  if (state.gear != kNoGear) {
    // A gear is being moved or is engaged: its branches blended by the state
    // machine's play operator, F = -d ((1 - beta) push(s) + beta pull(s)).
    const GearProfile& gear = profile_.gears[static_cast<std::size_t>(state.gear)];
    const double d = static_cast<double>(gear.direction);
    const double s_m = state.gear_position_m;
    const double beta = state.return_blend;
    if (state.gear != sync_gear_) {
      sync_gear_ = state.gear;
      blocker_ = gearbox::BlockerLine::of(gear);
      sync_.reset();
    }
    // The tick's period for the ring's impulse; a first tick or a jump in
    // time (a stall, a reset of the clock) adds nothing.
    const double dt_s = has_previous_time_ ? knob.time_s - previous_time_s_ : 0.0;
    const double push_n =
        sync_.push_n(gear, blocker_, s_m, 1.0 - beta, dt_s > 0.0 && dt_s < 0.1 ? dt_s : 0.0);
    last_.sync_impulse_n_s = sync_.impulse_n_s();
    last_.sync_released = sync_.released();
    const double operator_n = (1.0 - beta) * push_n + beta * gear.pull(s_m);
    profile_n = -d * operator_n;
    // Elastic end stop beyond end_stop_m, pushing back toward neutral (-s).
    wall_n = -d * wall_push_n(s_m - gear.end_stop_m, d * vy_m_s, gear.end_stop_stiffness_n_per_m,
                              gear.end_stop_damping_n_s_per_m, deepest_m);
    damping_n = -gear.damping_n_s_per_m * vy_m_s;
    lane_ = LaneDetent{};
  } else {
    sync_gear_ = kNoGear;
    const int side = y_m > 0.0 ? +1 : -1;  // the machine's sign(engagement) rule
    const double side_d = static_cast<double>(side);
    const double depth_m = std::abs(y_m) - grid.neutral_lane_half_width_m;
    if (state.lane_wall_contact) {
      // No gate accepts the knob here: the lane wall at |y| = L holds it.
      wall_n = -side_d * wall_push_n(depth_m, side_d * vy_m_s, grid.wall_stiffness_n_per_m,
                                     grid.wall_damping_n_s_per_m, deepest_m);
      lane_ = LaneDetent{};
    } else {
      // Inside the lane: the neutral detent of the gear the knob would enter
      // (the gears' branches cover s = 0 .. L). Only inside the selected
      // plane's window, where the machine would start that gear.
      const std::size_t plane = state.selected_plane;
      const bool in_window = std::abs(knob.position_m.x - profile_.planes[plane].selection_m) <=
                             grid.gate_half_width_m;
      const GearProfile* gear = in_window ? profile_.gear_in(plane, side) : nullptr;
      if (gear == nullptr && grid.lane_detent == gearbox::LaneDetent::Lane) {
        // Version 2: the detent is a ridge along the lane's edge, met
        // wherever the knob reaches it: that of the nearest gear on this side.
        gear = nearest_gear_on_side(knob.position_m.x, side);
      }
      const double s_m = side_d * y_m;  // = |y|
      if (gear != nullptr && depth_m < 0.0) {
        update_lane_detent(gear, s_m);
        const double operator_n =
            (1.0 - lane_.blend) * gear->push(s_m) + lane_.blend * gear->pull(s_m);
        profile_n = -side_d * operator_n;
      } else {
        lane_ = LaneDetent{};
      }
    }
    // In the lane the selection damping applies on both axes.
    damping_n = -profile_.selection.damping_n_s_per_m * vy_m_s;
  }

  last_.profile_force_n.y = profile_n;
  last_.wall_force_n.y = wall_n;
  last_.damping_force_n.y = damping_n;
}

const GearProfile* GearboxRenderer::nearest_gear_on_side(double selection_m,
                                                         int side) const noexcept {
  const GearProfile* nearest = nullptr;
  double distance_m = 0.0;
  for (const GearProfile& gear : profile_.gears) {
    const double d = std::abs(selection_m - profile_.planes[gear.plane].selection_m);
    if (gear.direction == side && (nearest == nullptr || d < distance_m)) {
      nearest = &gear;
      distance_m = d;
    }
  }
  return nearest;
}

void GearboxRenderer::update_lane_detent(const GearProfile* gear, double s_m) noexcept {
  const double hysteresis_m = profile_.grid.branch_hysteresis_m;
  if (lane_.gear != gear) {
    const bool had_gear = lane_.gear != nullptr;
    lane_.gear = gear;
    const bool leaving_that_gear =
        previous_gear_ != kNoGear &&
        &profile_.gears[static_cast<std::size_t>(previous_gear_)] == gear;
    if (leaving_that_gear) {
      // The gear has just fallen back into the lane: continue its play
      // operator so the return branch carries on without a step at s = L.
      // The extremum follows from the blend the machine reported last tick
      // (blend = (e - s) / Hb on travel in, 1 - (s - e) / Hb on travel out).
      lane_.play.travel = previous_travel_;
      lane_.play.extremum_m =
          previous_travel_ > 0 ? previous_gear_position_m_ + previous_blend_ * hysteresis_m
                               : previous_gear_position_m_ - (1.0 - previous_blend_) * hysteresis_m;
    } else if (!(profile_.grid.lane_detent == gearbox::LaneDetent::Lane && had_gear)) {
      // Entering the detent from the other side of the lane or from across it:
      // like a push from neutral. (Along a lane-wide detent the nearest gear
      // changes half way between two planes; the travel along s goes on, so
      // its play does: no jump between the push and the return branch.)
      lane_.play = gearbox::BranchPlay{+1, s_m};
    }
  }
  // The state machine's rate-independent play operator (docs: "Travel
  // direction and the branch blend").
  lane_.blend = lane_.play.update(s_m, hysteresis_m);
}

void GearboxRenderer::selection_force(const GearboxState& state, const KnobState& knob,
                                      double& deepest_m) noexcept {
  const gearbox::VirtualGrid& grid = profile_.grid;
  const gearbox::SelectionProfiles& selection = profile_.selection;
  const double x_m = knob.position_m.x;
  const double vx_m_s = knob.velocity_m_s.x;
  const double plane_m = profile_.planes[state.selected_plane].selection_m;
  double profile_n = 0.0;
  double wall_n = 0.0;
  double funnel_y_n = 0.0;  // the funnel wall's component along the gate

  // Where the gate's walls leave the selector free: the whole lane, the
  // funnel's width in a gate, the backlash in gear (walls a knob beyond it
  // presses are the virtual wall's compliance, not selector travel).
  std::optional<double> free_half_width_m;  // none in the lane
  switch (state.selection) {
    case SelectionState::FreeInLane:
    case SelectionState::Crossgate:
      break;
    case SelectionState::InGate: {
      // The gate funnels from the lane's window to the gear's backlash (no
      // step in the walls when the gear engages, docs "Gate funnel").
      const GearProfile& gear = profile_.gears[static_cast<std::size_t>(state.gear)];
      const gearbox::GateFreePlay free_play =
          gearbox::gate_free_play(grid, gear, state.gear_position_m);
      free_half_width_m = free_play.half_width_m;
      const Vec2 funnel_n =
          funnel_walls_n(knob, plane_m, static_cast<double>(gear.direction), free_play,
                         grid.wall_stiffness_n_per_m, grid.wall_damping_n_s_per_m, deepest_m);
      wall_n = funnel_n.x;
      funnel_y_n = funnel_n.y;
      break;
    }
    case SelectionState::Locked: {
      // Engaged: only the gear's backlash is free (defensive fallback to the
      // gate width if the machine ever reports Locked without a gear).
      const double backlash_m =
          state.engaged_gear != kNoGear
              ? profile_.gears[static_cast<std::size_t>(state.engaged_gear)].backlash_m
              : grid.gate_half_width_m;
      free_half_width_m = backlash_m;
      wall_n = two_sided_walls_n(x_m, vx_m_s, plane_m, backlash_m, grid.wall_stiffness_n_per_m,
                                 grid.wall_damping_n_s_per_m, deepest_m);
      break;
    }
  }
  // The selection springs (bias toward the rest plane, crossgate detents;
  // past the reverse boundary the crossing into R with the inhibitor) act on
  // the selector in every state: in a gate and in gear the knob leans on the
  // gate's wall with them, as the selector finger does on its rail's slot
  // (the recorder's physics, docs/gearbox-rendering.md "Selection springs in
  // the gates"). They see the selector where the walls stop it, so the force
  // is continuous where a gate's window starts and does not grow with a
  // wall's penetration.
  const double selector_m =
      free_half_width_m
          ? plane_m + std::clamp(x_m - plane_m, -*free_half_width_m, *free_half_width_m)
          : x_m;
  const bool toward_reverse =
      !selection.reverse.empty() &&
      (selector_m - selection.reverse_boundary_m) * static_cast<double>(selection.reverse_side) >
          0.0;
  const double springs_n =
      toward_reverse ? selection.reverse(selector_m) : selection.crossgate(selector_m);
  profile_n = -springs_n;
  // Version 2: a gear's own curve across its gate, in place of the springs
  // (a box whose selection springs let go in the gates, or measured). At
  // the lane's edge it takes over from the springs where the selector is,
  // and the springs' offset from the curve fades out over kAcrossBlendM, so
  // a knob entering or leaving a gate off its centre meets no step.
  if (state.selection == SelectionState::InGate || state.selection == SelectionState::Locked) {
    const int in_gate = state.gear != kNoGear ? state.gear : state.engaged_gear;
    if (in_gate != kNoGear) {
      const GearProfile& gear = profile_.gears[static_cast<std::size_t>(in_gate)];
      if (!gear.across.empty()) {
        const double s_m = state.gear_position_m;
        const double edge_m = grid.neutral_lane_half_width_m;
        const double fade = std::clamp(1.0 - (s_m - edge_m) / kAcrossBlendM, 0.0, 1.0);
        profile_n = -(gear.across(s_m) + fade * (springs_n - gear.across(edge_m)));
      }
    }
  }

  // Outer lateral stops, in every state (inside a gate the gate walls are
  // reached first, so they only matter in the lane).
  wall_n += wall_push_n(grid.selection_min_m - x_m, -vx_m_s, grid.wall_stiffness_n_per_m,
                        grid.wall_damping_n_s_per_m, deepest_m);
  wall_n -= wall_push_n(x_m - grid.selection_max_m, vx_m_s, grid.wall_stiffness_n_per_m,
                        grid.wall_damping_n_s_per_m, deepest_m);
  // The selection linkage's viscous term, in every state.
  const double damping_n = -selection.damping_n_s_per_m * vx_m_s;

  last_.profile_force_n.x = profile_n;
  last_.wall_force_n.x = wall_n;
  last_.wall_force_n.y += funnel_y_n;
  last_.damping_force_n.x = damping_n;
}

void GearboxRenderer::count_violations(const GearboxState& state) noexcept {
  if (last_.deepest_penetration_m > profile_.grid.allowed_penetration_m) {
    ++violations_.wall_penetration;
  }
  if (previous_engaged_gear_ != kNoGear && state.selected_plane != previous_plane_) {
    ++violations_.gate_crossing_engaged;
  }
  // Defensive: the machine holds one gear at a time, so an engaged gear
  // outside the selected plane is the only way "two gears" could show.
  if (state.engaged_gear != kNoGear &&
      profile_.gears[static_cast<std::size_t>(state.engaged_gear)].plane != state.selected_plane) {
    ++violations_.two_gears;
  }
}

}  // namespace gearshift::render
