// Reading a slave's SII (its EEPROM) through the ESC's EEPROM interface
// (Beckhoff ESC datasheet Section II, registers 0x0500-0x050F; ETG.2010):
// wait until 0x0502 is not busy, write the read command and the word
// address (one FPWR of 6 bytes at 0x0502), wait again, then read 4 or 8
// bytes at 0x0508 as the status register's bit 6 says. A missing
// acknowledge (NACK) is cleared and the read retried a bounded number of
// times. The image is read as far as the category list goes: the fixed
// header (words 0x00-0x3F), then category by category up to the end marker,
// bounded by the EEPROM size in word 0x003E. parse_sii_image then checks the
// checksum and decodes it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "gearshift/ethercat/sii.hpp"
#include "gearshift/ethercat_master/link.hpp"

namespace gearshift::ethercat::master {

struct SiiReadSettings {
  // One EEPROM command (SOEM's EC_TIMEOUTEEP is 20 ms).
  std::int64_t busy_timeout_ns = 20'000'000;
  int nack_retries = 3;
  // Upper bound of the walk whatever the EEPROM size word says (64 KiB).
  std::size_t max_bytes = 0x10000;
};

class SiiReader {
 public:
  SiiReader(Link& link, const SlaveAddress& slave, SiiReadSettings settings = {}) noexcept
      : link_(link), slave_(slave), settings_(settings) {}

  // The whole image: header and categories up to and with the end marker.
  // Throws Error naming the slave ("slave 0 (0x1001): SII read of word
  // 0x0040: EEPROM busy for 20 ms").
  std::vector<std::uint8_t> read_image();
  // read_image, then parse_sii_image; a malformed image throws Error
  // "slave 0 (0x1001): SII checksum 0x12 at word 0x0007 does not match ...".
  SiiInfo read();

  // EEPROM read commands issued (each reads 4 or 8 bytes).
  std::size_t read_commands() const noexcept { return read_commands_; }

 private:
  void extend_to(std::vector<std::uint8_t>& image, std::size_t bytes);
  // Reads the chunk (4 or 8 bytes) that starts at `word`.
  void read_chunk(std::uint32_t word, std::vector<std::uint8_t>& out);
  std::uint16_t wait_not_busy(std::uint32_t word);

  Link& link_;
  SlaveAddress slave_;
  SiiReadSettings settings_;
  std::size_t read_commands_ = 0;
};

}  // namespace gearshift::ethercat::master
