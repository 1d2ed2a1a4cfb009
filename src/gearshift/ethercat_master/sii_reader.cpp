#include "gearshift/ethercat_master/sii_reader.hpp"

#include <array>

#include <fmt/format.h>

#include "gearshift/ethercat/registers.hpp"
#include "gearshift/ethercat/wire.hpp"

namespace gearshift::ethercat::master {

namespace {

constexpr std::size_t kHeaderBytes = std::size_t{sii_word::kFirstCategory} * 2;
constexpr std::size_t kCategoryHeaderBytes = 4;  // type and size in words

}  // namespace

std::uint16_t SiiReader::wait_not_busy(std::uint32_t word) {
  const std::int64_t deadline = monotonic_now_ns() + settings_.busy_timeout_ns;
  while (true) {
    const auto status = link_.read_register<std::uint16_t>(slave_, reg::kEepromControl);
    if ((status & eeprom::kBusy) == 0) {
      return status;
    }
    if (monotonic_now_ns() >= deadline) {
      throw Error(fmt::format("{}: SII read of word {}: EEPROM busy for {} ms", slave_label(slave_),
                              hex(word, 4), settings_.busy_timeout_ns / 1'000'000));
    }
  }
}

void SiiReader::read_chunk(std::uint32_t word, std::vector<std::uint8_t>& out) {
  for (int attempt = 0;; ++attempt) {
    std::uint16_t status = wait_not_busy(word);
    if ((status & eeprom::kErrorMask) != 0) {
      // A command (here the no-op 0) clears the error bits.
      link_.write_register<std::uint16_t>(slave_, reg::kEepromControl, 0);
      wait_not_busy(word);
    }
    std::array<std::uint8_t, 6> command{};
    store_le16(command.data(), eeprom::kCommandRead);
    store_le32(command.data() + 2, word);
    link_.write_bytes(slave_, reg::kEepromControl, command);
    ++read_commands_;
    status = wait_not_busy(word);
    if ((status & eeprom::kErrorAcknowledge) != 0 && attempt < settings_.nack_retries) {
      continue;
    }
    if ((status & eeprom::kErrorMask) != 0) {
      throw Error(fmt::format(
          "{}: SII read of word {} failed: EEPROM status {}{}", slave_label(slave_), hex(word, 4),
          hex(status, 4),
          (status & eeprom::kErrorAcknowledge) != 0
              ? fmt::format(" (no acknowledge after {} retries)", settings_.nack_retries)
              : std::string()));
    }
    const std::size_t size = (status & eeprom::kReadSize8Bytes) != 0 ? 8 : 4;
    std::array<std::uint8_t, 8> data{};
    link_.read_bytes(slave_, reg::kEepromData, std::span<std::uint8_t>(data.data(), size));
    out.insert(out.end(), data.begin(), data.begin() + static_cast<std::ptrdiff_t>(size));
    return;
  }
}

void SiiReader::extend_to(std::vector<std::uint8_t>& image, std::size_t bytes) {
  while (image.size() < bytes) {
    read_chunk(static_cast<std::uint32_t>(image.size() / 2), image);
  }
}

std::vector<std::uint8_t> SiiReader::read_image() {
  std::vector<std::uint8_t> image;
  extend_to(image, kHeaderBytes);
  // Word 0x003E: EEPROM size in kbit, minus 1.
  const std::size_t eeprom_bytes =
      (static_cast<std::size_t>(load_le16(image.data() + std::size_t{sii_word::kEepromSize} * 2)) +
       1) *
      128;
  const std::size_t limit = std::min(eeprom_bytes, settings_.max_bytes);
  std::size_t category = kHeaderBytes;
  while (true) {
    if (category + kCategoryHeaderBytes > limit) {
      throw Error(fmt::format(
          "{}: SII category list runs past the end of the EEPROM ({} bytes) without an end marker",
          slave_label(slave_), limit));
    }
    extend_to(image, category + kCategoryHeaderBytes);
    const std::uint16_t type = load_le16(image.data() + category);
    if (type == static_cast<std::uint16_t>(SiiCategory::end)) {
      image.resize(category + kCategoryHeaderBytes);
      return image;
    }
    const std::size_t size_bytes =
        static_cast<std::size_t>(load_le16(image.data() + category + 2)) * 2;
    category += kCategoryHeaderBytes + size_bytes;
  }
}

SiiInfo SiiReader::read() {
  const std::vector<std::uint8_t> image = read_image();
  try {
    return parse_sii_image(image);
  } catch (const SiiError& error) {
    throw Error(fmt::format("{}: {}", slave_label(slave_), error.what()));
  }
}

}  // namespace gearshift::ethercat::master
