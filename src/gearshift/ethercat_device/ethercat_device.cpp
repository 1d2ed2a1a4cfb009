#include "gearshift/ethercat_device/ethercat_device.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>

#include <fmt/format.h>

#include "gearshift/core/constants.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/ethercat/raw_socket_transport.hpp"
#include "gearshift/ethercat_device/akd_slave_config.hpp"
#include "gearshift/ethercat_master/monotonic_sleep.hpp"

namespace gearshift::ethercat_device {

namespace master = ethercat::master;
using cia402::AxisCondition;

namespace {

// How long the non-real-time side waits for a running cycle to end before
// it gives up taking the cycles back (a cycle takes at most its receive
// window, 4 ms at the slowest rate).
constexpr std::int64_t kTakeBackTimeoutNs = 2'000'000'000;
constexpr std::int64_t kPollNs = 20'000;

int cycles_for(double seconds, double period_s, int at_least) noexcept {
  const double cycles = std::ceil(seconds / period_s - 1e-9);
  if (!std::isfinite(cycles) || cycles > 1e9) {
    return 1'000'000'000;
  }
  return std::max(static_cast<int>(cycles), at_least);
}

bool is_fault(AxisCondition condition) noexcept {
  return condition == AxisCondition::Fault || condition == AxisCondition::EnableTimedOut ||
         condition == AxisCondition::ModeNotConfirmed;
}

bool is_enabling(AxisCondition condition) noexcept {
  return condition == AxisCondition::Enabling || condition == AxisCondition::FaultResetting;
}

// Relative difference beyond which a figure the drive reports is said to
// differ from the preset's (both are rounded to the drive's units).
constexpr double kFigureTolerance = 0.005;

bool differs(double drive, double preset) noexcept {
  return std::abs(drive - preset) > kFigureTolerance * std::max(std::abs(preset), 1e-12);
}

}  // namespace

EthercatDevice::EthercatDevice(Passkey /*unused*/, std::unique_ptr<ethercat::Transport> owned,
                               ethercat::Transport& transport, std::string interface_name,
                               const sim::LeverModel& preset,
                               const EthercatDeviceSettings& settings)
    : settings_(settings),
      interface_name_(std::move(interface_name)),
      preset_name_(preset.name),
      owned_transport_(std::move(owned)),
      master_(transport, interface_name_, settings.master),
      preset_(preset),
      capabilities_(preset.capabilities()) {
  capabilities_.name = "ethercat:" + interface_name_;
  capabilities_.description = fmt::format(
      "Kollmorgen AKD drives on EtherCAT ({}), CiA 402 cyclic synchronous torque, "
      "with the lever of preset {}: {}",
      interface_name_, preset.name, preset.description);
  capabilities_.supported_cycle_times_s = akd_cycle_times(preset.supported_cycle_times_s);
  capabilities_.command_delay_cycles = preset.command_delay_cycles;
  // Nothing on the bus measures the knob force (the AKDs' analog inputs are
  // not mapped).
  capabilities_.has_knob_force_sensor = false;
}

EthercatDevice::~EthercatDevice() {
  shutdown();
  // shutdown() joined the keep-alive; a device whose open() failed before
  // starting it has none.
  if (keep_alive_.joinable()) {
    {
      const std::lock_guard lock(park_mutex_);
      stop_keep_alive_ = true;
    }
    park_.notify_all();
    keep_alive_.join();
  }
}

void EthercatDevice::open() {
  if (!(std::isfinite(settings_.rate_hz) && settings_.rate_hz > 0.0)) {
    throw InputError(
        "--rate", fmt::format("expected a positive control rate in Hz, got {}", settings_.rate_hz));
  }
  cycle_ns_ = std::llround(1e9 / settings_.rate_hz);
  period_s_ = static_cast<double>(cycle_ns_) * 1e-9;
  check_cycle_time(cycle_ns_, preset_.supported_cycle_times_s);
  if (!(settings_.torque_limit_fraction > 0.0 && settings_.torque_limit_fraction <= 1.0)) {
    throw InputError("torque limit fraction",
                     fmt::format("expected a number in (0, 1] of the preset's peak torque, got {}",
                                 settings_.torque_limit_fraction));
  }
  const double watchdog_100us = std::round(settings_.sm_watchdog_s * 1e4);
  if (!(watchdog_100us * 1e5 >= 3.0 * static_cast<double>(cycle_ns_) &&
        watchdog_100us * 1e5 <= static_cast<double>(master::kMaxSmWatchdogNs))) {
    throw InputError(
        "SM watchdog",
        fmt::format("expected three cycles ({:g} ms) to 100 ms, got {:g} ms",
                    3e-6 * static_cast<double>(cycle_ns_), settings_.sm_watchdog_s * 1e3));
  }
  if (settings_.keep_alive) {
    realtime::validate(settings_.keep_alive_realtime);
  }

  master_.scan();
  check_akd_bus(master_.slaves(), interface_name_);

  master::BusConfig config;
  config.cycle_time_ns = cycle_ns_;
  config.receive_window_ns = settings_.receive_window_ns;
  config.supervision = settings_.supervision;
  config.dc = settings_.dc;
  for (std::size_t i = 0; i < kDriveCount; ++i) {
    const device::AxisCapabilities& axis = capabilities_.axes[i];
    Drive& drive = drives_[i];
    drive.ratio = axis.transmission_ratio;
    drive.zero_count = preset_.axes[i].encoder.initial_count;
    drive.peak_limit_nm = axis.peak_motor_torque_nm * settings_.torque_limit_fraction;
    // 0x6072 in per mille of the rated torque the preset gives (the drive's
    // own 0x6076 is read once the bus is up; see read_drive_figures()).
    const double per_mille = std::floor(drive.peak_limit_nm / axis.rated_motor_torque_nm * 1000.0);
    drive.written_limit_per_mille = static_cast<std::uint16_t>(std::clamp(per_mille, 1.0, 32767.0));
    AkdDriveSettings akd_settings;
    akd_settings.cycle_time_ns = cycle_ns_;
    akd_settings.max_torque_per_mille = drive.written_limit_per_mille;
    akd_settings.sm_watchdog_100us = static_cast<std::uint16_t>(watchdog_100us);
    config.slaves.push_back(akd_slave_config(akd_settings));

    cia402::AxisSettings axis_settings;
    axis_settings.mode = akd::kCyclicSynchronousTorque;
    axis_settings.settle_cycles = 2;
    axis_settings.enable_timeout_cycles = cycles_for(settings_.enable_timeout_s, period_s_, 1);
    axis_settings.mode_confirm_timeout_cycles =
        cycles_for(settings_.mode_confirm_timeout_s, period_s_, 1);
    axis_settings.fault_reset_hold_cycles = cycles_for(settings_.fault_reset_hold_s, period_s_, 4);
    axis_settings.fault_reset_timeout_cycles =
        cycles_for(settings_.fault_reset_timeout_s, period_s_, 1);
    drive.axis = cia402::Axis(axis_settings);
    drive.freeze = FeedbackFreezeDetector(settings_.freeze, period_s_);
  }
  master_.configure(std::move(config));
  bring_up_ = master_.bring_up_to(ethercat::AlState::op);
  exchange_ = &master_.cyclic();
  opened_ = true;
  for (std::size_t i = 0; i < kDriveCount; ++i) {
    drives_[i].at = locate_akd_objects(exchange_->layout().slaves[i]);
  }

  // From here the process data must keep running: the drives supervise
  // their setpoints in OP.
  if (settings_.keep_alive) {
    exchange_->set_runner_active(true);
    owner_.store(kKeepAlive, std::memory_order_release);
    keep_alive_ = std::thread([this] { keep_alive_main(); });
  }
  const std::lock_guard lock(bus_mutex_);
  read_drive_figures();
  ready_.store(true, std::memory_order_release);
  // A first reading before anyone reads: ControlLoop::enable() reads at once.
  if (!settings_.keep_alive) {
    cycle(false);
    return;
  }
  const std::int64_t deadline = ethercat::monotonic_now_ns() + kTakeBackTimeoutNs;
  while (ready_cycles_.load(std::memory_order_acquire) == 0) {
    if (ethercat::monotonic_now_ns() > deadline) {
      throw master::Error(fmt::format("{}: the keep-alive ran no cycle within {} ms of OP",
                                      interface_name_, kTakeBackTimeoutNs / 1'000'000));
    }
    master::sleep_for_ns(kPollNs);
  }
}

void EthercatDevice::read_drive_figures() {
  for (std::size_t i = 0; i < kDriveCount; ++i) {
    Drive& drive = drives_[i];
    const master::SlaveInfo& slave = master_.slaves()[i];
    const std::string name =
        fmt::format("{} ({})", drive_name(i), master::slave_label(slave.address()));
    master::SdoClient& sdo = master_.sdo(i);
    const auto display = sdo.read<std::int8_t>({akd::kModesDisplay, 0});
    if (display != akd::kCyclicSynchronousTorque) {
      throw master::Error(fmt::format(
          "{}: 0x6060 = {} ({}) written, but 0x6061 displays {} ({}): the drive refuses the mode",
          name, akd::kCyclicSynchronousTorque,
          mode_of_operation_name(akd::kCyclicSynchronousTorque), display,
          mode_of_operation_name(display)));
    }
    const device::AxisCapabilities& axis = capabilities_.axes[i];
    const auto rated_mnm = sdo.read<std::uint32_t>({akd::kRatedTorque, 0});
    const auto increments = sdo.read<std::uint32_t>({akd::kPositionEncoderResolution, 1});
    const auto revolutions = sdo.read<std::uint32_t>({akd::kPositionEncoderResolution, 2});
    drive.scaling.rated_torque_nm = axis.rated_motor_torque_nm;
    if (rated_mnm == 0) {
      warnings_.push_back(
          fmt::format("{}: rated torque 0x6076 reads 0 mN*m; converting with the preset's {:g} N*m",
                      name, axis.rated_motor_torque_nm));
    } else {
      drive.scaling.rated_torque_nm = rated_mnm * 1e-3;
      if (differs(drive.scaling.rated_torque_nm, axis.rated_motor_torque_nm)) {
        warnings_.push_back(fmt::format(
            "{}: rated torque 0x6076 = {} mN*m, the preset says {:g} N*m; torque is converted "
            "with the drive's figure",
            name, rated_mnm, axis.rated_motor_torque_nm));
      }
    }
    drive.scaling.counts_per_rev = axis.encoder_counts_per_motor_rev;
    if (increments == 0 || revolutions == 0) {
      warnings_.push_back(fmt::format(
          "{}: encoder resolution 0x608F reads {} increments per {} revolutions; using the "
          "preset's {:g} counts per motor turn",
          name, increments, revolutions, axis.encoder_counts_per_motor_rev));
    } else {
      drive.scaling.counts_per_rev = static_cast<double>(increments) / revolutions;
      if (differs(drive.scaling.counts_per_rev, axis.encoder_counts_per_motor_rev)) {
        warnings_.push_back(fmt::format(
            "{}: encoder resolution 0x608F = {} increments per {} revolutions, the preset says "
            "{:g} counts per motor turn; positions are converted with the drive's figure",
            name, increments, revolutions, axis.encoder_counts_per_motor_rev));
      }
    }
    // What the master clamps to: the limit written, and never more than the
    // preset's peak x fraction in N*m with the drive's own rated torque.
    const double own = std::floor(drive.peak_limit_nm / drive.scaling.rated_torque_nm * 1000.0);
    drive.limit_per_mille = static_cast<std::uint16_t>(
        std::clamp(own, 0.0, static_cast<double>(drive.written_limit_per_mille)));
    drive.counts_per_rad = drive.scaling.counts_per_rev / kTwoPi;
    drive.joint_rad_per_count = kTwoPi / (drive.scaling.counts_per_rev * drive.ratio);
  }
}

// --- the cycle ---------------------------------------------------------------

void EthercatDevice::apply_requests(bool keep_alive) noexcept {
  if (keep_alive) {
    for (Drive& drive : drives_) {
      if (drive.enable_requested) {
        drive.axis.request_disable();
        drive.enable_requested = false;
      }
    }
  } else {
    const std::uint32_t command = command_.load(std::memory_order_acquire);
    if (command != applied_command_) {
      applied_command_ = command;
      const bool enable = (command & 1U) != 0;
      for (Drive& drive : drives_) {
        if (enable) {
          drive.axis.request_enable();
        } else {
          drive.axis.request_disable();
        }
        drive.enable_requested = enable;
      }
    }
  }
  const std::uint32_t resets = reset_requests_.load(std::memory_order_acquire);
  if (resets != applied_resets_) {
    applied_resets_ = resets;
    for (Drive& drive : drives_) {
      if (drive.axis.condition() == AxisCondition::Fault) {
        drive.axis.request_fault_reset();
      }
    }
  }
}

void EthercatDevice::decode(Drive& drive, std::size_t position) noexcept {
  drive.inputs = decode_akd_inputs(exchange_->slave_inputs(position), drive.at);
  drive.axis.step(drive.inputs.statusword, drive.inputs.mode_display);
  const std::int32_t raw = drive.inputs.position_counts;
  if (!drive.have_position) {
    // The representative of the 32-bit count nearest the lever's centre.
    const auto zero = static_cast<std::uint32_t>(drive.zero_count);
    drive.unwrapped =
        drive.zero_count + static_cast<std::int32_t>(static_cast<std::uint32_t>(raw) - zero);
    drive.have_position = true;
  } else {
    // Consecutive reads differ by far less than 2^31 counts: the 32-bit
    // difference unwraps the register exactly.
    drive.unwrapped += static_cast<std::int32_t>(static_cast<std::uint32_t>(raw) -
                                                 static_cast<std::uint32_t>(drive.last_raw));
  }
  drive.last_raw = raw;
  const double velocity_counts_per_s =
      akd::velocity_rad_s(drive.inputs.velocity_units, drive.scaling) * drive.counts_per_rad;
  drive.freeze.update(raw, velocity_counts_per_s);

  device::AxisReading& axis = reading_.axes[position];
  axis.raw_counts = raw;
  axis.angle_rad =
      static_cast<double>(drive.unwrapped - drive.zero_count) * drive.joint_rad_per_count;
  axis.motor_torque_actual_nm = akd::torque_nm(drive.inputs.torque_actual_per_mille, drive.scaling);
  device::DriveStatus& status = axis.status;
  const AxisCondition condition = drive.axis.condition();
  status.enabled = drive.axis.torque_allowed();
  status.enabling = is_enabling(condition);
  status.fault = is_fault(condition);
  status.fault_code = status.fault ? drive.inputs.error_code : 0;
  status.current_limited = drive.clamped;
  status.feedback_frozen = drive.freeze.frozen();
}

void EthercatDevice::cycle(bool keep_alive) noexcept {
  const std::int64_t now_ns = ethercat::monotonic_now_ns();
  const bool ready = ready_.load(std::memory_order_acquire);
  if (ready) {
    apply_requests(keep_alive);
  }
  for (std::size_t i = 0; i < kDriveCount; ++i) {
    Drive& drive = drives_[i];
    std::int16_t target = 0;
    drive.clamped = false;
    if (ready && !keep_alive && drive.axis.torque_allowed()) {
      const double motor_nm =
          drive.staged_joint_torque_nm.load(std::memory_order_relaxed) / drive.ratio;
      target = akd::torque_per_mille(motor_nm, drive.scaling, drive.limit_per_mille);
      drive.clamped =
          std::abs(motor_nm) / drive.scaling.rated_torque_nm * 1000.0 > drive.limit_per_mille + 0.5;
    }
    drive.target_per_mille = target;
    encode_akd_outputs(exchange_->slave_outputs(i), drive.at, drive.axis.last_controlword(),
                       target);
  }
  const master::CycleResult result = exchange_->run_cycle(now_ns);
  const bool fresh = result.returned && result.working_counters_ok;
  if (fresh && ready) {
    for (std::size_t i = 0; i < kDriveCount; ++i) {
      decode(drives_[i], i);
    }
    ++sequence_;
    reading_.sequence = sequence_;
    reading_.timestamp_s = static_cast<double>(now_ns) * 1e-9;
    reading_.knob_force_valid = false;
  } else if (fresh) {
    // Before the scaling is read: the axes follow the drives, nothing is
    // converted yet.
    for (std::size_t i = 0; i < kDriveCount; ++i) {
      drives_[i].inputs = decode_akd_inputs(exchange_->slave_inputs(i), drives_[i].at);
      drives_[i].axis.step(drives_[i].inputs.statusword, drives_[i].inputs.mode_display);
    }
  }
  Outcome outcome;
  outcome.reading = reading_;
  outcome.result = result.fault != master::BusFault::none ? device::IoResult::CommunicationError
                   : fresh                                ? device::IoResult::Ok
                                                          : device::IoResult::Timeout;
  outcomes_.publish(outcome);
  publish_status(!keep_alive);
  if (ready) {
    ready_cycles_.fetch_add(1, std::memory_order_acq_rel);
  }
}

void EthercatDevice::publish_status(bool control_thread) noexcept {
  const master::BusDiagnostics& bus = exchange_->diagnostics();
  EthercatDeviceStatus& s = status_scratch_;
  s.control_thread = control_thread;
  s.cycles = bus.cycles;
  s.frames_returned = bus.frames_returned;
  s.frames_lost = bus.frames_lost();
  s.frames_late = bus.frames_late;
  s.wkc_mismatches = bus.wkc_mismatches;
  s.round_trip_p50_us = static_cast<double>(bus.round_trip.p50_ns) * 1e-3;
  s.round_trip_p99_us = static_cast<double>(bus.round_trip.p99_ns) * 1e-3;
  s.round_trip_max_us = static_cast<double>(bus.round_trip.max_ns) * 1e-3;
  s.bus_fault = bus.fault;
  for (std::size_t i = 0; i < kDriveCount; ++i) {
    const Drive& drive = drives_[i];
    DriveSnapshot& d = s.drives[i];
    d.state = drive.axis.state();
    d.condition = drive.axis.condition();
    d.statusword = drive.inputs.statusword;
    d.controlword = drive.axis.last_controlword();
    d.error_code = drive.inputs.error_code;
    d.mode_display = drive.inputs.mode_display;
    d.position_counts = drive.inputs.position_counts;
    d.target_torque_per_mille = drive.target_per_mille;
    d.torque_actual_per_mille = drive.inputs.torque_actual_per_mille;
    d.feedback_frozen = drive.freeze.frozen();
  }
  statuses_.publish(s);
}

void EthercatDevice::exchange() noexcept {
  std::uint8_t state = owner_.load(std::memory_order_acquire);
  const std::uint8_t owner = state & kOwnerMask;
  if (owner == kManual) {
    cycle(false);
    exchange_skipped_ = false;
    return;
  }
  const bool may_take = (state & kBusy) == 0 &&
                        (owner == kControl || (owner == kKeepAlive && (state & kHandover) != 0));
  if (may_take && owner_.compare_exchange_strong(state, static_cast<std::uint8_t>(kControl | kBusy),
                                                 std::memory_order_acq_rel)) {
    cycle(false);
    owner_.store(kControl, std::memory_order_release);
    exchange_skipped_ = false;
    return;
  }
  // The keep-alive runs the cycles (or is in the middle of the one before
  // the takeover): no frame for this tick.
  exchange_skipped_ = true;
}

device::IoResult EthercatDevice::read(device::DeviceReading& out) noexcept {
  outcomes_.take(read_cache_);
  out = read_cache_.reading;
  return exchange_skipped_ ? device::IoResult::Timeout : read_cache_.result;
}

device::IoResult EthercatDevice::write(const device::TorqueCommand& command) noexcept {
  for (const double torque : command.joint_torque_nm) {
    if (!std::isfinite(torque)) {
      stage_zero();
      return device::IoResult::Rejected;
    }
  }
  for (std::size_t i = 0; i < kDriveCount; ++i) {
    drives_[i].staged_joint_torque_nm.store(command.joint_torque_nm[i], std::memory_order_relaxed);
  }
  return device::IoResult::Ok;
}

void EthercatDevice::stage_zero() noexcept {
  for (Drive& drive : drives_) {
    drive.staged_joint_torque_nm.store(0.0, std::memory_order_relaxed);
  }
}

void EthercatDevice::post_command(bool enable) noexcept {
  std::uint32_t command = command_.load(std::memory_order_relaxed);
  std::uint32_t next = 0;
  do {
    next = (((command >> 1) + 1) << 1) | (enable ? 1U : 0U);
  } while (!command_.compare_exchange_weak(command, next, std::memory_order_acq_rel));
}

device::IoResult EthercatDevice::enable() noexcept {
  stage_zero();
  if (exchange_ != nullptr && exchange_->fault() != master::BusFault::none) {
    return device::IoResult::CommunicationError;
  }
  post_command(true);
  return device::IoResult::Ok;
}

device::IoResult EthercatDevice::disable() noexcept {
  stage_zero();
  post_command(false);
  return device::IoResult::Ok;
}

void EthercatDevice::reset_faults() noexcept {
  reset_requests_.fetch_add(1, std::memory_order_acq_rel);
}

// --- the keep-alive and the hand-over -------------------------------------------

void EthercatDevice::keep_alive_main() noexcept {
  try {
    realtime::RealtimeReport report =
        realtime::make_current_thread_realtime(settings_.keep_alive_realtime);
    const std::lock_guard lock(park_mutex_);
    keep_alive_report_ = std::move(report);
  } catch (...) {
    // Normal scheduling then (the settings were validated in open()).
  }
  std::int64_t next = ethercat::monotonic_now_ns();
  while (!stopping_.load(std::memory_order_acquire)) {
    std::uint8_t state = owner_.load(std::memory_order_acquire);
    if ((state & kOwnerMask) != kKeepAlive) {
      // The control thread runs the cycles: wait for them to come back.
      std::unique_lock lock(park_mutex_);
      park_.wait(lock, [&] {
        return stop_keep_alive_ ||
               (owner_.load(std::memory_order_acquire) & kOwnerMask) == kKeepAlive;
      });
      next = ethercat::monotonic_now_ns();
      continue;
    }
    // Only this thread sets the busy bit while it owns the cycles; the CAS
    // fails only when the hand-over bit changed meanwhile.
    bool ran = false;
    for (int attempt = 0; attempt < 4 && !ran; ++attempt) {
      if ((state & kOwnerMask) != kKeepAlive) {
        break;
      }
      if (owner_.compare_exchange_weak(state, static_cast<std::uint8_t>(state | kBusy),
                                       std::memory_order_acq_rel)) {
        cycle(true);
        owner_.fetch_and(static_cast<std::uint8_t>(~kBusy), std::memory_order_acq_rel);
        ran = true;
      }
    }
    // A hand-over was asked for: give the cycles to the control thread now,
    // between two of this thread's cycles, and park. Left to the control
    // thread's ticks to find this one idle, two threads on the same period
    // can keep meeting inside this one's busy window (the receive wait) for
    // as long as their phases stay put: 12 ms of ticks without a frame were
    // seen, past the control loop's communication timeout.
    std::uint8_t after = owner_.load(std::memory_order_acquire);
    while ((after & kOwnerMask) == kKeepAlive && (after & kHandover) != 0 && (after & kBusy) == 0) {
      if (owner_.compare_exchange_weak(after, kControl, std::memory_order_acq_rel)) {
        break;
      }
    }
    if ((owner_.load(std::memory_order_acquire) & kOwnerMask) != kKeepAlive) {
      continue;  // parks at the top
    }
    next += cycle_ns_;
    const std::int64_t now = ethercat::monotonic_now_ns();
    if (next <= now) {
      // Overrun (the host held the thread off): skip the deadlines already
      // past instead of running them back to back.
      next = now + cycle_ns_ - (now - next) % cycle_ns_;
    }
    master::sleep_until_ns(next);
  }
}

void EthercatDevice::wake_keep_alive() {
  { const std::lock_guard lock(park_mutex_); }
  park_.notify_all();
}

void EthercatDevice::start_control() {
  if (exchange_ == nullptr) {
    return;
  }
  std::uint8_t state = owner_.load(std::memory_order_acquire);
  while (true) {
    const std::uint8_t owner = state & kOwnerMask;
    if (owner == kManual) {
      exchange_->set_runner_active(true);
      if (owner_.compare_exchange_weak(state, kControl, std::memory_order_acq_rel)) {
        return;
      }
    } else if (owner == kKeepAlive) {
      if (owner_.compare_exchange_weak(state, static_cast<std::uint8_t>(state | kHandover),
                                       std::memory_order_acq_rel)) {
        return;
      }
    } else {
      return;  // the control thread has them already, or the device is closed
    }
  }
}

void EthercatDevice::take_back_cycles() {
  if (exchange_ == nullptr) {
    return;
  }
  const std::uint8_t back = settings_.keep_alive ? kKeepAlive : kManual;
  const std::int64_t deadline = ethercat::monotonic_now_ns() + kTakeBackTimeoutNs;
  std::uint8_t state = owner_.load(std::memory_order_acquire);
  while (true) {
    const std::uint8_t owner = state & kOwnerMask;
    if (owner == kControl && (state & kBusy) == 0) {
      if (owner_.compare_exchange_weak(state, back, std::memory_order_acq_rel)) {
        break;
      }
    } else if (owner == kKeepAlive) {
      // Never taken over: only the pending hand-over is withdrawn.
      if (owner_.compare_exchange_weak(state, static_cast<std::uint8_t>(state & ~kHandover),
                                       std::memory_order_acq_rel)) {
        break;
      }
    } else if (owner == kControl) {
      if (ethercat::monotonic_now_ns() > deadline) {
        break;  // a cycle that never ends: leave it be
      }
      master::sleep_for_ns(kPollNs);
      state = owner_.load(std::memory_order_acquire);
    } else {
      break;  // manual or closed
    }
  }
  if (back == kManual) {
    exchange_->set_runner_active(false);
  } else {
    wake_keep_alive();
  }
}

void EthercatDevice::stop_control() {
  stage_zero();
  post_command(false);
  take_back_cycles();
}

// --- the non-real-time side --------------------------------------------------

realtime::RealtimeReport EthercatDevice::keep_alive_realtime() const {
  const std::lock_guard lock(park_mutex_);
  return keep_alive_report_;
}

EthercatDeviceStatus EthercatDevice::status() const {
  const std::lock_guard lock(status_mutex_);
  statuses_.take(status_cache_);
  return status_cache_;
}

std::string EthercatDevice::describe_fault() {
  const EthercatDeviceStatus now = status();
  std::vector<std::string> parts;
  const bool bus_fault = now.bus_fault.cause != master::BusFault::none;
  if (bus_fault) {
    parts.push_back("bus fault: " + master::describe(now.bus_fault));
  }
  for (std::size_t i = 0; i < kDriveCount; ++i) {
    const DriveSnapshot& drive = now.drives[i];
    const std::string name = drive_name(i);
    const std::string state = cia402::display_name(drive.state);
    switch (drive.condition) {
      case AxisCondition::Fault:
      case AxisCondition::FaultResetting: {
        const std::string code = fmt::format("0x603F = {}, {}", master::hex(drive.error_code, 4),
                                             akd::error_code_class(drive.error_code));
        std::string number;
        if (!bus_fault && opened_) {
          try {
            const std::lock_guard lock(bus_mutex_);
            const auto fault = master_.sdo(i).read<std::uint16_t>({akd::kFaultList, 1});
            const char* text = akd::fault_text(fault);
            number = fault == 0 ? std::string()
                                : fmt::format("AKD fault {}{}{}", fault, text != nullptr ? " " : "",
                                              text != nullptr ? text : "");
          } catch (const std::exception& error) {
            number = fmt::format("AKD fault number not readable ({})", error.what());
          }
        }
        parts.push_back(
            fmt::format("{}: {} ({})", name, number.empty() ? std::string("fault") : number, code));
        break;
      }
      case AxisCondition::EnableTimedOut:
        parts.push_back(fmt::format("{}: enable timed out in {} (statusword {})", name, state,
                                    master::hex(drive.statusword, 4)));
        break;
      case AxisCondition::ModeNotConfirmed:
        parts.push_back(fmt::format(
            "{}: mode of operation not confirmed: 0x6061 displays {} ({}), "
            "expected {} ({})",
            name, drive.mode_display, mode_of_operation_name(drive.mode_display),
            akd::kCyclicSynchronousTorque, mode_of_operation_name(akd::kCyclicSynchronousTorque)));
        break;
      case AxisCondition::LeftOperationEnabled:
        parts.push_back(fmt::format(
            "{}: left Operation enabled by itself, now {} (safe torque off or a drive-side stop)",
            name, state));
        break;
      default:
        break;
    }
    if (drive.feedback_frozen) {
      parts.push_back(fmt::format(
          "{}: position feedback frozen at {} counts while the drive's velocity says it moves",
          name, drive.position_counts));
    }
  }
  std::string out;
  for (const std::string& part : parts) {
    out += (out.empty() ? "" : "; ") + part;
  }
  return out;
}

void EthercatDevice::recover() {
  const std::lock_guard lock(bus_mutex_);
  if (!opened_ || shut_down_) {
    return;
  }
  master_.recover();
}

ShutdownReport EthercatDevice::shutdown() {
  const std::lock_guard lock(bus_mutex_);
  if (shut_down_) {
    return shutdown_report_;
  }
  shut_down_ = true;
  ShutdownReport report;
  if (!opened_) {
    try {
      master_.shutdown();
    } catch (const std::exception& error) {
      report.problems.emplace_back(error.what());
    }
    report.bus_state = master_.state();
    shutdown_report_ = report;
    return report;
  }
  // Zero torque first, then both drives to Switch on disabled.
  stage_zero();
  post_command(false);
  try {
    take_back_cycles();
    const std::int64_t deadline =
        ethercat::monotonic_now_ns() + std::llround(settings_.shutdown_timeout_s * 1e9);
    const auto disabled = [this] {
      const EthercatDeviceStatus now = status();
      return std::all_of(now.drives.begin(), now.drives.end(), [](const DriveSnapshot& drive) {
        return drive.state == cia402::State::SwitchOnDisabled;
      });
    };
    std::int64_t next = ethercat::monotonic_now_ns();
    while (!(report.drives_disabled = disabled()) && ethercat::monotonic_now_ns() < deadline) {
      if (settings_.keep_alive) {
        master::sleep_for_ns(std::min<std::int64_t>(cycle_ns_, 1'000'000));
      } else {
        // Nobody else runs the cycles: run them here, at the rate.
        exchange();
        next += cycle_ns_;
        master::sleep_until_ns(next);
      }
    }
    if (!report.drives_disabled) {
      const EthercatDeviceStatus now = status();
      for (std::size_t i = 0; i < kDriveCount; ++i) {
        if (now.drives[i].state != cia402::State::SwitchOnDisabled) {
          report.problems.push_back(
              fmt::format("{}: still in {} after {:g} s (statusword {})", drive_name(i),
                          cia402::display_name(now.drives[i].state), settings_.shutdown_timeout_s,
                          master::hex(now.drives[i].statusword, 4)));
        }
      }
    }
  } catch (const std::exception& error) {
    report.problems.emplace_back(error.what());
  }
  // Nobody runs cycles any more; the bus to PREOP (the master runs the
  // cycles of its state changes itself).
  stopping_.store(true, std::memory_order_release);
  {
    const std::lock_guard park(park_mutex_);
    stop_keep_alive_ = true;
  }
  park_.notify_all();
  if (keep_alive_.joinable()) {
    keep_alive_.join();
  }
  owner_.store(kClosed, std::memory_order_release);
  exchange_->set_runner_active(false);
  try {
    master_.bring_up_to(ethercat::AlState::preop);
  } catch (const std::exception& error) {
    report.problems.emplace_back(error.what());
  }
  report.bus_state = master_.state();
  shutdown_report_ = report;
  return report;
}

// --- opening -------------------------------------------------------------------

std::unique_ptr<EthercatDevice> open_ethercat_device(ethercat::Transport& transport,
                                                     const std::string& interface_name,
                                                     const sim::LeverModel& preset,
                                                     const EthercatDeviceSettings& settings) {
  auto device = std::make_unique<EthercatDevice>(EthercatDevice::Passkey{}, nullptr, transport,
                                                 interface_name, preset, settings);
  device->open();
  return device;
}

std::unique_ptr<EthercatDevice> open_ethercat_device(const std::string& interface_name,
                                                     const sim::LeverModel& preset,
                                                     const EthercatDeviceSettings& settings) {
  auto transport = std::make_unique<ethercat::RawSocketTransport>(interface_name);
  ethercat::Transport& wire = *transport;
  auto device = std::make_unique<EthercatDevice>(EthercatDevice::Passkey{}, std::move(transport),
                                                 wire, interface_name, preset, settings);
  device->open();
  return device;
}

}  // namespace gearshift::ethercat_device
