#include "gearshift/ethercat_sim/sii_eeprom.hpp"

#include <algorithm>
#include <utility>

#include "gearshift/ethercat/registers.hpp"
#include "gearshift/ethercat/wire.hpp"

namespace gearshift::ethercat::sim {
namespace {

// Offsets inside the 0x0500-0x050F block.
constexpr std::size_t kControl = 2;
constexpr std::size_t kAddress = 4;
constexpr std::size_t kData = 8;
constexpr std::uint16_t kWriteEnable = 0x0001;
constexpr std::uint16_t kCommandWriteBits = eeprom::kCommandWrite & eeprom::kCommandMask;

}  // namespace

SiiEeprom::SiiEeprom(std::vector<std::uint8_t> image, std::int64_t busy_ns, bool eight_byte_reads)
    : image_(std::move(image)),
      busy_ns_(std::max<std::int64_t>(busy_ns, 0)),
      eight_byte_reads_(eight_byte_reads) {}

void SiiEeprom::reset(Registers registers) noexcept {
  std::fill(registers.begin(), registers.end(), std::uint8_t{0});
  busy_ = false;
  command_ = 0;
  errors_ = 0;
  write_enable_ = false;
  set_status(registers);
}

void SiiEeprom::set_status(Registers registers) noexcept {
  std::uint16_t status = errors_;
  if (write_enable_) {
    status |= kWriteEnable;
  }
  if (eight_byte_reads_) {
    status |= eeprom::kReadSize8Bytes;
  }
  if (busy_) {
    status |= static_cast<std::uint16_t>(eeprom::kBusy | command_);
  }
  store_le16(registers.data() + kControl, status);
}

void SiiEeprom::on_control_written(Registers registers, std::uint16_t value,
                                   std::int64_t now_ns) noexcept {
  if (busy_) {
    ++counters_.refused;
    return;
  }
  write_enable_ = (value & kWriteEnable) != 0;
  const auto command = static_cast<std::uint16_t>(value & eeprom::kCommandMask);
  errors_ = 0;  // a new command (or the idle command) clears the error bits
  if (command != 0) {
    const bool known = command == eeprom::kCommandRead || command == kCommandWriteBits ||
                       command == eeprom::kCommandReload;
    if (!known) {
      errors_ |= eeprom::kErrorAcknowledge;
      ++counters_.refused;
    } else if (command == kCommandWriteBits && !write_enable_) {
      errors_ |= eeprom::kErrorWriteEnable;
      ++counters_.refused;
    } else {
      busy_ = true;
      command_ = command;
      done_ns_ = now_ns + busy_ns_;
    }
  }
  set_status(registers);
}

void SiiEeprom::update(Registers registers, std::int64_t now_ns) noexcept {
  if (!busy_ || now_ns < done_ns_) {
    return;
  }
  const std::uint64_t byte_address =
      static_cast<std::uint64_t>(load_le32(registers.data() + kAddress)) * 2;
  if (command_ == eeprom::kCommandRead) {
    const std::size_t count = eight_byte_reads_ ? 8 : 4;
    for (std::size_t i = 0; i < 8; ++i) {
      const std::uint64_t at = byte_address + i;
      // An erased EEPROM reads 0xFF past the image.
      registers[kData + i] = i >= count ? 0 : at < image_.size() ? image_[at] : 0xFF;
    }
    ++counters_.reads;
  } else if (command_ == kCommandWriteBits) {
    if (byte_address + 1 < image_.size()) {
      image_[byte_address] = registers[kData];
      image_[byte_address + 1] = registers[kData + 1];
      ++counters_.writes;
    } else {
      errors_ |= eeprom::kErrorAcknowledge;  // no EEPROM cell answers there
      ++counters_.refused;
    }
  } else {
    ++counters_.reloads;
  }
  busy_ = false;
  command_ = 0;
  set_status(registers);
}

}  // namespace gearshift::ethercat::sim
