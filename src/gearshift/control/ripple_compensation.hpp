// Feed-forward compensation of a brushless motor's torque ripple and cogging
// (thesis 4.2.2.4; docs/ripple-compensation.md). Per axis, the torque the motor
// actually delivers at the joint for a joint torque command u is modelled as
//
//   tau(phi) = u (1 + ripple(phi)) + cogging(phi)                         (1)
//
// with both maps position-periodic sums of harmonics of the rotor angle phi:
// ripple is relative (multiplies the electromagnetic torque), cogging is an
// additive joint torque in N*m (the motor-shaft detent torque times the
// transmission ratio). Inverting (1) gives the command that makes the motor
// deliver the desired torque:
//
//   u = (tau_desired - cogging(phi)) / (1 + ripple(phi))                  (2)
//
// with the denominator guarded and an optional fade-out with motor speed
// (as the Beckhoff AX8000 harmonic compensation fades out with speed).
//
// Which angle the maps are indexed by. The motor's ripple and cogging are
// locked to the rotor, so the maps are indexed by the rotor angle
//   phi = 2 pi (raw_counts mod counts_per_motor_rev) / counts_per_motor_rev,
// the single-turn position of the motor encoder: it does not move when the
// joint zero is re-homed. The tick does not use the raw register directly
// (it wraps at 2^32, which breaks the modulo when counts_per_motor_rev does
// not divide 2^32, and the modulo would need state to stay continuous);
// instead the compensator keeps per axis the offset between the rotor angle
// and ratio * joint angle, measured once from a reading off the tick
// (align()), and evaluates phi = ratio * theta_joint + offset on the tick
// from the unwrapped joint angle the Device reports. In the simulated lever
// (sim/simulated_lever.cpp) ripple and cogging depend on
// ratio * theta_joint, and the register reads floor(ratio * theta_joint *
// counts / 2 pi) + initial_count, so the offset there is
// 2 pi (initial_count mod counts) / counts, exactly.
//
// Real-time side: compensate() and everything it calls are noexcept and
// allocation-free; the maps are fixed-capacity (std::array) and are built and
// validated off the tick (constructors may throw InputError).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "gearshift/core/vec.hpp"
#include "gearshift/device/device.hpp"
#include "gearshift/kinematics/spherical_lever.hpp"

namespace gearshift::control {

// Harmonics per series (cogging or ripple) and axis. A motor has a handful:
// the cogging fundamental lcm(slots, poles) per turn and its multiples, the
// electrical 6th/12th and a current-gain mismatch term (assumption).
inline constexpr std::size_t kMaxRippleHarmonics = 16;

// One term s sin(h phi) + c cos(h phi) of a rotor-angle-periodic series.
struct RippleHarmonic {
  double order{1.0};  // h: cycles per motor revolution, a positive whole number
  double sin_coefficient{0.0};
  double cos_coefficient{0.0};

  double amplitude() const noexcept;
};

// Fixed-capacity sum of harmonics of the rotor angle.
class HarmonicSeries {
 public:
  HarmonicSeries() = default;
  // Throws InputError(where, ...) when there are more than kMaxRippleHarmonics
  // terms, an order is not a positive whole number, an order repeats, or a
  // coefficient is not finite.
  HarmonicSeries(const std::vector<RippleHarmonic>& terms, const std::string& where);

  double evaluate(double rotor_angle_rad) const noexcept;
  // Root mean square over one rotor revolution (Parseval).
  double rms() const noexcept;

  std::size_t size() const noexcept { return size_; }
  bool empty() const noexcept { return size_ == 0; }
  const RippleHarmonic& operator[](std::size_t index) const noexcept { return terms_[index]; }
  const RippleHarmonic* begin() const noexcept { return terms_.data(); }
  const RippleHarmonic* end() const noexcept { return terms_.data() + size_; }
  // The coefficients of order h, zero when the series has no such term.
  RippleHarmonic term_of_order(double order) const noexcept;

 private:
  std::array<RippleHarmonic, kMaxRippleHarmonics> terms_{};
  std::size_t size_{0};
};

// RMS over one rotor revolution of (a - b): the map error of an identified
// series against a reference one.
double rms_difference(const HarmonicSeries& a, const HarmonicSeries& b) noexcept;

struct AxisRippleMap {
  HarmonicSeries cogging_nm;  // additive, joint torque N*m
  HarmonicSeries ripple;      // relative to the command, dimensionless

  bool empty() const noexcept { return cogging_nm.empty() && ripple.empty(); }
};

// Both axes; indexed by the rotor angle (see the file comment).
struct RippleMap {
  std::array<AxisRippleMap, device::kAxisCount> axes{};

  bool empty() const noexcept { return axes[0].empty() && axes[1].empty(); }
};

struct RippleCompensatorConfig {
  // Fade-out with motor-shaft speed |ratio * joint velocity|: full
  // compensation up to fade_start, none from fade_end, linear in between.
  // The defaults (infinite) never fade. Beckhoff AX8000 fades harmonic
  // compensation the same way (Beckhoff AX8000 objects 0x32CB/0x32D3).
  double fade_start_motor_rad_s{std::numeric_limits<double>::infinity()};
  double fade_end_motor_rad_s{std::numeric_limits<double>::infinity()};
  // The map is looked up at the rotor angle predicted this far ahead (motor
  // speed * lookahead_s): the command written now acts about
  // (command_delay_cycles + 1/2) periods later, so the map is looked up at
  // a predicted position. 0 = at the measured angle.
  double lookahead_s{0.0};
  // Guard of the denominator of (2): 1 + ripple is never taken below this.
  double min_ripple_gain{0.5};
};

// What compensate() needs to know per axis: the transmission ratio and the
// rotor angle offset phi - ratio * theta_joint.
struct RippleAxisFrame {
  double transmission_ratio{1.0};
  double counts_per_motor_rev{0.0};  // 0: raw counts unknown, align() keeps the offset
  double rotor_offset_rad{0.0};
};

// Rotor angle in [0, 2 pi) from the encoder register. Exact when
// counts_per_motor_rev divides 2^32 (the AKD's 2^20 does) or the register has
// not wrapped; 0 when counts_per_motor_rev is not positive.
double rotor_angle_from_counts(std::int32_t raw_counts, double counts_per_motor_rev) noexcept;

// The lookahead that aligns the lookup with the torque the command will
// produce: (command_delay_cycles + 1/2) control periods (zero-order hold).
double recommended_lookahead_s(const device::DeviceCapabilities& capabilities,
                               double period_s) noexcept;

class RippleCompensator {
 public:
  // Identity: compensate() returns the desired torque unchanged.
  RippleCompensator() = default;
  // Takes the ratios and counts per revolution from the capabilities; the
  // rotor offsets start at 0 until align() or set_rotor_offsets(). Throws
  // InputError("ripple compensation", ...) on an invalid config.
  RippleCompensator(const RippleMap& map, const device::DeviceCapabilities& capabilities,
                    const RippleCompensatorConfig& config = {});

  // Off the tick (after enable): measure the rotor offsets from one reading,
  // phi = rotor_angle_from_counts(raw) and offset = phi - ratio * angle.
  void align(const device::DeviceReading& reading) noexcept;
  void set_rotor_offsets(const std::array<double, device::kAxisCount>& offsets_rad) noexcept;

  // Joint torques to command so that the motors deliver desired_joint_torque_nm
  // as well as the map allows, eq. (2). strength in [0, 1] scales both maps
  // (e.g. the soft-start ramp). Never makes a finite input non-finite:
  // non-finite angles or velocities disable the compensation (identity), a
  // non-finite desired torque is returned unchanged for the envelope to reject.
  Vec2 compensate(kinematics::JointAngles angles, Vec2 joint_velocity_rad_s,
                  Vec2 desired_joint_torque_nm, double strength = 1.0) const noexcept;
  // At rest (no fade-out, no lookahead).
  Vec2 compensate(kinematics::JointAngles angles, Vec2 desired_joint_torque_nm) const noexcept;
  // One axis at a given rotor angle and motor speed.
  double compensate_axis(std::size_t axis, double rotor_angle_rad, double motor_speed_rad_s,
                         double desired_joint_torque_nm, double strength = 1.0) const noexcept;

  // Forward model (1) with the map: the joint torque the motors deliver for
  // a command (to report the force a clamped command represents).
  Vec2 delivered_torque(kinematics::JointAngles angles, Vec2 joint_velocity_rad_s,
                        Vec2 joint_torque_command_nm, double strength = 1.0) const noexcept;

  // phi of an axis at a joint angle.
  double rotor_angle_rad(std::size_t axis, double joint_angle_rad) const noexcept;

  bool empty() const noexcept { return map_.empty(); }
  const RippleMap& map() const noexcept { return map_; }
  const RippleCompensatorConfig& config() const noexcept { return config_; }
  const std::array<RippleAxisFrame, device::kAxisCount>& frames() const noexcept { return frames_; }

 private:
  // Both series merged by order so each sin/cos pair is computed once.
  struct MergedTerm {
    double order{1.0};
    double cogging_sin_nm{0.0};
    double cogging_cos_nm{0.0};
    double ripple_sin{0.0};
    double ripple_cos{0.0};
  };
  struct AxisTable {
    std::array<MergedTerm, 2 * kMaxRippleHarmonics> terms{};
    std::size_t size{0};
  };
  struct MapValue {
    double cogging_nm{0.0};
    double ripple{0.0};
  };

  MapValue evaluate(std::size_t axis, double rotor_angle_rad) const noexcept;
  // Speed fade-out factor in [0, 1].
  double fade(double motor_speed_rad_s) const noexcept;

  RippleMap map_{};
  RippleCompensatorConfig config_{};
  std::array<RippleAxisFrame, device::kAxisCount> frames_{};
  std::array<AxisTable, device::kAxisCount> tables_{};
};

}  // namespace gearshift::control
