// The motion every calibration procedure is made of: a schedule of segments
// (moves, holds, constant-velocity passes) that a stiff joint-space PID loop
// tracks on a Bench, with a fixture at the knob and an optional excitation
// torque, under a safety supervisor that aborts to zero torque. Non-real-
// time (allocates its log up front; runs on the calling thread).
//
// Safety while the device moves itself (docs/calibration.md):
//  - the loop's torque is clamped to a fraction of each joint's peak;
//  - a schedule stays inside a centred fraction of each joint's range (away
//    from the end stops) and below a joint speed; beyond the range plus a
//    margin, or faster than allowed, is LeftEnvelope;
//  - a tracking error beyond a limit is TrackingLost (something holds or
//    pushes the knob that the load cell cannot see);
//  - the knob's load cell reading more than grab_force_n beyond what the
//    fixture pulls is KnobGrabbed: the operator touched the knob;
//  - a device error, a drive fault or a drive leaving Operation enabled is
//    DeviceFault; a non-finite reading is NonFinite; a stop request is
//    StopRequested.
// Every abort writes zero torque, disables the drives and removes the
// fixture's load before it throws Aborted with the named cause.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "gearshift/calibration/bench.hpp"
#include "gearshift/control/ripple_compensation.hpp"
#include "gearshift/device/device.hpp"

namespace gearshift::calibration {

struct Reference {
  double position_rad{0.0};
  double velocity_rad_s{0.0};
  double acceleration_rad_s2{0.0};
};

// Rest at `from` -> half-cosine velocity ramp -> cruise -> ramp down -> rest
// at `to`. A hold is from == to.
struct Motion {
  double from_rad{0.0};
  double to_rad{0.0};
  double ramp_s{0.0};
  double cruise_s{0.0};

  double duration_s() const noexcept { return 2.0 * ramp_s + cruise_s; }
  // Cruise speed (signed): the distance is covered in cruise + one ramp.
  double cruise_velocity() const noexcept {
    const double time = cruise_s + ramp_s;
    return time > 0.0 ? (to_rad - from_rad) / time : 0.0;
  }
  Reference at(double tau_s) const noexcept;

  static Motion hold(double at_rad, double duration_s) noexcept {
    return {at_rad, at_rad, 0.5 * duration_s, 0.0};
  }
  // A pass from `from` to `to` cruising at `speed_rad_s` (> 0).
  static Motion pass(double from_rad, double to_rad, double speed_rad_s, double ramp_s) noexcept;
};

struct Segment {
  double start_s{0.0};  // set by Schedule::add
  std::array<Motion, device::kAxisCount> motion{};
  Fixture fixture{};
  // A JointTorque fixture ramps smoothly from bias_from_nm to its
  // joint_torque_nm over the segment (the ripple sweeps change weights).
  std::array<double, device::kAxisCount> bias_from_nm{};
  bool ramps_bias{false};
  // The loop opposes the fixture's known joint torque in feed-forward.
  bool feed_forward_fixture{false};
  // Added to each axis's command while the segment runs (time since its
  // start); empty: none.
  std::array<std::function<double(double)>, device::kAxisCount> excitation{};
  // Added to each axis's reference (position, velocity, acceleration) while
  // the segment runs; empty: none.
  std::array<std::function<Reference(double)>, device::kAxisCount> reference_excitation{};
  int level{-1};     // the procedure's tag (bias level, speed index, fixture state)
  int direction{0};  // +1 forward, -1 reverse, 0 move or hold
  int axis{-1};      // the axis a pass is for; -1 both
  double settle_s{0.0};

  double duration_s() const noexcept { return motion[0].duration_s(); }
  double end_s() const noexcept { return start_s + duration_s(); }
  Vec2 fixture_torque_nm(double time_s) const noexcept;
  // Recorded while at constant velocity, after the loop settled.
  bool records(double time_s) const noexcept {
    const Motion& m = motion[axis == 1 ? 1 : 0];
    return direction != 0 && time_s >= start_s + m.ramp_s + settle_s &&
           time_s <= start_s + m.ramp_s + m.cruise_s;
  }
};

class Schedule {
 public:
  explicit Schedule(double start_s) : end_s_(start_s) {}
  void add(Segment segment);
  const std::vector<Segment>& segments() const noexcept { return segments_; }
  double end_s() const noexcept { return end_s_; }
  // Where each axis is at the end (the last segment's targets).
  std::array<double, device::kAxisCount> last_position_rad() const noexcept;

 private:
  std::vector<Segment> segments_;
  double end_s_{0.0};
};

struct SafetySettings {
  // The loop's torque clamp, a fraction of each joint's peak torque.
  double torque_fraction{0.3};
  // A centred fraction of each joint's range a schedule may use.
  double range_fraction{0.7};
  // The fastest joint speed a schedule may ask for.
  double max_speed_rad_s{1.0};
  // Beyond the schedule's range by more than this: LeftEnvelope.
  double envelope_margin_rad{0.02};
  // Faster than the schedule's fastest by this factor plus 0.1 rad/s:
  // LeftEnvelope.
  double overspeed_factor{1.5};
  double max_tracking_error_rad{0.03};
  // The knob load cell reading this much more than the fixture pulls:
  // KnobGrabbed (assumption: a hand resting on a knob pushes > 3 N; the
  // loop's own motion at the knob stays < 0.5 N).
  double grab_force_n{2.0};
  // Cycles in a row without a fresh reading before DeviceFault.
  int max_missed_readings{10};
};

enum class AbortCause : std::uint8_t {
  KnobGrabbed,
  LeftEnvelope,
  TrackingLost,
  DeviceFault,
  NonFinite,
  StopRequested,
};
const char* to_string(AbortCause cause) noexcept;

class Aborted : public std::runtime_error {
 public:
  Aborted(AbortCause cause, const std::string& what)
      : std::runtime_error(std::string("calibration aborted (") + to_string(cause) + "): " + what),
        cause_(cause) {}
  AbortCause cause() const noexcept { return cause_; }

 private:
  AbortCause cause_;
};

struct LoopSettings {
  double rate_hz{0.0};        // 0: the preset's default rate
  double bandwidth_hz{15.0};  // closed-loop poles of the PID (triple)
  double glitch_threshold_counts{100.0};
  double inertia_scale{1.0};  // the preset's inertia the loop is tuned for, x this
};

// What the loop applies to its command before it is written (what earlier
// procedures measured): the ripple and cogging feed-forward, then the
// division by each axis's torque coefficient.
struct Corrections {
  const control::RippleCompensator* ripple{nullptr};
  std::array<double, device::kAxisCount> torque_coefficient{1.0, 1.0};
};

struct AxisLog {
  std::vector<double> angle_rad;  // glitch-rejected
  std::vector<double> velocity_rad_s;
  std::vector<double> reference_rad;
  std::vector<double> command_nm;  // the loop's torque, before the corrections
  std::vector<std::uint8_t> glitch;
};

struct SweepLog {
  double period_s{0.0};
  int delay_cycles{0};
  std::vector<double> time_s;
  std::vector<std::int32_t> segment;
  std::vector<std::uint8_t> records;
  std::array<AxisLog, device::kAxisCount> axes;
  std::array<std::size_t, device::kAxisCount> glitches{};
  std::array<double, device::kAxisCount> rotor_offset_rad{};  // phi - ratio * theta at the start

  std::size_t size() const noexcept { return time_s.size(); }
  // The command acting around sample k: written delay cycles earlier and
  // held over the cycle before and after the sample. Valid for
  // k > delay_cycles.
  double acting_torque_nm(std::size_t axis, std::size_t k) const noexcept;
};

// The control period the procedures run at.
double procedure_period_s(const Bench& bench, const LoopSettings& loop);

// Runs `schedule` (which must start at bench.time_s()) and returns its log.
// The drives are enabled at the start and disabled at the end (zero torque
// first); the fixture is removed. Throws Aborted (see the header).
// `procedure` names it in an abort's message.
SweepLog run_schedule(Bench& bench, const Schedule& schedule, const LoopSettings& loop,
                      const SafetySettings& safety, const Corrections& corrections,
                      const char* procedure, const std::atomic<bool>* stop);

// The centred span of each joint's range a procedure may use.
struct AxisSpan {
  double lo_rad{0.0};
  double hi_rad{0.0};
};
AxisSpan usable_span(const sim::LeverModel& preset, std::size_t axis, double range_fraction);

// The pose the knob of `preset` has at joint angles; the knob force a
// JointTorque fixture implies there.
Vec2 fixture_knob_force_n(const sim::LeverModel& preset, const Fixture& fixture,
                          kinematics::JointAngles angles);

// Least squares min |A x - b| (Householder QR on unit-norm columns),
// column-major `a` with `rows` rows. Returns x; `residual_rms` and, when
// not null, the standard error of each unknown (residual variance x
// diag((A^T A)^-1)). Throws InputError(where, ...) when the columns are
// numerically dependent.
std::vector<double> least_squares(const std::vector<double>& a, const std::vector<double>& b,
                                  std::size_t rows, std::size_t cols, const char* where,
                                  double& residual_rms, std::vector<double>* standard_error);

}  // namespace gearshift::calibration
