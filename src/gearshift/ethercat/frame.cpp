#include "gearshift/ethercat/frame.hpp"

#include <algorithm>

#include "gearshift/ethercat/wire.hpp"

namespace gearshift::ethercat {
namespace {

constexpr std::size_t kPayloadStart = kEthernetHeaderBytes + kFrameHeaderBytes;
constexpr std::uint16_t kLengthMask = 0x07FF;
constexpr std::uint16_t kCirculatingBit = 0x4000;
constexpr std::uint16_t kMoreBit = 0x8000;

}  // namespace

bool is_known_command(std::uint8_t code) noexcept { return code <= 0x0E; }

std::string_view command_name(Command command) noexcept {
  switch (command) {
    case Command::nop:
      return "NOP";
    case Command::aprd:
      return "APRD";
    case Command::apwr:
      return "APWR";
    case Command::aprw:
      return "APRW";
    case Command::fprd:
      return "FPRD";
    case Command::fpwr:
      return "FPWR";
    case Command::fprw:
      return "FPRW";
    case Command::brd:
      return "BRD";
    case Command::bwr:
      return "BWR";
    case Command::brw:
      return "BRW";
    case Command::lrd:
      return "LRD";
    case Command::lwr:
      return "LWR";
    case Command::lrw:
      return "LRW";
    case Command::armw:
      return "ARMW";
    case Command::frmw:
      return "FRMW";
  }
  return "unknown";
}

Addressing command_addressing(Command command) noexcept {
  switch (command) {
    case Command::aprd:
    case Command::apwr:
    case Command::aprw:
    case Command::armw:
      return Addressing::auto_increment;
    case Command::fprd:
    case Command::fpwr:
    case Command::fprw:
    case Command::frmw:
      return Addressing::configured;
    case Command::brd:
    case Command::bwr:
    case Command::brw:
      return Addressing::broadcast;
    case Command::lrd:
    case Command::lwr:
    case Command::lrw:
      return Addressing::logical;
    case Command::nop:
      break;
  }
  return Addressing::none;
}

Access command_access(Command command) noexcept {
  switch (command) {
    case Command::aprd:
    case Command::fprd:
    case Command::brd:
    case Command::lrd:
      return Access::read;
    case Command::apwr:
    case Command::fpwr:
    case Command::bwr:
    case Command::lwr:
      return Access::write;
    case Command::aprw:
    case Command::fprw:
    case Command::brw:
    case Command::lrw:
      return Access::read_write;
    case Command::armw:
    case Command::frmw:
      return Access::read_multiple_write;
    case Command::nop:
      break;
  }
  return Access::none;
}

Command DatagramView::command() const noexcept { return static_cast<Command>(start_[0]); }
std::uint16_t DatagramView::adp() const noexcept { return load_le16(start_ + 2); }
void DatagramView::set_adp(std::uint16_t adp) const noexcept { store_le16(start_ + 2, adp); }
std::uint16_t DatagramView::ado() const noexcept { return load_le16(start_ + 4); }
std::uint32_t DatagramView::logical_address() const noexcept { return load_le32(start_ + 2); }
std::uint16_t DatagramView::length() const noexcept {
  return static_cast<std::uint16_t>(load_le16(start_ + 6) & kLengthMask);
}
bool DatagramView::circulating() const noexcept {
  return (load_le16(start_ + 6) & kCirculatingBit) != 0;
}
bool DatagramView::more_follows() const noexcept { return (load_le16(start_ + 6) & kMoreBit) != 0; }
std::uint16_t DatagramView::irq() const noexcept { return load_le16(start_ + 8); }
void DatagramView::set_irq(std::uint16_t irq) const noexcept { store_le16(start_ + 8, irq); }
std::span<std::uint8_t> DatagramView::data() const noexcept {
  return {start_ + kDatagramHeaderBytes, length()};
}
std::uint16_t DatagramView::working_counter() const noexcept {
  return load_le16(start_ + kDatagramHeaderBytes + length());
}
void DatagramView::set_working_counter(std::uint16_t wkc) const noexcept {
  store_le16(start_ + kDatagramHeaderBytes + length(), wkc);
}

std::string_view frame_error_text(FrameError error) noexcept {
  switch (error) {
    case FrameError::none:
      return "no error";
    case FrameError::too_short:
      return "frame shorter than the Ethernet and EtherCAT headers";
    case FrameError::wrong_ethertype:
      return "EtherType is not 0x88A4";
    case FrameError::wrong_type:
      return "EtherCAT header type is not 1 (datagrams)";
    case FrameError::bad_length:
      return "EtherCAT length runs past the end of the frame";
    case FrameError::truncated_datagram:
      return "a datagram runs past the EtherCAT length";
    case FrameError::too_many_datagrams:
      return "more datagrams than one frame may hold here";
    case FrameError::no_datagram:
      return "EtherCAT length of zero";
  }
  return "unknown frame error";
}

FrameError parse_frame(std::span<std::uint8_t> frame, DatagramList& out) noexcept {
  out.count = 0;
  if (frame.size() < kPayloadStart) {
    return FrameError::too_short;
  }
  if (frame[12] != (kEtherType >> 8) || frame[13] != (kEtherType & 0xFF)) {
    return FrameError::wrong_ethertype;
  }
  const std::uint16_t header = load_le16(frame.data() + kEthernetHeaderBytes);
  if ((header >> 12) != kFrameTypeDatagrams) {
    return FrameError::wrong_type;
  }
  const std::size_t length = header & kLengthMask;
  if (length == 0) {
    return FrameError::no_datagram;
  }
  if (kPayloadStart + length > frame.size()) {
    return FrameError::bad_length;
  }
  std::size_t offset = kPayloadStart;
  const std::size_t end = kPayloadStart + length;
  // Each datagram takes at least 12 bytes, so this loop runs at most
  // length / 12 + 1 times.
  while (true) {
    if (offset + kDatagramOverheadBytes > end) {
      out.count = 0;
      return FrameError::truncated_datagram;
    }
    const DatagramView view(frame.data() + offset);
    if (offset + view.size_bytes() > end) {
      out.count = 0;
      return FrameError::truncated_datagram;
    }
    if (out.count == kMaxDatagramsPerFrame) {
      out.count = 0;
      return FrameError::too_many_datagrams;
    }
    out.items[out.count++] = view;
    offset += view.size_bytes();
    if (!view.more_follows()) {
      break;
    }
  }
  return FrameError::none;
}

MacAddress frame_source(std::span<const std::uint8_t> frame) noexcept {
  MacAddress source{};
  if (frame.size() >= kEthernetHeaderBytes) {
    std::copy_n(frame.begin() + 6, source.size(), source.begin());
  }
  return source;
}

void mark_frame_processed(std::span<std::uint8_t> frame) noexcept {
  if (frame.size() >= kEthernetHeaderBytes) {
    frame[6] |= kProcessedSourceBit;
  }
}

bool frame_was_processed(std::span<const std::uint8_t> frame) noexcept {
  return frame.size() >= kEthernetHeaderBytes && (frame[6] & kProcessedSourceBit) != 0;
}

FrameBuilder::FrameBuilder(std::span<std::uint8_t> buffer) noexcept : buffer_(buffer) { reset(); }

void FrameBuilder::reset(const MacAddress& source) noexcept {
  count_ = 0;
  overflowed_ = buffer_.size() < kMaxFrameBytes;
  end_ = kPayloadStart;
  if (overflowed_) {
    return;
  }
  std::copy(kBroadcastMac.begin(), kBroadcastMac.end(), buffer_.begin());
  std::copy(source.begin(), source.end(), buffer_.begin() + 6);
  buffer_[12] = kEtherType >> 8;
  buffer_[13] = kEtherType & 0xFF;
  store_le16(buffer_.data() + kEthernetHeaderBytes, kFrameTypeDatagrams << 12);
}

std::span<std::uint8_t> FrameBuilder::append(Command command, std::uint8_t index, std::uint16_t adp,
                                             std::uint16_t ado, std::uint16_t length) noexcept {
  if (overflowed_ || count_ == kMaxDatagramsPerFrame || length > kMaxDatagramDataBytes ||
      end_ + kDatagramOverheadBytes + length > kMaxFrameBytes) {
    overflowed_ = true;
    return {};
  }
  std::uint8_t* start = buffer_.data() + end_;
  start[0] = static_cast<std::uint8_t>(command);
  start[1] = index;
  store_le16(start + 2, adp);
  store_le16(start + 4, ado);
  store_le16(start + 6, length);
  store_le16(start + 8, 0);
  std::fill_n(start + kDatagramHeaderBytes, length + kWorkingCounterBytes, std::uint8_t{0});
  offsets_[count_++] = end_;
  end_ += kDatagramOverheadBytes + length;
  return {start + kDatagramHeaderBytes, length};
}

std::span<std::uint8_t> FrameBuilder::append_logical(Command command, std::uint8_t index,
                                                     std::uint32_t logical_address,
                                                     std::uint16_t length) noexcept {
  return append(command, index, static_cast<std::uint16_t>(logical_address),
                static_cast<std::uint16_t>(logical_address >> 16), length);
}

std::span<const std::uint8_t> FrameBuilder::finish() noexcept {
  if (overflowed_ || count_ == 0) {
    return {};
  }
  for (std::size_t i = 0; i < count_; ++i) {
    std::uint8_t* start = buffer_.data() + offsets_[i];
    std::uint16_t field = load_le16(start + 6) & static_cast<std::uint16_t>(~kMoreBit);
    if (i + 1 < count_) {
      field |= kMoreBit;
    }
    store_le16(start + 6, field);
  }
  const auto length = static_cast<std::uint16_t>(end_ - kPayloadStart);
  store_le16(buffer_.data() + kEthernetHeaderBytes,
             static_cast<std::uint16_t>((kFrameTypeDatagrams << 12) | length));
  std::size_t size = end_;
  if (size < kMinFrameBytes) {
    std::fill(buffer_.begin() + static_cast<std::ptrdiff_t>(size),
              buffer_.begin() + static_cast<std::ptrdiff_t>(kMinFrameBytes), std::uint8_t{0});
    size = kMinFrameBytes;
  }
  return buffer_.first(size);
}

}  // namespace gearshift::ethercat
