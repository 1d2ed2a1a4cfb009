#include "gearshift/ethercat_sim/dc_unit.hpp"

#include <algorithm>
#include <cmath>

#include "gearshift/ethercat/transport.hpp"

namespace gearshift::ethercat::sim {
namespace {

// The loop's proportional gain, 1/s: a time constant of 20 ms, with the
// integral gain for critical damping (ki = kp^2 / 4). Assumption: the
// ESC's own filter and speed counter are not documented in this detail;
// this PI follows a constant frequency error without a residual and
// settles in a few hundred ms, like the ESCs the public masters report on.
constexpr double kLoopGainPerS = 50.0;
// The gain is lowered when compares come seldom, so that one correction
// never overshoots (kp * dt at most 0.5).
constexpr double kMaxGainTimesInterval = 0.5;
// The largest frequency correction, whatever 0x0930 says: 0.1 %.
constexpr std::int64_t kMaxBoundPpb = 1'000'000;
constexpr std::uint16_t kMinSpeedCounterStart = 0x0080;  // Section II Table 104

std::int64_t bound_for(std::uint16_t speed_counter_start) noexcept {
  // Assumption: one 10 ns tick of correction per `start` ticks of 10 ns at
  // most, so the default 0x1000 bounds the correction to 1/4096 = 244 ppm.
  const std::uint16_t start =
      std::max<std::uint16_t>(speed_counter_start & 0x7FFF, kMinSpeedCounterStart);
  return std::min<std::int64_t>(kNsPerSecond / start, kMaxBoundPpb);
}

std::int64_t clamp_ppb(double value, std::int64_t bound) noexcept {
  const auto b = static_cast<double>(bound);
  return static_cast<std::int64_t>(std::clamp(value, -b, b));
}

}  // namespace

DcUnit::DcUnit(std::int64_t offset_ns, double drift_ppm) noexcept
    : start_offset_ns_(offset_ns), bound_ppb_(bound_for(kDefaultSpeedCounterStart)) {
  set_drift_ppm(drift_ppm);
}

void DcUnit::set_drift_ppm(double ppm) noexcept {
  const double clamped = std::isfinite(ppm) ? std::clamp(ppm, -kMaxDriftPpm, kMaxDriftPpm) : 0.0;
  drift_ppb_ = static_cast<std::int64_t>(std::llround(clamped * 1000.0));
}

void DcUnit::advance_to(std::int64_t global_ns) noexcept {
  if (!started_) {
    started_ = true;
    last_global_ns_ = global_ns;
    local_ns_ = std::max<std::int64_t>(global_ns + start_offset_ns_, 0);
    return;
  }
  if (global_ns <= last_global_ns_) {
    return;
  }
  const std::int64_t dt = global_ns - last_global_ns_;
  last_global_ns_ = global_ns;
  const std::int64_t rate_ppb = drift_ppb_ + correction_ppb_;
  // Whole seconds first, so that the product stays within 64 bits for any
  // gap between frames (|rate| <= 1.1e7 ppb).
  local_ns_ += dt + (dt / kNsPerSecond) * rate_ppb;
  remainder_ += (dt % kNsPerSecond) * rate_ppb;
  local_ns_ += remainder_ / kNsPerSecond;
  remainder_ %= kNsPerSecond;
}

std::uint64_t DcUnit::local_at(std::int64_t global_ns) const noexcept {
  if (!started_) {
    return static_cast<std::uint64_t>(std::max<std::int64_t>(global_ns + start_offset_ns_, 0));
  }
  if (global_ns <= last_global_ns_) {
    return static_cast<std::uint64_t>(local_ns_);
  }
  const std::int64_t dt = global_ns - last_global_ns_;
  const std::int64_t rate_ppb = drift_ppb_ + correction_ppb_;
  const std::int64_t rest = remainder_ + (dt % kNsPerSecond) * rate_ppb;
  return static_cast<std::uint64_t>(local_ns_ + dt + (dt / kNsPerSecond) * rate_ppb +
                                    rest / kNsPerSecond);
}

void DcUnit::begin_frame(std::int64_t global_ns) noexcept {
  advance_to(global_ns);
  frame_global_ns_ = std::max(global_ns, last_global_ns_);
  frame_local_ns_ = static_cast<std::uint64_t>(local_ns_);
}

void DcUnit::compare_system_time(std::uint64_t received, unsigned bytes, std::uint64_t offset,
                                 std::uint32_t delay) noexcept {
  const std::uint64_t local_copy = system_time(offset, delay);
  std::int64_t difference = 0;
  if (bytes >= 8) {
    difference = static_cast<std::int64_t>(local_copy - received);
  } else {
    difference = static_cast<std::int32_t>(static_cast<std::uint32_t>(local_copy) -
                                           static_cast<std::uint32_t>(received));
  }
  last_difference_ns_ = difference;

  double gain = kLoopGainPerS;
  double dt_s = 0.0;
  if (have_compare_) {
    filtered_difference_ns_ += (difference - filtered_difference_ns_) / (1 + filter_depth_);
    dt_s = static_cast<double>(frame_global_ns_ - last_compare_global_ns_) * 1e-9;
    if (dt_s > 0.0) {
      gain = std::min(gain, kMaxGainTimesInterval / dt_s);
    }
  } else {
    filtered_difference_ns_ = difference;
  }
  const double integral_gain = gain * gain / 4.0;
  const auto bound = static_cast<double>(bound_ppb_);
  integral_ppb_ = std::clamp(integral_ppb_ + integral_gain * static_cast<double>(difference) * dt_s,
                             -bound, bound);
  // A positive difference: the local copy runs ahead, so slow it down.
  correction_ppb_ =
      clamp_ppb(-(gain * static_cast<double>(difference) + integral_ppb_), bound_ppb_);
  have_compare_ = true;
  last_compare_global_ns_ = frame_global_ns_;
}

void DcUnit::set_speed_counter_start(std::uint16_t value) noexcept {
  bound_ppb_ = bound_for(value);
  have_compare_ = false;
  integral_ppb_ = 0.0;
  correction_ppb_ = 0;
  filtered_difference_ns_ = 0;
  last_difference_ns_ = 0;
}

std::uint32_t DcUnit::difference_register() const noexcept {
  const std::int64_t value = filtered_difference_ns_;
  const std::uint64_t magnitude = std::min<std::uint64_t>(
      value < 0 ? static_cast<std::uint64_t>(-value) : static_cast<std::uint64_t>(value),
      0x7FFFFFFFU);
  return static_cast<std::uint32_t>(magnitude) | (value < 0 ? 0x80000000U : 0U);
}

void DcUnit::activate_sync(std::uint8_t activation, std::uint64_t start_system_ns,
                           std::uint32_t cycle_ns, std::uint64_t system_now) noexcept {
  sync0_ = Sync0Status{};
  sync0_.cycle_ns = cycle_ns;
  if ((activation & 0x03) != 0x03) {
    return;
  }
  if (start_system_ns <= system_now) {
    sync0_.start_time_missed = true;
    return;
  }
  sync0_.active = true;
  sync0_.next_pulse_system_ns = start_system_ns;
}

void DcUnit::update_sync(std::uint64_t system_now) noexcept {
  if (!sync0_.active || system_now < sync0_.next_pulse_system_ns) {
    return;
  }
  if (sync0_.pulses == 0) {
    sync0_.first_pulse_system_ns = sync0_.next_pulse_system_ns;
  }
  if (sync0_.cycle_ns == 0) {  // single shot (Section I 9.2.3)
    sync0_.pulses = 1;
    sync0_.last_pulse_system_ns = sync0_.next_pulse_system_ns;
    sync0_.active = false;
    return;
  }
  const std::uint64_t count = (system_now - sync0_.next_pulse_system_ns) / sync0_.cycle_ns + 1;
  sync0_.pulses += count;
  sync0_.last_pulse_system_ns = sync0_.next_pulse_system_ns + (count - 1) * sync0_.cycle_ns;
  sync0_.next_pulse_system_ns = sync0_.last_pulse_system_ns + sync0_.cycle_ns;
}

void DcUnit::step(std::int64_t ns) noexcept {
  local_ns_ = std::max<std::int64_t>(local_ns_ + ns, 0);
  frame_local_ns_ = static_cast<std::uint64_t>(local_ns_);
}

}  // namespace gearshift::ethercat::sim
