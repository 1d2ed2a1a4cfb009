#include "gearshift/ethercat/pcap_writer.hpp"

#include <algorithm>
#include <cerrno>
#include <system_error>

#include "gearshift/ethercat/transport.hpp"
#include "gearshift/ethercat/wire.hpp"

namespace gearshift::ethercat {
namespace {

constexpr std::uint32_t kPcapMagicMicroseconds = 0xA1B2C3D4;
constexpr std::uint16_t kPcapVersionMajor = 2;
constexpr std::uint16_t kPcapVersionMinor = 4;
constexpr std::int64_t kNsPerMicrosecond = 1'000;

}  // namespace

std::array<std::uint8_t, kPcapFileHeaderBytes> pcap_file_header() noexcept {
  std::array<std::uint8_t, kPcapFileHeaderBytes> header{};
  store_le32(header.data(), kPcapMagicMicroseconds);
  store_le16(header.data() + 4, kPcapVersionMajor);
  store_le16(header.data() + 6, kPcapVersionMinor);
  // bytes 8-15: time zone offset and timestamp accuracy, both 0
  store_le32(header.data() + 16, kPcapSnapLength);
  store_le32(header.data() + 20, kPcapLinkTypeEthernet);
  return header;
}

std::array<std::uint8_t, kPcapRecordHeaderBytes> pcap_record_header(
    std::int64_t timestamp_ns, std::uint32_t captured_bytes,
    std::uint32_t original_bytes) noexcept {
  const std::int64_t ns = std::max<std::int64_t>(timestamp_ns, 0);
  std::array<std::uint8_t, kPcapRecordHeaderBytes> header{};
  store_le32(header.data(), static_cast<std::uint32_t>(ns / kNsPerSecond));
  store_le32(header.data() + 4,
             static_cast<std::uint32_t>((ns % kNsPerSecond) / kNsPerMicrosecond));
  store_le32(header.data() + 8, captured_bytes);
  store_le32(header.data() + 12, original_bytes);
  return header;
}

PcapWriter::PcapWriter(const std::string& path) : path_(path) {
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) {
    throw PcapError("cannot create pcap file '" + path +
                    "': " + std::generic_category().message(errno));
  }
  const auto header = pcap_file_header();
  if (std::fwrite(header.data(), 1, header.size(), file_) != header.size()) {
    fail("writing the pcap header", errno);
  }
}

PcapWriter::~PcapWriter() {
  if (file_ != nullptr) {
    std::fclose(file_);
  }
}

void PcapWriter::fail(const std::string& what, int error) {
  if (file_ != nullptr) {
    std::fclose(file_);
    file_ = nullptr;
  }
  throw PcapError(what + " to '" + path_ + "' failed: " + std::generic_category().message(error));
}

void PcapWriter::write(std::span<const std::uint8_t> frame, std::int64_t timestamp_ns) {
  if (file_ == nullptr) {
    throw PcapError("pcap file '" + path_ + "' is closed");
  }
  const auto original = static_cast<std::uint32_t>(frame.size());
  const std::uint32_t captured = std::min(original, kPcapSnapLength);
  const auto header = pcap_record_header(timestamp_ns, captured, original);
  if (std::fwrite(header.data(), 1, header.size(), file_) != header.size() ||
      std::fwrite(frame.data(), 1, captured, file_) != captured) {
    fail("writing a frame", errno);
  }
  ++frames_written_;
}

void PcapWriter::flush() {
  if (file_ != nullptr && std::fflush(file_) != 0) {
    fail("flushing", errno);
  }
}

void PcapWriter::close() {
  if (file_ == nullptr) {
    return;
  }
  std::FILE* file = file_;
  file_ = nullptr;
  if (std::fclose(file) != 0) {
    throw PcapError("closing pcap file '" + path_ +
                    "' failed: " + std::generic_category().message(errno));
  }
}

}  // namespace gearshift::ethercat
