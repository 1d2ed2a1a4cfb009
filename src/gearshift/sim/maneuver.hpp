// Maneuvers for the simulated operator, compiled from a textual spec into a
// time-indexed plan of segments before the run (allocation happens here, never
// while the plan is evaluated).
//
// Spec grammar (steps separated by ';', several --maneuver options append):
//   hold:SECONDS                       keep the current set-point
//   move:SEL_M,ENG_M[:SPEED_M_S]       minimum-jerk move to a knob position
//   sweep:AXIS:AMPLITUDE_M[:PERIOD_S[:CYCLES]]
//                                      back and forth about the current point
//   push:AXIS:FORCE_N[:RAMP_S]         ramp the feed-forward push along AXIS to
//                                      FORCE_N (0 lets go) and keep it
//   press:AXIS:FORCE_N[:HOLD_S[:DITHER_N[:DITHER_HZ]]]
//                                      ramp a push along AXIS (sign = direction),
//                                      hold (optionally dithering the push by
//                                      +-DITHER_N at DITHER_HZ, default 5 Hz,
//                                      during the second half of the hold),
//                                      release; the set-point stays put
//   sequence:G1,G2,...                 shift through gears by name ("N" = neutral)
// AXIS is "selection" or "engagement". See docs/maneuvers.md.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "gearshift/core/vec.hpp"
#include "gearshift/sim/hand.hpp"
#include "gearshift/sim/shift_pattern.hpp"

namespace gearshift::sim {

struct PlannerSettings {
  double peak_speed_m_s{0.5};  // default for moves (min-jerk peak speed)
  double min_move_duration_s{0.15};
  double force_ramp_s{0.3};  // press ramps
  double default_press_hold_s{1.0};
  double default_sweep_period_s{1.0};
  int default_sweep_cycles{2};
  double settle_s{0.1};  // pause after each step
};

enum class SegmentKind : std::uint8_t { Hold, MinimumJerk, ForceRamp };

// One piece of the plan, valid on [start_s, end_s).
struct Segment {
  SegmentKind kind{SegmentKind::Hold};
  double start_s{0.0};
  double end_s{0.0};
  Vec2 from_m{};
  Vec2 to_m{};
  Vec2 force_from_n{};
  Vec2 force_to_n{};
  // Hold only: a sinusoidal force dither on top of force_from_n.
  Vec2 dither_n{};
  double dither_hz{0.0};
  int step_index{0};  // which user step this segment belongs to
};

struct ManeuverStep {
  std::string text;  // the step as written, for summaries
  double start_s{0.0};
  double end_s{0.0};
  Vec2 target_m{};  // set-point at the end of the step
};

class ManeuverPlan {
 public:
  // Throws InputError("--maneuver", ...) with the offending step and what was
  // expected. `start_m` is the initial knob position.
  static ManeuverPlan compile(const std::vector<std::string>& specs, const ShiftPattern& pattern,
                              Vec2 start_m, const PlannerSettings& settings = {});

  double duration_s() const noexcept { return duration_s_; }
  const std::vector<ManeuverStep>& steps() const noexcept { return steps_; }
  const std::vector<Segment>& segments() const noexcept { return segments_; }

  // Set-point, its velocity and the feed-forward force at time t. After the
  // end the final set-point is held. O(1) amortized for increasing t (cursor).
  HandTarget evaluate(double t_s) const noexcept;
  // Index of the step active at t (the last step after the end), -1 if none.
  int step_at(double t_s) const noexcept;

 private:
  std::vector<Segment> segments_;
  std::vector<ManeuverStep> steps_;
  double duration_s_{0.0};
  Vec2 start_m_{};
  mutable std::size_t cursor_{0};
};

}  // namespace gearshift::sim
