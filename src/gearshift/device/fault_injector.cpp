#include "gearshift/device/fault_injector.hpp"

namespace gearshift::device {

void FaultInjector::inject(Injection what, int reads, double spike_rad) noexcept {
  spike_rad_.store(spike_rad);
  what_.store(static_cast<std::uint8_t>(what));
  remaining_.store(reads > 0 ? reads : 0);
}

IoResult FaultInjector::read(DeviceReading& out) noexcept {
  // The inner device is read every cycle, so its own time and state go on.
  DeviceReading fresh{};
  const IoResult result = inner_.read(fresh);
  int remaining = remaining_.load();
  const auto what = static_cast<Injection>(what_.load());
  if (remaining <= 0 || what == Injection::None) {
    out = fresh;
    last_ = fresh;
    return result;
  }
  remaining_.store(remaining - 1);
  switch (what) {
    case Injection::Timeout:
      return IoResult::Timeout;
    case Injection::CommunicationError:
      return IoResult::CommunicationError;
    case Injection::Stale:
      out = last_;
      return IoResult::Ok;
    case Injection::DriveFault:
      out = fresh;
      for (AxisReading& axis : out.axes) {
        axis.status.fault = true;
        axis.status.fault_code = 0xFF;  // backend-specific; this one means "injected"
      }
      last_ = out;
      return result;
    case Injection::EncoderSpike:
      out = fresh;
      out.axes[1].angle_rad += spike_rad_.load();
      last_ = out;
      return result;
    case Injection::None:
      break;
  }
  out = fresh;
  return result;
}

}  // namespace gearshift::device
