#include "gearshift/control/control_loop.hpp"

#include <algorithm>
#include <cmath>

#include "gearshift/core/smoothstep.hpp"

namespace gearshift::control {
namespace {

bool positive_finite(double value) noexcept { return std::isfinite(value) && value > 0.0; }

bool valid(const ControlConfig& config) noexcept {
  const SafetyLimits& l = config.limits;
  bool ok =
      positive_finite(config.rate_hz) && positive_finite(l.max_knob_force_n) &&
      std::isfinite(l.ramp_in_s) && l.ramp_in_s >= 0.0 && std::isfinite(l.stiff_headroom) &&
      l.stiff_headroom >= 0.0 && l.stiff_headroom < 1.0 && positive_finite(l.torque_fault_factor) &&
      std::isfinite(config.swap_blend_s) && config.swap_blend_s >= 0.0 &&
      positive_finite(config.watchdog.communication_timeout_s) &&
      config.watchdog.stale_readings > 0 && positive_finite(config.watchdog.max_position_step_m);
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    ok = ok && positive_finite(l.max_joint_torque_nm[i]) &&
         std::isfinite(l.max_torque_rate_nm_per_s[i]) && l.max_torque_rate_nm_per_s[i] >= 0.0;
  }
  return ok;
}

}  // namespace

const char* to_string(LifecycleState state) noexcept {
  switch (state) {
    case LifecycleState::Unconfigured:
      return "unconfigured";
    case LifecycleState::Inactive:
      return "inactive";
    case LifecycleState::Active:
      return "active";
    case LifecycleState::Fault:
      return "fault";
  }
  return "unknown";
}

ControlLoop::ControlLoop(device::Device& device, render::Renderer& renderer,
                         stability::StabilityFilter& stability,
                         std::array<estimation::VelocityEstimator*, device::kAxisCount> estimators,
                         const ControlConfig& config, TelemetryRing* telemetry)
    : device_(device),
      renderer_(&renderer),
      stability_(&stability),
      estimators_(estimators),
      config_(config),
      telemetry_(telemetry),
      lever_(device.capabilities().geometry),
      envelope_(lever_, config.limits),
      period_s_(1.0 / config.rate_hz),
      limits_update_(config.limits),
      command_delay_cycles_(std::clamp(device.capabilities().command_delay_cycles, 0,
                                       static_cast<int>(kCommandHistorySlots) - 2)) {
  envelope_.set_torque_coefficients(config_.torque_coefficient);
  if (!config_.ripple.empty()) {
    envelope_.set_ripple_compensator(&config_.ripple);
  }
}

bool ControlLoop::configure() noexcept {
  const LifecycleState now = state();
  if (now == LifecycleState::Inactive || now == LifecycleState::Active) {
    return true;
  }
  if (now == LifecycleState::Fault || !valid(config_)) {
    return false;
  }
  state_.store(LifecycleState::Inactive, std::memory_order_release);
  return true;
}

device::IoResult ControlLoop::enable(double time_s) noexcept {
  if (state() == LifecycleState::Fault) {
    return device::IoResult::Rejected;  // a latched fault needs an explicit reset()
  }
  if (!configure()) {
    return device::IoResult::Rejected;
  }
  const device::IoResult enabled = device_.enable();
  if (enabled != device::IoResult::Ok) {
    return enabled;
  }
  const device::IoResult first = device_.read(reading_);
  if (first != device::IoResult::Ok) {
    latch(FaultCause::DeviceReadFailed);
    return first;
  }
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    estimators_[i]->reset(reading_.axes[i].angle_rad);
  }
  config_.ripple.align(reading_);
  const Vec2 knob = lever_.knob_coordinates(reading_.joint_angles());
  stability_->reset(knob);
  method_history_.fill(Vec2{});
  last_fresh_s_ = time_s;
  last_sequence_ = reading_.sequence;
  last_sample_stamp_s_ = reading_.timestamp_s;
  repeated_readings_ = 0;
  previous_knob_m_ = knob;
  envelope_.arm(time_s);
  state_.store(LifecycleState::Active, std::memory_order_release);
  write_zero();
  return device::IoResult::Ok;
}

void ControlLoop::disable() noexcept {
  write_zero();
  envelope_.disarm();
  const bool was_active = state() == LifecycleState::Active;
  if (was_active) {
    state_.store(LifecycleState::Inactive, std::memory_order_release);
  }
  device_.disable();
  if (was_active) {
    record_zero_between_cycles();
  }
}

void ControlLoop::trip(FaultCause cause) noexcept {
  const bool newly_faulted = state() != LifecycleState::Fault;
  latch(cause);
  if (newly_faulted) {
    record_zero_between_cycles();
  }
  // Between cycles: the history ends with the row of the zero just written
  // (or with the last cycle when the loop was already in fault).
  history_frozen_.store(true, std::memory_order_release);
}

void ControlLoop::record_zero_between_cycles() noexcept {
  if (!ticked_ || in_tick_) {
    // Nothing was commanded yet: no row to close. Inside a tick (a disable
    // request taken at its start) the cycle's own row records the zero.
    return;
  }
  TelemetrySample sample = begin_row(last_tick_time_s_ + period_s_);
  sample.knob_position_m = counters_.last_knob_position_m;
  counters_.last_commanded_force_n = {};
  end_row(sample);  // the history is not frozen yet: this row ends it
}

TelemetrySample ControlLoop::begin_row(double time_s) noexcept {
  TelemetrySample sample{};
  sample.tick = next_row_++;
  sample.time_s = time_s;
  last_tick_time_s_ = time_s;
  for (std::size_t i = 0; i < device::kAxisCount; ++i) {
    sample.raw_counts[i] = reading_.axes[i].raw_counts;
    sample.joint_angle_rad[i] = reading_.axes[i].angle_rad;
  }
  return sample;
}

void ControlLoop::end_row(TelemetrySample& sample) noexcept {
  sample.fault = static_cast<std::uint8_t>(fault());
  remember(sample);
  last_sample_ = sample;
  if (telemetry_ != nullptr && !telemetry_->try_push(sample)) {
    ++counters_.telemetry_dropped;
  }
}

void ControlLoop::reset(double time_s) noexcept {
  if (state() != LifecycleState::Fault) {
    return;
  }
  // The operator's explicit reset reaches the drives first (CiA 402: the
  // reset edge); the enable below then waits for them (DriveStatus::enabling).
  device_.reset_faults();
  fault_.store(FaultCause::None, std::memory_order_release);
  history_count_ = 0;
  history_next_ = 0;
  history_frozen_.store(false, std::memory_order_release);
  state_.store(LifecycleState::Inactive, std::memory_order_release);
  // Re-enable starts from the measured position: estimators are re-primed
  // and forces ramp in again from zero.
  enable(time_s);
}

bool ControlLoop::request_renderer_swap(render::Renderer* next) noexcept {
  if (next == nullptr || retired_renderer_.load(std::memory_order_acquire) != nullptr) {
    return false;
  }
  render::Renderer* expected = nullptr;
  return pending_renderer_.compare_exchange_strong(expected, next, std::memory_order_acq_rel);
}

render::Renderer* ControlLoop::take_retired_renderer() noexcept {
  return retired_renderer_.exchange(nullptr, std::memory_order_acq_rel);
}

bool ControlLoop::request_stability_swap(stability::StabilityFilter* next) noexcept {
  if (next == nullptr || retired_stability_.load(std::memory_order_acquire) != nullptr) {
    return false;
  }
  stability::StabilityFilter* expected = nullptr;
  return pending_stability_.compare_exchange_strong(expected, next, std::memory_order_acq_rel);
}

stability::StabilityFilter* ControlLoop::take_retired_stability() noexcept {
  return retired_stability_.exchange(nullptr, std::memory_order_acq_rel);
}

void ControlLoop::take_stability_swap() noexcept {
  if (retired_stability_.load(std::memory_order_acquire) != nullptr) {
    return;  // the previous one has not been taken back yet
  }
  stability::StabilityFilter* next =
      pending_stability_.exchange(nullptr, std::memory_order_acq_rel);
  if (next == nullptr) {
    return;
  }
  next->reset(counters_.last_knob_position_m);
  stability::StabilityFilter* previous = stability_;
  stability_ = next;
  retired_stability_.store(previous, std::memory_order_release);
}

std::vector<TelemetrySample> ControlLoop::fault_history() const {
  std::vector<TelemetrySample> out;
  if (reset_requested_.load(std::memory_order_acquire) ||
      !history_frozen_.load(std::memory_order_acquire)) {
    return out;
  }
  out.reserve(history_count_);
  const std::size_t first =
      (history_next_ + kFaultHistoryCycles - history_count_) % kFaultHistoryCycles;
  for (std::size_t i = 0; i < history_count_; ++i) {
    out.push_back(history_[(first + i) % kFaultHistoryCycles]);
  }
  return out;
}

void ControlLoop::write_zero() noexcept { device_.write(device::TorqueCommand{}); }

void ControlLoop::latch(FaultCause cause) noexcept {
  // Zero torque first, then remember why. The first cause wins.
  write_zero();
  envelope_.disarm();
  if (fault() == FaultCause::None) {
    fault_.store(cause, std::memory_order_release);
    faults_latched_.fetch_add(1, std::memory_order_acq_rel);
  }
  state_.store(LifecycleState::Fault, std::memory_order_release);
}

void ControlLoop::remember(const TelemetrySample& sample) noexcept {
  if (history_frozen_.load(std::memory_order_relaxed)) {
    return;
  }
  history_[history_next_] = sample;
  history_next_ = (history_next_ + 1) % kFaultHistoryCycles;
  history_count_ = std::min(history_count_ + 1, kFaultHistoryCycles);
  if (fault() != FaultCause::None) {
    history_frozen_.store(true, std::memory_order_release);
  }
}

void ControlLoop::take_requests(double time_s) noexcept {
  const auto trip_cause = static_cast<FaultCause>(pending_trip_.exchange(0));
  if (trip_cause != FaultCause::None) {
    latch(trip_cause);
  }
  const std::uint8_t request = pending_request_.exchange(kRequestNone);
  switch (request) {
    case kRequestEnable:
      enable(time_s);
      break;
    case kRequestDisable:
      disable();
      break;
    case kRequestReset:
      reset(time_s);
      break;
    default:
      break;
  }
  if (request != kRequestNone) {
    // Whatever was taken (a later request may have replaced a reset), the
    // history is consistent again.
    reset_requested_.store(false, std::memory_order_release);
  }
  SafetyLimits limits{};
  if (limits_update_.take(limits)) {
    envelope_.set_limits(limits);
  }
}

void ControlLoop::take_renderer_swap(double time_s) noexcept {
  if (blend_from_ != nullptr) {
    return;  // one swap at a time
  }
  render::Renderer* next = pending_renderer_.exchange(nullptr, std::memory_order_acq_rel);
  if (next == nullptr) {
    return;
  }
  blend_from_ = renderer_;
  renderer_ = next;
  blend_start_s_ = time_s;
}

double ControlLoop::sample_interval_s() noexcept {
  // Whole control periods between this fresh reading and the previous one,
  // by the device's own timestamps: a reading a bus lost in between (its
  // cycle wrote zero) leaves a gap of two or more periods, over which the
  // knob moved on; differencing over one period would multiply its speed
  // (and trip the velocity watchdog). Rounding to whole periods keeps a
  // wall-clock timestamp's wake-up jitter out of the estimate.
  const double elapsed_s = reading_.timestamp_s - last_sample_stamp_s_;
  last_sample_stamp_s_ = reading_.timestamp_s;
  if (!std::isfinite(elapsed_s) || elapsed_s <= 0.0) {
    return period_s_;
  }
  const double max_periods =
      std::max(1.0, std::ceil(config_.watchdog.communication_timeout_s / period_s_) + 1.0);
  return period_s_ * std::clamp(std::round(elapsed_s / period_s_), 1.0, max_periods);
}

void ControlLoop::tick(double time_s) noexcept {
  in_tick_ = true;
  take_requests(time_s);
  take_renderer_swap(time_s);
  take_stability_swap();

  ++counters_.ticks;
  ticked_ = true;

  // read (a fieldbus device exchanges its frame first: what the last cycle
  // wrote goes out, this cycle's inputs come back)
  device_.exchange();
  const device::IoResult read_result = device_.read(reading_);
  TelemetrySample sample = begin_row(time_s);
  if (reading_.knob_force_valid) {
    sample.sensor_force_n = reading_.knob_force_n;
    sample.flags |= kFlagSensorValid;
  }

  bool run = state() == LifecycleState::Active;
  const WatchdogConfig& watchdog = config_.watchdog;
  if (run) {
    bool fresh = false;
    if (read_result == device::IoResult::Ok) {
      if (reading_.sequence == last_sequence_) {
        if (++repeated_readings_ >= watchdog.stale_readings) {
          latch(FaultCause::StaleData);
          run = false;
        }
      } else {
        repeated_readings_ = 0;
        last_sequence_ = reading_.sequence;
        fresh = true;
      }
    } else if (read_result != device::IoResult::Timeout) {
      latch(FaultCause::DeviceReadFailed);
      run = false;
    }
    if (run && fresh) {
      last_fresh_s_ = time_s;
    } else if (run) {
      // No fresh data this cycle: zero torque (never the last command), and
      // a fault once the silence lasts longer than the timeout.
      ++counters_.missed_readings;
      if (time_s - last_fresh_s_ > watchdog.communication_timeout_s) {
        latch(FaultCause::DeviceTimeout);
      }
      run = false;
      sample.flags |= kFlagMissedReading;
    }
  }
  if (run) {
    bool enabling = false;
    for (const device::AxisReading& axis : reading_.axes) {
      const device::DriveStatus& status = axis.status;
      if (status.fault) {
        latch(FaultCause::DriveFault);
        run = false;
        break;
      }
      if (status.feedback_frozen) {
        latch(FaultCause::FeedbackFrozen);
        run = false;
        break;
      }
      if (status.enabling) {
        enabling = true;
      } else if (!status.enabled) {
        latch(FaultCause::DriveDisabled);
        run = false;
        break;
      }
      if (status.current_limited) {
        sample.flags |= kFlagCurrentLimited;
      }
    }
    if (run && enabling) {
      // The drives are still on their way to enabled: zero torque, and the
      // soft start begins only once they all are (it restarts each cycle),
      // from estimators and a stability method primed where the knob is.
      envelope_.arm(time_s);
      ++counters_.enabling_cycles;
      const kinematics::JointAngles at = reading_.joint_angles();
      if (std::isfinite(at.theta1_rad) && std::isfinite(at.theta2_rad)) {
        estimators_[0]->reset(at.theta1_rad);
        estimators_[1]->reset(at.theta2_rad);
        last_sample_stamp_s_ = reading_.timestamp_s;
        previous_knob_m_ = lever_.knob_coordinates(at);
        stability_->reset(previous_knob_m_);
      }
      method_history_.fill(Vec2{});
      run = false;
    }
  }
  const kinematics::JointAngles angles = reading_.joint_angles();
  if (run && !(std::isfinite(angles.theta1_rad) && std::isfinite(angles.theta2_rad))) {
    latch(FaultCause::NonFiniteState);
    run = false;
  }
  Vec2 knob_m{};
  double sample_dt_s = period_s_;
  if (run) {
    knob_m = lever_.knob_coordinates(angles);
    // The knob can move this far per period: after readings a bus lost, as
    // many times as periods have passed.
    sample_dt_s = sample_interval_s();
    if (norm(knob_m - previous_knob_m_) >
        watchdog.max_position_step_m * (sample_dt_s / period_s_)) {
      latch(FaultCause::EncoderSpike);
      run = false;
    }
    previous_knob_m_ = knob_m;
  }

  if (run) {
    // estimate
    const Vec2 joint_velocity{estimators_[0]->update(angles.theta1_rad, sample_dt_s),
                              estimators_[1]->update(angles.theta2_rad, sample_dt_s)};
    const render::KnobState knob{time_s, knob_m, lever_.knob_velocity(angles, joint_velocity)};
    // render (blending out a swapped renderer) -> stability
    // Each renderer's force, the part the stability method controls, and its
    // stiff part (walls, end stops), which may use the envelope's headroom.
    struct Parts {
      Vec2 force;
      Vec2 controlled;
      Vec2 stiff;
    };
    const auto render_parts = [&](render::Renderer& r) {
      Parts parts{};
      parts.force = r.render(knob);
      const bool has_stiff = r.has_stiff_part();
      parts.stiff = has_stiff ? r.stiff_force_n() : Vec2{};
      parts.controlled = config_.stabilize_stiff_part_only && has_stiff ? parts.stiff : parts.force;
      return parts;
    };
    Parts parts = render_parts(*renderer_);
    if (blend_from_ != nullptr) {
      const double w = config_.swap_blend_s > 0.0
                           ? smoothstep((time_s - blend_start_s_) / config_.swap_blend_s)
                           : 1.0;
      const Parts old = render_parts(*blend_from_);
      parts.force = old.force * (1.0 - w) + parts.force * w;
      parts.controlled = old.controlled * (1.0 - w) + parts.controlled * w;
      parts.stiff = old.stiff * (1.0 - w) + parts.stiff * w;
      sample.flags |= kFlagSwapBlending;
      if (w >= 1.0) {
        retired_renderer_.store(blend_from_, std::memory_order_release);
        blend_from_ = nullptr;
        ++counters_.swaps;
      }
    }
    const Vec2 rendered = parts.force;
    const Vec2 controlled = parts.controlled;
    const Vec2 bypass = rendered - controlled;
    const stability::StabilityInput stability_input{
        knob, controlled, method_history_[static_cast<std::size_t>(command_delay_cycles_)],
        period_s_, renderer_->context()};
    const Vec2 stabilized = stability_->apply(stability_input);
    if (stabilized.x != controlled.x || stabilized.y != controlled.y) {
      sample.flags |= kFlagStabilityActive;
    }
    // safety envelope (gravity compensation opposes the lever's weight)
    const GravityCompensation& g = config_.gravity;
    const Vec2 gravity_compensation =
        g.enabled ? -lever_.gravity_joint_torque(angles, g.lever_mass_kg, g.com_distance_m)
                  : Vec2{};
    EnvelopeInput envelope_input{};
    envelope_input.time_s = time_s;
    envelope_input.period_s = period_s_;
    envelope_input.angles = angles;
    envelope_input.joint_velocity_rad_s = joint_velocity;
    envelope_input.knob_position_m = knob.position_m;
    envelope_input.knob_velocity_m_s = knob.velocity_m_s;
    // With the method on the stiff part only, that part leaves it as
    // `stabilized`; with the method on everything, the stiff part is taken as
    // rendered and the method's change goes with the rest.
    const bool split = config_.stabilize_stiff_part_only && renderer_->has_stiff_part();
    envelope_input.stiff_force_n = split ? stabilized : parts.stiff;
    envelope_input.soft_force_n = split ? bypass : stabilized - parts.stiff;
    envelope_input.gravity_torque_nm = gravity_compensation;
    const EnvelopeOutput out = envelope_.apply(envelope_input);

    sample.joint_velocity_rad_s = {joint_velocity.x, joint_velocity.y};
    sample.knob_position_m = knob.position_m;
    sample.knob_velocity_m_s = knob.velocity_m_s;
    sample.rendered_force_n = rendered;
    sample.ramp_scale = out.ramp_scale;
    if (out.force_clamped) {
      sample.flags |= kFlagForceClamped;
    }
    if (out.torque_clamped) {
      sample.flags |= kFlagTorqueClamped;
    }
    if (out.motion_limited || out.slew_limited) {
      sample.flags |= kFlagMotionLimited;
    }
    counters_.last_knob_position_m = knob.position_m;
    // Whatever is written below (or zero on a fault) is what the drives
    // will hold; shift the history before knowing it.
    std::copy_backward(method_history_.begin(), method_history_.end() - 1, method_history_.end());
    method_history_[0] = Vec2{};

    // write
    if (out.fault != FaultCause::None) {
      latch(out.fault);
      counters_.last_commanded_force_n = {};
    } else if (device_.write(out.command) != device::IoResult::Ok) {
      latch(FaultCause::DeviceWriteFailed);
      counters_.last_commanded_force_n = {};
    } else {
      sample.commanded_force_n = out.knob_force_n;
      sample.joint_torque_nm = out.command.joint_torque_nm;
      counters_.last_commanded_force_n = out.knob_force_n;
      method_history_[0] = out.knob_force_n - bypass;
      const double magnitude = norm(out.knob_force_n);
      if (magnitude > counters_.max_commanded_force_n) {
        counters_.max_commanded_force_n = magnitude;
      }
    }
  } else {
    // Not active, faulted or without fresh data: the only command ever
    // written is zero.
    write_zero();
    envelope_.note_zero_written();
    counters_.last_commanded_force_n = {};
    if (std::isfinite(angles.theta1_rad) && std::isfinite(angles.theta2_rad)) {
      sample.knob_position_m = lever_.knob_coordinates(angles);
      counters_.last_knob_position_m = sample.knob_position_m;
    }
  }
  end_row(sample);
  in_tick_ = false;
}

}  // namespace gearshift::control
