#include "gearshift/device/device.hpp"

#include <cmath>

#include "gearshift/core/constants.hpp"

namespace gearshift::device {

double AxisCapabilities::joint_resolution_rad() const noexcept {
  const double counts = encoder_counts_per_joint_rev();
  return counts > 0.0 ? kTwoPi / counts : 0.0;
}

bool DeviceCapabilities::supports_cycle_time(double period_s) const noexcept {
  for (const double supported : supported_cycle_times_s) {
    if (std::abs(supported - period_s) <= 1e-9 * supported) {
      return true;
    }
  }
  return false;
}

const char* to_string(IoResult result) noexcept {
  switch (result) {
    case IoResult::Ok:
      return "ok";
    case IoResult::Timeout:
      return "timeout";
    case IoResult::CommunicationError:
      return "communication_error";
    case IoResult::Rejected:
      return "rejected";
  }
  return "unknown";
}

}  // namespace gearshift::device
