#include "gearshift/ethercat/sii.hpp"

#include <algorithm>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <utility>

#include "gearshift/ethercat/mailbox.hpp"
#include "gearshift/ethercat/wire.hpp"

namespace gearshift::ethercat {
namespace {

// Byte offset of an SII word.
constexpr std::size_t byte_of(std::size_t word) noexcept { return word * 2; }

constexpr std::size_t kHeaderBytes = byte_of(sii_word::kFirstCategory);  // words 0x00-0x3F
constexpr std::size_t kChecksummedBytes = 14;                            // words 0-6
constexpr std::size_t kCategoryHeaderBytes = 4;                          // type, size in words
constexpr std::uint16_t kCategoryTypeMask = 0x7FFF;                      // bit 15: vendor specific
// The general category is 16 words (ETG.2010, Table 8): string indices
// (group 0, image 1, order 2, name 3), CoE details at byte 5.
constexpr std::size_t kGeneralBytes = 32;
constexpr std::size_t kGeneralNameIndex = 3;
constexpr std::size_t kGeneralCoeDetails = 5;
// CoE details: SDO enabled, PDO assignment and PDO configuration by SDO
// (ETG.2010, Table 8). No SDO information and no complete access.
constexpr std::uint8_t kCoeDetails = 0x01 | 0x04 | 0x08;
constexpr std::size_t kSyncManagerEntryBytes = 8;
// One DC category entry (ETG.2010, Table 14): cycle time 0, shift times 0
// and 1, SYNC1 cycle factor, AssignActivate, SYNC0 cycle factor, name and
// description indices, 4 reserved bytes.
constexpr std::size_t kDcEntryBytes = 24;
constexpr std::size_t kDcAssignActivateOffset = 14;
constexpr std::uint16_t kAssignActivateCyclicSync0 = 0x0300;
constexpr std::size_t kMaxStringBytes = 255;

std::string hex(unsigned value, int digits) {
  char text[16];
  std::snprintf(text, sizeof text, "0x%0*X", digits, value);
  return text;
}

std::size_t word_of(std::size_t byte_offset) { return byte_offset / 2; }

// The strings category: a count, then each string as a length byte and its
// characters (ETG.2010, Table 6). String index 1 is the first.
std::vector<std::string> parse_strings(std::span<const std::uint8_t> data,
                                       std::size_t category_byte) {
  std::vector<std::string> strings;
  if (data.empty()) {
    return strings;
  }
  const std::size_t count = data[0];
  std::size_t offset = 1;
  for (std::size_t i = 0; i < count; ++i) {
    if (offset >= data.size() || offset + 1 + data[offset] > data.size()) {
      throw SiiError("SII strings category at word " + hex(word_of(category_byte), 4) +
                     ": string " + std::to_string(i + 1) + " runs past the category");
    }
    const std::size_t length = data[offset];
    strings.emplace_back(data.begin() + static_cast<std::ptrdiff_t>(offset + 1),
                         data.begin() + static_cast<std::ptrdiff_t>(offset + 1 + length));
    offset += 1 + length;
  }
  return strings;
}

void append_le16(std::vector<std::uint8_t>& out, std::uint16_t value) {
  out.push_back(static_cast<std::uint8_t>(value));
  out.push_back(static_cast<std::uint8_t>(value >> 8));
}

// Appends a category header and its data, padded to whole words.
void append_category(std::vector<std::uint8_t>& image, SiiCategory type,
                     std::vector<std::uint8_t> data) {
  if (data.size() % 2 != 0) {
    data.push_back(0);
  }
  append_le16(image, static_cast<std::uint16_t>(type));
  append_le16(image, static_cast<std::uint16_t>(data.size() / 2));
  image.insert(image.end(), data.begin(), data.end());
}

}  // namespace

std::uint8_t sii_checksum(std::span<const std::uint8_t> first_14_bytes) noexcept {
  std::uint8_t crc = 0xFF;
  for (const std::uint8_t byte : first_14_bytes) {
    crc ^= byte;
    for (int bit = 0; bit < 8; ++bit) {
      crc = (crc & 0x80) != 0 ? static_cast<std::uint8_t>((crc << 1) ^ 0x07)
                              : static_cast<std::uint8_t>(crc << 1);
    }
  }
  return crc;
}

SiiInfo parse_sii_image(std::span<const std::uint8_t> image) {
  if (image.size() < kHeaderBytes) {
    throw SiiError("SII image of " + std::to_string(image.size()) +
                   " bytes is shorter than its 128-byte header");
  }
  const std::uint8_t stored = image[byte_of(sii_word::kChecksum)];
  const std::uint8_t computed = sii_checksum(image.first(kChecksummedBytes));
  if (stored != computed) {
    throw SiiError("SII checksum " + hex(stored, 2) + " at word " + hex(sii_word::kChecksum, 4) +
                   " does not match the computed " + hex(computed, 2));
  }
  const auto word16 = [&](std::uint16_t word) { return load_le16(image.data() + byte_of(word)); };
  const auto word32 = [&](std::uint16_t word) { return load_le32(image.data() + byte_of(word)); };
  SiiInfo info;
  info.station_alias = word16(sii_word::kStationAlias);
  info.vendor_id = word32(sii_word::kVendorId);
  info.product_code = word32(sii_word::kProductCode);
  info.revision = word32(sii_word::kRevision);
  info.serial = word32(sii_word::kSerial);
  info.bootstrap_rx = {word16(sii_word::kBootstrapRxMailbox),
                       word16(sii_word::kBootstrapRxMailbox + 1)};
  info.bootstrap_tx = {word16(sii_word::kBootstrapTxMailbox),
                       word16(sii_word::kBootstrapTxMailbox + 1)};
  info.rx_mailbox = {word16(sii_word::kStandardRxMailboxOffset),
                     word16(sii_word::kStandardRxMailboxSize)};
  info.tx_mailbox = {word16(sii_word::kStandardTxMailboxOffset),
                     word16(sii_word::kStandardTxMailboxSize)};
  info.mailbox_protocols = word16(sii_word::kMailboxProtocols);

  std::vector<std::string> strings;
  std::size_t name_index = 0;
  // Each category takes at least 4 bytes, so the loop ends within
  // image.size() / 4 rounds. An image that ends at a category boundary
  // without the end marker is taken as ended (a master may stop reading
  // at its size limit).
  std::size_t offset = kHeaderBytes;
  while (offset + kCategoryHeaderBytes <= image.size()) {
    const std::uint16_t raw_type = load_le16(image.data() + offset);
    if (raw_type == static_cast<std::uint16_t>(SiiCategory::end)) {
      break;
    }
    const std::size_t bytes = byte_of(load_le16(image.data() + offset + 2));
    const std::size_t data_start = offset + kCategoryHeaderBytes;
    if (data_start + bytes > image.size()) {
      throw SiiError("SII category " + std::to_string(raw_type & kCategoryTypeMask) + " at word " +
                     hex(word_of(offset), 4) + " of " + std::to_string(bytes / 2) +
                     " words runs past the end of the " + std::to_string(image.size() / 2) +
                     "-word image");
    }
    const std::span<const std::uint8_t> data = image.subspan(data_start, bytes);
    switch (static_cast<SiiCategory>(raw_type & kCategoryTypeMask)) {
      case SiiCategory::strings:
        strings = parse_strings(data, offset);
        break;
      case SiiCategory::general:
        if (data.size() > kGeneralNameIndex) {
          name_index = data[kGeneralNameIndex];
        }
        break;
      case SiiCategory::sync_manager:
        for (std::size_t at = 0; at + kSyncManagerEntryBytes <= data.size();
             at += kSyncManagerEntryBytes) {
          SiiSyncManager sm;
          sm.start = load_le16(data.data() + at);
          sm.length = load_le16(data.data() + at + 2);
          sm.control = data[at + 4];
          sm.enable = data[at + 6];
          sm.type = data[at + 7];
          info.sync_managers.push_back(sm);
        }
        break;
      case SiiCategory::distributed_clocks:
        info.distributed_clocks = true;
        break;
      default:
        break;  // categories the master does not use
    }
    offset = data_start + bytes;
  }
  // A name index past the strings is a sloppy SII, not a broken one: the
  // name is only shown to the user.
  if (name_index >= 1 && name_index <= strings.size()) {
    info.name = strings[name_index - 1];
  }
  return info;
}

std::vector<std::uint8_t> build_sii_image(const SiiInfo& info) {
  if (info.name.size() > kMaxStringBytes) {
    throw std::invalid_argument("SII name of " + std::to_string(info.name.size()) +
                                " bytes is longer than 255");
  }
  std::vector<std::uint8_t> image(kHeaderBytes, 0);
  const auto put16 = [&](std::uint16_t word, std::uint16_t value) {
    store_le16(image.data() + byte_of(word), value);
  };
  const auto put32 = [&](std::uint16_t word, std::uint32_t value) {
    store_le32(image.data() + byte_of(word), value);
  };
  put16(sii_word::kStationAlias, info.station_alias);
  put32(sii_word::kVendorId, info.vendor_id);
  put32(sii_word::kProductCode, info.product_code);
  put32(sii_word::kRevision, info.revision);
  put32(sii_word::kSerial, info.serial);
  put16(sii_word::kBootstrapRxMailbox, info.bootstrap_rx.offset);
  put16(sii_word::kBootstrapRxMailbox + 1, info.bootstrap_rx.size);
  put16(sii_word::kBootstrapTxMailbox, info.bootstrap_tx.offset);
  put16(sii_word::kBootstrapTxMailbox + 1, info.bootstrap_tx.size);
  put16(sii_word::kStandardRxMailboxOffset, info.rx_mailbox.offset);
  put16(sii_word::kStandardRxMailboxSize, info.rx_mailbox.size);
  put16(sii_word::kStandardTxMailboxOffset, info.tx_mailbox.offset);
  put16(sii_word::kStandardTxMailboxSize, info.tx_mailbox.size);
  put16(sii_word::kMailboxProtocols, info.mailbox_protocols);
  put16(sii_word::kVersion, 1);
  image[byte_of(sii_word::kChecksum)] = sii_checksum(std::span(image).first(kChecksummedBytes));

  std::vector<std::uint8_t> strings;
  if (!info.name.empty()) {
    strings.push_back(1);
    strings.push_back(static_cast<std::uint8_t>(info.name.size()));
    strings.insert(strings.end(), info.name.begin(), info.name.end());
    append_category(image, SiiCategory::strings, std::move(strings));
  }
  std::vector<std::uint8_t> general(kGeneralBytes, 0);
  general[kGeneralNameIndex] = info.name.empty() ? 0 : 1;
  if ((info.mailbox_protocols & mailbox_protocol::kCoe) != 0) {
    general[kGeneralCoeDetails] = kCoeDetails;
  }
  append_category(image, SiiCategory::general, std::move(general));
  if (!info.sync_managers.empty()) {
    std::vector<std::uint8_t> sms;
    for (const SiiSyncManager& sm : info.sync_managers) {
      append_le16(sms, sm.start);
      append_le16(sms, sm.length);
      sms.push_back(sm.control);
      sms.push_back(0);  // status, unused in the SII
      sms.push_back(sm.enable);
      sms.push_back(sm.type);
    }
    append_category(image, SiiCategory::sync_manager, std::move(sms));
  }
  if (info.distributed_clocks) {
    std::vector<std::uint8_t> dc(kDcEntryBytes, 0);
    store_le16(dc.data() + kDcAssignActivateOffset, kAssignActivateCyclicSync0);
    append_category(image, SiiCategory::distributed_clocks, std::move(dc));
  }
  append_le16(image, static_cast<std::uint16_t>(SiiCategory::end));
  append_le16(image, 0);
  // EEPROM size in kbit minus 1 (ETG.2010, Table 2), rounded up.
  const std::size_t kbit = std::max<std::size_t>(1, (image.size() * 8 + 1023) / 1024);
  put16(sii_word::kEepromSize, static_cast<std::uint16_t>(kbit - 1));
  return image;
}

}  // namespace gearshift::ethercat
