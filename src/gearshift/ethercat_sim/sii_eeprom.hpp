// The SII EEPROM behind ESC registers 0x0500-0x050F as the EtherCAT side
// sees it (Beckhoff, "EtherCAT Slave Controller", Section I chapter 11 and
// Section II 0x0500-0x050F): the master writes a command and a word address,
// the interface is busy for a while, then the data registers hold 4 or 8
// bytes. The image is fixed at construction; nothing here allocates later.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace gearshift::ethercat::sim {

struct EepromCounters {
  std::uint64_t reads = 0;
  std::uint64_t writes = 0;
  std::uint64_t reloads = 0;
  std::uint64_t refused = 0;  // invalid command, write without enable, command while busy
};

class SiiEeprom {
 public:
  // `busy_ns`: how long a command keeps the busy bit set (a real I2C EEPROM
  // takes ~0.1-1 ms per access; 0 completes at the next frame).
  SiiEeprom(std::vector<std::uint8_t> image, std::int64_t busy_ns, bool eight_byte_reads);

  // Registers 0x0500-0x050F of the ESC, as one block.
  using Registers = std::span<std::uint8_t, 16>;

  // The reset values of 0x0500-0x050F.
  void reset(Registers registers) noexcept;
  // True while a command runs: the ESC then ignores ECAT writes of
  // 0x0502-0x050F (Section II, 0x0502 note).
  bool busy() const noexcept { return busy_; }
  // The EtherCAT side wrote the control word (0x0502:0x0503) with `value`.
  void on_control_written(Registers registers, std::uint16_t value, std::int64_t now_ns) noexcept;
  // Completes a command whose time is up.
  void update(Registers registers, std::int64_t now_ns) noexcept;

  std::span<const std::uint8_t> image() const noexcept { return image_; }
  // A fault: inverts one byte of the image (the master's checksum check of
  // words 0-6 then fails when the byte is below 14).
  void corrupt_byte(std::size_t offset) noexcept {
    if (offset < image_.size()) {
      image_[offset] = static_cast<std::uint8_t>(~image_[offset]);
    }
  }
  const EepromCounters& counters() const noexcept { return counters_; }

 private:
  void set_status(Registers registers) noexcept;

  std::vector<std::uint8_t> image_;
  std::int64_t busy_ns_ = 0;
  bool eight_byte_reads_ = true;
  bool busy_ = false;
  std::uint16_t command_ = 0;  // the running command (bits 8-10)
  std::uint16_t errors_ = 0;   // bits 11-14
  bool write_enable_ = false;
  std::int64_t done_ns_ = 0;
  EepromCounters counters_{};
};

}  // namespace gearshift::ethercat::sim
