#include "gearshift/control/fault.hpp"

#include <array>

namespace gearshift::control {
namespace {

constexpr std::array kAllCauses{
    FaultCause::None,          FaultCause::NonFiniteCommand, FaultCause::NonFiniteState,
    FaultCause::DriveFault,    FaultCause::DeviceReadFailed, FaultCause::DeviceWriteFailed,
    FaultCause::StopRequested, FaultCause::DeviceTimeout,    FaultCause::StaleData,
    FaultCause::OverrunBurst,  FaultCause::VelocityLimit,    FaultCause::TorqueLimit,
    FaultCause::EncoderSpike,  FaultCause::WorkspaceLimit,   FaultCause::ExternalFault,
    FaultCause::ControlStall,  FaultCause::DriveDisabled,    FaultCause::FeedbackFrozen,
};

}  // namespace

const char* to_string(FaultCause cause) noexcept {
  switch (cause) {
    case FaultCause::None:
      return "none";
    case FaultCause::NonFiniteCommand:
      return "non_finite_command";
    case FaultCause::NonFiniteState:
      return "non_finite_state";
    case FaultCause::DriveFault:
      return "drive_fault";
    case FaultCause::DeviceReadFailed:
      return "device_read_failed";
    case FaultCause::DeviceWriteFailed:
      return "device_write_failed";
    case FaultCause::StopRequested:
      return "stop_requested";
    case FaultCause::DeviceTimeout:
      return "device_timeout";
    case FaultCause::StaleData:
      return "stale_data";
    case FaultCause::OverrunBurst:
      return "overrun_burst";
    case FaultCause::VelocityLimit:
      return "velocity_limit";
    case FaultCause::TorqueLimit:
      return "torque_limit";
    case FaultCause::EncoderSpike:
      return "encoder_spike";
    case FaultCause::WorkspaceLimit:
      return "workspace_limit";
    case FaultCause::ExternalFault:
      return "external_fault";
    case FaultCause::ControlStall:
      return "control_stall";
    case FaultCause::DriveDisabled:
      return "drive_disabled";
    case FaultCause::FeedbackFrozen:
      return "feedback_frozen";
  }
  return "unknown";
}

std::optional<FaultCause> fault_cause_from_string(std::string_view name) noexcept {
  for (const FaultCause cause : kAllCauses) {
    if (name == to_string(cause)) {
      return cause;
    }
  }
  return std::nullopt;
}

}  // namespace gearshift::control
