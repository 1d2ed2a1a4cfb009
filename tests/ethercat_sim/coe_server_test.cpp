#include "gearshift/ethercat_sim/coe_server.hpp"

#include <string>

#include <gtest/gtest.h>

#include "gearshift/ethercat_sim/generic_slave.hpp"
#include "sdo_client.hpp"

namespace gearshift::ethercat::sim::coe_server_test {

using namespace testing_support;

std::vector<std::uint8_t> le(std::uint64_t value, std::size_t bytes) {
  return le_bytes(value, bytes);
}

// A generic slave with one more object: a 64-byte writable string, for a
// normal (unsegmented) download.
std::vector<SlaveConfig> slaves_with_text_object() {
  std::vector<SlaveConfig> configs = generic_chain_configs(1);
  configs[0].build_dictionary = [](ObjectDictionary& d, const SlaveConfig& c) {
    build_generic_io_dictionary(d, c);
    d.add_variable(0x2001, "note",
                   {0, "note", DataType::visible_string, object_access::kReadWrite, {}, false, 64});
  };
  return configs;
}

struct InPreop : ::testing::Test {
  SimBus bus{slaves_with_text_object()};
  SdoClient client{bus, 0};
  void SetUp() override {
    bus.assign_addresses();
    bus.configure_mailboxes(0);
    ASSERT_EQ(bus.request_state(0, kPreop).first, kPreop);
  }
};

TEST_F(InPreop, ExpeditedUploadOfTheVendorId) {
  const SdoResult result = client.upload({0x1018, 1});
  ASSERT_EQ(result.abort_code, 0U);
  EXPECT_EQ(result.exchanges, 1);
  EXPECT_EQ(result.data, le(0xE0000001, 4));
}

TEST_F(InPreop, TheDeviceNameIsUploadedInSegments) {
  const SdoResult result = client.upload({0x1008, 0});
  ASSERT_EQ(result.abort_code, 0U);
  const std::string name(result.data.begin(), result.data.end());
  EXPECT_EQ(name.rfind("gearshift simulated slave (serial 1000)", 0), 0U) << name;
  EXPECT_GT(name.size(), 128U);
  EXPECT_GE(result.exchanges, 2);  // initiate + at least one segment
  EXPECT_FALSE(bus.slave(0).coe()->transfer_in_progress());
}

TEST_F(InPreop, ExpeditedDownloadThenUploadRoundTrips) {
  ASSERT_EQ(client.download({0x7000, 1}, le(0xCAFE, 2)).abort_code, 0U);
  EXPECT_EQ(client.upload({0x7000, 1}).data, le(0xCAFE, 2));
}

TEST_F(InPreop, NormalDownloadOfAStringInOneMessage) {
  const std::string text = "a note longer than four bytes";
  const SdoResult result =
      client.download({0x2001, 0}, std::vector<std::uint8_t>(text.begin(), text.end()));
  ASSERT_EQ(result.abort_code, 0U);
  EXPECT_EQ(result.exchanges, 1);
  const SdoResult back = client.upload({0x2001, 0});
  EXPECT_EQ(std::string(back.data.begin(), back.data.end()), text);
}

TEST_F(InPreop, SegmentedDownloadOf300BytesRoundTrips) {
  std::vector<std::uint8_t> data(300);
  for (std::size_t i = 0; i < data.size(); ++i) {
    data[i] = static_cast<std::uint8_t>(i * 7 + 3);
  }
  const SdoResult result = client.download({0x2000, 0}, data);
  ASSERT_EQ(result.abort_code, 0U);
  EXPECT_GE(result.exchanges, 3);
  const SdoResult back = client.upload({0x2000, 0});
  ASSERT_EQ(back.abort_code, 0U);
  EXPECT_EQ(back.data, data);
}

TEST_F(InPreop, ASegmentWithTheWrongToggleAborts) {
  std::vector<std::uint8_t> data(300, 0x55);
  std::vector<std::uint8_t> out = client.mailbox();
  std::vector<std::uint8_t> raw;
  encode_sdo_download_initiate(out, client.next_counter(), {0x2000, 0}, data);
  ASSERT_EQ(client.request(out, raw).kind, SdoKind::download_response);
  out = client.mailbox();
  encode_sdo_download_segment(out, client.next_counter(), true, data);  // must start with 0
  const SdoMessage response = client.request(out, raw);
  EXPECT_EQ(response.kind, SdoKind::abort);
  EXPECT_EQ(response.abort_code, sdo_abort::kToggleBitNotAlternated);
  EXPECT_EQ(response.address, (SdoAddress{0x2000, 0}));
}

TEST_F(InPreop, ASegmentWithoutATransferAborts) {
  std::vector<std::uint8_t> out = client.mailbox();
  std::vector<std::uint8_t> raw;
  encode_sdo_upload_segment_request(out, client.next_counter(), false);
  const SdoMessage response = client.request(out, raw);
  EXPECT_EQ(response.kind, SdoKind::abort);
  EXPECT_EQ(response.abort_code, sdo_abort::kUnknownCommand);
}

TEST_F(InPreop, AbortCodesNameWhatWasWrong) {
  EXPECT_EQ(client.upload({0x5555, 0}).abort_code, sdo_abort::kObjectDoesNotExist);
  EXPECT_EQ(client.upload({0x1018, 9}).abort_code, sdo_abort::kSubindexDoesNotExist);
  EXPECT_EQ(client.download({0x1018, 1}, le(1, 4)).abort_code, sdo_abort::kReadOnly);
  EXPECT_EQ(client.download({0x7000, 1}, le(1, 4)).abort_code, sdo_abort::kDataTypeMismatch);
  EXPECT_EQ(client.download({0x2000, 0}, std::vector<std::uint8_t>(301, 0)).abort_code,
            sdo_abort::kDataTypeTooLong);
  EXPECT_EQ(client.download({0x2000, 0}, std::vector<std::uint8_t>(10, 0)).abort_code,
            sdo_abort::kDataTypeTooShort);
  EXPECT_EQ(client.download({0x2001, 0}, std::vector<std::uint8_t>(65, 'x')).abort_code,
            sdo_abort::kDataTypeTooLong);
  EXPECT_EQ(client.download({0x1600, 0}, le(9, 1)).abort_code, sdo_abort::kValueTooHigh);
}

TEST_F(InPreop, CompleteAccessUploadCarriesSubindexZeroInSixteenBits) {
  const SdoResult result = client.upload({0x1018, 0}, true);
  ASSERT_EQ(result.abort_code, 0U);
  ASSERT_EQ(result.data.size(), 2U + 16U);
  EXPECT_EQ(result.data[0], 4);
  EXPECT_EQ(result.data[1], 0);
  EXPECT_EQ(load_le32(result.data.data() + 2), 0xE0000001U);
  EXPECT_EQ(load_le32(result.data.data() + 14), 1000U);
}

TEST_F(InPreop, AMappingEntryIsWritableOnlyWhileItsCountIsZero) {
  EXPECT_EQ(client.download({0x1600, 1}, le(0x70000110, 4)).abort_code,
            sdo_abort::kSubindexZeroMustBeZero);
  EXPECT_EQ(client.download({0x1C12, 1}, le(0x1600, 2)).abort_code,
            sdo_abort::kSubindexZeroMustBeZero);
}

TEST_F(InPreop, AMappingOfAnAbsentOrMisSizedObjectIsRefused) {
  ASSERT_EQ(client.download({0x1600, 0}, le(0, 1)).abort_code, 0U);
  EXPECT_EQ(client.download({0x1600, 1}, le(0x70000320, 4)).abort_code, sdo_abort::kCannotMapToPdo);
  EXPECT_EQ(client.download({0x1600, 1}, le(0x70000120, 4)).abort_code, sdo_abort::kCannotMapToPdo);
  EXPECT_EQ(client.download({0x1600, 1}, le(0x10180120, 4)).abort_code,
            sdo_abort::kCannotMapToPdo);  // not mappable
  ASSERT_EQ(client.download({0x1C12, 0}, le(0, 1)).abort_code, 0U);
  EXPECT_EQ(client.download({0x1C12, 1}, le(0x1A00, 2)).abort_code, sdo_abort::kValueOutOfRange);
}

TEST_F(InPreop, ARemappedOutputPdoSetsTheSizeSafeopExpects) {
  // The standard order: assignment 0, mapping 0, entries, mapping n, assignment.
  ASSERT_EQ(client.download({0x1C12, 0}, le(0, 1)).abort_code, 0U);
  ASSERT_EQ(client.download({0x1600, 0}, le(0, 1)).abort_code, 0U);
  ASSERT_EQ(client.download({0x1600, 1}, le(0x70000110, 4)).abort_code, 0U);
  ASSERT_EQ(client.download({0x1600, 0}, le(1, 1)).abort_code, 0U);
  ASSERT_EQ(client.download({0x1C12, 1}, le(0x1600, 2)).abort_code, 0U);
  ASSERT_EQ(client.download({0x1C12, 0}, le(1, 1)).abort_code, 0U);
  EXPECT_EQ(bus.slave(0).mapped_output_bytes(), 2U);
  // SM2 still at the old 6 bytes: refused, then at 2 bytes: accepted.
  bus.configure_process_data(0, 0x10000);
  std::vector<std::uint8_t> sm2(8, 0);
  SyncManagerRecord{0x1100, 6, kSmControlBufferedWrite, 0, 1, 0}.encode(
      std::span<std::uint8_t, 8>(sm2.data(), 8));
  bus.exchange(Command::fpwr, station(0), sm_register(2) + 6, {0});
  bus.exchange(Command::fpwr, station(0), sm_register(2), sm2);
  EXPECT_EQ(bus.request_state(0, kSafeop).second, al_code::kInvalidOutputConfiguration);
  bus.request_state(0, kPreop | kAlErrorFlag);
  bus.exchange(Command::fpwr, station(0), sm_register(2) + 6, {0});  // writable when disabled
  bus.configure_process_data(0, 0x10000);
  EXPECT_EQ(bus.request_state(0, kSafeop).first, kSafeop);
}

TEST_F(InPreop, MappingObjectsAreReadOnlyOutsidePreop) {
  bus.configure_process_data(0, 0x10000);
  ASSERT_EQ(bus.request_state(0, kSafeop).first, kSafeop);
  EXPECT_EQ(client.download({0x1C12, 0}, le(0, 1)).abort_code, sdo_abort::kCannotStoreDeviceState);
  EXPECT_EQ(client.upload({0x1C12, 1}).data, le(0x1600, 2));  // still readable
}

TEST_F(InPreop, AnInjectedAbortAnswersEveryAccessToThatIndex) {
  ASSERT_TRUE(bus.slave(0).abort_sdo(0x1018, 0x06060000));
  EXPECT_EQ(client.upload({0x1018, 1}).abort_code, 0x06060000U);
  EXPECT_EQ(client.upload({0x1000, 0}).abort_code, 0U);
}

TEST_F(InPreop, AnEmergencyArrivesInTheSendMailbox) {
  bus.slave(0).raise_emergency({0x8110, 0x11, {1, 2, 3, 4, 5}});
  bus.read(Command::brd, 0, reg::kAlStatus, 2);  // a frame for the firmware to post it
  const auto message = client.receive();
  ASSERT_TRUE(message.has_value());
  Emergency emergency;
  ASSERT_EQ(decode_emergency(*message, emergency), MailboxError::none);
  EXPECT_EQ(emergency.error_code, 0x8110);
  EXPECT_EQ(emergency.error_register, 0x11);
  EXPECT_EQ(emergency.data[4], 5);
}

TEST_F(InPreop, ARequestWithTheSameCounterAsTheOneBeforeIsNotProcessedAgain) {
  std::vector<std::uint8_t> out = client.mailbox();
  std::vector<std::uint8_t> raw;
  encode_sdo_upload_initiate(out, 3, {0x1018, 1});
  ASSERT_EQ(client.request(out, raw).kind, SdoKind::upload_expedited_response);
  ASSERT_EQ(client.send(out), 1);
  EXPECT_FALSE(client.receive().has_value());
  EXPECT_EQ(bus.slave(0).coe()->counters().repeats_ignored, 1U);
}

TEST_F(InPreop, AnotherMailboxProtocolGetsAMailboxError) {
  std::vector<std::uint8_t> out = client.mailbox();
  MailboxHeader header;
  header.length = 10;
  header.type = MailboxType::foe;
  header.counter = 1;
  header.encode(std::span<std::uint8_t, kMailboxHeaderBytes>(out.data(), kMailboxHeaderBytes));
  ASSERT_EQ(client.send(out), 1);
  const auto reply = client.receive();
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ((*reply)[5] & 0x0F, 0);  // type 0: error
  EXPECT_EQ(load_le16(reply->data() + 8), mailbox_error::kUnsupportedProtocol);
}

// ----- mailbox SyncManager rules

TEST_F(InPreop, ASecondWriteIntoAFullReceiveMailboxIsNotCounted) {
  std::vector<std::uint8_t> out = client.mailbox();
  encode_sdo_upload_initiate(out, client.next_counter(), {0x1000, 0});
  const auto replies = bus.frame({{Command::fpwr, station(0), 0x1000, out},
                                  {Command::fpwr, station(0), 0x1000, out},
                                  {Command::fprd, station(0), sm_register(0) + 5, {0}}});
  ASSERT_EQ(replies.size(), 3U);
  EXPECT_EQ(replies[0].wkc, 1);
  EXPECT_EQ(replies[1].wkc, 0);  // full until the firmware has read it
  EXPECT_NE(replies[2].data[0] & kSmStatusMailboxFull, 0);
}

TEST_F(InPreop, AnEmptySendMailboxReadsWithWorkingCounterZero) {
  EXPECT_EQ(bus.read(Command::fprd, station(0), 0x1080, 128).wkc, 0);
}

TEST_F(InPreop, TheSendMailboxStaysFullUntilItsLastByteIsRead) {
  std::vector<std::uint8_t> out = client.mailbox();
  encode_sdo_upload_initiate(out, client.next_counter(), {0x1000, 0});
  ASSERT_EQ(client.send(out), 1);
  EXPECT_EQ(bus.read(Command::fprd, station(0), 0x1080, 16).wkc, 1);  // partial read
  EXPECT_NE(bus.read(Command::fprd, station(0), sm_register(1) + 5, 1).data[0] & 0x08, 0);
  EXPECT_EQ(bus.read(Command::fprd, station(0), 0x1080, 128).wkc, 1);
  EXPECT_EQ(bus.read(Command::fprd, station(0), sm_register(1) + 5, 1).data[0] & 0x08, 0);
}

TEST_F(InPreop, ARepeatRequestPutsTheLastReplyBackAndIsAcknowledged) {
  std::vector<std::uint8_t> out = client.mailbox();
  std::vector<std::uint8_t> first;
  encode_sdo_upload_initiate(out, client.next_counter(), {0x1018, 1});
  client.request(out, first);  // read: now "lost"
  ASSERT_FALSE(client.receive().has_value());
  const std::uint8_t activate = bus.read(Command::fprd, station(0), sm_register(1) + 6, 1).data[0];
  bus.exchange(Command::fpwr, station(0), sm_register(1) + 6,
               {static_cast<std::uint8_t>(activate ^ kSmActivateRepeat)});
  const Reply ack = bus.read(Command::fprd, station(0), sm_register(1) + 6, 2);
  EXPECT_EQ((ack.data[1] & 0x02) != 0, (ack.data[0] & kSmActivateRepeat) != 0);
  const auto again = client.receive();
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(*again, first);
}

}  // namespace gearshift::ethercat::sim::coe_server_test
