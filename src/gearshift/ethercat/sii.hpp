// The Slave Information Interface (SII): the slave's EEPROM, read by the
// master word by word through ESC registers 0x0502-0x050F. Its fixed header
// (identity, mailbox offsets and sizes, supported protocols) and the
// categories after it (ETG.2010 "EtherCAT Slave Information Interface",
// Tables 2 and 3). The simulated slaves build their EEPROM image with
// build_sii_image; the master parses what it read with parse_sii_image.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace gearshift::ethercat {

// Word addresses in the SII.
namespace sii_word {
constexpr std::uint16_t kPdiControl = 0x0000;
constexpr std::uint16_t kStationAlias = 0x0004;
constexpr std::uint16_t kChecksum = 0x0007;  // CRC-8 of words 0-6 in the low byte
constexpr std::uint16_t kVendorId = 0x0008;
constexpr std::uint16_t kProductCode = 0x000A;
constexpr std::uint16_t kRevision = 0x000C;
constexpr std::uint16_t kSerial = 0x000E;
constexpr std::uint16_t kBootstrapRxMailbox = 0x0014;  // offset, size
constexpr std::uint16_t kBootstrapTxMailbox = 0x0016;
constexpr std::uint16_t kStandardRxMailboxOffset = 0x0018;
constexpr std::uint16_t kStandardRxMailboxSize = 0x0019;
constexpr std::uint16_t kStandardTxMailboxOffset = 0x001A;
constexpr std::uint16_t kStandardTxMailboxSize = 0x001B;
constexpr std::uint16_t kMailboxProtocols = 0x001C;
constexpr std::uint16_t kEepromSize = 0x003E;  // (kbit) - 1
constexpr std::uint16_t kVersion = 0x003F;
constexpr std::uint16_t kFirstCategory = 0x0040;
}  // namespace sii_word

enum class SiiCategory : std::uint16_t {
  nop = 0,
  strings = 10,
  data_types = 20,
  general = 30,
  fmmu = 40,
  sync_manager = 41,
  tx_pdo = 50,
  rx_pdo = 51,
  distributed_clocks = 60,
  end = 0xFFFF,
};

// CRC-8 over the first 14 bytes (words 0-6), polynomial x^8 + x^2 + x + 1
// (0x07), initial value 0xFF, no reflection (ETG.2010, 2.1).
std::uint8_t sii_checksum(std::span<const std::uint8_t> first_14_bytes) noexcept;

struct SiiMailbox {
  std::uint16_t offset = 0;  // physical address in the ESC
  std::uint16_t size = 0;    // bytes
};

// A SyncManager as the SII's category 41 describes it.
struct SiiSyncManager {
  std::uint16_t start = 0;
  std::uint16_t length = 0;
  std::uint8_t control = 0;
  std::uint8_t enable = 0;  // bit 0: enabled by default
  std::uint8_t type = 0;    // 1 mailbox out, 2 mailbox in, 3 process outputs, 4 process inputs
};

struct SiiInfo {
  std::uint16_t station_alias = 0;
  std::uint32_t vendor_id = 0;
  std::uint32_t product_code = 0;
  std::uint32_t revision = 0;
  std::uint32_t serial = 0;
  SiiMailbox bootstrap_rx{};
  SiiMailbox bootstrap_tx{};
  SiiMailbox rx_mailbox{};              // master -> slave (SM0)
  SiiMailbox tx_mailbox{};              // slave -> master (SM1)
  std::uint16_t mailbox_protocols = 0;  // mailbox_protocol bits
  std::string name;                     // general category's name string ("" if none)
  std::vector<SiiSyncManager> sync_managers;
  bool distributed_clocks = false;  // the SII has a DC category
};

// A malformed SII: a checksum mismatch, a category running past the image.
// Its message says which word and what was found.
class SiiError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Parses an SII image (the bytes as read, little-endian words). Throws
// SiiError on a checksum mismatch ("SII checksum 0x5A at word 0x0007 does
// not match the computed 0x3C") or a malformed category list.
SiiInfo parse_sii_image(std::span<const std::uint8_t> image);

// The image a slave with this information would carry: header with a valid
// checksum, categories strings, general, SyncManager (and DC when set), end.
std::vector<std::uint8_t> build_sii_image(const SiiInfo& info);

}  // namespace gearshift::ethercat
