#include "gearshift/ethercat_device/akd_process_data.hpp"

#include <array>
#include <cstdint>

#include <gtest/gtest.h>

#include "ethercat_master/thrown_by.hpp"
#include "gearshift/ethercat_device/akd_slave_config.hpp"

namespace gearshift::ethercat_device {
namespace {

namespace master = ethercat::master;

master::SlaveProcessData akd_process_data() {
  const master::SlaveConfig config = akd_slave_config({});
  master::SlaveProcessData slave;
  slave.address = {1, 0x1002};
  slave.pdos.outputs = config.pdo.outputs;
  slave.pdos.inputs = config.pdo.inputs;
  slave.output_bytes = 4;
  slave.input_bytes = 19;
  return slave;
}

TEST(AkdProcessData, FindsEveryObjectWhereTheMappingPutsIt) {
  const AkdPdoLocations at = locate_akd_objects(akd_process_data());
  EXPECT_EQ(at.controlword, 0U);
  EXPECT_EQ(at.target_torque, 2U);
  EXPECT_EQ(at.statusword, 0U);
  EXPECT_EQ(at.position, 2U);
  EXPECT_EQ(at.torque_actual, 6U);
  EXPECT_EQ(at.velocity, 8U);
  EXPECT_EQ(at.error_code, 16U);
  EXPECT_EQ(at.mode_display, 18U);
}

TEST(AkdProcessData, EncodesLittleEndianAndDecodesSignedValues) {
  const AkdPdoLocations at = locate_akd_objects(akd_process_data());
  std::array<std::uint8_t, 4> outputs{};
  encode_akd_outputs(outputs, at, 0x000F, -1234);
  EXPECT_EQ(outputs, (std::array<std::uint8_t, 4>{0x0F, 0x00, 0x2E, 0xFB}));

  const std::array<std::uint8_t, 19> inputs{0x37, 0x06,              // statusword 0x0637
                                            0xFE, 0xFF, 0xFF, 0xFF,  // position -2
                                            0x18, 0xFC,              // torque actual -1000
                                            0x40, 0xE2, 0x01, 0x00,  // velocity 123456
                                            0x00, 0x00, 0x00, 0x00,  // digital inputs
                                            0x10, 0x32,              // error code 0x3210
                                            0x0A};                   // mode display 10
  const AkdInputs in = decode_akd_inputs(inputs, at);
  EXPECT_EQ(in.statusword, 0x0637);
  EXPECT_EQ(in.position_counts, -2);
  EXPECT_EQ(in.torque_actual_per_mille, -1000);
  EXPECT_EQ(in.velocity_units, 123456);
  EXPECT_EQ(in.error_code, 0x3210);
  EXPECT_EQ(in.mode_display, 10);
}

TEST(AkdProcessData, AMappingWithoutAnObjectIsRefusedNamingIt) {
  master::SlaveProcessData slave = akd_process_data();
  slave.pdos.inputs.pop_back();  // no 0x603F, no 0x6061
  const master::Error error =
      master::testing_support::thrown_by([&] { locate_akd_objects(slave); });
  EXPECT_STREQ(error.what(),
               "slave 1 (0x1002): object 0x603F:00 is not mapped as a byte-aligned 16-bit entry "
               "of the inputs (the AKD mapping the device writes)");
}

}  // namespace
}  // namespace gearshift::ethercat_device
