#include "gearshift/control/ripple_compensation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "gearshift/core/constants.hpp"
#include "gearshift/core/input_error.hpp"

namespace gearshift::control {
namespace {

// Beyond this an "order" is no motor's harmonic but a typo (assumption: even
// a 2^20-count encoder's own interpolation error sits at 4-64 per turn).
constexpr double kMaxOrder = 1.0e6;

std::string number(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.17g", value);
  return buffer;
}

// Angle reduced to [-pi, pi], so h * phi stays small for the sin/cos.
double reduced_angle(double angle_rad) noexcept { return std::remainder(angle_rad, kTwoPi); }

}  // namespace

double RippleHarmonic::amplitude() const noexcept {
  return std::hypot(sin_coefficient, cos_coefficient);
}

HarmonicSeries::HarmonicSeries(const std::vector<RippleHarmonic>& terms, const std::string& where) {
  if (terms.size() > kMaxRippleHarmonics) {
    throw InputError(where, "expected at most " + std::to_string(kMaxRippleHarmonics) +
                                " harmonics, got " + std::to_string(terms.size()));
  }
  for (std::size_t k = 0; k < terms.size(); ++k) {
    const RippleHarmonic& term = terms[k];
    const std::string key = where + "[" + std::to_string(k) + "]";
    if (!std::isfinite(term.order) || term.order < 1.0 || term.order > kMaxOrder ||
        std::floor(term.order) != term.order) {
      throw InputError(key + ".order",
                       "expected a whole number of cycles per motor revolution "
                       "in [1, 1e6], got " +
                           number(term.order));
    }
    if (!std::isfinite(term.sin_coefficient) || !std::isfinite(term.cos_coefficient)) {
      throw InputError(key, "expected finite sin/cos coefficients, got " +
                                number(term.sin_coefficient) + ", " + number(term.cos_coefficient));
    }
    for (std::size_t j = 0; j < k; ++j) {
      if (terms[j].order == term.order) {
        throw InputError(key + ".order", "order " + number(term.order) +
                                             " appears twice; expected one term per order");
      }
    }
    terms_[k] = term;
  }
  size_ = terms.size();
}

double HarmonicSeries::evaluate(double rotor_angle_rad) const noexcept {
  const double phi = reduced_angle(rotor_angle_rad);
  double sum = 0.0;
  for (std::size_t k = 0; k < size_; ++k) {
    const RippleHarmonic& term = terms_[k];
    const double angle = term.order * phi;
    sum += term.sin_coefficient * std::sin(angle) + term.cos_coefficient * std::cos(angle);
  }
  return sum;
}

double HarmonicSeries::rms() const noexcept {
  double sum_squares = 0.0;
  for (std::size_t k = 0; k < size_; ++k) {
    const RippleHarmonic& term = terms_[k];
    sum_squares +=
        term.sin_coefficient * term.sin_coefficient + term.cos_coefficient * term.cos_coefficient;
  }
  return std::sqrt(0.5 * sum_squares);
}

RippleHarmonic HarmonicSeries::term_of_order(double order) const noexcept {
  for (std::size_t k = 0; k < size_; ++k) {
    if (terms_[k].order == order) {
      return terms_[k];
    }
  }
  return RippleHarmonic{order, 0.0, 0.0};
}

double rms_difference(const HarmonicSeries& a, const HarmonicSeries& b) noexcept {
  // Distinct orders are orthogonal over a revolution: the mean square of the
  // difference is half the sum of the squared coefficient differences.
  double sum_squares = 0.0;
  for (const RippleHarmonic& term : a) {
    const RippleHarmonic other = b.term_of_order(term.order);
    const double ds = term.sin_coefficient - other.sin_coefficient;
    const double dc = term.cos_coefficient - other.cos_coefficient;
    sum_squares += ds * ds + dc * dc;
  }
  for (const RippleHarmonic& term : b) {
    bool in_a = false;
    for (const RippleHarmonic& mine : a) {
      in_a = in_a || mine.order == term.order;
    }
    if (!in_a) {
      sum_squares +=
          term.sin_coefficient * term.sin_coefficient + term.cos_coefficient * term.cos_coefficient;
    }
  }
  return std::sqrt(0.5 * sum_squares);
}

double rotor_angle_from_counts(std::int32_t raw_counts, double counts_per_motor_rev) noexcept {
  if (!(counts_per_motor_rev > 0.0) || !std::isfinite(counts_per_motor_rev)) {
    return 0.0;
  }
  // The register as the unsigned value a CiA 402 drive reports (0x6064 wraps
  // at 2^32), reduced to one motor turn.
  const double turns =
      std::fmod(static_cast<double>(static_cast<std::uint32_t>(raw_counts)), counts_per_motor_rev) /
      counts_per_motor_rev;
  const double phi = kTwoPi * turns;
  return phi < kTwoPi ? phi : 0.0;
}

double recommended_lookahead_s(const device::DeviceCapabilities& capabilities,
                               double period_s) noexcept {
  // Sampled at t_k, the command acts from t_k + d T to t_k + (d + 1) T
  // (zero-order hold): its mean instant is (d + 1/2) T ahead.
  return (static_cast<double>(std::max(capabilities.command_delay_cycles, 0)) + 0.5) * period_s;
}

RippleCompensator::RippleCompensator(const RippleMap& map,
                                     const device::DeviceCapabilities& capabilities,
                                     const RippleCompensatorConfig& config)
    : map_(map), config_(config) {
  const std::string where = "ripple compensation";
  if (!(config.fade_start_motor_rad_s >= 0.0)) {
    throw InputError(where, "fade_start_motor_rad_s: expected a number >= 0, got " +
                                number(config.fade_start_motor_rad_s));
  }
  if (!(config.fade_end_motor_rad_s >= config.fade_start_motor_rad_s)) {
    throw InputError(where, "fade_end_motor_rad_s: expected a number >= fade_start_motor_rad_s (" +
                                number(config.fade_start_motor_rad_s) + "), got " +
                                number(config.fade_end_motor_rad_s));
  }
  if (!(config.lookahead_s >= 0.0) || !std::isfinite(config.lookahead_s)) {
    throw InputError(
        where, "lookahead_s: expected a finite number >= 0, got " + number(config.lookahead_s));
  }
  if (!(config.min_ripple_gain > 0.0 && config.min_ripple_gain <= 1.0)) {
    throw InputError(where, "min_ripple_gain: expected a number in (0, 1], got " +
                                number(config.min_ripple_gain));
  }
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const device::AxisCapabilities& axis = capabilities.axes[i];
    if (!(axis.transmission_ratio > 0.0) || !std::isfinite(axis.transmission_ratio)) {
      throw InputError(where, "axis " + std::to_string(i) +
                                  ": expected a positive transmission ratio, got " +
                                  number(axis.transmission_ratio));
    }
    frames_[i].transmission_ratio = axis.transmission_ratio;
    frames_[i].counts_per_motor_rev = axis.encoder_counts_per_motor_rev;
    frames_[i].rotor_offset_rad = 0.0;

    // Merge both series by order (ascending) into the tick's table.
    AxisTable& table = tables_[i];
    const AxisRippleMap& axis_map = map.axes[i];
    std::array<double, 2 * kMaxRippleHarmonics> orders{};
    std::size_t count = 0;
    for (const HarmonicSeries* series : {&axis_map.cogging_nm, &axis_map.ripple}) {
      for (const RippleHarmonic& term : *series) {
        if (std::find(orders.begin(), orders.begin() + static_cast<std::ptrdiff_t>(count),
                      term.order) == orders.begin() + static_cast<std::ptrdiff_t>(count)) {
          orders[count++] = term.order;
        }
      }
    }
    std::sort(orders.begin(), orders.begin() + static_cast<std::ptrdiff_t>(count));
    for (std::size_t k = 0; k < count; ++k) {
      const RippleHarmonic cogging = axis_map.cogging_nm.term_of_order(orders[k]);
      const RippleHarmonic ripple = axis_map.ripple.term_of_order(orders[k]);
      table.terms[k] = MergedTerm{orders[k], cogging.sin_coefficient, cogging.cos_coefficient,
                                  ripple.sin_coefficient, ripple.cos_coefficient};
    }
    table.size = count;
  }
}

void RippleCompensator::align(const device::DeviceReading& reading) noexcept {
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    RippleAxisFrame& frame = frames_[i];
    const double angle_rad = reading.axes[i].angle_rad;
    if (!(frame.counts_per_motor_rev > 0.0) || !std::isfinite(angle_rad)) {
      continue;  // nothing to align to: keep the offset
    }
    const double phi =
        rotor_angle_from_counts(reading.axes[i].raw_counts, frame.counts_per_motor_rev);
    frame.rotor_offset_rad = reduced_angle(phi - frame.transmission_ratio * angle_rad);
  }
}

void RippleCompensator::set_rotor_offsets(
    const std::array<double, device::kAxisCount>& offsets_rad) noexcept {
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    if (std::isfinite(offsets_rad[i])) {
      frames_[i].rotor_offset_rad = reduced_angle(offsets_rad[i]);
    }
  }
}

double RippleCompensator::rotor_angle_rad(std::size_t axis, double joint_angle_rad) const noexcept {
  const RippleAxisFrame& frame = frames_[axis];
  return frame.transmission_ratio * joint_angle_rad + frame.rotor_offset_rad;
}

RippleCompensator::MapValue RippleCompensator::evaluate(std::size_t axis,
                                                        double rotor_angle_rad) const noexcept {
  const AxisTable& table = tables_[axis];
  const double phi = reduced_angle(rotor_angle_rad);
  MapValue value{};
  for (std::size_t k = 0; k < table.size; ++k) {
    const MergedTerm& term = table.terms[k];
    const double angle = term.order * phi;
    const double s = std::sin(angle);
    const double c = std::cos(angle);
    value.cogging_nm += term.cogging_sin_nm * s + term.cogging_cos_nm * c;
    value.ripple += term.ripple_sin * s + term.ripple_cos * c;
  }
  return value;
}

double RippleCompensator::fade(double motor_speed_rad_s) const noexcept {
  if (!std::isfinite(motor_speed_rad_s)) {
    return 0.0;
  }
  const double speed = std::abs(motor_speed_rad_s);
  if (speed <= config_.fade_start_motor_rad_s) {
    return 1.0;
  }
  if (speed >= config_.fade_end_motor_rad_s) {
    return 0.0;
  }
  return (config_.fade_end_motor_rad_s - speed) /
         (config_.fade_end_motor_rad_s - config_.fade_start_motor_rad_s);
}

double RippleCompensator::compensate_axis(std::size_t axis, double rotor_angle_rad,
                                          double motor_speed_rad_s, double desired_joint_torque_nm,
                                          double strength) const noexcept {
  if (axis >= device::kAxisCount || tables_[axis].size == 0 ||
      !std::isfinite(desired_joint_torque_nm) || !std::isfinite(rotor_angle_rad)) {
    return desired_joint_torque_nm;
  }
  const double scale =
      std::clamp(std::isfinite(strength) ? strength : 0.0, 0.0, 1.0) * fade(motor_speed_rad_s);
  if (scale == 0.0) {
    return desired_joint_torque_nm;
  }
  const MapValue value = evaluate(axis, rotor_angle_rad + motor_speed_rad_s * config_.lookahead_s);
  // Eq. (2), with 1 + ripple guarded away from zero.
  double gain = 1.0 + scale * value.ripple;
  if (!(gain >= config_.min_ripple_gain)) {
    gain = config_.min_ripple_gain;
  }
  return (desired_joint_torque_nm - scale * value.cogging_nm) / gain;
}

Vec2 RippleCompensator::compensate(kinematics::JointAngles angles, Vec2 joint_velocity_rad_s,
                                   Vec2 desired_joint_torque_nm, double strength) const noexcept {
  const double angle[device::kAxisCount] = {angles.theta1_rad, angles.theta2_rad};
  const double velocity[device::kAxisCount] = {joint_velocity_rad_s.x, joint_velocity_rad_s.y};
  const double desired[device::kAxisCount] = {desired_joint_torque_nm.x, desired_joint_torque_nm.y};
  double out[device::kAxisCount] = {};
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    out[i] = compensate_axis(i, rotor_angle_rad(i, angle[i]),
                             frames_[i].transmission_ratio * velocity[i], desired[i], strength);
  }
  return {out[0], out[1]};
}

Vec2 RippleCompensator::compensate(kinematics::JointAngles angles,
                                   Vec2 desired_joint_torque_nm) const noexcept {
  return compensate(angles, Vec2{}, desired_joint_torque_nm, 1.0);
}

Vec2 RippleCompensator::delivered_torque(kinematics::JointAngles angles, Vec2 joint_velocity_rad_s,
                                         Vec2 joint_torque_command_nm,
                                         double strength) const noexcept {
  const double angle[device::kAxisCount] = {angles.theta1_rad, angles.theta2_rad};
  const double velocity[device::kAxisCount] = {joint_velocity_rad_s.x, joint_velocity_rad_s.y};
  const double command[device::kAxisCount] = {joint_torque_command_nm.x, joint_torque_command_nm.y};
  double out[device::kAxisCount] = {};
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    out[i] = command[i];
    const double phi = rotor_angle_rad(i, angle[i]);
    const double motor_speed = frames_[i].transmission_ratio * velocity[i];
    if (tables_[i].size == 0 || !std::isfinite(phi) || !std::isfinite(command[i])) {
      continue;
    }
    const double scale =
        std::clamp(std::isfinite(strength) ? strength : 0.0, 0.0, 1.0) * fade(motor_speed);
    if (scale == 0.0) {
      continue;
    }
    const MapValue value = evaluate(i, phi + motor_speed * config_.lookahead_s);
    out[i] = command[i] * (1.0 + scale * value.ripple) + scale * value.cogging_nm;  // eq. (1)
  }
  return {out[0], out[1]};
}

}  // namespace gearshift::control
