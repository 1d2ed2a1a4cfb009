#include "gearshift/cia402/controlword.hpp"

namespace gearshift::cia402 {

Command decode_command(std::uint16_t controlword) noexcept {
  using namespace controlword;
  // The command coding table, most specific pattern first: a set bit 7 is
  // a fault reset whatever the low bits say; bit 1 clear is disable voltage
  // whatever bits 0, 2, 3 say; then bit 2 clear is quick stop.
  if ((controlword & kFaultReset) != 0) {
    return Command::FaultReset;
  }
  if ((controlword & kEnableVoltage) == 0) {
    return Command::DisableVoltage;
  }
  if ((controlword & kQuickStop) == 0) {
    return Command::QuickStop;
  }
  if ((controlword & kSwitchOn) == 0) {
    return Command::Shutdown;
  }
  if ((controlword & kEnableOperation) == 0) {
    return Command::SwitchOn;
  }
  return Command::EnableOperation;
}

const char* to_string(Command command) noexcept {
  switch (command) {
    case Command::DisableVoltage:
      return "disable_voltage";
    case Command::QuickStop:
      return "quick_stop";
    case Command::Shutdown:
      return "shutdown";
    case Command::SwitchOn:
      return "switch_on";
    case Command::EnableOperation:
      return "enable_operation";
    case Command::FaultReset:
      return "fault_reset";
  }
  return "unknown";
}

}  // namespace gearshift::cia402
