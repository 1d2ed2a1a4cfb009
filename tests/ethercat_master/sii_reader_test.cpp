#include "gearshift/ethercat_master/sii_reader.hpp"

#include <gtest/gtest.h>

#include "ethercat_master/fake_slaves.hpp"
#include "ethercat_master/thrown_by.hpp"
#include "gearshift/ethercat/in_process_transport.hpp"
#include "gearshift/ethercat/mailbox.hpp"
#include "gearshift/ethercat/registers.hpp"
#include "gearshift/ethercat/sii.hpp"

namespace gearshift::ethercat::master::sii_reader_test {

using testing_support::thrown_by;

SiiInfo identity() {
  SiiInfo info;
  info.vendor_id = 0xE0000001;
  info.product_code = 0x00000001;
  info.revision = 1;
  info.serial = 1001;
  info.rx_mailbox = {0x1000, 128};
  info.tx_mailbox = {0x1080, 128};
  info.mailbox_protocols = mailbox_protocol::kCoe;
  info.name = "gearshift simulated slave";
  info.sync_managers = {{0x1000, 128, 0x26, 1, 1}, {0x1080, 128, 0x22, 1, 2}};
  info.distributed_clocks = true;
  return info;
}

struct Bus {
  Bus() : chain(1), transport(chain), link(transport, "test0") {
    chain.slaves[0].set_u16(reg::kStationAddress, 0x1001);
    chain.slaves[0].sii = build_sii_image(identity());
  }
  fake::FakeChain chain;
  InProcessTransport transport;
  Link link;
};

TEST(SiiReader, ReadsTheIdentityNameAndMailboxesUpToTheEndMarker) {
  Bus bus;
  SiiReader reader(bus.link, SlaveAddress{0, 0x1001});
  const std::vector<std::uint8_t> image = reader.read_image();
  EXPECT_EQ(image, bus.chain.slaves[0].sii);  // exactly up to and with the end marker
  const SiiInfo info = SiiReader(bus.link, SlaveAddress{0, 0x1001}).read();
  EXPECT_EQ(info.vendor_id, 0xE0000001U);
  EXPECT_EQ(info.serial, 1001U);
  EXPECT_EQ(info.name, "gearshift simulated slave");
  EXPECT_EQ(info.rx_mailbox.offset, 0x1000);
  EXPECT_EQ(info.tx_mailbox.size, 128);
  EXPECT_EQ(info.mailbox_protocols, mailbox_protocol::kCoe);
}

TEST(SiiReader, ReadsFourBytesAtATimeWhenTheEscCannotReadEight) {
  Bus bus;
  SiiReader eight(bus.link, SlaveAddress{0, 0x1001});
  const auto image8 = eight.read_image();
  bus.chain.slaves[0].eight_byte_reads = false;
  bus.chain.slaves[0].set_u16(reg::kEepromControl, 0);
  SiiReader four(bus.link, SlaveAddress{0, 0x1001});
  EXPECT_EQ(four.read_image(), image8);
  EXPECT_GT(four.read_commands(), eight.read_commands() * 3 / 2);
}

TEST(SiiReader, WaitsWhileTheEepromIsBusy) {
  Bus bus;
  bus.chain.slaves[0].eeprom_busy_polls = 3;
  const SiiInfo info = SiiReader(bus.link, SlaveAddress{0, 0x1001}).read();
  EXPECT_EQ(info.product_code, 1U);
}

TEST(SiiReader, AMissingAcknowledgeIsRetried) {
  Bus bus;
  bus.chain.slaves[0].nack_reads = 2;
  EXPECT_EQ(SiiReader(bus.link, SlaveAddress{0, 0x1001}).read().serial, 1001U);
}

TEST(SiiReader, AnEepromThatNeverAcknowledgesFailsAfterTheRetries) {
  Bus bus;
  bus.chain.slaves[0].nack_reads = 100;
  const Error error = thrown_by([&] { SiiReader(bus.link, SlaveAddress{0, 0x1001}).read(); });
  EXPECT_STREQ(error.what(),
               "slave 0 (0x1001): SII read of word 0x0000 failed: EEPROM status 0x2040 (no "
               "acknowledge after 3 retries)");
}

TEST(SiiReader, AChecksumMismatchIsNamedWithTheSlave) {
  Bus bus;
  bus.chain.slaves[0].sii[sii_word::kChecksum * 2] ^= 0xFF;
  const Error error = thrown_by([&] { SiiReader(bus.link, SlaveAddress{0, 0x1001}).read(); });
  const std::string message = error.what();
  EXPECT_EQ(message.rfind("slave 0 (0x1001): SII checksum 0x", 0), 0U) << message;
  EXPECT_NE(message.find("at word 0x0007 does not match the computed 0x"), std::string::npos)
      << message;
}

TEST(SiiReader, ACategoryListWithoutAnEndMarkerIsRefusedNotReadForever) {
  Bus bus;
  auto& sii = bus.chain.slaves[0].sii;
  sii.resize(sii_word::kFirstCategory * 2);
  // Empty categories of type 1, never an end marker.
  for (int i = 0; i < 64; ++i) {
    sii.push_back(0x01);
    sii.push_back(0x00);
    sii.push_back(0x00);
    sii.push_back(0x00);
  }
  store_le16(sii.data() + sii_word::kEepromSize * 2, 1);  // 2 kbit: 256 bytes
  const Error error = thrown_by([&] { SiiReader(bus.link, SlaveAddress{0, 0x1001}).read_image(); });
  EXPECT_STREQ(error.what(),
               "slave 0 (0x1001): SII category list runs past the end of the EEPROM (256 bytes) "
               "without an end marker");
}

}  // namespace gearshift::ethercat::master::sii_reader_test
