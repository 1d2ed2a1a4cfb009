// The gearbox's logical state machines (thesis 6.3.1-6.3.3). The rules, as
// tables, are in docs/gearbox-rendering.md; the comments here say why a rule
// is the way it is.
#include "gearshift/gearbox/state_machines.hpp"

#include <cmath>
#include <cstddef>
#include <limits>

namespace gearshift::gearbox {

const char* to_string(SelectionState state) noexcept {
  switch (state) {
    case SelectionState::FreeInLane:
      return "free-in-lane";
    case SelectionState::Crossgate:
      return "crossgate";
    case SelectionState::InGate:
      return "in-gate";
    case SelectionState::Locked:
      return "locked";
  }
  return "unknown";
}

const char* to_string(EngagementState state) noexcept {
  switch (state) {
    case EngagementState::Neutral:
      return "neutral";
    case EngagementState::Engaging:
      return "engaging";
    case EngagementState::Synchronizing:
      return "synchronizing";
    case EngagementState::Engaged:
      return "engaged";
    case EngagementState::Disengaging:
      return "disengaging";
  }
  return "unknown";
}

GateFreePlay gate_free_play(const VirtualGrid& grid, const GearProfile& gear, double s_m) noexcept {
  const double mouth_s_m = grid.neutral_lane_half_width_m;
  const double end_s_m = gear.disengage_threshold_m;
  if (!(end_s_m > mouth_s_m)) {
    // Defensive (the loader requires disengage_threshold_m > the lane half
    // width): no funnel, the gate's width up to the threshold.
    return {s_m >= end_s_m ? gear.backlash_m : grid.gate_half_width_m, 0.0};
  }
  if (s_m <= mouth_s_m) {
    return {grid.gate_half_width_m, 0.0};
  }
  if (s_m >= end_s_m) {
    return {gear.backlash_m, 0.0};
  }
  const double slope = (gear.backlash_m - grid.gate_half_width_m) / (end_s_m - mouth_s_m);
  return {grid.gate_half_width_m + slope * (s_m - mouth_s_m), slope};
}

namespace {

// Own lookup (rather than GearboxProfile::gear_in) so the machine depends on
// nothing but the profile's data. O(number of gears), no allocation.
int gear_index_in(const GearboxProfile& profile, std::size_t plane, int direction) noexcept {
  for (std::size_t i = 0; i < profile.gears.size(); ++i) {
    const GearProfile& gear = profile.gears[i];
    if (gear.plane == plane && gear.direction == direction) {
      return static_cast<int>(i);
    }
  }
  return kNoGear;
}

// Position-only classification of a gear moving in: allows any step size
// (a big step from Neutral lands directly in the right state). The sync
// window is a window, so the free fly after it (the second bump) is Engaging.
EngagementState classify_moving_in(const GearProfile& gear, double s_m) noexcept {
  if (s_m >= gear.engage_threshold_m) {
    return EngagementState::Engaged;
  }
  if (s_m >= gear.sync_start_m && s_m <= gear.sync_end_m) {
    return EngagementState::Synchronizing;
  }
  return EngagementState::Engaging;
}

}  // namespace

void GearboxStateMachine::reset(Vec2 knob_m) noexcept {
  state_ = GearboxState{};
  play_ = BranchPlay{};
  // Nearest plane; ties go to the lower index (first found).
  double best_distance_m = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < profile_.planes.size(); ++i) {
    const double distance_m = std::abs(knob_m.x - profile_.planes[i].selection_m);
    if (distance_m < best_distance_m) {
      best_distance_m = distance_m;
      state_.selected_plane = i;
    }
  }
  // Classify the starting position without counting it as a transition (a
  // reset inside a gate starts the gear's machine like a push from neutral).
  step(knob_m);
  state_.transitions = 0;
}

const GearboxState& GearboxStateMachine::update(Vec2 knob_m) noexcept {
  const SelectionState previous_selection = state_.selection;
  const EngagementState previous_engagement = state_.engagement;
  const std::size_t previous_plane = state_.selected_plane;
  const int previous_gear = state_.gear;
  step(knob_m);
  if (state_.selection != previous_selection || state_.engagement != previous_engagement ||
      state_.selected_plane != previous_plane || state_.gear != previous_gear) {
    ++state_.transitions;
  }
  return state_;
}

void GearboxStateMachine::step(Vec2 knob_m) noexcept {
  if (profile_.planes.empty()) {
    return;  // nothing to select (the loader rejects such profiles)
  }
  if (state_.engagement != EngagementState::Neutral) {
    step_gear(knob_m);  // may fall back to Neutral
  }
  if (state_.engagement == EngagementState::Neutral) {
    // No gear is being moved: the knob is (logically) in the lane, even when
    // it presses against a lane wall, so the plane method keeps running.
    update_selected_plane(knob_m.x);
    step_neutral(knob_m);
  }
  update_selection(knob_m.x);
}

void GearboxStateMachine::update_selected_plane(double selection_m) noexcept {
  // Switch to a neighbour j only when the knob is past the midpoint toward j
  // by plane_hysteresis_m: |x - x_j| + 2 h < |x - x_k| (for x between the two
  // planes this is exactly "x beyond midpoint + h"). Back needs midpoint - h.
  // Bounded: one plane per iteration, at most planes - 1 iterations.
  const auto& planes = profile_.planes;
  const double margin_m = 2.0 * profile_.grid.plane_hysteresis_m;
  for (std::size_t iteration = 0; iteration + 1 < planes.size(); ++iteration) {
    const std::size_t k = state_.selected_plane;
    const double distance_k_m = std::abs(selection_m - planes[k].selection_m);
    std::size_t next = k;
    if (k + 1 < planes.size() &&
        std::abs(selection_m - planes[k + 1].selection_m) + margin_m < distance_k_m) {
      next = k + 1;
    } else if (k > 0 &&
               std::abs(selection_m - planes[k - 1].selection_m) + margin_m < distance_k_m) {
      next = k - 1;
    }
    if (next == k) {
      break;
    }
    state_.selected_plane = next;
  }
}

void GearboxStateMachine::step_neutral(Vec2 knob_m) noexcept {
  const VirtualGrid& grid = profile_.grid;
  state_.gear = kNoGear;
  state_.engaged_gear = kNoGear;
  state_.gear_position_m = 0.0;
  state_.travel = +1;
  state_.return_blend = 0.0;
  state_.lane_wall_contact = false;
  if (std::abs(knob_m.y) < grid.neutral_lane_half_width_m) {
    return;  // in the lane
  }
  // Leaving the lane: a gear starts only through its own plane's window and
  // only where a gear exists; otherwise the lane wall holds the knob.
  const int direction = knob_m.y > 0.0 ? +1 : -1;
  const std::size_t plane = state_.selected_plane;
  const bool in_window =
      std::abs(knob_m.x - profile_.planes[plane].selection_m) <= grid.gate_half_width_m;
  const int gear_index = in_window ? gear_index_in(profile_, plane, direction) : kNoGear;
  if (gear_index == kNoGear) {
    state_.lane_wall_contact = true;
    return;
  }
  const GearProfile& gear = profile_.gears[static_cast<std::size_t>(gear_index)];
  const double s_m = static_cast<double>(gear.direction) * knob_m.y;
  state_.gear = gear_index;
  state_.gear_position_m = s_m;
  play_ = BranchPlay{+1, s_m};
  state_.engagement = classify_moving_in(gear, s_m);
  if (state_.engagement == EngagementState::Engaged) {
    state_.engaged_gear = gear_index;
  }
}

void GearboxStateMachine::update_travel(double s_m) noexcept {
  state_.return_blend = play_.update(s_m, profile_.grid.branch_hysteresis_m);
  state_.travel = play_.travel;
}

void GearboxStateMachine::step_gear(Vec2 knob_m) noexcept {
  const GearProfile& gear = profile_.gears[static_cast<std::size_t>(state_.gear)];
  const double s_m = static_cast<double>(gear.direction) * knob_m.y;
  state_.gear_position_m = s_m;
  state_.lane_wall_contact = false;
  if (s_m < profile_.grid.neutral_lane_half_width_m) {
    // Back in the lane (or across it in one step): the gear is out.
    state_.engagement = EngagementState::Neutral;
    return;  // step() runs the Neutral rules next, in the same tick
  }
  update_travel(s_m);
  switch (state_.engagement) {
    case EngagementState::Engaging:
    case EngagementState::Synchronizing:
      state_.engagement =
          state_.travel < 0 ? EngagementState::Disengaging : classify_moving_in(gear, s_m);
      break;
    case EngagementState::Engaged:
      if (s_m < gear.disengage_threshold_m) {
        state_.engagement = EngagementState::Disengaging;
      }
      break;
    case EngagementState::Disengaging:
      if (state_.travel > 0) {
        state_.engagement = classify_moving_in(gear, s_m);  // re-push
      }
      break;
    case EngagementState::Neutral:
      break;
  }
  state_.engaged_gear = state_.engagement == EngagementState::Engaged ? state_.gear : kNoGear;
}

void GearboxStateMachine::update_selection(double selection_m) noexcept {
  const VirtualGrid& grid = profile_.grid;
  const double offset_m =
      std::abs(selection_m - profile_.planes[state_.selected_plane].selection_m);
  switch (state_.engagement) {
    case EngagementState::Engaged: {
      // Leaving the gate while engaged: stays Locked, the plane unchanged, the
      // backlash wall is in contact.
      const GearProfile& gear = profile_.gears[static_cast<std::size_t>(state_.engaged_gear)];
      state_.selection = SelectionState::Locked;
      state_.gate_wall_contact = offset_m > gear.backlash_m;
      break;
    }
    case EngagementState::Engaging:
    case EngagementState::Synchronizing:
    case EngagementState::Disengaging: {
      // The gate funnels toward the gear's backlash as the knob moves in.
      const GearProfile& gear = profile_.gears[static_cast<std::size_t>(state_.gear)];
      state_.selection = SelectionState::InGate;
      state_.gate_wall_contact =
          offset_m > gate_free_play(grid, gear, state_.gear_position_m).half_width_m;
      break;
    }
    case EngagementState::Neutral:
      state_.selection = offset_m <= grid.gate_half_width_m ? SelectionState::FreeInLane
                                                            : SelectionState::Crossgate;
      state_.gate_wall_contact = false;
      break;
  }
}

}  // namespace gearshift::gearbox
