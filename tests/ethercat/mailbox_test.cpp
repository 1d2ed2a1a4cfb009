#include "gearshift/ethercat/mailbox.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <numeric>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/ethercat/wire.hpp"

namespace gearshift::ethercat::mailbox_test {

using Bytes = std::vector<std::uint8_t>;

// A mailbox the size of the simulated slaves' SM0/SM1 (128 bytes).
constexpr std::size_t kMailboxBytes = 128;
using Mailbox = std::array<std::uint8_t, kMailboxBytes>;

Bytes message_of(const Mailbox& mailbox, std::size_t bytes) {
  return {mailbox.begin(), mailbox.begin() + static_cast<std::ptrdiff_t>(bytes)};
}

// The bytes of a whole mailbox message: mailbox header for CoE with
// `length` and `counter`, then `rest` (CoE header and SDO body).
Bytes coe_message(std::uint16_t length, std::uint8_t counter, std::initializer_list<int> rest) {
  Bytes out{static_cast<std::uint8_t>(length),
            static_cast<std::uint8_t>(length >> 8),
            0,
            0,
            0,
            static_cast<std::uint8_t>(0x03 | (counter << 4))};
  for (const int byte : rest) {
    out.push_back(static_cast<std::uint8_t>(byte));
  }
  return out;
}

Bytes iota_bytes(std::size_t n, std::uint8_t first = 1) {
  Bytes out(n);
  std::iota(out.begin(), out.end(), first);
  return out;
}

TEST(MailboxHeader, EncodesLengthAddressChannelPriorityTypeAndCounterInSixBytes) {
  MailboxHeader header;
  header.length = 0x0123;
  header.address = 0x1001;
  header.channel = 5;
  header.priority = 2;
  header.type = MailboxType::coe;
  header.counter = 6;
  std::array<std::uint8_t, kMailboxHeaderBytes> out{};
  header.encode(out);
  EXPECT_EQ(out, (std::array<std::uint8_t, 6>{0x23, 0x01, 0x01, 0x10, 0x85, 0x63}));
  const MailboxHeader back = MailboxHeader::decode(out);
  EXPECT_EQ(back.length, 0x0123);
  EXPECT_EQ(back.address, 0x1001);
  EXPECT_EQ(back.channel, 5);
  EXPECT_EQ(back.priority, 2);
  EXPECT_EQ(back.type, MailboxType::coe);
  EXPECT_EQ(back.counter, 6);
}

TEST(MailboxCounter, RunsOneToSevenAndWrapsToOneNeverZero) {
  EXPECT_EQ(next_mailbox_counter(0), 1);
  std::uint8_t counter = 1;
  for (int i = 0; i < 20; ++i) {
    const std::uint8_t next = next_mailbox_counter(counter);
    EXPECT_GE(next, 1);
    EXPECT_LE(next, 7);
    EXPECT_EQ(next, counter == 7 ? 1 : counter + 1);
    counter = next;
  }
}

TEST(SdoDownload, ExpeditedCommandBytesAre2F2B2723ForOneToFourBytes) {
  const std::array<std::uint8_t, 4> expected_command{0x2F, 0x2B, 0x27, 0x23};
  const Bytes data{0xA1, 0xB2, 0xC3, 0xD4};
  for (std::size_t n = 1; n <= 4; ++n) {
    Mailbox mailbox;
    mailbox.fill(0xEE);
    const EncodedSdo encoded =
        encode_sdo_download_initiate(mailbox, 3, {0x6060, 0x01}, std::span(data).first(n));
    ASSERT_EQ(encoded.message_bytes, 16U);
    EXPECT_EQ(encoded.data_bytes, n);
    Bytes payload{0x00, 0x20, expected_command[n - 1], 0x60, 0x60, 0x01, 0, 0, 0, 0};
    std::copy_n(data.begin(), n, payload.begin() + 6);
    Bytes expected = coe_message(10, 3, {});
    expected.insert(expected.end(), payload.begin(), payload.end());
    EXPECT_EQ(message_of(mailbox, 16), expected) << n << " bytes";
    EXPECT_TRUE(std::all_of(mailbox.begin() + 16, mailbox.end(), [](auto b) { return b == 0; }))
        << "the rest of the mailbox is zeroed";
  }
}

TEST(SdoDownload, NormalInitiateIs21WithTheCompleteSizeAndTheDataThatFits) {
  const Bytes data = iota_bytes(10);
  Mailbox mailbox{};
  const EncodedSdo encoded = encode_sdo_download_initiate(mailbox, 1, {0x2000, 0x00}, data);
  ASSERT_EQ(encoded.message_bytes, 26U);
  EXPECT_EQ(encoded.data_bytes, 10U);
  EXPECT_EQ(message_of(mailbox, 26),
            coe_message(20, 1, {0x00, 0x20, 0x21, 0x00, 0x20, 0x00, 10, 0, 0, 0,
                                1,    2,    3,    4,    5,    6,    7,  8, 9, 10}));
}

TEST(SdoDownload, NormalInitiateCarriesMailboxSizeMinusSixteenBytesAndLeavesTheRestForSegments) {
  const Bytes data = iota_bytes(300);
  Mailbox mailbox{};
  const EncodedSdo encoded = encode_sdo_download_initiate(mailbox, 2, {0x2000, 0x00}, data, true);
  EXPECT_EQ(encoded.message_bytes, kMailboxBytes);
  EXPECT_EQ(encoded.data_bytes, kMailboxBytes - 16);
  EXPECT_EQ(mailbox[8], 0x31) << "complete access adds 0x10";
  EXPECT_EQ(load_le32(mailbox.data() + 12), 300U);
  EXPECT_EQ(load_le16(mailbox.data()), kMailboxBytes - 6);
}

TEST(SdoDownload, SegmentsCarryTheToggleAndForShortOnesTheUnusedByteCount) {
  // A full segment of a 128-byte mailbox: 119 data bytes, not the last.
  const Bytes data = iota_bytes(200);
  Mailbox mailbox{};
  EncodedSdo encoded = encode_sdo_download_segment(mailbox, 4, false, data);
  EXPECT_EQ(encoded.message_bytes, kMailboxBytes);
  EXPECT_EQ(encoded.data_bytes, kMailboxBytes - 9);
  EXPECT_EQ(mailbox[8], 0x00);
  EXPECT_EQ(load_le16(mailbox.data()), kMailboxBytes - 6);
  EXPECT_EQ(mailbox[9], 1);
  // The last segment of 3 bytes with toggle set: 0x10 | (7-3)<<1 | 1 = 0x19,
  // padded to the 10-byte minimum.
  const Bytes tail{0xAA, 0xBB, 0xCC};
  encoded = encode_sdo_download_segment(mailbox, 5, true, tail);
  EXPECT_EQ(encoded.message_bytes, 16U);
  EXPECT_EQ(encoded.data_bytes, 3U);
  EXPECT_EQ(message_of(mailbox, 16),
            coe_message(10, 5, {0x00, 0x20, 0x19, 0xAA, 0xBB, 0xCC, 0, 0, 0, 0}));
  // A last segment of exactly 7 bytes has no unused bytes: 0x01.
  encoded = encode_sdo_download_segment(mailbox, 6, false, std::span(data).first(7));
  EXPECT_EQ(encoded.message_bytes, 16U);
  EXPECT_EQ(mailbox[8], 0x01);
  // A last segment of 9 bytes is longer than the minimum: length 3 + 9.
  encoded = encode_sdo_download_segment(mailbox, 7, true, std::span(data).first(9));
  EXPECT_EQ(encoded.message_bytes, 6U + 12U);
  EXPECT_EQ(mailbox[8], 0x11);
  EXPECT_EQ(load_le16(mailbox.data()), 12);
}

TEST(SdoUpload, RequestIs40AndSegmentRequestIs60WithTheToggle) {
  Mailbox mailbox{};
  ASSERT_EQ(encode_sdo_upload_initiate(mailbox, 1, {0x1018, 0x02}), 16U);
  EXPECT_EQ(message_of(mailbox, 16),
            coe_message(10, 1, {0x00, 0x20, 0x40, 0x18, 0x10, 0x02, 0, 0, 0, 0}));
  ASSERT_EQ(encode_sdo_upload_initiate(mailbox, 1, {0x1C12, 0x00}, true), 16U);
  EXPECT_EQ(mailbox[8], 0x50);
  ASSERT_EQ(encode_sdo_upload_segment_request(mailbox, 2, false), 16U);
  EXPECT_EQ(message_of(mailbox, 16), coe_message(10, 2, {0x00, 0x20, 0x60, 0, 0, 0, 0, 0, 0, 0}));
  ASSERT_EQ(encode_sdo_upload_segment_request(mailbox, 3, true), 16U);
  EXPECT_EQ(mailbox[8], 0x70);
}

TEST(SdoUpload, ExpeditedResponsesAre4F4B4743AndNormalIs41WithTheCompleteSize) {
  const std::array<std::uint8_t, 4> expected_command{0x4F, 0x4B, 0x47, 0x43};
  const Bytes data{0x11, 0x22, 0x33, 0x44};
  for (std::size_t n = 1; n <= 4; ++n) {
    Mailbox mailbox{};
    const EncodedSdo encoded =
        encode_sdo_upload_response(mailbox, 2, {0x1018, 0x01}, std::span(data).first(n));
    ASSERT_EQ(encoded.message_bytes, 16U);
    Bytes expected =
        coe_message(10, 2, {0x00, 0x30, expected_command[n - 1], 0x18, 0x10, 0x01, 0, 0, 0, 0});
    std::copy_n(data.begin(), n, expected.begin() + 12);
    EXPECT_EQ(message_of(mailbox, 16), expected) << n << " bytes";
  }
  const Bytes name{'s', 'l', 'a', 'v', 'e'};
  Mailbox mailbox{};
  const EncodedSdo encoded = encode_sdo_upload_response(mailbox, 3, {0x1008, 0x00}, name);
  ASSERT_EQ(encoded.message_bytes, 21U);
  EXPECT_EQ(message_of(mailbox, 21),
            coe_message(15, 3,
                        {0x00, 0x30, 0x41, 0x08, 0x10, 0x00, 5, 0, 0, 0, 's', 'l', 'a', 'v', 'e'}));
}

TEST(SdoUpload, SegmentResponsesCarryToggleUnusedBytesAndTheLastBit) {
  Mailbox mailbox{};
  const Bytes tail{'x', 'y'};
  const EncodedSdo encoded = encode_sdo_upload_segment_response(mailbox, 4, true, tail);
  ASSERT_EQ(encoded.message_bytes, 16U);
  // 0x10 toggle | (7-2)<<1 | 1 last = 0x1B
  EXPECT_EQ(message_of(mailbox, 16),
            coe_message(10, 4, {0x00, 0x30, 0x1B, 'x', 'y', 0, 0, 0, 0, 0}));
}

TEST(SdoResponses, DownloadResponseIs60AndSegmentResponseIs20WithTheToggle) {
  Mailbox mailbox{};
  ASSERT_EQ(encode_sdo_download_response(mailbox, 5, {0x7000, 0x01}), 16U);
  EXPECT_EQ(message_of(mailbox, 16),
            coe_message(10, 5, {0x00, 0x30, 0x60, 0x00, 0x70, 0x01, 0, 0, 0, 0}));
  ASSERT_EQ(encode_sdo_download_segment_response(mailbox, 6, true), 16U);
  EXPECT_EQ(message_of(mailbox, 16), coe_message(10, 6, {0x00, 0x30, 0x30, 0, 0, 0, 0, 0, 0, 0}));
}

TEST(SdoAbort, Is80WithTheCodeAndGoesAsAnSdoRequestUnlessToldOtherwise) {
  Mailbox mailbox{};
  ASSERT_EQ(encode_sdo_abort(mailbox, 7, {0x1C12, 0x00}, sdo_abort::kReadOnly), 16U);
  EXPECT_EQ(message_of(mailbox, 16),
            coe_message(10, 7, {0x00, 0x20, 0x80, 0x12, 0x1C, 0x00, 0x02, 0x00, 0x01, 0x06}));
  ASSERT_EQ(
      encode_sdo_abort(mailbox, 7, {0x1C12, 0x00}, sdo_abort::kReadOnly, CoeService::sdo_response),
      16U);
  EXPECT_EQ(mailbox[7], 0x30);
}

TEST(SdoEncoders, RefuseAMailboxSmallerThanSixteenBytes) {
  std::array<std::uint8_t, 15> small{};
  const Bytes data{1, 2};
  EXPECT_EQ(encode_sdo_download_initiate(small, 1, {0x6060, 0}, data).message_bytes, 0U);
  EXPECT_EQ(encode_sdo_download_segment(small, 1, false, data).message_bytes, 0U);
  EXPECT_EQ(encode_sdo_upload_initiate(small, 1, {0x6060, 0}), 0U);
  EXPECT_EQ(encode_sdo_upload_segment_request(small, 1, false), 0U);
  EXPECT_EQ(encode_sdo_abort(small, 1, {0x6060, 0}, sdo_abort::kGeneralError), 0U);
  EXPECT_EQ(encode_sdo_download_response(small, 1, {0x6060, 0}), 0U);
  EXPECT_EQ(encode_sdo_download_segment_response(small, 1, false), 0U);
  EXPECT_EQ(encode_sdo_upload_response(small, 1, {0x6060, 0}, data).message_bytes, 0U);
  EXPECT_EQ(encode_sdo_upload_segment_response(small, 1, false, data).message_bytes, 0U);
  EXPECT_EQ(encode_emergency(small, 1, {}), 0U);
}

TEST(SdoRoundTrip, EveryClientMessageDecodesOnTheServerSide) {
  Mailbox mailbox{};
  SdoMessage message;
  const Bytes two{0x34, 0x12};
  encode_sdo_download_initiate(mailbox, 1, {0x7000, 0x01}, two);
  ASSERT_EQ(decode_sdo_request(mailbox, message), MailboxError::none);
  EXPECT_EQ(message.kind, SdoKind::download_expedited_request);
  EXPECT_EQ(message.service, CoeService::sdo_request);
  EXPECT_EQ(message.counter, 1);
  EXPECT_EQ(message.address, (SdoAddress{0x7000, 0x01}));
  EXPECT_EQ(Bytes(message.data.begin(), message.data.end()), two);

  const Bytes big = iota_bytes(300);
  const EncodedSdo first = encode_sdo_download_initiate(mailbox, 2, {0x2000, 0x00}, big, true);
  ASSERT_EQ(decode_sdo_request(mailbox, message), MailboxError::none);
  EXPECT_EQ(message.kind, SdoKind::download_normal_request);
  EXPECT_TRUE(message.complete_access);
  EXPECT_EQ(message.complete_size, 300U);
  EXPECT_EQ(Bytes(message.data.begin(), message.data.end()),
            Bytes(big.begin(), big.begin() + static_cast<std::ptrdiff_t>(first.data_bytes)));

  // The remaining bytes through segments, reassembled by the decoder's views.
  Bytes received(message.data.begin(), message.data.end());
  bool toggle = false;
  std::span<const std::uint8_t> remaining = std::span(big).subspan(first.data_bytes);
  for (int segment = 0; segment < 10 && !remaining.empty(); ++segment) {
    const EncodedSdo encoded = encode_sdo_download_segment(mailbox, 3, toggle, remaining);
    ASSERT_GT(encoded.message_bytes, 0U);
    ASSERT_EQ(decode_sdo_request(mailbox, message), MailboxError::none);
    EXPECT_EQ(message.kind, SdoKind::download_segment_request);
    EXPECT_EQ(message.toggle, toggle);
    EXPECT_EQ(message.last_segment, encoded.data_bytes == remaining.size());
    received.insert(received.end(), message.data.begin(), message.data.end());
    remaining = remaining.subspan(encoded.data_bytes);
    toggle = !toggle;
  }
  EXPECT_EQ(received, big);
  EXPECT_TRUE(message.last_segment);

  encode_sdo_upload_initiate(mailbox, 4, {0x1008, 0x00}, true);
  ASSERT_EQ(decode_sdo_request(mailbox, message), MailboxError::none);
  EXPECT_EQ(message.kind, SdoKind::upload_request);
  EXPECT_TRUE(message.complete_access);
  EXPECT_EQ(message.address, (SdoAddress{0x1008, 0x00}));

  encode_sdo_upload_segment_request(mailbox, 5, true);
  ASSERT_EQ(decode_sdo_request(mailbox, message), MailboxError::none);
  EXPECT_EQ(message.kind, SdoKind::upload_segment_request);
  EXPECT_TRUE(message.toggle);

  encode_sdo_abort(mailbox, 6, {0x1008, 0x00}, sdo_abort::kTimeout);
  ASSERT_EQ(decode_sdo_request(mailbox, message), MailboxError::none);
  EXPECT_EQ(message.kind, SdoKind::abort);
  EXPECT_EQ(message.abort_code, sdo_abort::kTimeout);
  EXPECT_EQ(message.address, (SdoAddress{0x1008, 0x00}));
}

TEST(SdoRoundTrip, EveryServerMessageDecodesOnTheClientSide) {
  Mailbox mailbox{};
  SdoMessage message;
  encode_sdo_download_response(mailbox, 1, {0x1C12, 0x01});
  ASSERT_EQ(decode_sdo_response(mailbox, message), MailboxError::none);
  EXPECT_EQ(message.kind, SdoKind::download_response);
  EXPECT_EQ(message.service, CoeService::sdo_response);
  EXPECT_EQ(message.address, (SdoAddress{0x1C12, 0x01}));

  encode_sdo_download_segment_response(mailbox, 2, true);
  ASSERT_EQ(decode_sdo_response(mailbox, message), MailboxError::none);
  EXPECT_EQ(message.kind, SdoKind::download_segment_response);
  EXPECT_TRUE(message.toggle);

  const Bytes three{1, 2, 3};
  encode_sdo_upload_response(mailbox, 3, {0x1018, 0x04}, three);
  ASSERT_EQ(decode_sdo_response(mailbox, message), MailboxError::none);
  EXPECT_EQ(message.kind, SdoKind::upload_expedited_response);
  EXPECT_EQ(Bytes(message.data.begin(), message.data.end()), three);

  // A long visible string: normal response with the first part, then segments.
  const Bytes name = iota_bytes(250, 0x20);
  const EncodedSdo first = encode_sdo_upload_response(mailbox, 4, {0x1008, 0x00}, name);
  ASSERT_EQ(decode_sdo_response(mailbox, message), MailboxError::none);
  EXPECT_EQ(message.kind, SdoKind::upload_normal_response);
  EXPECT_EQ(message.complete_size, 250U);
  EXPECT_EQ(message.data.size(), first.data_bytes);
  Bytes received(message.data.begin(), message.data.end());
  std::span<const std::uint8_t> remaining = std::span(name).subspan(first.data_bytes);
  bool toggle = false;
  for (int segment = 0; segment < 10 && !remaining.empty(); ++segment) {
    const EncodedSdo encoded = encode_sdo_upload_segment_response(mailbox, 5, toggle, remaining);
    ASSERT_EQ(decode_sdo_response(mailbox, message), MailboxError::none);
    EXPECT_EQ(message.kind, SdoKind::upload_segment_response);
    EXPECT_EQ(message.toggle, toggle);
    received.insert(received.end(), message.data.begin(), message.data.end());
    remaining = remaining.subspan(encoded.data_bytes);
    toggle = !toggle;
  }
  EXPECT_TRUE(message.last_segment);
  EXPECT_EQ(received, name);

  // A slave's abort comes as an SDO request (service 2); the client decodes it.
  encode_sdo_abort(mailbox, 6, {0x6000, 0x05}, sdo_abort::kSubindexDoesNotExist);
  ASSERT_EQ(decode_sdo_response(mailbox, message), MailboxError::none);
  EXPECT_EQ(message.kind, SdoKind::abort);
  EXPECT_EQ(message.service, CoeService::sdo_request);
  EXPECT_EQ(message.abort_code, sdo_abort::kSubindexDoesNotExist);
  EXPECT_EQ(message.address, (SdoAddress{0x6000, 0x05}));
}

TEST(SdoDecoder, ExpeditedWithoutSizeIndicatedTakesAllFourBytes) {
  const Bytes message = coe_message(10, 1, {0x00, 0x20, 0x22, 0x00, 0x70, 0x02, 1, 2, 3, 4});
  SdoMessage decoded;
  ASSERT_EQ(decode_sdo_request(message, decoded), MailboxError::none);
  EXPECT_EQ(decoded.kind, SdoKind::download_expedited_request);
  EXPECT_EQ(decoded.data.size(), 4U);
}

TEST(SdoDecoder, IgnoresPaddingAfterTheMailboxLength) {
  Mailbox mailbox{};
  const Bytes five{1, 2, 3, 4, 5};
  encode_sdo_download_initiate(mailbox, 1, {0x2000, 0}, five);
  mailbox[30] = 0xFF;  // past the message
  SdoMessage decoded;
  ASSERT_EQ(decode_sdo_request(mailbox, decoded), MailboxError::none);
  EXPECT_EQ(Bytes(decoded.data.begin(), decoded.data.end()), five);
}

TEST(SdoDecoder, RejectsShortMessagesLengthsPastTheEndOtherProtocolsAndUnknownCommands) {
  SdoMessage decoded;
  EXPECT_EQ(decode_sdo_request(Bytes{0x0A, 0, 0, 0, 0}, decoded), MailboxError::too_short);
  EXPECT_EQ(decode_sdo_response(Bytes{}, decoded), MailboxError::too_short);

  Bytes past = coe_message(10, 1, {0x00, 0x20, 0x40, 0, 0x10, 0, 0, 0, 0, 0});
  past[0] = 11;
  EXPECT_EQ(decode_sdo_request(past, decoded), MailboxError::length_past_end);

  Bytes foe = coe_message(10, 1, {0x00, 0x20, 0x40, 0, 0x10, 0, 0, 0, 0, 0});
  foe[5] = 0x14;  // FoE
  EXPECT_EQ(decode_sdo_request(foe, decoded), MailboxError::not_coe);

  EXPECT_EQ(decode_sdo_request(coe_message(1, 1, {0x00}), decoded), MailboxError::bad_coe);
  EXPECT_EQ(decode_sdo_request(coe_message(4, 1, {0x00, 0x20, 0x40, 0}), decoded),
            MailboxError::bad_coe);

  const Bytes emergency = coe_message(10, 1, {0x00, 0x10, 0, 0, 0, 0, 0, 0, 0, 0});
  EXPECT_EQ(decode_sdo_response(emergency, decoded), MailboxError::not_sdo);

  // Command specifiers 5..7 (block transfer in CiA 301) are not CoE.
  for (const int command : {0xA0, 0xC0, 0xE0}) {
    const Bytes unknown = coe_message(10, 1, {0x00, 0x20, command, 0, 0x10, 0, 0, 0, 0, 0});
    EXPECT_EQ(decode_sdo_request(unknown, decoded), MailboxError::unknown_command) << command;
    EXPECT_EQ(decode_sdo_response(unknown, decoded), MailboxError::unknown_command) << command;
  }
  // A download initiate that is neither expedited nor sized is reserved.
  EXPECT_EQ(
      decode_sdo_request(coe_message(10, 1, {0x00, 0x20, 0x20, 0, 0x10, 0, 0, 0, 0, 0}), decoded),
      MailboxError::unknown_command);
  EXPECT_FALSE(mailbox_error_text(MailboxError::unknown_command).empty());
}

TEST(Emergency, EncodesErrorCodeRegisterAndFiveBytesAsCoeServiceOne) {
  Mailbox mailbox{};
  const Emergency emergency{0x8130, 0x11, {1, 2, 3, 4, 5}};
  ASSERT_EQ(encode_emergency(mailbox, 2, emergency), 16U);
  EXPECT_EQ(message_of(mailbox, 16),
            coe_message(10, 2, {0x00, 0x10, 0x30, 0x81, 0x11, 1, 2, 3, 4, 5}));
  Emergency back;
  ASSERT_EQ(decode_emergency(mailbox, back), MailboxError::none);
  EXPECT_EQ(back.error_code, 0x8130);
  EXPECT_EQ(back.error_register, 0x11);
  EXPECT_EQ(back.data, emergency.data);
  CoeService service{};
  MailboxHeader header;
  std::span<const std::uint8_t> payload;
  ASSERT_EQ(decode_mailbox(mailbox, header, payload), MailboxError::none);
  ASSERT_EQ(decode_coe_service(payload, service), MailboxError::none);
  EXPECT_EQ(service, CoeService::emergency);
  encode_sdo_download_response(mailbox, 1, {0x1000, 0});
  EXPECT_EQ(decode_emergency(mailbox, back), MailboxError::not_emergency);
}

TEST(SdoAbortText, NamesTheListedCodesAndSaysUnknownOtherwise) {
  EXPECT_EQ(sdo_abort_text(sdo_abort::kReadOnly), "attempt to write a read only object");
  EXPECT_EQ(sdo_abort_text(sdo_abort::kObjectDoesNotExist),
            "object does not exist in the object dictionary");
  EXPECT_EQ(sdo_abort_text(sdo_abort::kSubindexDoesNotExist), "subindex does not exist");
  EXPECT_EQ(sdo_abort_text(sdo_abort::kDataTypeMismatch),
            "data type does not match, length of service parameter does not match");
  EXPECT_EQ(sdo_abort_text(sdo_abort::kToggleBitNotAlternated), "toggle bit not alternated");
  for (const std::uint32_t code : {sdo_abort::kToggleBitNotAlternated,
                                   sdo_abort::kTimeout,
                                   sdo_abort::kUnknownCommand,
                                   sdo_abort::kOutOfMemory,
                                   sdo_abort::kUnsupportedAccess,
                                   sdo_abort::kWriteOnly,
                                   sdo_abort::kReadOnly,
                                   sdo_abort::kSubindexZeroMustBeZero,
                                   sdo_abort::kObjectDoesNotExist,
                                   sdo_abort::kCannotMapToPdo,
                                   sdo_abort::kPdoLengthExceeded,
                                   sdo_abort::kGeneralParameterIncompatibility,
                                   sdo_abort::kDataTypeMismatch,
                                   sdo_abort::kDataTypeTooLong,
                                   sdo_abort::kDataTypeTooShort,
                                   sdo_abort::kSubindexDoesNotExist,
                                   sdo_abort::kValueOutOfRange,
                                   sdo_abort::kValueTooHigh,
                                   sdo_abort::kValueTooLow,
                                   sdo_abort::kGeneralError,
                                   sdo_abort::kCannotStoreOrTransfer,
                                   sdo_abort::kCannotStoreLocalControl,
                                   sdo_abort::kCannotStoreDeviceState}) {
    EXPECT_NE(sdo_abort_text(code), "unknown SDO abort code") << std::hex << code;
  }
  EXPECT_EQ(sdo_abort_text(0x12345678), "unknown SDO abort code");
}

}  // namespace gearshift::ethercat::mailbox_test
