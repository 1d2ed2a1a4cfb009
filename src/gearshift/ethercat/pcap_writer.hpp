// Writes frames to a classic pcap file (the libpcap format every capture
// tool reads: magic 0xA1B2C3D4, version 2.4, link type 1 Ethernet), so the
// master's or the simulated slaves' traffic can be opened in Wireshark or
// decoded by tshark. Not real-time: it writes to a file, so the bus cycle
// hands frames to a non-real-time thread that records them.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <span>
#include <stdexcept>
#include <string>

namespace gearshift::ethercat {

constexpr std::size_t kPcapFileHeaderBytes = 24;
constexpr std::size_t kPcapRecordHeaderBytes = 16;
constexpr std::uint32_t kPcapSnapLength = 65535;
constexpr std::uint32_t kPcapLinkTypeEthernet = 1;

// The file header: magic, version 2.4, time zone 0, accuracy 0, snap
// length, link type; little-endian (readers tell the order by the magic).
std::array<std::uint8_t, kPcapFileHeaderBytes> pcap_file_header() noexcept;
// A record header: the time in seconds and microseconds (ns truncated to
// us; before the epoch is written as 0), the captured and original lengths.
std::array<std::uint8_t, kPcapRecordHeaderBytes> pcap_record_header(
    std::int64_t timestamp_ns, std::uint32_t captured_bytes, std::uint32_t original_bytes) noexcept;

class PcapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class PcapWriter {
 public:
  // Creates (or truncates) the file and writes the header. Throws PcapError
  // naming the file and the cause.
  explicit PcapWriter(const std::string& path);
  ~PcapWriter();
  PcapWriter(const PcapWriter&) = delete;
  PcapWriter& operator=(const PcapWriter&) = delete;

  // One frame (Ethernet, without FCS) at `timestamp_ns`, nanoseconds since
  // the Unix epoch (CLOCK_REALTIME, so the capture shows the right date;
  // any clock works for relative times). Frames longer than the snap length
  // are cut to it. Throws PcapError when the write fails.
  void write(std::span<const std::uint8_t> frame, std::int64_t timestamp_ns);
  // Pushes what was written to the file (a reader may open it while open).
  void flush();
  // Flushes and closes; throws PcapError if that fails. The destructor
  // closes without reporting.
  void close();

  const std::string& path() const noexcept { return path_; }
  std::size_t frames_written() const noexcept { return frames_written_; }

 private:
  void fail(const std::string& what, int error);

  std::string path_;
  std::FILE* file_ = nullptr;
  std::size_t frames_written_ = 0;
};

}  // namespace gearshift::ethercat
