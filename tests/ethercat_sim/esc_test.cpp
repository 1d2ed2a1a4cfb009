#include "gearshift/ethercat_sim/esc.hpp"

#include <gtest/gtest.h>

#include "gearshift/ethercat/sii.hpp"
#include "gearshift/ethercat_sim/generic_slave.hpp"
#include "sim_bus.hpp"

namespace gearshift::ethercat::sim::esc_test {

using namespace testing_support;

std::vector<std::uint8_t> u16(std::uint16_t v) {
  return {static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8)};
}

TEST(SlaveChainAddressing, BroadcastReadCountsEverySlaveAndIncrementsTheAddressPerSlave) {
  SimBus bus(generic_chain_configs(3));
  const Reply reply = bus.read(Command::brd, 0, reg::kType, 2);
  EXPECT_EQ(reply.wkc, 3);
  EXPECT_EQ(reply.adp, 3);
  EXPECT_EQ(reply.data[0], 0x11);  // ESC type
}

TEST(SlaveChainAddressing, BroadcastReadOrsTheSlavesData) {
  SimBus bus(generic_chain_configs(3));
  bus.write16(Command::apwr, 0, reg::kStationAddress, 0x0001);
  bus.write16(Command::apwr, auto_increment_address(1), reg::kStationAddress, 0x0010);
  bus.write16(Command::apwr, auto_increment_address(2), reg::kStationAddress, 0x0300);
  const Reply reply = bus.exchange(Command::brd, 0, reg::kStationAddress, u16(0x8000));
  EXPECT_EQ(reply.wkc, 3);
  EXPECT_EQ(reply.u16(), 0x8311);  // the master's bits stay, each slave ORs its own
}

TEST(SlaveChainAddressing, AutoIncrementReadAddressesThePositionItCountsTo) {
  SimBus bus(generic_chain_configs(3));
  bus.assign_addresses();
  for (std::uint16_t p = 0; p < 3; ++p) {
    const Reply reply = bus.read(Command::aprd, auto_increment_address(p), reg::kStationAddress, 2);
    EXPECT_EQ(reply.wkc, 1);
    EXPECT_EQ(reply.u16(), station(p));
    EXPECT_EQ(reply.adp, static_cast<std::uint16_t>(auto_increment_address(p) + 3));
  }
  EXPECT_EQ(bus.read(Command::aprd, auto_increment_address(3), reg::kStationAddress, 2).wkc, 0);
}

TEST(SlaveChainAddressing, ConfiguredAddressReadsOnlyTheSlaveWithThatStationAddress) {
  SimBus bus(generic_chain_configs(3));
  bus.assign_addresses();
  const Reply reply = bus.read(Command::fprd, station(1), reg::kStationAddress, 2);
  EXPECT_EQ(reply.wkc, 1);
  EXPECT_EQ(reply.u16(), station(1));
  EXPECT_EQ(reply.adp, station(1));  // FPxx leaves the address alone
  EXPECT_EQ(bus.read(Command::fprd, 0x7777, reg::kStationAddress, 2).wkc, 0);
}

TEST(SlaveChainAddressing, TheAliasFromTheSiiAnswersOnlyWhenEnabledInDlControl) {
  std::vector<SlaveConfig> configs = generic_chain_configs(2);
  configs[1].station_alias = 0x0ABC;
  SimBus bus(std::move(configs));
  bus.assign_addresses();
  EXPECT_EQ(bus.fprd16(1, reg::kStationAlias), 0x0ABC);
  EXPECT_EQ(bus.read(Command::fprd, 0x0ABC, reg::kStationAddress, 2).wkc, 0);
  ASSERT_EQ(bus.exchange(Command::fpwr, station(1), reg::kDlControl, {0, 0, 0, 1}).wkc, 1);
  const Reply reply = bus.read(Command::fprd, 0x0ABC, reg::kStationAddress, 2);
  EXPECT_EQ(reply.wkc, 1);
  EXPECT_EQ(reply.u16(), station(1));
}

TEST(SlaveChainWorkingCounter, WritesCountOnceAndReadWritesCountThree) {
  SimBus bus(generic_chain_configs(3));
  bus.assign_addresses();
  EXPECT_EQ(bus.write16(Command::bwr, 0, reg::kEcatEventMask, 0).wkc, 3);
  EXPECT_EQ(bus.write16(Command::apwr, auto_increment_address(2), reg::kEcatEventMask, 0).wkc, 1);
  EXPECT_EQ(bus.write16(Command::fpwr, station(0), reg::kEcatEventMask, 0).wkc, 1);
  const Reply rw = bus.write16(Command::fprw, station(0), reg::kEcatEventMask, 0x00F0);
  EXPECT_EQ(rw.wkc, 3);
  EXPECT_EQ(rw.u16(), 0x0000);  // the old value comes back
  EXPECT_EQ(bus.fprd16(0, reg::kEcatEventMask), 0x00F0);
  EXPECT_EQ(bus.write16(Command::aprw, 0, reg::kEcatEventMask, 0).wkc, 3);
  EXPECT_EQ(bus.write16(Command::brw, 0, reg::kEcatEventMask, 0).wkc, 9);
}

TEST(SlaveChainWorkingCounter, NopIsIgnoredByEverySlave) {
  SimBus bus(generic_chain_configs(3));
  const Reply reply = bus.exchange(Command::nop, 0x1234, reg::kType, {0xAA, 0xBB});
  EXPECT_TRUE(reply.returned);
  EXPECT_EQ(reply.wkc, 0);
  EXPECT_EQ(reply.adp, 0x1234);
  EXPECT_EQ(reply.data, (std::vector<std::uint8_t>{0xAA, 0xBB}));
}

TEST(SlaveChainWorkingCounter, ReadMultipleWriteReadsAtTheAddressedSlaveAndWritesTheOthers) {
  SimBus bus(generic_chain_configs(3));
  bus.assign_addresses();
  // The addressed slave's station address travels to the slaves behind it.
  const Reply armw = bus.read(Command::armw, auto_increment_address(1), reg::kStationAddress, 2);
  EXPECT_EQ(armw.wkc, 3);  // 1 read + 2 writes
  EXPECT_EQ(armw.u16(), station(1));
  EXPECT_EQ(bus.read(Command::aprd, auto_increment_address(2), reg::kStationAddress, 2).u16(),
            station(1));
  // Slave 0 saw the datagram before slave 1 read: it was written with zeros.
  EXPECT_EQ(bus.read(Command::aprd, 0, reg::kStationAddress, 2).u16(), 0);
}

TEST(SlaveChainWorkingCounter, FrmwCountsOneReadAndAWritePerOtherSlave) {
  SimBus bus(generic_chain_configs(3));
  bus.assign_addresses();
  EXPECT_EQ(bus.read(Command::frmw, station(0), reg::kDcSystemTime, 8).wkc, 3);
}

TEST(SlaveChainRegisters, AReadOnlyRegisterKeepsItsValueButTheWriteCounts) {
  SimBus bus(generic_chain_configs(1));
  bus.assign_addresses();
  EXPECT_EQ(bus.write16(Command::fpwr, station(0), reg::kAlStatus, 0x0008).wkc, 1);
  EXPECT_EQ(bus.fprd16(0, reg::kAlStatus), 0x0001);
  EXPECT_EQ(bus.write16(Command::fpwr, station(0), reg::kType, 0x0000).wkc, 1);
  EXPECT_EQ(bus.fprd16(0, reg::kType) & 0xFF, 0x11);
}

TEST(SlaveChainRegisters, SyncManagerStartAndLengthAreWritableOnlyWhileDisabled) {
  SimBus bus(generic_chain_configs(1));
  bus.assign_addresses();
  bus.configure_mailboxes(0);
  EXPECT_EQ(bus.write16(Command::fpwr, station(0), sm_register(0), 0x1400).wkc, 1);
  EXPECT_EQ(bus.fprd16(0, sm_register(0)), 0x1000);
  // Status (+5) and PDI control (+7) are the slave's.
  EXPECT_EQ(bus.exchange(Command::fpwr, station(0), sm_register(0) + 6, {0x00, 0x01}).wkc, 1);
  EXPECT_EQ(bus.fprd16(0, sm_register(0) + 6), 0x0000);
  EXPECT_EQ(bus.write16(Command::fpwr, station(0), sm_register(0), 0x1400).wkc, 1);
  EXPECT_EQ(bus.fprd16(0, sm_register(0)), 0x1400);
}

TEST(SlaveChainRegisters, MemoryBeyondTheRamIsNotCounted) {
  SimBus bus(generic_chain_configs(1));
  bus.assign_addresses();
  EXPECT_EQ(bus.read(Command::fprd, station(0), 0x1800, 4).wkc, 1);  // inside 8 KiB of RAM
  EXPECT_EQ(bus.read(Command::fprd, station(0), 0x4000, 4).wkc, 0);
}

// ----- EEPROM

std::vector<std::uint8_t> eeprom_read_command(std::uint32_t word) {
  std::vector<std::uint8_t> bytes(6, 0);
  store_le16(bytes.data(), eeprom::kCommandRead);
  store_le32(bytes.data() + 2, word);
  return bytes;
}

TEST(SlaveEeprom, ReadsTheIdentityWordsAfterTheBusyTime) {
  SimBus bus(generic_chain_configs(2));
  bus.assign_addresses();
  EXPECT_NE(bus.fprd16(1, reg::kEepromControl) & eeprom::kReadSize8Bytes, 0);
  ASSERT_EQ(bus.exchange(Command::fpwr, station(1), reg::kEepromControl,
                         eeprom_read_command(sii_word::kVendorId))
                .wkc,
            1);
  EXPECT_NE(bus.fprd16(1, reg::kEepromControl) & eeprom::kBusy, 0);
  bus.advance(25'000);  // past the default 20 us
  EXPECT_EQ(bus.fprd16(1, reg::kEepromControl) & (eeprom::kBusy | eeprom::kErrorMask), 0);
  const Reply data = bus.read(Command::fprd, station(1), reg::kEepromData, 8);
  EXPECT_EQ(data.u32(0), 0xE0000001U);  // vendor id
  EXPECT_EQ(data.u32(4), 0x00000001U);  // product code
  ASSERT_EQ(bus.exchange(Command::fpwr, station(1), reg::kEepromControl,
                         eeprom_read_command(sii_word::kSerial))
                .wkc,
            1);
  bus.advance(25'000);
  EXPECT_EQ(bus.read(Command::fprd, station(1), reg::kEepromData, 4).u32(), 1001U);
}

TEST(SlaveEeprom, ServesAnImageTheMasterCanParse) {
  SimBus bus(generic_chain_configs(1));
  bus.assign_addresses();
  std::vector<std::uint8_t> image;
  for (std::uint32_t word = 0; word < 512; word += 4) {
    bus.exchange(Command::fpwr, station(0), reg::kEepromControl, eeprom_read_command(word));
    bus.advance(25'000);
    const Reply data = bus.read(Command::fprd, station(0), reg::kEepromData, 8);
    image.insert(image.end(), data.data.begin(), data.data.end());
    if (std::all_of(data.data.begin(), data.data.end(), [](std::uint8_t b) { return b == 0xFF; })) {
      break;
    }
  }
  const SiiInfo info = parse_sii_image(image);
  EXPECT_EQ(info.vendor_id, 0xE0000001U);
  EXPECT_EQ(info.serial, 1000U);
  EXPECT_EQ(info.name, "gearshift simulated slave");
  EXPECT_EQ(info.rx_mailbox.offset, 0x1000);
  EXPECT_EQ(info.rx_mailbox.size, 128);
  EXPECT_EQ(info.tx_mailbox.offset, 0x1080);
  EXPECT_NE(info.mailbox_protocols & mailbox_protocol::kCoe, 0);
  EXPECT_TRUE(info.distributed_clocks);
  ASSERT_EQ(info.sync_managers.size(), 4U);
  EXPECT_EQ(info.sync_managers[2].start, 0x1100);
  EXPECT_EQ(info.sync_managers[2].length, 6);
  EXPECT_EQ(info.sync_managers[2].control, 0x64);
  EXPECT_EQ(info.sync_managers[3].length, 10);
}

TEST(SlaveEeprom, AnInvalidCommandSetsTheErrorBitAndTheIdleCommandClearsIt) {
  SimBus bus(generic_chain_configs(1));
  bus.assign_addresses();
  bus.write16(Command::fpwr, station(0), reg::kEepromControl, 0x0700);
  EXPECT_NE(bus.fprd16(0, reg::kEepromControl) & eeprom::kErrorAcknowledge, 0);
  bus.write16(Command::fpwr, station(0), reg::kEepromControl, 0x0000);
  EXPECT_EQ(bus.fprd16(0, reg::kEepromControl) & eeprom::kErrorMask, 0);
  bus.write16(Command::fpwr, station(0), reg::kEepromControl, 0x0200);  // write without enable
  EXPECT_NE(bus.fprd16(0, reg::kEepromControl) & eeprom::kErrorWriteEnable, 0);
}

TEST(SlaveEeprom, WritesWhileBusyAreIgnored) {
  SimBus bus(generic_chain_configs(1));
  bus.assign_addresses();
  bus.exchange(Command::fpwr, station(0), reg::kEepromControl,
               eeprom_read_command(sii_word::kVendorId));
  bus.exchange(Command::fpwr, station(0), reg::kEepromControl,
               eeprom_read_command(sii_word::kSerial));  // ignored: busy
  bus.advance(25'000);
  EXPECT_EQ(bus.read(Command::fprd, station(0), reg::kEepromData, 4).u32(), 0xE0000001U);
  EXPECT_EQ(bus.slave(0).esc().eeprom().counters().refused, 0U);
}

}  // namespace gearshift::ethercat::sim::esc_test
