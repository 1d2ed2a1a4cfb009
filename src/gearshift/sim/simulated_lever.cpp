#include "gearshift/sim/simulated_lever.hpp"

#include <algorithm>
#include <cmath>

#include "gearshift/core/constants.hpp"

namespace gearshift::sim {
namespace {

constexpr std::size_t kDelayLineLength = kMaxCommandDelayCycles + 1;

// Largest harmonic order evaluated by exact powering of the phasor; any
// physical motor is far below (assumption: orders past 2^53 are not doubles'
// integers anyway, and are clamped).
constexpr double kMaxHarmonicOrder = 9007199254740992.0;  // 2^53

// Float-to-integer conversion that never overflows (a diverged state must not
// become undefined behaviour in the encoder).
std::int64_t saturating_int64(double value) noexcept {
  constexpr double kLimit = 9.0e18;
  if (!(value > -kLimit)) {
    return std::isnan(value) ? 0 : -static_cast<std::int64_t>(kLimit);
  }
  if (!(value < kLimit)) {
    return static_cast<std::int64_t>(kLimit);
  }
  return static_cast<std::int64_t>(value);
}

// Two's-complement sum without signed overflow.
std::int64_t wrapping_add(std::int64_t a, std::int64_t b) noexcept {
  return static_cast<std::int64_t>(static_cast<std::uint64_t>(a) + static_cast<std::uint64_t>(b));
}

std::int64_t wrapping_sub(std::int64_t a, std::int64_t b) noexcept {
  return static_cast<std::int64_t>(static_cast<std::uint64_t>(a) - static_cast<std::uint64_t>(b));
}

// The low 32 bits of a count, the register a CiA 402 drive reports (0x6064).
std::uint32_t low_word(std::int64_t count) noexcept {
  return static_cast<std::uint32_t>(static_cast<std::uint64_t>(count) & 0xFFFFFFFFU);
}

double sign(double x) noexcept { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }

bool is_finite_command(const device::TorqueCommand& command) noexcept {
  for (const double torque_nm : command.joint_torque_nm) {
    if (!std::isfinite(torque_nm)) {
      return false;
    }
  }
  return true;
}

}  // namespace

SimulatedLever::SimulatedLever(const LeverModel& model, std::uint64_t seed, PlantOptions options)
    : model_(model),
      options_(options),
      lever_(model.geometry),
      capabilities_(model.capabilities()),
      random_(seed) {
  // Precondition made explicit: an invalid model (Kt = 0, no stop stiffness,
  // ...) would otherwise turn into NaN states; throws InputError naming the key.
  model_.validate();
  const double radius_m = lever_.radius_m();
  gravity_torque_scale_nm_ = options_.gravity && radius_m > 0.0
                                 ? model_.gravity.lever_mass_kg * kStandardGravity_m_s2 *
                                       model_.gravity.com_distance_m / radius_m
                                 : 0.0;

  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const AxisModel& axis = model_.axes[i];
    AxisConstants& c = constants_[i];
    c.ratio = axis.transmission.ratio;
    c.torque_constant_nm_per_a = axis.motor.torque_constant_nm_per_a;
    c.configured_torque_constant_nm_per_a = axis.amplifier.configured_torque_constant_nm_per_a > 0.0
                                                ? axis.amplifier.configured_torque_constant_nm_per_a
                                                : axis.motor.torque_constant_nm_per_a;
    c.peak_current_a = axis.amplifier.peak_current_a;
    c.command_lsb_nm = axis.amplifier.command_lsb_nm;
    c.bandwidth_rad_s = kTwoPi * axis.amplifier.bandwidth_hz;
    c.joint_inertia_kg_m2 = axis.joint_inertia_kg_m2();
    c.viscous_nm_s_per_rad = axis.friction.viscous_nm_s_per_rad;
    c.coulomb_nm = axis.friction.coulomb_nm;
    c.static_nm = axis.friction.static_nm;
    c.stick_velocity_rad_s = axis.friction.stick_velocity_rad_s;
    c.min_rad = axis.limits.min_rad;
    c.max_rad = axis.limits.max_rad;
    c.stop_stiffness_nm_per_rad = axis.limits.stop_stiffness_nm_per_rad;
    c.stop_damping_nm_s_per_rad = axis.limits.stop_damping_nm_s_per_rad;
    c.counts_per_joint_rad = axis.encoder.counts_per_motor_rev * c.ratio / kTwoPi;
    c.joint_rad_per_count = kTwoPi / (axis.encoder.counts_per_motor_rev * c.ratio);
    c.initial_count = axis.encoder.initial_count;
    c.noise_counts_rms = axis.encoder.noise_counts_rms;
    c.spike_probability = axis.encoder.spike_probability;
    c.spike_amplitude_counts = axis.encoder.spike_amplitude_counts;

    // Distinct orders shared by ripple and cogging.
    const auto order_of = [](const Harmonic& harmonic) {
      return static_cast<std::uint64_t>(
          std::clamp(std::round(harmonic.cycles_per_motor_rev), 1.0, kMaxHarmonicOrder));
    };
    for (const auto* series : {&axis.motor.ripple, &axis.motor.cogging}) {
      for (const Harmonic& harmonic : *series) {
        c.orders.push_back(order_of(harmonic));
      }
    }
    std::sort(c.orders.begin(), c.orders.end());
    c.orders.erase(std::unique(c.orders.begin(), c.orders.end()), c.orders.end());
    const auto term_of = [&](const Harmonic& harmonic) {
      const auto index = static_cast<std::size_t>(
          std::lower_bound(c.orders.begin(), c.orders.end(), order_of(harmonic)) -
          c.orders.begin());
      return HarmonicTerm{index, harmonic.amplitude * std::cos(harmonic.phase_rad),
                          harmonic.amplitude * std::sin(harmonic.phase_rad)};
    };
    for (const Harmonic& harmonic : axis.motor.ripple) {
      c.ripple.push_back(term_of(harmonic));
    }
    for (const Harmonic& harmonic : axis.motor.cogging) {
      c.cogging.push_back(term_of(harmonic));
    }
    axes_[i].phasors.assign(c.orders.size(), Phasor{});
  }
  reset_encoder_memory();
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    axes_[i].motor_torque_nm = motor_torque_nm(i);
  }
  update_truth();
}

const device::DeviceCapabilities& SimulatedLever::capabilities() const noexcept {
  return capabilities_;
}

void SimulatedLever::clear_commands() noexcept {
  held_command_nm_ = {};
  for (auto& entry : delay_line_) {
    entry = {};
  }
  delay_head_ = 0;
}

device::IoResult SimulatedLever::enable() noexcept {
  if (enabled_) {
    return device::IoResult::Ok;  // already in operation: keep running undisturbed
  }
  clear_commands();
  for (AxisRuntime& axis : axes_) {
    axis.current_a = 0.0;
    axis.current_reference_a = 0.0;
    axis.saturated = false;
  }
  enabled_ = true;
  return device::IoResult::Ok;
}

device::IoResult SimulatedLever::disable() noexcept {
  enabled_ = false;
  clear_commands();
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    AxisRuntime& axis = axes_[i];
    axis.current_a = 0.0;
    axis.current_reference_a = 0.0;
    axis.saturated = false;
    axis.motor_torque_nm = motor_torque_nm(i);  // cogging remains
  }
  update_truth();
  return device::IoResult::Ok;
}

device::IoResult SimulatedLever::write(const device::TorqueCommand& command) noexcept {
  if (!enabled_ || !is_finite_command(command)) {
    held_command_nm_ = {};  // a refused command leaves zero torque, never the old one
    return device::IoResult::Rejected;
  }
  held_command_nm_ = command.joint_torque_nm;
  return device::IoResult::Ok;
}

std::int64_t SimulatedLever::true_count(std::size_t i) const noexcept {
  const AxisConstants& c = constants_[i];
  // Quantization: the count of the encoder line the motor shaft has passed.
  return wrapping_add(saturating_int64(std::floor(axes_[i].angle_rad * c.counts_per_joint_rad)),
                      c.initial_count);
}

std::int64_t SimulatedLever::measured_count(std::size_t i) noexcept {
  const AxisConstants& c = constants_[i];
  std::int64_t count = true_count(i);
  if (options_.encoder_noise) {
    if (c.noise_counts_rms > 0.0) {
      count =
          wrapping_add(count, saturating_int64(std::round(c.noise_counts_rms * random_.normal())));
    }
    if (c.spike_probability > 0.0 && random_.uniform() < c.spike_probability) {
      const double spike =
          random_.uniform() < 0.5 ? -c.spike_amplitude_counts : c.spike_amplitude_counts;
      count = wrapping_add(count, saturating_int64(std::round(spike)));
    }
  }
  return count;
}

device::IoResult SimulatedLever::read(device::DeviceReading& out) noexcept {
  out.sequence = ++read_sequence_;
  out.timestamp_s = truth_.time_s;
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    AxisRuntime& axis = axes_[i];
    const AxisConstants& c = constants_[i];
    const std::uint32_t raw = low_word(measured_count(i));
    // The register wraps; the difference of two reads is always small, so the
    // 32-bit two's-complement difference unwraps it exactly.
    const auto step = static_cast<std::int32_t>(raw - axis.last_raw_count);
    axis.unwrapped_count = wrapping_add(axis.unwrapped_count, step);
    axis.last_raw_count = raw;

    device::AxisReading& reading = out.axes[i];
    reading.raw_counts = static_cast<std::int32_t>(raw);
    reading.angle_rad = static_cast<double>(wrapping_sub(axis.unwrapped_count, c.initial_count)) *
                        c.joint_rad_per_count;
    reading.motor_torque_actual_nm = axis.motor_torque_nm;
    reading.status.enabled = enabled_;
    reading.status.fault = false;
    reading.status.current_limited = axis.saturated;
    reading.status.fault_code = 0;
  }
  out.knob_force_valid = model_.has_knob_force_sensor;
  out.knob_force_n = model_.has_knob_force_sensor ? load_force_n_ : Vec2{};
  return device::IoResult::Ok;
}

void SimulatedLever::reset_encoder_memory() noexcept {
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const std::int64_t count = true_count(i);
    axes_[i].unwrapped_count = count;
    axes_[i].last_raw_count = low_word(count);
  }
}

void SimulatedLever::set_state(kinematics::JointAngles angles, Vec2 joint_velocity_rad_s) noexcept {
  axes_[0].angle_rad = angles.theta1_rad;
  axes_[1].angle_rad = angles.theta2_rad;
  axes_[0].velocity_rad_s = joint_velocity_rad_s.x;
  axes_[1].velocity_rad_s = joint_velocity_rad_s.y;
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    axes_[i].stuck = false;
    axes_[i].torque_nm = 0.0;
    axes_[i].motor_torque_nm = motor_torque_nm(i);
  }
  clear_commands();
  reset_encoder_memory();
  needs_evaluation_ = true;
  update_truth();
}

double SimulatedLever::motor_torque_nm(std::size_t i) noexcept {
  const AxisConstants& c = constants_[i];
  AxisRuntime& axis = axes_[i];
  const double electromagnetic_nm = c.torque_constant_nm_per_a * axis.current_a;
  if (c.orders.empty()) {
    return electromagnetic_nm;
  }
  // sin/cos of h theta_m for every distinct order h by exact powering of the
  // unit phasor e^{i theta_m} (binary exponentiation, the repeated squares
  // shared by all orders): one sin/cos pair per axis and sub-step.
  const double theta_m = c.ratio * axis.angle_rad;
  Phasor square{std::sin(theta_m), std::cos(theta_m)};  // e^{i 2^bit theta_m}
  for (Phasor& phasor : axis.phasors) {
    phasor = Phasor{};
  }
  const std::size_t order_count = c.orders.size();
  for (std::uint64_t remaining = c.orders.back(), bit = 0; remaining != 0;
       remaining >>= 1U, ++bit) {  // <= 54 iterations, orders are <= 2^53
    for (std::size_t k = 0; k < order_count; ++k) {
      if (((c.orders[k] >> bit) & 1U) != 0) {
        Phasor& p = axis.phasors[k];
        p = {p.sin * square.cos + p.cos * square.sin, p.cos * square.cos - p.sin * square.sin};
      }
    }
    square = {2.0 * square.sin * square.cos, square.cos * square.cos - square.sin * square.sin};
  }
  double ripple = 1.0;
  for (const HarmonicTerm& term : c.ripple) {
    const Phasor& p = axis.phasors[term.order_index];
    ripple += term.sin_coefficient * p.sin + term.cos_coefficient * p.cos;
  }
  double cogging_nm = 0.0;
  for (const HarmonicTerm& term : c.cogging) {
    const Phasor& p = axis.phasors[term.order_index];
    cogging_nm += term.sin_coefficient * p.sin + term.cos_coefficient * p.cos;
  }
  return electromagnetic_nm * ripple + cogging_nm;
}

// All joint torques at the current angles; velocity-dependent terms use the
// velocity stored in axes_ (the half-step velocity inside a sub-step).
// Leaves the net torque in axes_[i].torque_nm; a stuck axis gets zero torque
// and zero velocity.
void SimulatedLever::evaluate_torques(double time_s) noexcept {
  // One evaluation of the joint trig functions serves gravity, the load
  // mapping and the knob coordinates.
  using kinematics::SphericalLever;
  const kinematics::LeverPose at = lever_.pose({axes_[0].angle_rad, axes_[1].angle_rad});
  const Mat32& j = at.jacobian;
  const Vec2 velocity{axes_[0].velocity_rad_s, axes_[1].velocity_rad_s};

  // tau = J^T F for the load's knob force.
  Vec2 load_torque_nm{};
  if (load_ != nullptr) {
    const KnobKinematics knob{time_s, SphericalLever::knob_from_cartesian(at.position_m),
                              SphericalLever::knob_velocity_at(at, velocity)};
    load_force_n_ = load_->knob_force_n(knob);
    load_torque_nm = SphericalLever::joint_torque_from_knob_force_at(at, load_force_n_);
  } else {
    load_force_n_ = {};
  }
  // tau_g = (com / R) J^T (0, 0, m g).
  const Vec2 gravity_torque_nm{gravity_torque_scale_nm_ * j.col0.z,
                               gravity_torque_scale_nm_ * j.col1.z};
  const double external_nm[device::kAxisCount] = {load_torque_nm.x + gravity_torque_nm.x,
                                                  load_torque_nm.y + gravity_torque_nm.y};

  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const AxisConstants& c = constants_[i];
    AxisRuntime& axis = axes_[i];
    const double theta = axis.angle_rad;
    const double omega = axis.velocity_rad_s;

    axis.motor_torque_nm = motor_torque_nm(i);
    double torque = c.ratio * axis.motor_torque_nm + external_nm[i];

    // Elastic end stops: a unilateral contact, it pushes but never pulls.
    if (theta > c.max_rad) {
      double stop_nm = -c.stop_stiffness_nm_per_rad * (theta - c.max_rad);
      if (options_.end_stop_damping) {
        stop_nm -= c.stop_damping_nm_s_per_rad * omega;
      }
      torque += std::min(stop_nm, 0.0);
    } else if (theta < c.min_rad) {
      double stop_nm = c.stop_stiffness_nm_per_rad * (c.min_rad - theta);
      if (options_.end_stop_damping) {
        stop_nm -= c.stop_damping_nm_s_per_rad * omega;
      }
      torque += std::max(stop_nm, 0.0);
    }

    axis.stuck = false;
    if (options_.friction) {
      torque -= c.viscous_nm_s_per_rad * omega;
      if (std::abs(omega) < axis.stick_band_rad_s) {
        // Karnopp: inside the zero-velocity band static friction holds the
        // axis unless the other torques exceed the breakaway torque.
        if (std::abs(torque) <= c.static_nm) {
          axis.stuck = true;
          axis.velocity_rad_s = 0.0;
          torque = 0.0;
        } else {
          torque -= c.coulomb_nm * sign(torque);
        }
      } else {
        torque -= c.coulomb_nm * sign(omega);
      }
    }
    axis.torque_nm = torque;
  }
}

void SimulatedLever::start_cycle(double dt_s) noexcept {
  const int substeps = model_.physics_substeps;
  if (dt_s != cycle_dt_s_) {
    epoch_time_s_ = truth_.time_s;
    steps_since_epoch_ = 0;
    cycle_dt_s_ = dt_s;
    step_s_ = dt_s / substeps;
    for (std::size_t i = 0; i < device::kAxisCount; ++i) {
      // Exact discretization of di/dt = w (i_ref - i) over one sub-step.
      axes_[i].current_alpha = -std::expm1(-constants_[i].bandwidth_rad_s * step_s_);
    }
  }

  // Delay line: the command held now takes effect command_delay_cycles later.
  const auto delay = static_cast<std::size_t>(model_.command_delay_cycles);
  const auto head = static_cast<std::size_t>(delay_head_);
  delay_line_[head] = enabled_ ? held_command_nm_ : std::array<double, device::kAxisCount>{};
  const std::array<double, device::kAxisCount> applied =
      delay_line_[(head + kDelayLineLength - delay) % kDelayLineLength];
  delay_head_ = static_cast<int>((head + 1) % kDelayLineLength);

  const double radius_m = lever_.radius_m();
  const double attached_mass_kg = load_ != nullptr ? load_->attached_mass_kg() : 0.0;
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const AxisConstants& c = constants_[i];
    AxisRuntime& axis = axes_[i];
    // Joint torque -> motor torque -> torque reference resolution -> current.
    double motor_nm = applied[i] / c.ratio;
    if (c.command_lsb_nm > 0.0) {
      motor_nm = c.command_lsb_nm * std::round(motor_nm / c.command_lsb_nm);
    }
    const double reference_a = enabled_ ? motor_nm / c.configured_torque_constant_nm_per_a : 0.0;
    axis.saturated = std::abs(reference_a) > c.peak_current_a;
    axis.current_reference_a = std::clamp(reference_a, -c.peak_current_a, c.peak_current_a);

    // The gripping hand's mass moves with the knob at distance R (exact at
    // the upright pose, see docs/simulator.md).
    axis.inertia_kg_m2 = c.joint_inertia_kg_m2 + attached_mass_kg * radius_m * radius_m;
    // Karnopp band wide enough that Coulomb friction cannot flip the velocity
    // across it in one sub-step (no chattering).
    axis.stick_band_rad_s =
        std::max(c.stick_velocity_rad_s, 2.0 * c.static_nm / axis.inertia_kg_m2 * step_s_);
  }
}

void SimulatedLever::advance(double dt_s) noexcept {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) {
    return;
  }
  start_cycle(dt_s);
  if (needs_evaluation_) {
    evaluate_torques(truth_.time_s);
    needs_evaluation_ = false;
  }

  const double h = step_s_;
  const double half_h = 0.5 * h;
  const int substeps = model_.physics_substeps;
  for (int step = 0; step < substeps; ++step) {
    // Velocity Verlet: half kick, drift, forces at the new pose, half kick.
    for (AxisRuntime& axis : axes_) {
      axis.velocity_rad_s += half_h * axis.torque_nm / axis.inertia_kg_m2;
      axis.angle_rad += h * axis.velocity_rad_s;
      axis.current_a += axis.current_alpha * (axis.current_reference_a - axis.current_a);
    }
    ++steps_since_epoch_;
    evaluate_torques(epoch_time_s_ + static_cast<double>(steps_since_epoch_) * h);
    for (AxisRuntime& axis : axes_) {
      axis.velocity_rad_s += half_h * axis.torque_nm / axis.inertia_kg_m2;
    }
  }
  truth_.time_s = epoch_time_s_ + static_cast<double>(steps_since_epoch_) * h;
  update_truth();
}

void SimulatedLever::update_truth() noexcept {
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const AxisRuntime& axis = axes_[i];
    AxisTruth& out = truth_.axes[i];
    out.angle_rad = axis.angle_rad;
    out.velocity_rad_s = axis.velocity_rad_s;
    out.current_a = axis.current_a;
    out.motor_torque_nm = axis.motor_torque_nm;
    out.joint_torque_nm = constants_[i].ratio * axis.motor_torque_nm;
    out.stuck = axis.stuck;
  }
  const kinematics::LeverPose at = lever_.pose({axes_[0].angle_rad, axes_[1].angle_rad});
  const Vec2 velocity{axes_[0].velocity_rad_s, axes_[1].velocity_rad_s};
  truth_.knob_position_m = kinematics::SphericalLever::knob_from_cartesian(at.position_m);
  truth_.knob_velocity_m_s = kinematics::SphericalLever::knob_velocity_at(at, velocity);
  truth_.load_force_n = load_force_n_;
}

double SimulatedLever::mechanical_energy_j() const noexcept {
  const double radius_m = lever_.radius_m();
  const double attached_mass_kg = load_ != nullptr ? load_->attached_mass_kg() : 0.0;
  double energy_j = 0.0;
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    const AxisModel& model_axis = model_.axes[i];
    const AxisConstants& c = constants_[i];
    const AxisRuntime& axis = axes_[i];
    const double inertia = c.joint_inertia_kg_m2 + attached_mass_kg * radius_m * radius_m;
    energy_j += 0.5 * inertia * axis.velocity_rad_s * axis.velocity_rad_s;

    // Cogging potential on the motor shaft, tau_cog = -dU/dtheta_m:
    // U = sum (a_k / h_k) cos(h_k theta_m + phi_k).
    const double theta_m = c.ratio * axis.angle_rad;
    for (const Harmonic& harmonic : model_axis.motor.cogging) {
      const double order = harmonic.cycles_per_motor_rev;
      energy_j += harmonic.amplitude / order * std::cos(order * theta_m + harmonic.phase_rad);
    }

    double penetration_rad = 0.0;
    if (axis.angle_rad > c.max_rad) {
      penetration_rad = axis.angle_rad - c.max_rad;
    } else if (axis.angle_rad < c.min_rad) {
      penetration_rad = c.min_rad - axis.angle_rad;
    }
    energy_j += 0.5 * c.stop_stiffness_nm_per_rad * penetration_rad * penetration_rad;
  }
  if (options_.gravity) {
    energy_j +=
        lever_.gravity_potential_j({axes_[0].angle_rad, axes_[1].angle_rad},
                                   model_.gravity.lever_mass_kg, model_.gravity.com_distance_m);
  }
  return energy_j;
}

}  // namespace gearshift::sim
