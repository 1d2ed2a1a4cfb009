#include "gearshift/ethercat_master/scan.hpp"

#include <array>

#include <fmt/format.h>

#include "gearshift/ethercat/registers.hpp"
#include "gearshift/ethercat/transport.hpp"

namespace gearshift::ethercat::master {

namespace {

constexpr std::uint16_t kResetFmmus = 4;         // FMMUs cleared (the master uses two per slave)
constexpr std::uint16_t kResetSms = 4;           // SyncManagers cleared (mailbox and process data)
constexpr std::uint8_t kEepromForceEcat = 0x02;  // 0x0500 bit 1: take EEPROM access from the PDI
// The first contact is given this long at least (sent again after each lost
// reply): the first frames on a link that has just come up can be lost (a
// veth pair drops them until its queue discipline is attached, just after
// its carrier shows), and a host busy elsewhere can answer late. A bus with
// nothing on it still fails within it. Assumption: 100 ms, 50 of the 2 ms
// replies of the ethercat commands, 20 of a session's 5 ms.
constexpr std::int64_t kFirstContactNs = 100'000'000;

// A broadcast write every slave must take (working counter = slave count).
void broadcast(Link& link, std::uint16_t reg, std::span<std::uint8_t> bytes, std::size_t count,
               const char* what) {
  const std::uint16_t wkc = link.transact(Command::bwr, datagram_address(0, reg), bytes);
  if (wkc != count) {
    throw Error(fmt::format("bus reset on {}: {} (BWR {}) taken by {} of {} slaves",
                            link.interface_name(), what, hex(reg, 4), wkc, count));
  }
}

}  // namespace

std::vector<ScannedSlave> scan_bus(Link& link, StateMachine& states) {
  // Reset every slave to INIT and acknowledge any error. The first datagram
  // tells whether anything answers at all.
  std::array<std::uint8_t, 2> init_ack{};
  store_le16(init_ack.data(), static_cast<std::uint16_t>(AlState::init) | kAlErrorFlag);
  bool answered = false;
  const std::int64_t first_contact_end_ns = monotonic_now_ns() + kFirstContactNs;
  for (int attempt = 0; !answered && (attempt < link.settings().attempts ||
                                      monotonic_now_ns() < first_contact_end_ns);
       ++attempt) {
    const CarryResult result =
        link.try_transact(Command::bwr, datagram_address(0, reg::kAlControl), init_ack);
    if (result.status == CarryStatus::link_down) {
      throw Error(fmt::format("link down on {}", link.interface_name()));
    }
    answered = result.status == CarryStatus::replied && result.working_counter > 0;
  }
  if (!answered) {
    throw Error(fmt::format("no slave answered on {}", link.interface_name()));
  }
  const std::uint16_t count = link.brd<std::uint16_t>(reg::kType).working_counter;
  if (count == 0) {
    throw Error(fmt::format("no slave answered on {}", link.interface_name()));
  }
  if (count > kMaxSlaves) {
    throw Error(fmt::format("{} slaves answered on {}, more than the {} this master drives", count,
                            link.interface_name(), kMaxSlaves));
  }

  std::array<std::uint8_t, std::size_t{kFmmuBytes} * kResetFmmus> fmmus{};
  broadcast(link, reg::kFmmu0, fmmus, count, "clear the FMMUs");
  std::array<std::uint8_t, std::size_t{kSmBytes} * kResetSms> sms{};
  broadcast(link, reg::kSm0, sms, count, "clear the SyncManagers");
  // AssignActivate (0x0980-0x0981): cyclic unit to EtherCAT, SYNC off.
  std::array<std::uint8_t, 2> dc_off{};
  broadcast(link, reg::kDcCyclicUnitControl, dc_off, count, "stop the DC sync signals");
  std::array<std::uint8_t, 1> eeprom{kEepromForceEcat};
  broadcast(link, reg::kEepromConfig, eeprom, count, "take the EEPROM from the PDI");
  eeprom[0] = 0;
  broadcast(link, reg::kEepromConfig, eeprom, count, "give the EEPROM to EtherCAT");

  std::vector<ScannedSlave> slaves(count);
  std::vector<SlaveAddress> addresses(count);
  for (std::uint16_t position = 0; position < count; ++position) {
    const SlaveAddress address{position, station_address_of(position)};
    const SlaveAddress unassigned{position, 0};
    if (link.apwr<std::uint16_t>(position, reg::kStationAddress, address.station) != 1) {
      throw Error(fmt::format("{}: no answer to the station address write (APWR 0x0010)",
                              slave_label(unassigned)));
    }
    const Reading<std::uint16_t> back = link.aprd<std::uint16_t>(position, reg::kStationAddress);
    if (back.working_counter != 1 || back.value != address.station) {
      throw Error(fmt::format("{}: station address reads back as {} (working counter {}), not {}",
                              slave_label(unassigned), hex(back.value, 4), back.working_counter,
                              hex(address.station, 4)));
    }
    std::array<std::uint8_t, 10> esc{};
    link.read_bytes(address, reg::kType, esc);
    ScannedSlave& slave = slaves[position];
    slave.address = address;
    slave.esc.type = esc[0];
    slave.esc.revision = esc[1];
    slave.esc.build = load_le16(esc.data() + 2);
    slave.esc.fmmu_count = esc[4];
    slave.esc.sm_count = esc[5];
    slave.esc.ram_kib = esc[6];
    slave.esc.port_descriptor = esc[7];
    slave.esc.features = load_le16(esc.data() + 8);
    addresses[position] = address;
  }
  // The reset above asked for INIT; a slave coming down from OP takes a
  // while. Waiting for it acknowledges a pending error too.
  states.change_all(addresses, AlState::init);
  for (ScannedSlave& slave : slaves) {
    slave.al = states.status(slave.address);
  }
  return slaves;
}

}  // namespace gearshift::ethercat::master
