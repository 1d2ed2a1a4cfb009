#include "gearshift/ethercat_master/sdo_client.hpp"

#include <gtest/gtest.h>

#include "ethercat_master/sim_master_bus.hpp"
#include "ethercat_master/thrown_by.hpp"
#include "gearshift/ethercat/mailbox.hpp"
#include "gearshift/ethercat/wire.hpp"
#include "gearshift/ethercat_master/cycle_runner.hpp"

namespace gearshift::ethercat::master::sdo_client_test {

using sim_bus::SimMasterBus;
using testing_support::thrown_by;

struct PreopBus {
  PreopBus() : bus(1) {
    bus.master.scan();
    bus.master.bring_up_to(AlState::preop);
  }
  SdoClient& sdo() { return bus.master.sdo(0); }
  SimMasterBus bus;
};

std::string expected_name(std::uint32_t serial) {
  return "gearshift simulated slave (serial " + std::to_string(serial) +
         "): a simulated EtherCAT slave controller with SyncManagers, FMMUs, distributed "
         "clocks, an SII EEPROM and a CoE SDO server, for trying an EtherCAT master without "
         "hardware";
}

TEST(SdoClient, ExpeditedUploadsOfTypedObjects) {
  PreopBus bus;
  EXPECT_EQ(bus.sdo().read<std::uint32_t>({0x1018, 1}), 0xE0000001U);
  EXPECT_EQ(bus.sdo().read<std::uint32_t>({0x1018, 4}), 1000U);
  EXPECT_EQ(bus.sdo().read<std::uint8_t>({0x1C12, 0}), 1);
  EXPECT_EQ(bus.sdo().read<std::uint16_t>({0x1C12, 1}), 0x1600);
}

TEST(SdoClient, ASegmentedUploadLongerThanTheMailboxArrivesWhole) {
  PreopBus bus;
  const std::string name = bus.sdo().read_string({0x1008, 0});
  EXPECT_GT(name.size(), 128U);  // longer than the 128-byte mailbox
  EXPECT_EQ(name, expected_name(1000));
}

TEST(SdoClient, ASegmentedDownloadReadsBackByteForByte) {
  PreopBus bus;
  std::vector<std::uint8_t> value(300);
  for (std::size_t i = 0; i < value.size(); ++i) {
    value[i] = static_cast<std::uint8_t>(255 - i);
  }
  bus.sdo().download({0x2000, 0}, value);
  EXPECT_EQ(bus.sdo().upload({0x2000, 0}), value);
}

TEST(SdoClient, ExpeditedDownloadsOfOneAndFourBytes) {
  PreopBus bus;
  bus.sdo().write<std::uint8_t>({0x1600, 0}, 0);  // a mapping entry is written with :00 = 0
  bus.sdo().write<std::uint32_t>({0x1600, 1}, 0x70000220);
  bus.sdo().write<std::uint8_t>({0x1600, 0}, 1);
  EXPECT_EQ(bus.sdo().read<std::uint32_t>({0x1600, 1}), 0x70000220U);
  EXPECT_EQ(bus.sdo().read<std::uint8_t>({0x1600, 0}), 1);
}

TEST(SdoClient, ACompleteAccessUploadReadsTheWholeRecord) {
  PreopBus bus;
  const std::vector<std::uint8_t> identity = bus.sdo().upload({0x1018, 0}, true);
  ASSERT_EQ(identity.size(), 18U);  // subindex 0 as 16 bits, then four u32
  EXPECT_EQ(load_le16(identity.data()), 4);
  EXPECT_EQ(load_le32(identity.data() + 2), 0xE0000001U);
  EXPECT_EQ(load_le32(identity.data() + 14), 1000U);
}

TEST(SdoClient, AnAbortIsThrownWithItsCodeAndText) {
  PreopBus bus;
  const Error error = thrown_by([&] { bus.sdo().upload({0x5555, 0}); });
  EXPECT_EQ(std::string(error.what()),
            "slave 0 (0x1001): SDO upload 0x5555:00 aborted: 0x06020000 " +
                std::string(sdo_abort_text(0x06020000)));
  EXPECT_EQ(error.sdo_abort_code(), 0x06020000U);
}

TEST(SdoClient, WritingAReadOnlyObjectIsAborted) {
  PreopBus bus;
  const Error error = thrown_by([&] { bus.sdo().write<std::uint32_t>({0x1000, 0}, 5); });
  EXPECT_EQ(std::string(error.what()),
            "slave 0 (0x1001): SDO download 0x1000:00 aborted: 0x06010002 " +
                std::string(sdo_abort_text(0x06010002)));
}

TEST(SdoClient, AnInjectedAbortOfADownloadNamesTheObject) {
  PreopBus bus;
  bus.bus.chain.slave(0).abort_sdo(0x1C12, sdo_abort::kCannotStoreDeviceState);
  const Error error = thrown_by([&] { bus.sdo().write<std::uint8_t>({0x1C12, 0}, 0); });
  EXPECT_EQ(std::string(error.what()),
            "slave 0 (0x1001): SDO download 0x1C12:00 aborted: 0x08000022 " +
                std::string(sdo_abort_text(0x08000022)));
}

TEST(SdoClient, AnUploadOfAnotherSizeThanTheTypeIsRefused) {
  PreopBus bus;
  const Error error = thrown_by([&] { bus.sdo().read<std::uint16_t>({0x1018, 1}); });
  EXPECT_STREQ(error.what(), "slave 0 (0x1001): SDO upload 0x1018:01 returned 4 bytes, expected 2");
}

TEST(SdoClient, AnEmergencyIsKeptAndDoesNotStandInForTheReply) {
  PreopBus bus;
  Emergency emergency;
  emergency.error_code = 0x8130;  // CiA 301: life guard / heartbeat error
  emergency.error_register = 0x11;
  bus.bus.chain.slave(0).raise_emergency(emergency);
  EXPECT_EQ(bus.sdo().read<std::uint32_t>({0x1018, 2}), 1U);
  const auto& kept = bus.bus.master.emergencies(0);
  ASSERT_EQ(kept.size(), 1U);
  EXPECT_EQ(kept[0].emergency.error_code, 0x8130);
  EXPECT_EQ(kept[0].emergency.error_register, 0x11);
  EXPECT_EQ(kept[0].slave.station, 0x1001);
}

TEST(SdoClient, ALostMailboxReadIsRepeatedByTheRepeatRequest) {
  PreopBus bus;
  bus.bus.dropping.drop_next(Command::fprd, 0x1080);  // the SM1 area read
  EXPECT_EQ(bus.sdo().read<std::uint32_t>({0x1018, 4}), 1000U);
  EXPECT_EQ(bus.bus.dropping.dropped, 1);
  EXPECT_EQ(bus.sdo().mailbox().repeat_requests(), 1U);
}

TEST(SdoClient, SdoTransfersWhileTheCycleThreadRuns) {
  SimMasterBus bus(2);
  bus.bring_up();
  CycleRunnerSettings settings;
  settings.rate_hz = 2000;
  settings.realtime.enabled = false;
  CycleRunner runner(bus.master.cyclic(), settings);
  runner.start();
  const std::string name = bus.master.sdo(1).read_string({0x1008, 0});
  std::vector<std::uint8_t> value(300, 0x5A);
  bus.master.sdo(0).download({0x2000, 0}, value);
  const std::vector<std::uint8_t> back = bus.master.sdo(0).upload({0x2000, 0});
  runner.stop();
  EXPECT_EQ(name, expected_name(1001));
  EXPECT_EQ(back, value);
  EXPECT_EQ(bus.master.cyclic().fault(), BusFault::none);  // process data never stopped
  EXPECT_GT(runner.statistics().cycles, 10U);
}

}  // namespace gearshift::ethercat::master::sdo_client_test
