#include "gearshift/calibration/sweep.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include <Eigen/Dense>

#include "gearshift/core/constants.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/core/smoothstep.hpp"
#include "gearshift/kinematics/spherical_lever.hpp"

namespace gearshift::calibration {

Reference Motion::at(double tau_s) const noexcept {
  const double v = cruise_velocity();
  const double tau = std::clamp(tau_s, 0.0, duration_s());
  if (v == 0.0) {
    return {from_rad, 0.0, 0.0};
  }
  const double w = ramp_s > 0.0 ? kPi / ramp_s : 0.0;
  if (tau < ramp_s) {  // v(tau) = v (1 - cos(w tau)) / 2
    return {from_rad + 0.5 * v * (tau - std::sin(w * tau) / w), 0.5 * v * (1.0 - std::cos(w * tau)),
            0.5 * v * w * std::sin(w * tau)};
  }
  const double ramp_distance = 0.5 * v * ramp_s;
  if (tau < ramp_s + cruise_s) {
    return {from_rad + ramp_distance + v * (tau - ramp_s), v, 0.0};
  }
  const double back = duration_s() - tau;  // mirror image of the first ramp
  return {to_rad - 0.5 * v * (back - std::sin(w * back) / w), 0.5 * v * (1.0 - std::cos(w * back)),
          -0.5 * v * w * std::sin(w * back)};
}

Motion Motion::pass(double from_rad, double to_rad, double speed_rad_s, double ramp_s) noexcept {
  // |to - from| = speed (cruise + ramp).
  const double time_s = std::abs(to_rad - from_rad) / speed_rad_s;
  return {from_rad, to_rad, ramp_s, std::max(time_s - ramp_s, 0.0)};
}

Vec2 Segment::fixture_torque_nm(double time_s) const noexcept {
  if (fixture.kind != Fixture::Kind::JointTorque) {
    return {};
  }
  if (!ramps_bias) {
    return fixture.joint_torque_nm;
  }
  const double duration = duration_s();
  const double s = duration > 0.0 ? smoothstep((time_s - start_s) / duration) : 1.0;
  return {bias_from_nm[0] + (fixture.joint_torque_nm.x - bias_from_nm[0]) * s,
          bias_from_nm[1] + (fixture.joint_torque_nm.y - bias_from_nm[1]) * s};
}

void Schedule::add(Segment segment) {
  segment.start_s = end_s_;
  end_s_ += segment.duration_s();
  segments_.push_back(std::move(segment));
}

std::array<double, device::kAxisCount> Schedule::last_position_rad() const noexcept {
  std::array<double, device::kAxisCount> out{};
  if (!segments_.empty()) {
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      out[i] = segments_.back().motion[i].to_rad;
    }
  }
  return out;
}

const char* to_string(AbortCause cause) noexcept {
  switch (cause) {
    case AbortCause::KnobGrabbed:
      return "knob_grabbed";
    case AbortCause::LeftEnvelope:
      return "left_envelope";
    case AbortCause::TrackingLost:
      return "tracking_lost";
    case AbortCause::DeviceFault:
      return "device_fault";
    case AbortCause::NonFinite:
      return "non_finite";
    case AbortCause::StopRequested:
      return "stop_requested";
  }
  return "unknown";
}

double SweepLog::acting_torque_nm(std::size_t axis, std::size_t k) const noexcept {
  const auto d = static_cast<std::size_t>(std::max(delay_cycles, 0));
  const std::vector<double>& u = axes[axis].command_nm;
  return 0.5 * (u[k - d - 1] + u[k - d]);
}

double procedure_period_s(const Bench& bench, const LoopSettings& loop) {
  const double rate = loop.rate_hz > 0.0 ? loop.rate_hz : bench.preset().default_rate_hz;
  return 1.0 / rate;
}

AxisSpan usable_span(const sim::LeverModel& preset, std::size_t axis, double range_fraction) {
  const sim::JointLimitParams& limits = preset.axes[axis].limits;
  const double centre = 0.5 * (limits.min_rad + limits.max_rad);
  const double half = 0.5 * range_fraction * (limits.max_rad - limits.min_rad);
  return {centre - half, centre + half};
}

Vec2 fixture_knob_force_n(const sim::LeverModel& preset, const Fixture& fixture,
                          kinematics::JointAngles angles) {
  switch (fixture.kind) {
    case Fixture::Kind::None:
      return {};
    case Fixture::Kind::KnobPull:
      return fixture.knob_force_n;
    case Fixture::Kind::JointTorque: {
      const kinematics::SphericalLever lever(preset.geometry);
      return lever.knob_force_from_joint_torque(angles, fixture.joint_torque_nm);
    }
  }
  return {};
}

namespace {

std::string short_number(double value, const char* format = "%.3g") {
  char buffer[48];
  std::snprintf(buffer, sizeof(buffer), format, value);
  return buffer;
}

// Zero torque first, then the drives off and the fixture's load gone, on
// every way out of a run.
class SwitchOff {
 public:
  explicit SwitchOff(Bench& bench) : bench_(bench) {}
  SwitchOff(const SwitchOff&) = delete;
  SwitchOff& operator=(const SwitchOff&) = delete;
  ~SwitchOff() { now(); }
  void now() {
    if (armed_) {
      armed_ = false;
      bench_.device().write(device::TorqueCommand{});
      bench_.device().disable();
      bench_.set_fixture(Fixture::none());
    }
  }

 private:
  Bench& bench_;
  bool armed_{true};
};

}  // namespace

SweepLog run_schedule(Bench& bench, const Schedule& schedule, const LoopSettings& loop_settings,
                      const SafetySettings& safety, const Corrections& corrections,
                      const char* procedure, const std::atomic<bool>* stop) {
  const sim::LeverModel& preset = bench.preset();
  device::Device& device = bench.device();
  const device::DeviceCapabilities& caps = device.capabilities();
  const double period_s = procedure_period_s(bench, loop_settings);
  const std::vector<Segment>& segments = schedule.segments();
  if (segments.empty()) {
    throw InputError(procedure, "an empty schedule");
  }

  // The envelope: the schedule's range on each axis and its fastest speed.
  std::array<double, device::kAxisCount> lo{};
  std::array<double, device::kAxisCount> hi{};
  std::array<double, device::kAxisCount> fastest{};
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    // Where the lever starts (anywhere: the first move brings it in) is
    // inside the envelope, but not checked against the span.
    const double start = segments.front().motion[i].from_rad;
    lo[i] = hi[i] = segments.front().motion[i].to_rad;
    for (const Segment& s : segments) {
      const Motion& m = s.motion[i];
      if (&s != &segments.front()) {
        lo[i] = std::min(lo[i], m.from_rad);
        hi[i] = std::max(hi[i], m.from_rad);
      }
      lo[i] = std::min(lo[i], m.to_rad);
      hi[i] = std::max(hi[i], m.to_rad);
      // The half-cosine ramp peaks at the cruise speed.
      fastest[i] = std::max(fastest[i], std::abs(m.cruise_velocity()));
    }
    const AxisSpan span = usable_span(preset, i, safety.range_fraction);
    // A schedule is the procedure's, not the user's: outside the span is a
    // bug, refused before anything moves.
    if (lo[i] < span.lo_rad - 1e-9 || hi[i] > span.hi_rad + 1e-9 ||
        fastest[i] > safety.max_speed_rad_s + 1e-9) {
      throw InputError(procedure, "axis " + preset.axes[i].name +
                                      ": the schedule leaves the safe range or speed (" +
                                      short_number(lo[i]) + ".." + short_number(hi[i]) +
                                      " rad at " + short_number(fastest[i]) + " rad/s; allowed " +
                                      short_number(span.lo_rad) + ".." + short_number(span.hi_rad) +
                                      " at " + short_number(safety.max_speed_rad_s) + ")");
    }
    lo[i] = std::min(lo[i], start);
    hi[i] = std::max(hi[i], start);
  }

  SweepLog log;
  log.period_s = period_s;
  log.delay_cycles = std::max(caps.command_delay_cycles, 0);
  const auto cycles =
      static_cast<std::size_t>(std::ceil((schedule.end_s() - segments.front().start_s) / period_s));
  log.time_s.reserve(cycles);
  log.segment.reserve(cycles);
  log.records.reserve(cycles);
  for (AxisLog& axis : log.axes) {
    axis.angle_rad.reserve(cycles);
    axis.velocity_rad_s.reserve(cycles);
    axis.reference_rad.reserve(cycles);
    axis.command_nm.reserve(cycles);
    axis.glitch.reserve(cycles);
  }

  struct AxisLoop {
    double inertia{0.0};
    double kp{0.0};
    double kd{0.0};
    double ki{0.0};
    double glitch_rad{0.0};
    double angle{0.0};
    double velocity{0.0};
    double integral{0.0};
    int rejected_in_row{0};
    double limit_nm{0.0};
  };
  const double w0 = kTwoPi * loop_settings.bandwidth_hz;
  std::array<AxisLoop, device::kAxisCount> loops{};

  SwitchOff switch_off(bench);
  const auto abort = [&](AbortCause cause, const std::string& what) {
    switch_off.now();  // zero torque, drives off, fixture removed
    throw Aborted(cause, what + " at " + short_number(bench.time_s(), "%.3f") + " s of the " +
                             procedure + " procedure; zero torque written, drives disabled");
  };
  bench.set_fixture(segments.front().fixture);
  if (device.enable() != device::IoResult::Ok) {
    abort(AbortCause::DeviceFault, "the drives did not enable");
  }
  device::DeviceReading reading{};
  device.exchange();
  if (device.read(reading) != device::IoResult::Ok) {
    abort(AbortCause::DeviceFault, "no reading from the device after enable");
  }
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    AxisLoop& loop = loops[i];
    loop.inertia = loop_settings.inertia_scale * preset.axes[i].joint_inertia_kg_m2();
    loop.kd = 3.0 * loop.inertia * w0;
    loop.kp = 3.0 * loop.inertia * w0 * w0;
    loop.ki = loop.inertia * w0 * w0 * w0;
    loop.glitch_rad = loop_settings.glitch_threshold_counts * caps.axes[i].joint_resolution_rad();
    loop.angle = reading.axes[i].angle_rad;
    loop.limit_nm = safety.torque_fraction * caps.axes[i].peak_joint_torque_nm();
    log.rotor_offset_rad[i] =
        std::remainder(control::rotor_angle_from_counts(reading.axes[i].raw_counts,
                                                        caps.axes[i].encoder_counts_per_motor_rev) -
                           caps.axes[i].transmission_ratio * reading.axes[i].angle_rad,
                       kTwoPi);
    if (!std::isfinite(loop.angle)) {
      abort(AbortCause::NonFinite,
            "the " + preset.axes[i].name + " angle read " + short_number(loop.angle));
    }
    const double start_error = std::abs(segments.front().motion[i].from_rad - loop.angle);
    if (start_error > safety.max_tracking_error_rad) {
      abort(AbortCause::TrackingLost, "the " + preset.axes[i].name + " joint is " +
                                          short_number(start_error) +
                                          " rad from where the procedure starts");
    }
  }

  int missed = 0;
  std::size_t segment_index = 0;
  const Fixture* fixture_set = &segments.front().fixture;
  for (std::size_t k = 0; k < cycles; ++k) {
    if (stop != nullptr && stop->load(std::memory_order_relaxed)) {
      abort(AbortCause::StopRequested, "stop requested");
    }
    if (k > 0) {
      device.exchange();
      const device::IoResult result = device.read(reading);
      if (result == device::IoResult::Timeout) {
        if (++missed > safety.max_missed_readings) {
          abort(AbortCause::DeviceFault,
                std::to_string(missed) + " cycles in a row without a reading");
        }
      } else if (result != device::IoResult::Ok) {
        abort(AbortCause::DeviceFault,
              std::string("the device answered ") + device::to_string(result));
      } else {
        missed = 0;
      }
    }
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      const device::DriveStatus& status = reading.axes[i].status;
      if (status.fault || (!status.enabled && !status.enabling)) {
        abort(AbortCause::DeviceFault,
              "the " + preset.axes[i].name + " drive " +
                  (status.fault ? "faulted (code " + std::to_string(status.fault_code) + ")"
                                : std::string("left operation enabled")));
      }
    }
    const double now = bench.time_s();
    while (segment_index + 1 < segments.size() && now >= segments[segment_index].end_s()) {
      ++segment_index;
    }
    const Segment& segment = segments[segment_index];
    if (&segment.fixture != fixture_set) {
      bench.set_fixture(segment.fixture);
      fixture_set = &segment.fixture;
    }
    const Vec2 bias = segment.fixture_torque_nm(now);
    if (segment.fixture.kind == Fixture::Kind::JointTorque) {
      // The weights' torque follows the schedule (a real bench changes them
      // at rest, by hand).
      Fixture current = segment.fixture;
      current.joint_torque_nm = bias;
      bench.set_fixture(current);
    }

    device::TorqueCommand command{};
    Vec2 desired{};
    Vec2 measured_velocity{};
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      AxisLoop& loop = loops[i];
      Reference ref = segment.motion[i].at(now - segment.start_s);
      if (segment.reference_excitation[i]) {
        const Reference extra = segment.reference_excitation[i](now - segment.start_s);
        ref.position_rad += extra.position_rad;
        ref.velocity_rad_s += extra.velocity_rad_s;
        ref.acceleration_rad_s2 += extra.acceleration_rad_s2;
      }
      bool glitch = false;
      if (k > 0) {
        const double measured = reading.axes[i].angle_rad;
        if (!std::isfinite(measured)) {
          abort(AbortCause::NonFinite,
                "the " + preset.axes[i].name + " angle read " + short_number(measured));
        }
        // Glitch rejection: a reading far from the prediction is replaced by
        // it (encoder spikes last one sample; three in a row are believed).
        const double predicted = loop.angle + loop.velocity * period_s;
        glitch = !(std::abs(measured - predicted) <= loop.glitch_rad) && loop.rejected_in_row < 2;
        const double angle = glitch ? predicted : measured;
        loop.rejected_in_row = glitch ? loop.rejected_in_row + 1 : 0;
        loop.velocity = (angle - loop.angle) / period_s;
        loop.angle = angle;
      }
      if (glitch) {
        ++log.glitches[i];
      }
      // The envelope.
      const std::string& name = preset.axes[i].name;
      if (loop.angle < lo[i] - safety.envelope_margin_rad ||
          loop.angle > hi[i] + safety.envelope_margin_rad) {
        abort(AbortCause::LeftEnvelope,
              "the " + name + " joint reached " + short_number(loop.angle) + " rad, outside " +
                  short_number(lo[i]) + ".." + short_number(hi[i]) + " rad by more than " +
                  short_number(safety.envelope_margin_rad));
      }
      const double speed_limit = safety.overspeed_factor * fastest[i] + 0.1;
      if (std::abs(loop.velocity) > speed_limit && !glitch) {
        abort(AbortCause::LeftEnvelope, "the " + name + " joint moved at " +
                                            short_number(loop.velocity) + " rad/s, limit " +
                                            short_number(speed_limit));
      }
      const double error = ref.position_rad - loop.angle;
      if (std::abs(error) > safety.max_tracking_error_rad) {
        abort(AbortCause::TrackingLost,
              "the " + name + " joint is " + short_number(std::abs(error)) +
                  " rad from its reference, limit " + short_number(safety.max_tracking_error_rad));
      }
      loop.integral += error * period_s;
      double torque = loop.inertia * ref.acceleration_rad_s2 + loop.kp * error +
                      loop.kd * (ref.velocity_rad_s - loop.velocity) + loop.ki * loop.integral;
      if (segment.feed_forward_fixture) {
        torque -= i == 0 ? bias.x : bias.y;
      }
      if (segment.excitation[i]) {
        torque += segment.excitation[i](now - segment.start_s);
      }
      torque = std::clamp(torque, -loop.limit_nm, loop.limit_nm);
      (i == 0 ? desired.x : desired.y) = torque;
      (i == 0 ? measured_velocity.x : measured_velocity.y) = loop.velocity;

      AxisLog& axis_log = log.axes[i];
      axis_log.angle_rad.push_back(loop.angle);
      axis_log.velocity_rad_s.push_back(loop.velocity);
      axis_log.reference_rad.push_back(ref.position_rad);
      axis_log.command_nm.push_back(torque);
      axis_log.glitch.push_back(glitch ? 1 : 0);
    }
    // The operator's hand: the load cell beyond what the fixture pulls.
    if (reading.knob_force_valid) {
      const Vec2 expected = fixture_knob_force_n(preset,
                                                 segment.fixture.kind == Fixture::Kind::JointTorque
                                                     ? Fixture::joint_torque(bias)
                                                     : segment.fixture,
                                                 {loops[0].angle, loops[1].angle});
      const Vec2 extra = reading.knob_force_n - expected;
      const double extra_n = std::hypot(extra.x, extra.y);
      if (!std::isfinite(extra_n)) {
        abort(AbortCause::NonFinite, "the knob load cell read a non-finite force");
      }
      if (extra_n > safety.grab_force_n) {
        abort(AbortCause::KnobGrabbed, "the knob load cell read " + short_number(extra_n) +
                                           " N more than the fixture pulls, limit " +
                                           short_number(safety.grab_force_n) + " N");
      }
    }
    log.time_s.push_back(now);
    log.segment.push_back(static_cast<std::int32_t>(segment_index));
    log.records.push_back(segment.records(now) ? 1 : 0);

    Vec2 written = corrections.ripple != nullptr
                       ? corrections.ripple->compensate({loops[0].angle, loops[1].angle},
                                                        measured_velocity, desired)
                       : desired;
    written.x /= corrections.torque_coefficient[0];
    written.y /= corrections.torque_coefficient[1];
    command.joint_torque_nm = {
        std::clamp(written.x, -2.0 * loops[0].limit_nm, 2.0 * loops[0].limit_nm),
        std::clamp(written.y, -2.0 * loops[1].limit_nm, 2.0 * loops[1].limit_nm)};
    if (device.write(command) != device::IoResult::Ok) {
      abort(AbortCause::DeviceFault, "the device refused a torque command");
    }
    bench.advance(period_s);
  }
  switch_off.now();
  return log;
}

std::vector<double> least_squares(const std::vector<double>& a, const std::vector<double>& b,
                                  std::size_t rows, std::size_t cols, const char* where,
                                  double& residual_rms, std::vector<double>* standard_error) {
  if (rows < cols || a.size() != rows * cols || b.size() != rows) {
    throw InputError(where, "too few samples (" + std::to_string(rows) + ") for " +
                                std::to_string(cols) + " fitted terms");
  }
  const Eigen::Map<const Eigen::MatrixXd> matrix(a.data(), static_cast<Eigen::Index>(rows),
                                                 static_cast<Eigen::Index>(cols));
  const Eigen::Map<const Eigen::VectorXd> rhs(b.data(), static_cast<Eigen::Index>(rows));
  // Unit-norm columns: the terms' scales differ by orders of magnitude.
  Eigen::VectorXd scale(static_cast<Eigen::Index>(cols));
  for (Eigen::Index j = 0; j < scale.size(); ++j) {
    const double norm = matrix.col(j).norm();
    if (!(norm > 0.0)) {
      throw InputError(where, "the data leave fitted term " + std::to_string(j) +
                                  " undetermined (its column is zero)");
    }
    scale(j) = 1.0 / norm;
  }
  const Eigen::MatrixXd scaled = matrix * scale.asDiagonal();
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(scaled);
  const Eigen::MatrixXd r =
      qr.matrixQR().topRows(static_cast<Eigen::Index>(cols)).triangularView<Eigen::Upper>();
  const double largest = r.diagonal().cwiseAbs().maxCoeff();
  for (Eigen::Index j = 0; j < r.rows(); ++j) {
    if (!(std::abs(r(j, j)) > 1e-9 * largest)) {
      throw InputError(where,
                       "the data cannot separate the fitted terms (rank deficient at "
                       "term " +
                           std::to_string(j) + ")");
    }
  }
  const Eigen::VectorXd y = qr.solve(rhs);
  const Eigen::VectorXd x = scale.asDiagonal() * y;
  const Eigen::VectorXd residual = rhs - matrix * x;
  residual_rms = std::sqrt(residual.squaredNorm() / static_cast<double>(rows));
  if (standard_error != nullptr) {
    // Var(x) = s^2 S (R^T R)^-1 S, s^2 = |r|^2 / (rows - cols).
    const double dof = static_cast<double>(rows > cols ? rows - cols : 1);
    const double variance = residual.squaredNorm() / dof;
    const Eigen::MatrixXd r_inverse =
        r.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(
            static_cast<Eigen::Index>(cols), static_cast<Eigen::Index>(cols)));
    standard_error->assign(cols, 0.0);
    for (std::size_t j = 0; j < cols; ++j) {
      const auto jj = static_cast<Eigen::Index>(j);
      (*standard_error)[j] = std::sqrt(variance * r_inverse.row(jj).squaredNorm()) * scale(jj);
    }
  }
  std::vector<double> out(cols);
  for (std::size_t j = 0; j < cols; ++j) {
    out[j] = x(static_cast<Eigen::Index>(j));
  }
  return out;
}

}  // namespace gearshift::calibration
