// A device on a fieldbus, as a session runs it: the device interface the
// control loop ticks, plus the non-real-time calls around a session — who
// runs the bus cycle (the device's own keep-alive cycle between sessions,
// the control thread's ticks during one), the recovery after a bus fault,
// the orderly shutdown, and the bus and drive figures for the summary.
// The EtherCAT device (src/gearshift/ethercat_device) is one (session/ethercat_bus_device.hpp).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "gearshift/device/device.hpp"
#include "gearshift/sim/lever_model.hpp"

namespace gearshift::session {

struct DriveReport {
  std::string axis;       // "selection" / "engagement"
  std::string state;      // CiA 402 state, e.g. "operation_enabled"
  std::string condition;  // what the master's side is doing, e.g. "enabled", "fault"
  std::uint16_t statusword{0};
  std::uint16_t error_code{0};  // 0x603F
};

struct BusReport {
  std::uint64_t cycles{0};
  std::uint64_t frames_lost{0};
  std::uint64_t frames_late{0};
  std::uint64_t wkc_mismatches{0};
  double round_trip_p50_us{0.0};
  double round_trip_p99_us{0.0};
  double round_trip_max_us{0.0};
  std::string bus_fault{"none"};
  std::vector<DriveReport> drives;
};

class BusDevice {
 public:
  virtual ~BusDevice() = default;

  virtual device::Device& device() noexcept = 0;
  // The control thread's ticks (device::Device::exchange) take over the bus
  // cycle from the device's own keep-alive cycle, and give it back.
  virtual void start_control() = 0;
  virtual void stop_control() = 0;
  // After a bus fault: bring the bus back (throws a one-line error when it
  // cannot). Not real-time; any thread while the control thread runs.
  virtual void recover() = 0;
  // True while the bus has a fault latched that recover() must clear.
  virtual bool bus_faulted() const noexcept = 0;
  // Zero torque, the drives to their disabled state, the bus to PREOP.
  // Idempotent; after stop_control().
  virtual void shutdown() = 0;
  // Any thread.
  virtual BusReport report() const = 0;
};

struct BusDeviceSettings {
  double rate_hz{1000.0};  // the control rate: the bus cycle
  // The control loop's communication timeout (control::WatchdogConfig): the
  // bus supervision allows the same silence, and two cycles more, before it
  // takes the slaves to SAFEOP, so that lost frames are the loop's
  // device_timeout first.
  double communication_timeout_s{0.010};
};

// Opens a bus device for a preset (already limited to the session's torque
// limit). Sessions take one for tests; the default opens the EtherCAT
// backend.
using BusDeviceFactory = std::function<std::unique_ptr<BusDevice>(
    const sim::LeverModel& preset, const BusDeviceSettings& settings)>;

}  // namespace gearshift::session
