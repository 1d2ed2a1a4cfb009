// Named force-off causes (Force Dimension's DHD_FORCE_OFF_*, libfranka's error
// flags): every fault zeroes the torque first and latches one of these. The
// printable names (to_string) appear in the JSON summaries, the log's fault
// column and the fault dump (docs/safety.md).
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

namespace gearshift::control {

enum class FaultCause : std::uint8_t {
  None = 0,
  NonFiniteCommand,   // NaN/Inf anywhere in the command path (renderer, stability, torque)
  NonFiniteState,     // NaN/Inf in the measured state
  DriveFault,         // a drive reported a fault
  DeviceReadFailed,   // read() reported a communication error
  DeviceWriteFailed,  // write() was refused
  StopRequested,      // operator stop (Ctrl-C / SIGTERM)
  DeviceTimeout,      // no fresh reading for longer than the communication timeout
  StaleData,          // readings arrive but the sensor data stopped changing (frozen sequence)
  OverrunBurst,       // this many control cycles in a row missed their deadline
  VelocityLimit,      // knob or joint velocity above the safe maximum
  TorqueLimit,        // the requested joint torque far beyond what the drives may deliver
  EncoderSpike,       // a joint angle jumped further in one cycle than the device can move
  WorkspaceLimit,     // the knob left the configured workspace (plus its margin)
  ExternalFault,      // tripped from outside the tick for another reason (tests, the UI)
  ControlStall,       // the control thread held one command longer than the stall limit
  DriveDisabled,   // a drive left its enabled state by itself (safe torque off, a drive-side stop)
  FeedbackFrozen,  // a drive's position stopped while its own velocity says the motor turns
};

// The highest cause number (the log's fault column holds 0..this).
inline constexpr FaultCause kLastFaultCause = FaultCause::FeedbackFrozen;

// Stable snake_case name, e.g. "velocity_limit".
const char* to_string(FaultCause cause) noexcept;
// The inverse of to_string (nothing for an unknown name).
std::optional<FaultCause> fault_cause_from_string(std::string_view name) noexcept;

}  // namespace gearshift::control
