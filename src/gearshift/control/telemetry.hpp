// What leaves the control tick every cycle, by value, through a lock-free SPSC
// ring to the logger thread. Plain data only.
#pragma once

#include <array>
#include <cstdint>

#include "gearshift/core/spsc_ring.hpp"
#include "gearshift/core/vec.hpp"
#include "gearshift/device/device.hpp"

namespace gearshift::control {

struct TelemetrySample {
  std::uint64_t tick{0};
  double time_s{0.0};
  std::array<std::int32_t, device::kAxisCount> raw_counts{};
  std::array<double, device::kAxisCount> joint_angle_rad{};
  std::array<double, device::kAxisCount> joint_velocity_rad_s{};
  Vec2 knob_position_m{};  // {selection, engagement}
  Vec2 knob_velocity_m_s{};
  Vec2 rendered_force_n{};   // renderer output
  Vec2 commanded_force_n{};  // after stability and the safety envelope
  std::array<double, device::kAxisCount> joint_torque_nm{};  // written to the device
  Vec2 sensor_force_n{};   // knob load cell (operator force), when present
  double ramp_scale{0.0};  // soft-start factor 0..1
  std::uint8_t fault{0};   // FaultCause
  std::uint8_t flags{0};   // TelemetryFlags bits
};

enum TelemetryFlags : std::uint8_t {
  kFlagSensorValid = 1U << 0U,
  kFlagForceClamped = 1U << 1U,
  kFlagTorqueClamped = 1U << 2U,
  kFlagCurrentLimited = 1U << 3U,
  kFlagStabilityActive = 1U << 4U,  // the stability method changed the force
  kFlagMotionLimited = 1U << 5U,    // velocity limiter, workspace limit or slew limit acted
  kFlagMissedReading = 1U << 6U,    // no fresh reading: zero torque this cycle
  kFlagSwapBlending = 1U << 7U,     // a renderer swap is blending
};

// 8192 cycles = 8 s of slack at 1 kHz before the tick starts dropping samples.
using TelemetryRing = SpscRing<TelemetrySample, 8192>;

}  // namespace gearshift::control
