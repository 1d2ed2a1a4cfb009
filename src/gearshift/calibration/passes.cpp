#include "gearshift/calibration/passes.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>

#include "gearshift/core/constants.hpp"

namespace gearshift::calibration {

PassPlanner::PassPlanner(Bench& bench, double move_speed_rad_s, double ramp_s)
    : schedule_(bench.time_s()), move_speed_rad_s_(move_speed_rad_s), ramp_s_(ramp_s) {
  device::DeviceReading reading{};
  bench.device().read(reading);
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    position_rad_[i] = reading.axes[i].angle_rad;
  }
}

void PassPlanner::move_to(std::array<double, device::kAxisCount> target_rad,
                          const Fixture& fixture) {
  double distance = 0.0;
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    distance = std::max(distance, std::abs(target_rad[i] - position_rad_[i]));
  }
  // Both joints take the same time; the longer move cruises at the speed.
  const double cruise_s = std::max(distance / move_speed_rad_s_ - ramp_s_, 0.0);
  Segment move;
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    move.motion[i] = {position_rad_[i], target_rad[i], ramp_s_, cruise_s};
  }
  move.fixture = fixture;
  schedule_.add(move);
  position_rad_ = target_rad;
}

void PassPlanner::hold(double duration_s, const Fixture& fixture) {
  Segment rest;
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    rest.motion[i] = Motion::hold(position_rad_[i], duration_s);
  }
  rest.fixture = fixture;
  schedule_.add(rest);
}

void PassPlanner::round_trip(std::size_t axis, double from_rad, double to_rad, double speed_rad_s,
                             double settle_s, const Fixture& fixture, int level,
                             const std::function<double(double)>& excitation,
                             const std::function<Reference(double)>& reference_excitation) {
  std::array<double, device::kAxisCount> start = position_rad_;
  start[axis] = from_rad;
  move_to(start, fixture);
  for (const int direction : {+1, -1}) {
    Segment pass;
    pass.axis = static_cast<int>(axis);
    pass.direction = direction;
    pass.level = level;
    pass.settle_s = settle_s;
    pass.fixture = fixture;
    const double a = direction > 0 ? from_rad : to_rad;
    const double b = direction > 0 ? to_rad : from_rad;
    pass.motion[axis] = Motion::pass(a, b, speed_rad_s, ramp_s_);
    const std::size_t other = 1 - axis;
    pass.motion[other] = Motion::hold(position_rad_[other], pass.motion[axis].duration_s());
    if (excitation) {
      pass.excitation[axis] = excitation;
    }
    if (reference_excitation) {
      pass.reference_excitation[axis] = reference_excitation;
    }
    schedule_.add(pass);
  }
  position_rad_[axis] = from_rad;
}

namespace {

void append(PassSamples& out, const SweepLog& log, std::size_t axis, std::size_t k) {
  out.time_s.push_back(log.time_s[k]);
  out.angle_rad.push_back(log.axes[axis].angle_rad[k]);
  out.torque_nm.push_back(log.acting_torque_nm(axis, k));
  out.command_nm.push_back(log.axes[axis].command_nm[k]);
  out.velocity_rad_s.push_back(log.axes[axis].velocity_rad_s[k]);
  out.reference_rad.push_back(log.axes[axis].reference_rad[k]);
  out.other_angle_rad.push_back(log.axes[1 - axis].angle_rad[k]);
}

bool usable(const SweepLog& log, const Segment& segment, std::size_t axis, std::size_t k, int level,
            int direction) {
  return log.records[k] != 0 && segment.axis == static_cast<int>(axis) && segment.level == level &&
         segment.direction == direction && log.axes[axis].glitch[k] == 0 &&
         k > static_cast<std::size_t>(log.delay_cycles) + 1;
}

}  // namespace

PassSamples collect_passes(const SweepLog& log, const Schedule& schedule, std::size_t axis,
                           int level, int direction) {
  PassSamples out;
  for (std::size_t k = 0; k < log.size(); ++k) {
    const Segment& segment = schedule.segments()[static_cast<std::size_t>(log.segment[k])];
    if (usable(log, segment, axis, k, level, direction)) {
      append(out, log, axis, k);
    }
  }
  return out;
}

std::vector<PassSamples> collect_each_pass(const SweepLog& log, const Schedule& schedule,
                                           std::size_t axis, int level, int direction) {
  std::vector<PassSamples> out;
  std::int32_t current = -1;
  for (std::size_t k = 0; k < log.size(); ++k) {
    const Segment& segment = schedule.segments()[static_cast<std::size_t>(log.segment[k])];
    if (!usable(log, segment, axis, k, level, direction)) {
      continue;
    }
    if (log.segment[k] != current) {
      out.emplace_back();
      current = log.segment[k];
    }
    append(out.back(), log, axis, k);
  }
  return out;
}

BinnedRoundTrip bin_round_trip(const PassSamples& forward, const PassSamples& reverse,
                               double bin_width_rad) {
  BinnedRoundTrip out;
  if (forward.angle_rad.empty() || reverse.angle_rad.empty()) {
    return out;
  }
  const auto [f_lo, f_hi] = std::minmax_element(forward.angle_rad.begin(), forward.angle_rad.end());
  const auto [r_lo, r_hi] = std::minmax_element(reverse.angle_rad.begin(), reverse.angle_rad.end());
  const double lo = std::max(*f_lo, *r_lo);
  const double hi = std::min(*f_hi, *r_hi);
  if (!(hi > lo)) {
    return out;
  }
  const auto bins = static_cast<std::size_t>(std::ceil((hi - lo) / bin_width_rad));
  struct Sum {
    double n{0.0};
    double torque{0.0};
    double other{0.0};
  };
  std::vector<Sum> f(bins);
  std::vector<Sum> r(bins);
  const auto add = [&](const PassSamples& samples, std::vector<Sum>& sums) {
    for (std::size_t k = 0; k < samples.angle_rad.size(); ++k) {
      const double x = (samples.angle_rad[k] - lo) / bin_width_rad;
      if (x < 0.0 || x >= static_cast<double>(bins)) {
        continue;
      }
      Sum& s = sums[static_cast<std::size_t>(x)];
      s.n += 1.0;
      s.torque += samples.torque_nm[k];
      s.other += samples.other_angle_rad[k];
    }
  };
  add(forward, f);
  add(reverse, r);
  for (std::size_t b = 0; b < bins; ++b) {
    if (f[b].n < 3.0 || r[b].n < 3.0) {
      continue;
    }
    out.angle_rad.push_back(lo + (static_cast<double>(b) + 0.5) * bin_width_rad);
    out.forward_nm.push_back(f[b].torque / f[b].n);
    out.reverse_nm.push_back(r[b].torque / r[b].n);
    out.other_angle_rad.push_back(0.5 * (f[b].other / f[b].n + r[b].other / r[b].n));
  }
  return out;
}

BinnedRoundTrip whole_periods(const BinnedRoundTrip& trip, double period_rad) {
  if (!(period_rad > 0.0) || trip.size() < 2) {
    return trip;
  }
  const double span = trip.angle_rad.back() - trip.angle_rad.front();
  const double periods = std::floor(span / period_rad);
  if (periods < 1.0) {
    return trip;
  }
  const double end = trip.angle_rad.front() + periods * period_rad;
  BinnedRoundTrip out;
  for (std::size_t b = 0; b < trip.size() && trip.angle_rad[b] < end; ++b) {
    out.angle_rad.push_back(trip.angle_rad[b]);
    out.forward_nm.push_back(trip.forward_nm[b]);
    out.reverse_nm.push_back(trip.reverse_nm[b]);
    out.other_angle_rad.push_back(trip.other_angle_rad[b]);
  }
  return out;
}

double periodic_torque_period_rad(const sim::AxisModel& axis) {
  std::uint64_t divisor = 0;
  for (const auto* series : {&axis.motor.ripple, &axis.motor.cogging}) {
    for (const sim::Harmonic& harmonic : *series) {
      divisor = std::gcd(divisor, static_cast<std::uint64_t>(harmonic.cycles_per_motor_rev));
    }
  }
  return divisor == 0 ? 0.0 : kTwoPi / (axis.transmission.ratio * static_cast<double>(divisor));
}

Estimate mean_estimate(const std::vector<double>& values) {
  Estimate out;
  if (values.empty()) {
    return out;
  }
  double sum = 0.0;
  for (const double v : values) {
    sum += v;
  }
  const double n = static_cast<double>(values.size());
  out.value = sum / n;
  if (values.size() > 1) {
    double sq = 0.0;
    for (const double v : values) {
      sq += (v - out.value) * (v - out.value);
    }
    out.uncertainty = std::sqrt(sq / (n - 1.0) / n);
  }
  return out;
}

}  // namespace gearshift::calibration
