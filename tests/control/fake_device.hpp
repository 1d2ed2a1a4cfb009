// A scriptable device for control-loop tests: returns the reading it is given
// and records every command written.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "gearshift/control/clock.hpp"
#include "gearshift/device/device.hpp"
#include "gearshift/render/renderer.hpp"

namespace gearshift::testing_support {

class FakeDevice final : public device::Device {
 public:
  FakeDevice() {
    capabilities_.name = "fake";
    capabilities_.geometry = {0.20, 0.03};
    capabilities_.supported_cycle_times_s = {0.001};
    for (auto& axis : capabilities_.axes) {
      axis.transmission_ratio = 10.0;
      axis.rated_motor_torque_nm = 1.0;
      axis.peak_motor_torque_nm = 4.0;
      axis.encoder_counts_per_motor_rev = 1 << 20;
      axis.joint_min_rad = -0.35;
      axis.joint_max_rad = 0.35;
    }
    writes.reserve(100000);
  }

  const device::DeviceCapabilities& capabilities() const noexcept override { return capabilities_; }
  device::IoResult enable() noexcept override {
    enabled = true;
    ++enable_calls;
    return device::IoResult::Ok;
  }
  device::IoResult disable() noexcept override {
    enabled = false;
    return device::IoResult::Ok;
  }
  device::IoResult read(device::DeviceReading& out) noexcept override {
    out = reading;
    if (!freeze_sequence) {
      ++sequence;
    }
    out.sequence = sequence;
    for (std::size_t i = 0; i < out.axes.size(); ++i) {
      device::DriveStatus& status = out.axes[i].status;
      status.enabled = enabled && !enabling[i] && !left_enabled[i];
      status.enabling = enabled && enabling[i];
      status.feedback_frozen = feedback_frozen[i];
    }
    ++reads;
    if (exchanged_since_read) {
      ++reads_after_exchange;
    }
    exchanged_since_read = false;
    return read_result;
  }
  void exchange() noexcept override {
    ++exchanges;
    exchanged_since_read = true;
  }
  void reset_faults() noexcept override { ++fault_resets; }
  device::IoResult write(const device::TorqueCommand& command) noexcept override {
    if (writes.size() < writes.capacity()) {
      writes.push_back(command);
    }
    return write_result;
  }

  const device::TorqueCommand& last_write() const { return writes.back(); }

  device::DeviceCapabilities capabilities_{};
  device::DeviceReading reading{};
  device::IoResult read_result{device::IoResult::Ok};
  device::IoResult write_result{device::IoResult::Ok};
  std::vector<device::TorqueCommand> writes;
  bool enabled{false};
  int enable_calls{0};
  std::uint64_t sequence{0};
  bool freeze_sequence{false};  // readings keep coming, the data does not (stale)
  // Per axis, while enabled: still on its way to enabled; left enabled by
  // itself (STO); position feedback frozen.
  std::array<bool, device::kAxisCount> enabling{};
  std::array<bool, device::kAxisCount> left_enabled{};
  std::array<bool, device::kAxisCount> feedback_frozen{};
  int reads{0};
  int exchanges{0};
  bool exchanged_since_read{false};
  int reads_after_exchange{0};  // reads with an exchange since the previous read
  int fault_resets{0};
};

// Returns whatever force it is told to.
class ScriptedRenderer final : public render::Renderer {
 public:
  Vec2 render(const render::KnobState& knob) noexcept override {
    last_knob = knob;
    ++calls;
    return force;
  }
  const char* name() const noexcept override { return "scripted"; }

  Vec2 force{};
  render::KnobState last_knob{};
  int calls{0};
};

// A fake clock whose n-th sleep wakes `late_ns` after its deadline: the
// thread could not run for that long (preempted, swapped out, stopped).
class StallingClock final : public control::Clock {
 public:
  StallingClock(std::uint64_t stalling_sleep, control::Nanoseconds late_ns)
      : stalling_sleep_(stalling_sleep), late_ns_(late_ns) {}
  control::Nanoseconds now() noexcept override { return now_; }
  void sleep_until(control::Nanoseconds deadline) noexcept override {
    now_ = std::max(now_, deadline) + (sleeps_++ == stalling_sleep_ ? late_ns_ : 0);
  }
  void advance(control::Nanoseconds dt) noexcept { now_ += dt; }

 private:
  std::uint64_t stalling_sleep_;
  control::Nanoseconds late_ns_;
  control::Nanoseconds now_{0};
  std::uint64_t sleeps_{0};
};

}  // namespace gearshift::testing_support
