// The EtherCAT frame and datagram codec: an Ethernet II frame of EtherType
// 0x88A4 holding a 2-byte EtherCAT header and one or more datagrams, each a
// 10-byte header, its data and a 2-byte working counter (ETG.1000.4; Beckhoff,
// "EtherCAT Slave Controller Technology", Section I, 2.2 and Table 7).
//
// The builder writes into a caller-owned buffer and the parser returns views
// into the caller's bytes: neither allocates, so both run in the bus cycle.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace gearshift::ethercat {

constexpr std::uint16_t kEtherType = 0x88A4;
constexpr std::size_t kEthernetHeaderBytes = 14;  // destination, source, EtherType
constexpr std::size_t kFrameHeaderBytes = 2;      // EtherCAT length and type
constexpr std::size_t kDatagramHeaderBytes = 10;
constexpr std::size_t kWorkingCounterBytes = 2;
constexpr std::size_t kDatagramOverheadBytes = kDatagramHeaderBytes + kWorkingCounterBytes;
// Ethernet's minimum and maximum frame without the 4-byte FCS (IEEE 802.3).
constexpr std::size_t kMinFrameBytes = 60;
constexpr std::size_t kMaxFrameBytes = 1514;
// The EtherCAT payload of one frame is at most 1498 bytes, so one datagram
// carries at most 1486 data bytes (ETG.1000.4, 2.2).
constexpr std::size_t kMaxPayloadBytes = kMaxFrameBytes - kEthernetHeaderBytes - kFrameHeaderBytes;
constexpr std::size_t kMaxDatagramDataBytes = kMaxPayloadBytes - kDatagramOverheadBytes;
// Assumption: a master for 1 to 8 slaves never needs more datagrams in one
// frame; a received frame with more is refused, not truncated.
constexpr std::size_t kMaxDatagramsPerFrame = 16;

// EtherCAT header type 1: the frame carries datagrams (DLPDUs).
constexpr std::uint16_t kFrameTypeDatagrams = 1;

enum class Command : std::uint8_t {
  nop = 0x00,
  aprd = 0x01,  // auto-increment read
  apwr = 0x02,  // auto-increment write
  aprw = 0x03,  // auto-increment read/write
  fprd = 0x04,  // configured-address read
  fpwr = 0x05,  // configured-address write
  fprw = 0x06,  // configured-address read/write
  brd = 0x07,   // broadcast read
  bwr = 0x08,   // broadcast write
  brw = 0x09,   // broadcast read/write
  lrd = 0x0A,   // logical read
  lwr = 0x0B,   // logical write
  lrw = 0x0C,   // logical read/write
  armw = 0x0D,  // auto-increment read, multiple write
  frmw = 0x0E,  // configured-address read, multiple write
};

enum class Addressing : std::uint8_t { none, auto_increment, configured, broadcast, logical };
enum class Access : std::uint8_t { none, read, write, read_write, read_multiple_write };

bool is_known_command(std::uint8_t code) noexcept;
// "APRD", "LRW", ...; "unknown" for a code outside the table.
std::string_view command_name(Command command) noexcept;
Addressing command_addressing(Command command) noexcept;
Access command_access(Command command) noexcept;

using MacAddress = std::array<std::uint8_t, 6>;
// ESCs ignore MAC addresses; the master sends to broadcast, and every ESC
// sets bit 1 of the first source byte (the locally-administered bit) on the
// way (Section I, 3), so a returned frame is told from the master's own.
// The master's source must therefore have that bit clear (04:... comes back
// as 06:...), and be unicast: Wireshark flags a group address as source.
// Assumption: a fixed address in no vendor's use on a dedicated EtherCAT
// segment (SOEM's secondary port uses 04:04:04:04:04:04 the same way).
constexpr MacAddress kBroadcastMac{0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF};
constexpr MacAddress kMasterMac{0x04, 0x00, 0x00, 0x00, 0x00, 0x01};
constexpr std::uint8_t kProcessedSourceBit = 0x02;
static_assert((kMasterMac[0] & (kProcessedSourceBit | 0x01)) == 0,
              "the master's source address must be unicast with the processed bit clear");

// ADP of the slave at `position` (0 = first) in auto-increment addressing:
// each slave increments ADP and the one that sees 0 is addressed.
constexpr std::uint16_t auto_increment_address(std::uint16_t position) noexcept {
  return static_cast<std::uint16_t>(0U - position);
}

// A datagram inside a frame buffer: reads and writes its fields in place.
// Like std::span, a const view still writes the bytes it refers to.
class DatagramView {
 public:
  DatagramView() noexcept = default;
  explicit DatagramView(std::uint8_t* start) noexcept : start_(start) {}

  Command command() const noexcept;
  std::uint8_t command_code() const noexcept { return start_[0]; }
  std::uint8_t index() const noexcept { return start_[1]; }
  std::uint16_t adp() const noexcept;
  void set_adp(std::uint16_t adp) const noexcept;
  std::uint16_t ado() const noexcept;
  // LRD/LWR/LRW: the 32-bit logical address (ADP low half, ADO high half).
  std::uint32_t logical_address() const noexcept;
  std::uint16_t length() const noexcept;
  bool circulating() const noexcept;
  bool more_follows() const noexcept;
  std::uint16_t irq() const noexcept;
  void set_irq(std::uint16_t irq) const noexcept;
  std::span<std::uint8_t> data() const noexcept;
  std::uint16_t working_counter() const noexcept;
  void set_working_counter(std::uint16_t wkc) const noexcept;
  // The datagram's bytes in its frame: header, data and working counter.
  std::size_t size_bytes() const noexcept { return kDatagramOverheadBytes + length(); }

 private:
  std::uint8_t* start_ = nullptr;
};

enum class FrameError : std::uint8_t {
  none,
  too_short,           // shorter than the Ethernet and EtherCAT headers
  wrong_ethertype,     // not 0x88A4
  wrong_type,          // EtherCAT header type other than 1
  bad_length,          // the EtherCAT length runs past the frame
  truncated_datagram,  // a datagram runs past the EtherCAT length
  too_many_datagrams,  // more than kMaxDatagramsPerFrame
  no_datagram,         // an EtherCAT length of zero
};

std::string_view frame_error_text(FrameError error) noexcept;

// The datagrams of one parsed frame, in order.
struct DatagramList {
  std::array<DatagramView, kMaxDatagramsPerFrame> items{};
  std::size_t count = 0;

  const DatagramView* begin() const noexcept { return items.data(); }
  const DatagramView* end() const noexcept { return items.data() + count; }
  const DatagramView& operator[](std::size_t i) const noexcept { return items[i]; }
};

// Parses an Ethernet frame (no FCS) into views of its datagrams. Bytes past
// the EtherCAT length (Ethernet padding) are ignored.
FrameError parse_frame(std::span<std::uint8_t> frame, DatagramList& out) noexcept;

MacAddress frame_source(std::span<const std::uint8_t> frame) noexcept;
// What an ESC does to every frame it forwards: set bit 1 of the first
// source byte. The frame must hold an Ethernet header.
void mark_frame_processed(std::span<std::uint8_t> frame) noexcept;
// True when the frame went through at least one ESC (or was written by one).
bool frame_was_processed(std::span<const std::uint8_t> frame) noexcept;

// Builds one frame in a caller-owned buffer of at least kMaxFrameBytes.
class FrameBuilder {
 public:
  explicit FrameBuilder(std::span<std::uint8_t> buffer) noexcept;

  // Starts a new frame: Ethernet header (broadcast destination) and an empty
  // EtherCAT header.
  void reset(const MacAddress& source = kMasterMac) noexcept;

  // Appends a datagram with `length` zeroed data bytes and a working counter
  // of 0, and returns its data for the caller to fill. Returns an empty span
  // (and sets overflowed()) when the frame has no room or is full.
  std::span<std::uint8_t> append(Command command, std::uint8_t index, std::uint16_t adp,
                                 std::uint16_t ado, std::uint16_t length) noexcept;
  std::span<std::uint8_t> append_logical(Command command, std::uint8_t index,
                                         std::uint32_t logical_address,
                                         std::uint16_t length) noexcept;

  // Sets the 'more datagrams' flags and the EtherCAT length, pads the frame
  // to the Ethernet minimum and returns it.
  std::span<const std::uint8_t> finish() noexcept;

  std::size_t datagram_count() const noexcept { return count_; }
  // Offset of datagram i from the start of the frame (for finding its reply).
  std::size_t datagram_offset(std::size_t i) const noexcept { return offsets_[i]; }
  bool overflowed() const noexcept { return overflowed_; }

 private:
  std::span<std::uint8_t> buffer_;
  std::size_t end_ = 0;
  std::size_t count_ = 0;
  std::array<std::size_t, kMaxDatagramsPerFrame> offsets_{};
  bool overflowed_ = false;
};

}  // namespace gearshift::ethercat
