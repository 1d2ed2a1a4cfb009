// Discovering the bus (the order SOEM's ecx_config_init and IgH's slave scan
// follow, ETG.1000.4 and the Beckhoff ESC datasheet Section II): reset every
// slave to INIT (BWR AL control = INIT | acknowledge), count the slaves (the
// working counter of a BRD), put the registers the master configures back to
// their defaults (FMMUs, SyncManagers, DC activation 0x0981 = 0 early, or
// some DC slaves refuse the next start with AL 0x002C), give the EEPROM to
// the EtherCAT side, assign the station addresses 0x1001 + position (APWR
// 0x0010, checked by APRD), read each ESC's features and check that every
// slave is in INIT.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "gearshift/ethercat_master/link.hpp"
#include "gearshift/ethercat_master/state_machine.hpp"

namespace gearshift::ethercat::master {

// The master is sized for a small fixed bus (its cyclic frame, diagnostics
// and supervision hold this many slaves in fixed arrays).
constexpr std::size_t kMaxSlaves = 8;
constexpr std::uint16_t kFirstStationAddress = 0x1001;

constexpr std::uint16_t station_address_of(std::uint16_t position) noexcept {
  return static_cast<std::uint16_t>(kFirstStationAddress + position);
}

// ESC registers 0x0000-0x0009.
struct EscInfo {
  std::uint8_t type = 0;
  std::uint8_t revision = 0;
  std::uint16_t build = 0;
  std::uint8_t fmmu_count = 0;
  std::uint8_t sm_count = 0;
  std::uint8_t ram_kib = 0;
  std::uint8_t port_descriptor = 0;
  std::uint16_t features = 0;

  bool distributed_clocks() const noexcept { return (features & 0x0004) != 0; }
};

struct ScannedSlave {
  SlaveAddress address{};
  EscInfo esc{};
  AlStatus al{};
};

// Resets and discovers the bus. Throws Error: "no slave answered on ecm0",
// "link down on ecm0", "9 slaves answered on ecm0, more than the 8 this
// master drives", a slave whose station address does not read back, one that
// does not reach INIT.
std::vector<ScannedSlave> scan_bus(Link& link, StateMachine& states);

}  // namespace gearshift::ethercat::master
