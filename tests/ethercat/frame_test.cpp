#include "gearshift/ethercat/frame.hpp"

#include <algorithm>
#include <array>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/ethercat/wire.hpp"

namespace gearshift::ethercat::frame_test {

TEST(FrameBuilder, TwoDatagramsRoundTripThroughTheParserWithTheMoreFlagOnTheFirstOnly) {
  std::array<std::uint8_t, kMaxFrameBytes> buffer{};
  FrameBuilder builder(buffer);
  auto lrw = builder.append_logical(Command::lrw, 7, 0x00010000, 12);
  ASSERT_EQ(lrw.size(), 12U);
  lrw[0] = 0xAB;
  auto frmw = builder.append(Command::frmw, 8, 0x1000, 0x0910, 8);
  ASSERT_EQ(frmw.size(), 8U);
  const auto frame = builder.finish();
  ASSERT_EQ(frame.size(), kMinFrameBytes);  // 16 + 24 + 20 = 60 bytes exactly
  std::vector<std::uint8_t> copy(frame.begin(), frame.end());
  DatagramList list;
  ASSERT_EQ(parse_frame(copy, list), FrameError::none);
  ASSERT_EQ(list.count, 2U);
  EXPECT_EQ(list[0].command(), Command::lrw);
  EXPECT_EQ(list[0].index(), 7);
  EXPECT_EQ(list[0].logical_address(), 0x00010000U);
  EXPECT_TRUE(list[0].more_follows());
  EXPECT_EQ(list[0].data()[0], 0xAB);
  EXPECT_EQ(list[1].command(), Command::frmw);
  EXPECT_EQ(list[1].adp(), 0x1000);
  EXPECT_EQ(list[1].ado(), 0x0910);
  EXPECT_FALSE(list[1].more_follows());
  EXPECT_EQ(list[1].working_counter(), 0);
  EXPECT_EQ(load_le16(copy.data() + kEthernetHeaderBytes), 0x1000 | 44);
}

TEST(FrameParser, RefusesADatagramThatRunsPastTheEtherCatLength) {
  std::array<std::uint8_t, kMaxFrameBytes> buffer{};
  FrameBuilder builder(buffer);
  builder.append(Command::brd, 0, 0, 0x0000, 2);
  const auto frame = builder.finish();
  std::vector<std::uint8_t> copy(frame.begin(), frame.end());
  store_le16(copy.data() + kEthernetHeaderBytes, 0x1000 | 10);  // shorter than the datagram
  DatagramList list;
  EXPECT_EQ(parse_frame(copy, list), FrameError::truncated_datagram);
  EXPECT_EQ(list.count, 0U);
}

// A frame of one BRD of AL status, as the master sends it.
std::vector<std::uint8_t> al_status_frame() {
  std::array<std::uint8_t, kMaxFrameBytes> buffer{};
  FrameBuilder builder(buffer);
  builder.append(Command::brd, 1, 0, 0x0130, 2);
  const auto frame = builder.finish();
  return {frame.begin(), frame.end()};
}

TEST(FrameParser, IgnoresEthernetPaddingAfterTheEtherCatLength) {
  std::vector<std::uint8_t> copy = al_status_frame();
  ASSERT_EQ(copy.size(), kMinFrameBytes);  // 30 bytes padded to 60
  // Padding that looks like another datagram's header must not be read.
  std::fill(copy.begin() + 30, copy.end(), std::uint8_t{0xFF});
  DatagramList list;
  ASSERT_EQ(parse_frame(copy, list), FrameError::none);
  ASSERT_EQ(list.count, 1U);
  EXPECT_EQ(list[0].ado(), 0x0130);
  // The same frame unpadded, as it crosses a veth pair, parses the same.
  copy.resize(30);
  ASSERT_EQ(parse_frame(copy, list), FrameError::none);
  EXPECT_EQ(list.count, 1U);
}

TEST(FrameParser, ATruncatedSecondDatagramLeavesNoViews) {
  std::array<std::uint8_t, kMaxFrameBytes> buffer{};
  FrameBuilder builder(buffer);
  builder.append(Command::brd, 1, 0, 0x0130, 2);
  builder.append(Command::fprd, 2, 0x1001, 0x092C, 4);
  const auto frame = builder.finish();
  std::vector<std::uint8_t> copy(frame.begin(), frame.end());
  store_le16(copy.data() + kEthernetHeaderBytes, 0x1000 | (14 + 10));  // cuts the second
  DatagramList list;
  EXPECT_EQ(parse_frame(copy, list), FrameError::truncated_datagram);
  EXPECT_EQ(list.count, 0U);
}

TEST(FrameBuilder, AnAppendPastTheFrameSizeOverflowsAndFinishReturnsNothing) {
  std::array<std::uint8_t, kMaxFrameBytes> buffer{};
  FrameBuilder builder(buffer);
  ASSERT_EQ(builder.append(Command::lrw, 1, 0, 0, 1000).size(), 1000U);
  EXPECT_FALSE(builder.overflowed());
  EXPECT_TRUE(builder.append(Command::lrw, 2, 0, 0, 1000).empty());
  EXPECT_TRUE(builder.overflowed());
  EXPECT_EQ(builder.datagram_count(), 1U);
  EXPECT_TRUE(builder.finish().empty());
  // A datagram exactly filling the frame fits.
  builder.reset();
  EXPECT_EQ(builder.append(Command::lrw, 1, 0, 0, kMaxDatagramDataBytes).size(),
            kMaxDatagramDataBytes);
  EXPECT_EQ(builder.finish().size(), kMaxFrameBytes);
}

TEST(FrameBuilder, RefusesMoreThanSixteenDatagrams) {
  std::array<std::uint8_t, kMaxFrameBytes> buffer{};
  FrameBuilder builder(buffer);
  for (std::size_t i = 0; i < kMaxDatagramsPerFrame; ++i) {
    ASSERT_EQ(builder.append(Command::brd, static_cast<std::uint8_t>(i), 0, 0x0130, 2).size(), 2U);
  }
  EXPECT_TRUE(builder.append(Command::brd, 99, 0, 0x0130, 2).empty());
  EXPECT_TRUE(builder.overflowed());
}

TEST(FrameSource, TheMastersFrameIsNotProcessedUntilAnEscMarksIt) {
  std::vector<std::uint8_t> copy = al_status_frame();
  EXPECT_EQ(frame_source(copy), kMasterMac);
  EXPECT_FALSE(frame_was_processed(copy));
  mark_frame_processed(copy);
  EXPECT_TRUE(frame_was_processed(copy));
  EXPECT_EQ(frame_source(copy)[0], 0x06);
  EXPECT_EQ(copy[0], 0xFF) << "the destination stays broadcast";
}

TEST(FrameBuilder, ABufferSmallerThanAFrameOverflowsAtOnce) {
  std::array<std::uint8_t, 100> small{};
  FrameBuilder builder(small);
  EXPECT_TRUE(builder.overflowed());
  EXPECT_TRUE(builder.append(Command::brd, 1, 0, 0x0130, 2).empty());
}

}  // namespace gearshift::ethercat::frame_test
