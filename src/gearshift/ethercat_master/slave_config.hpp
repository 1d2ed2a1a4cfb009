// What the application asks of one slave: the identity it expects, the SDOs
// written in PREOP before the process data is set up (a drive's mode, cycle
// time, limits), its process data (the PDO assignment and mapping written
// by SDO, or the slave's own read back), and its distributed-clock use.
// Nothing here is specific to a device: a CiA 402 drive is a SlaveConfig.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "gearshift/ethercat/mailbox.hpp"

namespace gearshift::ethercat::master {

// One mapped object: the u32 of a PDO mapping entry is
// index << 16 | subindex << 8 | bit length (ETG.1000.6 5.6.7.4; CiA 301 7.4.8).
struct PdoEntry {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint8_t bits = 0;

  constexpr std::uint32_t encode() const noexcept {
    return (static_cast<std::uint32_t>(index) << 16) | (static_cast<std::uint32_t>(subindex) << 8) |
           bits;
  }
  static constexpr PdoEntry decode(std::uint32_t value) noexcept {
    return {static_cast<std::uint16_t>(value >> 16), static_cast<std::uint8_t>(value >> 8),
            static_cast<std::uint8_t>(value)};
  }
  friend bool operator==(const PdoEntry&, const PdoEntry&) = default;
};

// A PDO: its mapping object (0x1600.. for outputs, 0x1A00.. for inputs) and
// the entries in order.
struct Pdo {
  std::uint16_t index = 0;
  std::vector<PdoEntry> entries;

  std::size_t bits() const noexcept {
    std::size_t total = 0;
    for (const PdoEntry& entry : entries) {
      total += entry.bits;
    }
    return total;
  }
  friend bool operator==(const Pdo&, const Pdo&) = default;
};

enum class PdoSource : std::uint8_t {
  // Keep the slave's own assignment and mapping; the master reads them back
  // by SDO (0x1C12/0x1C13, then each assigned PDO's entries) for the sizes.
  read_from_slave,
  // Write `outputs` and `inputs` by SDO in the standard order (0x1C12:00 = 0,
  // 0x1C13:00 = 0, each PDO's :00 = 0, its entries, :00 = n, then the
  // assignments' entries and counts).
  write,
  // No process data (a slave without CoE, or one the application ignores).
  none,
};

struct PdoConfig {
  PdoSource source = PdoSource::read_from_slave;
  std::vector<Pdo> outputs;  // RxPDOs, assigned to SM2 (0x1C12): master -> slave
  std::vector<Pdo> inputs;   // TxPDOs, assigned to SM3 (0x1C13): slave -> master
};

// An SDO written in PREOP, in order, before the PDO configuration.
struct StartupSdo {
  SdoAddress address{};
  std::vector<std::uint8_t> value;  // little-endian, exactly the object's size
  bool complete_access = false;
};

// Fields left empty are not checked.
struct ExpectedIdentity {
  std::optional<std::uint32_t> vendor_id;
  std::optional<std::uint32_t> product_code;
  std::optional<std::uint32_t> revision;
  std::optional<std::uint32_t> serial;
};

enum class DcMode : std::uint8_t {
  automatic,  // SYNC0 at the cycle time when the slave supports DC, else free run
  free_run,   // no SYNC0 (the slave's clock is still synchronized when it has one)
  sync0,      // SYNC0 required: a slave without DC is refused at configuration
};

struct DcConfig {
  DcMode mode = DcMode::automatic;
  // Written to 0x0980 (16 bits): 0x0300 = cyclic unit and SYNC0 active, the
  // value drives such as the AKD's ESI files give (IgH's AssignActivate).
  std::uint16_t assign_activate = 0x0300;
  // SYNC0 fires this long after the cycle's start (ns, may be 0).
  std::int64_t sync0_shift_ns = 0;
};

struct SlaveConfig {
  ExpectedIdentity identity{};
  std::vector<StartupSdo> startup_sdos;
  PdoConfig pdo{};
  DcConfig dc{};
  // The SM watchdog (0x0420, in units of 100 us with the default divider
  // 0x0400 = 2498; Beckhoff ESC datasheet Section II, 0x0400-0x0420). Empty:
  // leave the slave's default (usually 100 ms). Master::configure refuses 0
  // (disabled), more than 100 ms, and less than three cycles.
  std::optional<std::uint16_t> sm_watchdog_100us;
};

// The longest SM watchdog the master writes: the ESCs' default, 100 ms.
constexpr std::int64_t kMaxSmWatchdogNs = 100'000'000;

}  // namespace gearshift::ethercat::master
