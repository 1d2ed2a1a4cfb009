#include "gearshift/ethercat_device/akd_slave_config.hpp"

#include <gtest/gtest.h>

#include "ethercat_master/thrown_by.hpp"
#include "gearshift/akd/akd_profile.hpp"
#include "gearshift/core/input_error.hpp"

namespace gearshift::ethercat_device {
namespace {

namespace master = ethercat::master;
using master::testing_support::thrown_by;

const master::StartupSdo* find_sdo(const master::SlaveConfig& config, std::uint16_t index,
                                   std::uint8_t subindex) {
  for (const master::StartupSdo& sdo : config.startup_sdos) {
    if (sdo.address.index == index && sdo.address.subindex == subindex) {
      return &sdo;
    }
  }
  return nullptr;
}

std::string input_error_of(const std::function<void()>& body) {
  try {
    body();
  } catch (const InputError& error) {
    return error.what();
  }
  ADD_FAILURE() << "no InputError thrown";
  return {};
}

const std::vector<double> kPresetTimes{0.00025, 0.0005, 0.001, 0.002, 0.004};

TEST(AkdSlaveConfig, WritesTheCycleTimeTheModeAndTheTorqueLimitInPreop) {
  AkdDriveSettings settings;
  settings.cycle_time_ns = 250'000;
  settings.max_torque_per_mille = 3266;
  const master::SlaveConfig config = akd_slave_config(settings);
  ASSERT_EQ(config.startup_sdos.size(), 4U);
  // 250 us = 25 x 10^-5 s (AKD EtherCAT manual 4.9).
  const master::StartupSdo* units = find_sdo(config, akd::kInterpolationTimePeriod, 1);
  const master::StartupSdo* index = find_sdo(config, akd::kInterpolationTimePeriod, 2);
  ASSERT_NE(units, nullptr);
  ASSERT_NE(index, nullptr);
  EXPECT_EQ(units->value, (std::vector<std::uint8_t>{25}));
  EXPECT_EQ(index->value, (std::vector<std::uint8_t>{static_cast<std::uint8_t>(-5)}));
  const master::StartupSdo* mode = find_sdo(config, akd::kModesOfOperation, 0);
  ASSERT_NE(mode, nullptr);
  EXPECT_EQ(mode->value, (std::vector<std::uint8_t>{10}));
  const master::StartupSdo* limit = find_sdo(config, akd::kMaxTorque, 0);
  ASSERT_NE(limit, nullptr);
  EXPECT_EQ(limit->value, (std::vector<std::uint8_t>{3266 & 0xFF, 3266 >> 8}));
  // The cycle time goes first, its power of ten before its units (as the
  // public AKD drivers write it).
  EXPECT_EQ(config.startup_sdos[0].address,
            (ethercat::SdoAddress{akd::kInterpolationTimePeriod, 2}));
  EXPECT_EQ(config.startup_sdos[1].address,
            (ethercat::SdoAddress{akd::kInterpolationTimePeriod, 1}));
}

TEST(AkdSlaveConfig, EncodesEveryCycleTimeOfThePresetAsTheAkdExpects) {
  for (const std::int64_t cycle_ns : {250'000, 500'000, 1'000'000, 2'000'000, 4'000'000}) {
    AkdDriveSettings settings;
    settings.cycle_time_ns = cycle_ns;
    const master::SlaveConfig config = akd_slave_config(settings);
    const auto units = find_sdo(config, akd::kInterpolationTimePeriod, 1)->value.at(0);
    const auto index =
        static_cast<std::int8_t>(find_sdo(config, akd::kInterpolationTimePeriod, 2)->value.at(0));
    EXPECT_EQ(akd::cycle_ns({units, index}), cycle_ns);
  }
}

TEST(AkdSlaveConfig, MapsControlwordAndTargetTorqueOutAndTheDriveStateIn) {
  const master::SlaveConfig config = akd_slave_config({});
  EXPECT_EQ(config.pdo.source, master::PdoSource::write);
  ASSERT_EQ(config.pdo.outputs.size(), 1U);
  EXPECT_EQ(config.pdo.outputs[0].index, 0x1600);
  EXPECT_EQ(config.pdo.outputs[0].entries,
            (std::vector<master::PdoEntry>{{0x6040, 0, 16}, {0x6071, 0, 16}}));
  ASSERT_EQ(config.pdo.inputs.size(), 3U);
  EXPECT_EQ(config.pdo.inputs[0].entries,
            (std::vector<master::PdoEntry>{{0x6041, 0, 16}, {0x6064, 0, 32}, {0x6077, 0, 16}}));
  EXPECT_EQ(config.pdo.inputs[1].entries,
            (std::vector<master::PdoEntry>{{0x606C, 0, 32}, {0x60FD, 0, 32}}));
  EXPECT_EQ(config.pdo.inputs[2].entries,
            (std::vector<master::PdoEntry>{{0x603F, 0, 16}, {0x6061, 0, 8}}));
  // Within the AKD's limits: an RxPDO of at most 8 bytes, 32 bytes of TxPDOs.
  EXPECT_LE(config.pdo.outputs[0].bits(), 64U);
  std::size_t input_bits = 0;
  for (const master::Pdo& pdo : config.pdo.inputs) {
    input_bits += pdo.bits();
  }
  EXPECT_LE(input_bits, 256U);
}

TEST(AkdSlaveConfig, ExpectsTheAkdIdentityAndRequiresSync0AndTheWatchdog) {
  AkdDriveSettings settings;
  settings.sm_watchdog_100us = 200;
  const master::SlaveConfig config = akd_slave_config(settings);
  EXPECT_EQ(config.identity.vendor_id, 0x6AU);
  EXPECT_EQ(config.identity.product_code, 0x414B44U);
  EXPECT_EQ(config.dc.mode, master::DcMode::sync0);
  EXPECT_EQ(config.dc.assign_activate, 0x0300);
  EXPECT_EQ(config.sm_watchdog_100us, 200);
}

TEST(AkdSlaveConfig, RefusesACycleTimeTheAkdDoesNotTake) {
  for (const std::int64_t cycle_ns : {125'000, 8'000'000, 333'333}) {
    AkdDriveSettings settings;
    settings.cycle_time_ns = cycle_ns;
    const std::string message = input_error_of([&] { akd_slave_config(settings); });
    EXPECT_NE(message.find("--rate: expected a cycle time the AKD drives take"), std::string::npos)
        << message;
    EXPECT_NE(message.find(std::to_string(cycle_ns) + " ns"), std::string::npos) << message;
  }
}

TEST(AkdCycleTime, AnUnsupportedRateIsOneLineListingTheCycleTimes) {
  const std::string message = input_error_of([] { check_cycle_time(333'333, kPresetTimes); });
  EXPECT_EQ(message,
            "--rate: expected a control rate whose cycle time the AKD drives take (250 us to 4 "
            "ms) and the device preset lists: 250 us (4000 Hz), 500 us (2000 Hz), 1 ms (1000 "
            "Hz), 2 ms (500 Hz), 4 ms (250 Hz); got 3000 Hz (333.333 us)");
  EXPECT_EQ(message.find('\n'), std::string::npos);
  EXPECT_NO_THROW(check_cycle_time(250'000, kPresetTimes));
  EXPECT_NO_THROW(check_cycle_time(4'000'000, kPresetTimes));
}

TEST(AkdCycleTime, OnlyThePresetsCycleTimesWithinTheAkdsRangeCount) {
  // The preset's 100 us and 8 ms are outside 250 us..4 ms; 300 us is no
  // recommended cycle but 0x60C2 encodes it and the preset lists it.
  const std::vector<double> times{0.0001, 0.008, 0.0003, 0.001};
  EXPECT_EQ(akd_cycle_times(times), (std::vector<double>{0.0003, 0.001}));
  EXPECT_NO_THROW(check_cycle_time(300'000, times));
  EXPECT_THROW(check_cycle_time(100'000, times), InputError);
  EXPECT_THROW(check_cycle_time(500'000, times), InputError);  // not in the preset
}

master::SlaveInfo slave(std::uint16_t position, std::uint32_t vendor, std::uint32_t product) {
  master::SlaveInfo info;
  info.position = position;
  info.station_address = static_cast<std::uint16_t>(0x1001 + position);
  info.sii.vendor_id = vendor;
  info.sii.product_code = product;
  info.sii.name = vendor == akd::kVendorId ? akd::kDeviceName : "gearshift simulated slave";
  return info;
}

TEST(AkdBusCheck, TakesExactlyTwoAkds) {
  EXPECT_NO_THROW(check_akd_bus({slave(0, 0x6A, 0x414B44), slave(1, 0x6A, 0x414B44)}, "ecm0"));
}

TEST(AkdBusCheck, OneOrThreeSlavesAreRefusedInOneLine) {
  EXPECT_STREQ(thrown_by([] { check_akd_bus({slave(0, 0x6A, 0x414B44)}, "ecm0"); }).what(),
               "ecm0: expected two AKD drives (slave 0 selection, slave 1 engagement), found 1 "
               "slave");
  EXPECT_STREQ(thrown_by([] {
                 check_akd_bus(
                     {slave(0, 0x6A, 0x414B44), slave(1, 0x6A, 0x414B44), slave(2, 0x6A, 0x414B44)},
                     "ecm0");
               }).what(),
               "ecm0: expected two AKD drives (slave 0 selection, slave 1 engagement), found 3 "
               "slaves");
}

TEST(AkdBusCheck, AWrongIdentityNamesTheSlaveWhatItIsAndWhatWasExpected) {
  EXPECT_STREQ(
      thrown_by([] {
        check_akd_bus({slave(0, 0x6A, 0x414B44), slave(1, 0xE0000001, 1)}, "ecm0");
      }).what(),
      "slave 1 (0x1002) (engagement drive): vendor 0xE0000001 product 0x00000001 \"gearshift "
      "simulated slave\", expected a Kollmorgen AKD: vendor 0x0000006A product 0x00414B44");
  // Another Kollmorgen product is no AKD either.
  EXPECT_THROW(check_akd_bus({slave(0, 0x6A, 0x414B45), slave(1, 0x6A, 0x414B44)}, "ecm0"),
               master::Error);
}

TEST(AkdModes, NamesTheCiA402ModesOfOperation) {
  EXPECT_STREQ(mode_of_operation_name(10), "cyclic synchronous torque");
  EXPECT_STREQ(mode_of_operation_name(8), "cyclic synchronous position");
  EXPECT_STREQ(mode_of_operation_name(-3), "manufacturer-specific");
  EXPECT_STREQ(mode_of_operation_name(5), "reserved");
}

}  // namespace
}  // namespace gearshift::ethercat_device
