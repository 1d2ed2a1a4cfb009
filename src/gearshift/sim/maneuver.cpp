#include "gearshift/sim/maneuver.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <system_error>
#include <utility>

#include "gearshift/core/constants.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/core/text.hpp"

namespace gearshift::sim {
namespace {

constexpr const char* kWhere = "--maneuver";

// Limits of the grammar. They reject typos (a millimetre value typed as
// metres, a missing decimal point) rather than model a physical bound.
constexpr double kMaxHoldS = 600.0;
constexpr double kMaxMoveCoordinateM = 0.2;  // assumption: 4x the +-50 mm engaged position
// Knob speeds are 0.3-1.5 m/s; 3 m/s leaves a 2x margin (assumption).
constexpr double kMaxSpeedM_S = 3.0;
constexpr double kMaxSweepAmplitudeM = 0.1;
constexpr double kMaxSweepPeriodS = 60.0;
constexpr int kMaxSweepCycles = 1000;
// Hand force up to ~150 N (assumption); 200 N lets a press test saturation.
constexpr double kMaxPressForceN = 200.0;
// Engagement closer to 0 than this counts as "in the neutral lane".
constexpr double kLaneToleranceM = 1e-9;

// Minimum-jerk profile (Flash & Hogan 1985): x(s) = x0 + (x1 - x0) p(s),
// p(s) = 10 s^3 - 15 s^4 + 6 s^5, s = (t - t0) / T. Zero velocity and
// acceleration at both ends; the peak of dp/ds is 1.875 at s = 1/2, so the
// peak speed is 1.875 D / T.
constexpr double kMinJerkPeakRate = 1.875;
constexpr double min_jerk_shape(double s) noexcept {
  return s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
}
// dp/ds = 30 s^2 - 60 s^3 + 30 s^4 = 30 s^2 (1 - s)^2.
constexpr double min_jerk_rate(double s) noexcept {
  const double u = s * (1.0 - s);
  return 30.0 * u * u;
}

constexpr const char* kHoldForm = "hold:SECONDS";
constexpr const char* kMoveForm = "move:SEL_M,ENG_M[:SPEED_M_S]";
constexpr const char* kSweepForm = "sweep:AXIS:AMPLITUDE_M[:PERIOD_S[:CYCLES]]";
constexpr const char* kPushForm = "push:AXIS:FORCE_N[:RAMP_S]";
constexpr const char* kPressForm = "press:AXIS:FORCE_N[:HOLD_S[:DITHER_N[:DITHER_HZ]]]";
constexpr const char* kSequenceForm = "sequence:G1,G2,...";

std::string format_4g(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4g", value);
  return buffer;
}

// One user step being parsed: every error names it and its expected form.
struct StepContext {
  int number;  // 1-based
  std::string_view text;
  const char* form;

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(kWhere,
                     "step " + std::to_string(number) + " '" + std::string(text) + "': " + what);
  }
  [[noreturn]] void fail_form() const { fail(std::string("expected ") + form); }

  // A finite decimal number, consumed completely ("0.03x", "nan", "" fail).
  double number_field(std::string_view field, const char* name) const {
    std::string_view digits = trim(field);
    // from_chars rejects a leading '+', which users write for positive planes.
    if (digits.size() > 1 && digits.front() == '+' && digits[1] != '-') {
      digits.remove_prefix(1);
    }
    double value = 0.0;
    const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (digits.empty() || error != std::errc() || end != digits.data() + digits.size() ||
        !std::isfinite(value)) {
      fail(std::string(name) + " '" + std::string(trim(field)) +
           "' is not a finite number: expected " + form);
    }
    return value;
  }

  int integer_field(std::string_view field, const char* name) const {
    const std::string_view digits = trim(field);
    int value = 0;
    const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (digits.empty() || error != std::errc() || end != digits.data() + digits.size()) {
      fail(std::string(name) + " '" + std::string(digits) + "' is not an integer: expected " +
           form);
    }
    return value;
  }

  void require(bool in_range, const char* name, double value, const std::string& range) const {
    if (!in_range) {
      fail(std::string(name) + " " + format_4g(value) + " is out of range: expected " + range +
           " in " + form);
    }
  }

  Vec2 axis_field(std::string_view field) const {
    const std::string_view axis = trim(field);
    if (axis == "selection") {
      return {1.0, 0.0};
    }
    if (axis == "engagement") {
      return {0.0, 1.0};
    }
    fail("unknown AXIS '" + std::string(axis) + "': expected selection or engagement in " + form);
  }
};

// Appends contiguous segments; the set-point and the feed-forward force carry
// over from one segment to the next so the plan is continuous by construction.
class PlanBuilder {
 public:
  PlanBuilder(Vec2 start_m, const PlannerSettings& settings)
      : settings_(settings), position_m_(start_m) {}

  void begin_step(int step_index) noexcept { step_index_ = step_index; }
  Vec2 position_m() const noexcept { return position_m_; }
  Vec2 force_n() const noexcept { return force_n_; }
  double time_s() const noexcept { return time_s_; }
  const PlannerSettings& settings() const noexcept { return settings_; }

  void hold(double duration_s) { append(SegmentKind::Hold, duration_s, position_m_, force_n_); }
  void hold_dithering(double duration_s, Vec2 dither_n, double dither_hz) {
    append(SegmentKind::Hold, duration_s, position_m_, force_n_);
    if (duration_s > 0.0) {
      segments_.back().dither_n = dither_n;
      segments_.back().dither_hz = dither_hz;
    }
  }
  void settle() { hold(settings_.settle_s); }

  void move_to(Vec2 to_m, double duration_s) {
    append(SegmentKind::MinimumJerk, duration_s, to_m, force_n_);
  }
  // T = max(min_move_duration_s, 1.875 D / v_peak): the requested peak speed
  // unless the move is so short that it would look like a jolt.
  void move_at_speed(Vec2 to_m, double peak_speed_m_s) {
    const double distance_m = norm(to_m - position_m_);
    move_to(to_m, std::max(settings_.min_move_duration_s,
                           kMinJerkPeakRate * distance_m / peak_speed_m_s));
  }
  void ramp_force(Vec2 to_n, double duration_s) {
    append(SegmentKind::ForceRamp, duration_s, position_m_, to_n);
  }

  std::vector<Segment> take_segments() { return std::move(segments_); }

 private:
  void append(SegmentKind kind, double duration_s, Vec2 to_m, Vec2 to_n) {
    // Zero-length pieces (settle_s = 0, an instant ramp) only change the state.
    if (duration_s > 0.0) {
      Segment segment;
      segment.kind = kind;
      segment.start_s = time_s_;
      segment.end_s = time_s_ + duration_s;
      segment.from_m = position_m_;
      segment.to_m = to_m;
      segment.force_from_n = force_n_;
      segment.force_to_n = to_n;
      segment.step_index = step_index_;
      segments_.push_back(segment);
      time_s_ = segment.end_s;
    }
    position_m_ = to_m;
    force_n_ = to_n;
  }

  const PlannerSettings& settings_;
  std::vector<Segment> segments_;
  Vec2 position_m_;
  Vec2 force_n_{};
  double time_s_{0.0};
  int step_index_{0};
};

void compile_hold(const StepContext& step, const std::vector<std::string_view>& args,
                  PlanBuilder& plan) {
  if (args.size() != 1) {
    step.fail_form();
  }
  const double seconds = step.number_field(args[0], "SECONDS");
  step.require(seconds > 0.0 && seconds <= kMaxHoldS, "SECONDS", seconds, "0 < SECONDS <= 600 s");
  plan.hold(seconds);
  plan.settle();
}

void compile_move(const StepContext& step, const std::vector<std::string_view>& args,
                  PlanBuilder& plan) {
  if (args.empty() || args.size() > 2) {
    step.fail_form();
  }
  const std::vector<std::string_view> coordinates = split(args[0], ',');
  if (coordinates.size() != 2) {
    step.fail_form();
  }
  const double selection_m = step.number_field(coordinates[0], "SEL_M");
  const double engagement_m = step.number_field(coordinates[1], "ENG_M");
  step.require(std::abs(selection_m) <= kMaxMoveCoordinateM, "SEL_M", selection_m,
               "|SEL_M| <= 0.2 m");
  step.require(std::abs(engagement_m) <= kMaxMoveCoordinateM, "ENG_M", engagement_m,
               "|ENG_M| <= 0.2 m");
  double speed_m_s = plan.settings().peak_speed_m_s;
  if (args.size() == 2) {
    speed_m_s = step.number_field(args[1], "SPEED_M_S");
    step.require(speed_m_s > 0.0 && speed_m_s <= kMaxSpeedM_S, "SPEED_M_S", speed_m_s,
                 "0 < SPEED_M_S <= 3 m/s");
  }
  plan.move_at_speed({selection_m, engagement_m}, speed_m_s);
  plan.settle();
}

// About the centre c along the axis e, amplitude A, period P, C cycles:
//   c -> c+A (P/4), then C times [c+A -> c-A (P/2)], each but the last
//   followed by c-A -> c+A (P/2), and finally c-A -> c (P/4).
// Total C P, ends at c; every leg is min-jerk with the same peak speed
// 1.875 A / (P/4) = 1.875 (2A) / (P/2) = 7.5 A / P.
void compile_sweep(const StepContext& step, const std::vector<std::string_view>& args,
                   PlanBuilder& plan) {
  if (args.size() < 2 || args.size() > 4) {
    step.fail_form();
  }
  const Vec2 axis = step.axis_field(args[0]);
  const double amplitude_m = step.number_field(args[1], "AMPLITUDE_M");
  step.require(amplitude_m > 0.0 && amplitude_m <= kMaxSweepAmplitudeM, "AMPLITUDE_M", amplitude_m,
               "0 < AMPLITUDE_M <= 0.1 m");
  double period_s = plan.settings().default_sweep_period_s;
  if (args.size() >= 3) {
    period_s = step.number_field(args[2], "PERIOD_S");
    step.require(period_s > 0.0 && period_s <= kMaxSweepPeriodS, "PERIOD_S", period_s,
                 "0 < PERIOD_S <= 60 s");
  }
  int cycles = plan.settings().default_sweep_cycles;
  if (args.size() == 4) {
    cycles = step.integer_field(args[3], "CYCLES");
    step.require(cycles >= 1 && cycles <= kMaxSweepCycles, "CYCLES", cycles, "1 <= CYCLES <= 1000");
  }
  const double peak_speed_m_s = 4.0 * kMinJerkPeakRate * amplitude_m / period_s;
  if (peak_speed_m_s > kMaxSpeedM_S) {
    step.fail("peak speed 7.5 AMPLITUDE_M / PERIOD_S = " + format_4g(peak_speed_m_s) +
              " m/s is above 3 m/s: expected a longer PERIOD_S or a smaller AMPLITUDE_M in " +
              step.form);
  }
  const Vec2 centre_m = plan.position_m();
  const Vec2 high_m = centre_m + axis * amplitude_m;
  const Vec2 low_m = centre_m - axis * amplitude_m;
  plan.move_to(high_m, period_s / 4.0);
  for (int cycle = 1; cycle <= cycles; ++cycle) {
    plan.move_to(low_m, period_s / 2.0);
    if (cycle < cycles) {
      plan.move_to(high_m, period_s / 2.0);
    }
  }
  plan.move_to(centre_m, period_s / 4.0);
  plan.settle();
}

void compile_press(const StepContext& step, const std::vector<std::string_view>& args,
                   PlanBuilder& plan) {
  if (args.size() < 2 || args.size() > 5) {
    step.fail_form();
  }
  const Vec2 axis = step.axis_field(args[0]);
  const double force_n = step.number_field(args[1], "FORCE_N");
  step.require(force_n != 0.0 && std::abs(force_n) <= kMaxPressForceN, "FORCE_N", force_n,
               "0 < |FORCE_N| <= 200 N");
  double hold_s = plan.settings().default_press_hold_s;
  if (args.size() >= 3) {
    hold_s = step.number_field(args[2], "HOLD_S");
    step.require(hold_s >= 0.0 && hold_s <= kMaxHoldS, "HOLD_S", hold_s, "0 <= HOLD_S <= 600 s");
  }
  double dither_n = 0.0;
  double dither_hz = 5.0;
  if (args.size() >= 4) {
    dither_n = step.number_field(args[3], "DITHER_N");
    step.require(dither_n >= 0.0 && dither_n <= std::abs(force_n), "DITHER_N", dither_n,
                 "0 <= DITHER_N <= |FORCE_N|");
  }
  if (args.size() == 5) {
    dither_hz = step.number_field(args[4], "DITHER_HZ");
    step.require(dither_hz > 0.0 && dither_hz <= 100.0, "DITHER_HZ", dither_hz,
                 "0 < DITHER_HZ <= 100 Hz");
  }
  const double ramp_s = plan.settings().force_ramp_s;
  plan.ramp_force(axis * force_n, ramp_s);
  if (dither_n > 0.0) {
    // A still first half, then the dither: a stability judgement can look
    // at the one and a quantization-mode test at the other.
    plan.hold(0.5 * hold_s);
    plan.hold_dithering(0.5 * hold_s, axis * dither_n, dither_hz);
  } else {
    plan.hold(hold_s);
  }
  plan.ramp_force({}, ramp_s);
  plan.settle();
}

// Ramps the feed-forward push along AXIS to FORCE_N (0 releases it) and keeps
// it; the component across AXIS is kept as it was.
void compile_push(const StepContext& step, const std::vector<std::string_view>& args,
                  PlanBuilder& plan) {
  if (args.size() < 2 || args.size() > 3) {
    step.fail_form();
  }
  const Vec2 axis = step.axis_field(args[0]);
  const double force_n = step.number_field(args[1], "FORCE_N");
  step.require(std::abs(force_n) <= kMaxPressForceN, "FORCE_N", force_n, "|FORCE_N| <= 200 N");
  double ramp_s = plan.settings().force_ramp_s;
  if (args.size() == 3) {
    ramp_s = step.number_field(args[2], "RAMP_S");
    step.require(ramp_s > 0.0 && ramp_s <= kMaxHoldS, "RAMP_S", ramp_s, "0 < RAMP_S <= 600 s");
  }
  const Vec2 now = plan.force_n();
  const Vec2 across = now - axis * dot(now, axis);
  plan.ramp_force(across + axis * force_n, ramp_s);
}

std::string gear_names(const ShiftPattern& pattern) {
  std::string names = "N";
  for (const GearSlot& slot : pattern.gears) {
    names += ", " + slot.name;
  }
  return names;
}

// Like a driver: out of gear along the current gate to the neutral lane,
// across the lane to the target plane, then into the gear along its gate.
void compile_sequence(const StepContext& step, const std::vector<std::string_view>& args,
                      const ShiftPattern& pattern, PlanBuilder& plan) {
  if (args.size() != 1) {
    step.fail_form();
  }
  std::vector<Vec2> targets_m;
  for (const std::string_view piece : split(args[0], ',')) {
    const std::string_view gear = trim(piece);
    if (gear.empty()) {
      step.fail(std::string("empty gear name: expected ") + step.form + " with gears from " +
                gear_names(pattern));
    }
    if (gear == "N") {
      targets_m.push_back({pattern.neutral_selection_m, 0.0});
    } else if (const GearSlot* slot = pattern.find(gear)) {
      targets_m.push_back({slot->selection_m, slot->engagement_m});
    } else {
      step.fail("unknown gear '" + std::string(gear) + "' in pattern '" + pattern.name +
                "': expected one of " + gear_names(pattern));
    }
  }
  const double speed_m_s = plan.settings().peak_speed_m_s;
  for (const Vec2 target_m : targets_m) {
    const Vec2 from_m = plan.position_m();
    if (std::abs(from_m.y) > kLaneToleranceM) {
      plan.move_at_speed({from_m.x, 0.0}, speed_m_s);
    }
    const double lane_m = plan.position_m().y;
    if (std::abs(target_m.x - plan.position_m().x) > kLaneToleranceM) {
      plan.move_at_speed({target_m.x, lane_m}, speed_m_s);
    }
    if (std::abs(target_m.y - lane_m) > kLaneToleranceM) {
      plan.move_at_speed(target_m, speed_m_s);
    }
    plan.settle();
  }
}

void validate_settings(const PlannerSettings& s) {
  const auto check = [](bool ok, const char* what) {
    if (!ok) {
      throw InputError(kWhere, std::string("planner settings: ") + what);
    }
  };
  const auto finite = [](double v) { return std::isfinite(v); };
  check(finite(s.peak_speed_m_s) && s.peak_speed_m_s > 0.0 && s.peak_speed_m_s <= kMaxSpeedM_S,
        "peak_speed_m_s must be in (0, 3] m/s");
  check(finite(s.min_move_duration_s) && s.min_move_duration_s >= 0.0,
        "min_move_duration_s must be >= 0 s");
  check(finite(s.force_ramp_s) && s.force_ramp_s >= 0.0, "force_ramp_s must be >= 0 s");
  check(finite(s.default_press_hold_s) && s.default_press_hold_s >= 0.0 &&
            s.default_press_hold_s <= kMaxHoldS,
        "default_press_hold_s must be in [0, 600] s");
  check(finite(s.default_sweep_period_s) && s.default_sweep_period_s > 0.0 &&
            s.default_sweep_period_s <= kMaxSweepPeriodS,
        "default_sweep_period_s must be in (0, 60] s");
  check(s.default_sweep_cycles >= 1 && s.default_sweep_cycles <= kMaxSweepCycles,
        "default_sweep_cycles must be in [1, 1000]");
  check(finite(s.settle_s) && s.settle_s >= 0.0 && s.settle_s <= kMaxHoldS,
        "settle_s must be in [0, 600] s");
}

HandTarget evaluate_segment(const Segment& segment, double t_s) noexcept {
  const double duration_s = segment.end_s - segment.start_s;
  const double s = std::clamp((t_s - segment.start_s) / duration_s, 0.0, 1.0);
  switch (segment.kind) {
    case SegmentKind::MinimumJerk: {
      const Vec2 distance_m = segment.to_m - segment.from_m;
      return {segment.from_m + distance_m * min_jerk_shape(s),
              distance_m * (min_jerk_rate(s) / duration_s), segment.force_from_n};
    }
    case SegmentKind::ForceRamp:
      return {
          segment.from_m,
          {},
          segment.force_from_n + (segment.force_to_n - segment.force_from_n) * min_jerk_shape(s)};
    case SegmentKind::Hold:
      if (segment.dither_hz > 0.0) {
        const double phase = 2.0 * kPi * segment.dither_hz * (t_s - segment.start_s);
        return {segment.from_m, {}, segment.force_from_n + segment.dither_n * std::sin(phase)};
      }
      break;
  }
  return {segment.from_m, {}, segment.force_from_n};
}

}  // namespace

ManeuverPlan ManeuverPlan::compile(const std::vector<std::string>& specs,
                                   const ShiftPattern& pattern, Vec2 start_m,
                                   const PlannerSettings& settings) {
  validate_settings(settings);
  if (!is_finite(start_m)) {
    throw InputError(kWhere, "start position is not finite");
  }
  if (specs.empty()) {
    throw InputError(kWhere,
                     "no maneuver given: expected STEP[;STEP...] with STEP one of hold, move, "
                     "sweep, press, sequence");
  }

  ManeuverPlan result;
  result.start_m_ = start_m;
  PlanBuilder plan(start_m, settings);
  int spec_number = 0;
  for (const std::string& spec : specs) {
    ++spec_number;
    bool spec_has_step = false;
    for (const std::string_view piece : split(spec, ';')) {
      const std::string_view text = trim(piece);
      if (text.empty()) {
        continue;
      }
      spec_has_step = true;
      const int step_index = static_cast<int>(result.steps_.size());
      const std::size_t colon = text.find(':');
      const std::string_view kind = trim(text.substr(0, colon));
      const std::vector<std::string_view> args = colon == std::string_view::npos
                                                     ? std::vector<std::string_view>{}
                                                     : split(text.substr(colon + 1), ':');
      ManeuverStep step;
      step.text = std::string(text);
      step.start_s = plan.time_s();
      plan.begin_step(step_index);
      StepContext context{step_index + 1, text, nullptr};
      if (kind == "hold") {
        context.form = kHoldForm;
        compile_hold(context, args, plan);
      } else if (kind == "move") {
        context.form = kMoveForm;
        compile_move(context, args, plan);
      } else if (kind == "sweep") {
        context.form = kSweepForm;
        compile_sweep(context, args, plan);
      } else if (kind == "push") {
        context.form = kPushForm;
        compile_push(context, args, plan);
      } else if (kind == "press") {
        context.form = kPressForm;
        compile_press(context, args, plan);
      } else if (kind == "sequence") {
        context.form = kSequenceForm;
        compile_sequence(context, args, pattern, plan);
      } else {
        context.fail("unknown step kind '" + std::string(kind) +
                     "': expected one of hold, move, sweep, push, press, sequence");
      }
      step.end_s = plan.time_s();
      step.target_m = plan.position_m();
      result.steps_.push_back(std::move(step));
    }
    if (!spec_has_step) {
      throw InputError(kWhere, "maneuver " + std::to_string(spec_number) + " '" + spec +
                                   "' has no step: expected STEP[;STEP...] with STEP one of "
                                   "hold, move, sweep, push, press, sequence");
    }
  }
  result.segments_ = plan.take_segments();
  result.duration_s_ = plan.time_s();
  return result;
}

HandTarget ManeuverPlan::evaluate(double t_s) const noexcept {
  if (segments_.empty() || !(t_s >= 0.0)) {
    return {start_m_, {}, {}};  // also catches NaN
  }
  if (t_s >= duration_s_) {
    const Segment& last = segments_.back();
    return {last.to_m, {}, last.force_to_n};
  }
  // Physics steps move forward by a fraction of a segment: check the cursor
  // and its successor first, fall back to a binary search after a jump.
  std::size_t index = cursor_ < segments_.size() ? cursor_ : 0;
  if (!(segments_[index].start_s <= t_s && t_s < segments_[index].end_s)) {
    if (index + 1 < segments_.size() && segments_[index + 1].start_s <= t_s &&
        t_s < segments_[index + 1].end_s) {
      ++index;
    } else {
      const auto found = std::partition_point(segments_.begin(), segments_.end(),
                                              [t_s](const Segment& s) { return s.end_s <= t_s; });
      index = found == segments_.end() ? segments_.size() - 1
                                       : static_cast<std::size_t>(found - segments_.begin());
    }
    cursor_ = index;
  }
  return evaluate_segment(segments_[index], t_s);
}

int ManeuverPlan::step_at(double t_s) const noexcept {
  if (steps_.empty()) {
    return -1;
  }
  // First step still running at t; steps are ordered and contiguous. Leaves
  // the cursor alone so a logger may ask while the physics evaluates.
  const auto found = std::partition_point(steps_.begin(), steps_.end(),
                                          [t_s](const ManeuverStep& s) { return s.end_s <= t_s; });
  if (found == steps_.end()) {
    return static_cast<int>(steps_.size()) - 1;
  }
  return static_cast<int>(found - steps_.begin());
}

}  // namespace gearshift::sim
