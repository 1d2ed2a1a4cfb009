#include "gearshift/ethercat_master/diagnostics.hpp"

#include <fmt/format.h>

#include "gearshift/ethercat_master/state_machine.hpp"

namespace gearshift::ethercat::master {

std::string_view bus_fault_name(BusFault fault) noexcept {
  switch (fault) {
    case BusFault::none:
      return "none";
    case BusFault::link_down:
      return "link_down";
    case BusFault::frames_lost:
      return "frames_lost";
    case BusFault::working_counter:
      return "working_counter";
    case BusFault::slave_lost:
      return "slave_lost";
    case BusFault::slave_state:
      return "slave_state";
    case BusFault::sm_watchdog:
      return "sm_watchdog";
    case BusFault::dc_drift:
      return "dc_drift";
  }
  return "unknown";
}

std::string describe(const FaultReport& fault) {
  std::string name(bus_fault_name(fault.cause));
  const SlaveAddress slave{static_cast<std::uint16_t>(fault.position < 0 ? 0 : fault.position),
                           fault.station};
  switch (fault.cause) {
    case BusFault::none:
      return name;
    case BusFault::link_down:
      return fmt::format("{}: the link is down (cycle {})", name, fault.cycle);
    case BusFault::frames_lost:
      return fmt::format("{}: no frame came back (cycle {})", name, fault.cycle);
    case BusFault::working_counter:
      return fmt::format("{}: process data working counter {}, expected {} (cycle {})", name,
                         fault.working_counter, fault.expected_working_counter, fault.cycle);
    case BusFault::slave_lost:
      return fmt::format("{}: {} does not answer (cycle {})", name, slave_label(slave),
                         fault.cycle);
    case BusFault::slave_state:
    case BusFault::sm_watchdog:
      return fmt::format("{}: {} in {} (cycle {})", name, slave_label(slave),
                         describe(AlStatus{fault.state, fault.error_flag, fault.al_status_code}),
                         fault.cycle);
    case BusFault::dc_drift:
      return fmt::format("{}: {} system time difference {} ns (cycle {})", name, slave_label(slave),
                         fault.dc_deviation_ns, fault.cycle);
  }
  return name;
}

}  // namespace gearshift::ethercat::master
