// What the EtherCAT device shows the session's JSON and the dashboard: the
// bus figures of the cyclic exchange and, per drive, its CiA 402 state and
// what the master's axis sequencer makes of it. A plain value, published
// by the bus cycle each cycle (EthercatDevice::status() reads the newest
// from any thread).
#pragma once

#include <array>
#include <cstdint>

#include "gearshift/cia402/axis.hpp"
#include "gearshift/cia402/statusword.hpp"
#include "gearshift/ethercat_device/akd_slave_config.hpp"
#include "gearshift/ethercat_master/diagnostics.hpp"

namespace gearshift::ethercat_device {

struct DriveSnapshot {
  cia402::State state{cia402::State::Unknown};  // decoded from the statusword
  cia402::AxisCondition condition{cia402::AxisCondition::Disabled};
  std::uint16_t statusword{0};
  std::uint16_t controlword{0};  // the last one sent
  std::uint16_t error_code{0};   // 0x603F
  std::int8_t mode_display{0};   // 0x6061
  std::int32_t position_counts{0};
  std::int16_t target_torque_per_mille{0};  // the last one sent
  std::int16_t torque_actual_per_mille{0};
  bool feedback_frozen{false};

  // "operation_enabled", "enabled" (the cia402::to_string names).
  const char* state_name() const noexcept { return cia402::to_string(state); }
  const char* condition_name() const noexcept { return cia402::to_string(condition); }
};

struct EthercatDeviceStatus {
  // Who runs the bus cycles: the control thread's ticks (true) or the
  // device's own keep-alive thread (false).
  bool control_thread{false};
  std::uint64_t cycles{0};
  std::uint64_t frames_returned{0};
  std::uint64_t frames_lost{0};
  std::uint64_t frames_late{0};
  std::uint64_t wkc_mismatches{0};
  // The master's round-trip summary (refreshed every
  // BusDiagnostics::kSummaryCycles cycles).
  double round_trip_p50_us{0.0};
  double round_trip_p99_us{0.0};
  double round_trip_max_us{0.0};
  // The latched bus fault (cause none when none); describe() names it.
  ethercat::master::FaultReport bus_fault{};
  std::array<DriveSnapshot, kDriveCount> drives{};
};

}  // namespace gearshift::ethercat_device
