#include "gearshift/ethercat/pcap_writer.hpp"

#include <array>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "scratch_directory.hpp"

namespace gearshift::ethercat::pcap_test {

std::vector<std::uint8_t> read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(PcapWriter, WritesTheClassicHeaderAndOneRecordWithMicrosecondTime) {
  const testing_support::ScratchDirectory dir("pcap");
  const auto path = dir.path() / "one.pcap";
  const std::vector<std::uint8_t> frame{0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x04, 0,
                                        0,    0,    0,    1,    0x88, 0xA4, 0x0C, 0x10};
  {
    PcapWriter writer(path.string());
    // 1 700 000 000.123456789 s: the microseconds are truncated, not rounded.
    writer.write(frame, 1'700'000'000'123'456'789);
    EXPECT_EQ(writer.frames_written(), 1U);
    writer.close();
  }
  const std::vector<std::uint8_t> expected_header{
      0xD4, 0xC3, 0xB2, 0xA1,              // magic 0xA1B2C3D4, little-endian
      0x02, 0x00, 0x04, 0x00,              // version 2.4
      0,    0,    0,    0,    0, 0, 0, 0,  // time zone, accuracy
      0xFF, 0xFF, 0x00, 0x00,              // snap length 65535
      0x01, 0x00, 0x00, 0x00,              // link type 1, Ethernet
  };
  std::vector<std::uint8_t> expected = expected_header;
  const std::vector<std::uint8_t> record{
      0x00, 0xF1, 0x53, 0x65,  // 1700000000 s = 0x6553F100
      0x40, 0xE2, 0x01, 0x00,  // 123456 us = 0x0001E240
      16,   0,    0,    0,     // captured
      16,   0,    0,    0,     // original
  };
  expected.insert(expected.end(), record.begin(), record.end());
  expected.insert(expected.end(), frame.begin(), frame.end());
  EXPECT_EQ(read_bytes(path), expected);
  EXPECT_EQ(pcap_record_header(-5, 1, 1)[0], 0) << "before the epoch is written as 0";
}

TEST(PcapWriter, AFileThatCannotBeCreatedIsNamedInTheError) {
  try {
    PcapWriter writer("/nonexistent-directory/x.pcap");
    FAIL() << "created a file in a missing directory";
  } catch (const PcapError& error) {
    EXPECT_EQ(std::string(error.what()),
              "cannot create pcap file '/nonexistent-directory/x.pcap': No such file or directory");
  }
}

}  // namespace gearshift::ethercat::pcap_test
