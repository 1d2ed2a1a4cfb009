// The device against the simulated rig (two simulated AKDs whose motors are
// the simulated lever's axes, the operator's hand on the knob): both ends
// of the wire agree on the units, the signs and the period.
#include <cmath>

#include <gtest/gtest.h>

#include "ethercat_device/akd_bench.hpp"
#include "gearshift/ethercat/in_process_transport.hpp"
#include "gearshift/ethercat_device/ethercat_device.hpp"
#include "gearshift/rig/simulated_rig.hpp"
#include "rig/rig_bus.hpp"

namespace gearshift::ethercat_device {
namespace {

TEST(EthercatDeviceOnTheRig, ReadsThePlantsAnglesAndDrivesItsMotorsWithTheTorqueWritten) {
  rig::SimulatedRig rig(rig::test_bus::rig_setup({"hold:1"}));
  ethercat::InProcessTransport transport(rig);
  const auto device = open_ethercat_device(transport, "rig0", rig::test_bus::thesis_akd(),
                                           testing_support::quick_settings(4000.0));
  EXPECT_EQ(rig.period_ns(), 250'000);
  device::DeviceReading reading;
  device->enable();
  for (int k = 0; k < 100 && !(reading.axes[0].status.enabled && reading.axes[1].status.enabled);
       ++k) {
    device->exchange();
    device->read(reading);
  }
  ASSERT_TRUE(reading.axes[0].status.enabled && reading.axes[1].status.enabled);
  // +1.2 N*m at the selection joint, -2.4 N*m at the engagement joint: 0.12
  // and -0.24 N*m at the motors (100 and -200 per mille of 1.2 N*m).
  for (int k = 0; k < 20; ++k) {
    device->write({{1.2, -2.4}});
    device->exchange();
    device->read(reading);
  }
  EXPECT_NEAR(rig.applied_motor_torque_nm(0), 0.12, 1e-9);
  EXPECT_NEAR(rig.applied_motor_torque_nm(1), -0.24, 1e-9);
  for (std::size_t axis = 0; axis < 2; ++axis) {
    // The reading is the plant's angle one period ago, within its encoder
    // noise (2 counts rms, 1.2 urad at the joint) and a period of motion.
    EXPECT_NEAR(reading.axes[axis].angle_rad, rig.plant().truth().axes[axis].angle_rad, 1e-4)
        << axis;
  }
  // The drive's torque actual comes back with the sign it was given.
  EXPECT_GT(reading.axes[0].motor_torque_actual_nm, 0.0);
  EXPECT_LT(reading.axes[1].motor_torque_actual_nm, 0.0);
}

}  // namespace
}  // namespace gearshift::ethercat_device
