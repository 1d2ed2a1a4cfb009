// How the control loop treats drives that take cycles to enable, leave their
// enabled state by themselves, or report frozen feedback, and its bus
// exchange (device::Device::exchange) once per tick before the read.
#include <cmath>

#include <gtest/gtest.h>

#include "control/fake_device.hpp"
#include "gearshift/control/control_loop.hpp"

namespace gearshift::control {
namespace {

using testing_support::FakeDevice;
using testing_support::ScriptedRenderer;

struct DriveStatesFixture : ::testing::Test {
  FakeDevice device;
  ScriptedRenderer renderer;
  stability::NoStabilityFilter stability;
  estimation::BackwardDifference e1;
  estimation::BackwardDifference e2;
  TelemetryRing ring;

  ControlConfig config(double ramp_s) const {
    ControlConfig c{};
    c.rate_hz = 1000.0;
    c.limits.max_knob_force_n = 150.0;
    c.limits.max_joint_torque_nm = {40.0, 40.0};
    c.limits.ramp_in_s = ramp_s;
    c.limits.soft_start_radius_m = 10.0;
    return c;
  }
  ControlLoop make(const ControlConfig& c) {
    return ControlLoop(device, renderer, stability, {&e1, &e2}, c, &ring);
  }
  static bool is_zero(const device::TorqueCommand& c) {
    return c.joint_torque_nm[0] == 0.0 && c.joint_torque_nm[1] == 0.0;
  }
};

TEST_F(DriveStatesFixture, EveryTickExchangesOnceBeforeItReads) {
  ControlLoop loop = make(config(0.0));
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  const int reads_before = device.reads;
  for (int i = 0; i < 20; ++i) {
    loop.tick(0.001 * i);
  }
  EXPECT_EQ(device.exchanges, 20);
  EXPECT_EQ(device.reads - reads_before, 20);
  // enable() read once without an exchange (between cycles); every tick's
  // read came after that tick's exchange.
  EXPECT_EQ(device.reads_after_exchange, 20);
}

TEST_F(DriveStatesFixture, EnablingDrivesGetZeroTorqueAndTheSoftStartBeginsWhenBothAreEnabled) {
  ControlLoop loop = make(config(0.1));
  renderer.force = {0.0, 30.0};
  device.enabling = {true, true};
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  for (int i = 0; i < 50; ++i) {
    loop.tick(0.001 * i);
    ASSERT_TRUE(is_zero(device.last_write())) << "cycle " << i;
  }
  device.enabling[0] = false;  // one drive is there, the other is not yet
  for (int i = 50; i < 80; ++i) {
    loop.tick(0.001 * i);
    ASSERT_TRUE(is_zero(device.last_write())) << "cycle " << i;
  }
  EXPECT_EQ(loop.state(), LifecycleState::Active);
  EXPECT_EQ(loop.fault(), FaultCause::None);
  EXPECT_EQ(loop.counters().enabling_cycles, 80U);
  device.enabling[1] = false;
  // From here the forces ramp in over the full 100 ms, not what is left of
  // a ramp started at enable() 80 ms earlier.
  loop.tick(0.080);
  const double full =
      std::abs(loop.lever().joint_torque_from_knob_force({0.0, 0.0}, {0.0, 30.0}).y);
  for (int i = 81; i <= 130; ++i) {
    loop.tick(0.001 * i);
  }
  const double halfway = std::abs(device.last_write().joint_torque_nm[1]);
  EXPECT_GT(halfway, 0.0);
  EXPECT_LT(halfway, 0.9 * full);
  for (int i = 131; i <= 200; ++i) {
    loop.tick(0.001 * i);
  }
  EXPECT_NEAR(std::abs(device.last_write().joint_torque_nm[1]), full, 1e-9);
}

TEST_F(DriveStatesFixture, EnablingDrivesAreNoDeviceTimeout) {
  ControlLoop loop = make(config(0.0));
  device.enabling = {true, true};
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  for (int i = 0; i < 500; ++i) {  // far past the 10 ms communication timeout
    loop.tick(0.001 * i);
  }
  EXPECT_EQ(loop.fault(), FaultCause::None);
  EXPECT_EQ(loop.counters().missed_readings, 0U);
}

TEST_F(DriveStatesFixture, ADriveThatLeavesItsEnabledStateLatchesDriveDisabledWithZeroTorque) {
  ControlLoop loop = make(config(0.0));
  renderer.force = {10.0, 10.0};
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  loop.tick(0.0);
  ASSERT_FALSE(is_zero(device.last_write()));
  device.left_enabled[0] = true;  // e.g. safe torque off on the selection drive
  loop.tick(0.001);
  EXPECT_TRUE(is_zero(device.last_write()));
  EXPECT_EQ(loop.fault(), FaultCause::DriveDisabled);
  EXPECT_STREQ(to_string(loop.fault()), "drive_disabled");
  // It stays latched after the drive is back, until an explicit reset.
  device.left_enabled[0] = false;
  for (int i = 2; i < 50; ++i) {
    loop.tick(0.001 * i);
    ASSERT_TRUE(is_zero(device.last_write()));
  }
  EXPECT_EQ(loop.state(), LifecycleState::Fault);
}

TEST_F(DriveStatesFixture, FrozenFeedbackLatchesFeedbackFrozenWithZeroTorque) {
  ControlLoop loop = make(config(0.0));
  renderer.force = {10.0, 10.0};
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  loop.tick(0.0);
  device.feedback_frozen[1] = true;
  loop.tick(0.001);
  EXPECT_TRUE(is_zero(device.last_write()));
  EXPECT_EQ(loop.fault(), FaultCause::FeedbackFrozen);
  EXPECT_STREQ(to_string(loop.fault()), "feedback_frozen");
}

TEST_F(DriveStatesFixture, OnlyAnExplicitResetAsksTheDrivesToResetTheirFaults) {
  ControlLoop loop = make(config(0.0));
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  device.reading.axes[1].status.fault = true;
  for (int i = 0; i < 100; ++i) {
    loop.tick(0.001 * i);
  }
  EXPECT_EQ(loop.fault(), FaultCause::DriveFault);
  EXPECT_EQ(device.fault_resets, 0);
  EXPECT_EQ(loop.enable(0.2), device::IoResult::Rejected);
  EXPECT_EQ(device.fault_resets, 0);
  device.reading.axes[1].status.fault = false;
  loop.request_reset();
  loop.tick(0.2);
  EXPECT_EQ(device.fault_resets, 1);
  EXPECT_EQ(loop.fault(), FaultCause::None);
}

TEST_F(DriveStatesFixture, AReadingAfterLostOnesIsDifferencedOverTheWholeGap) {
  // A bus lost three readings while the knob moved on at a steady speed:
  // the estimate after the gap is that speed, not four times it.
  ControlLoop loop = make(config(0.0));
  const double speed_rad_s = 2.0;
  const double period_s = 0.001;
  const auto at = [&](int cycle) {
    device.reading.timestamp_s = cycle * period_s;
    device.reading.axes[0].angle_rad = speed_rad_s * cycle * period_s;
  };
  at(0);
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  for (int i = 1; i <= 10; ++i) {
    at(i);
    loop.tick(i * period_s);
  }
  ASSERT_NEAR(loop.last_sample().joint_velocity_rad_s[0], speed_rad_s, 1e-9);
  device.read_result = device::IoResult::Timeout;
  for (int i = 11; i <= 13; ++i) {
    at(i);
    loop.tick(i * period_s);
  }
  device.read_result = device::IoResult::Ok;
  at(14);
  loop.tick(14 * period_s);
  EXPECT_EQ(loop.fault(), FaultCause::None);
  EXPECT_NEAR(loop.last_sample().joint_velocity_rad_s[0], speed_rad_s, 1e-9);
}

TEST_F(DriveStatesFixture, AKnobThatMovedOnDuringLostReadingsIsNoEncoderSpike) {
  // 20 lost readings at 1 kHz while the knob moved 0.5 m/s: 10 mm, more
  // than the 9 mm a single period allows, and no spike. A jump of 10 mm in
  // one period still is one.
  ControlConfig c = config(0.0);
  c.watchdog.communication_timeout_s = 0.05;
  ControlLoop loop = make(c);
  const double radius_m = 0.23;  // FakeDevice: lever 0.20 m + knob 0.03 m
  const auto at = [&](int cycle, double knob_m) {
    device.reading.timestamp_s = cycle * 0.001;
    device.reading.axes[1].angle_rad = knob_m / radius_m;
  };
  at(0, 0.0);
  ASSERT_EQ(loop.enable(0.0), device::IoResult::Ok);
  at(1, 0.0);
  loop.tick(0.001);
  device.read_result = device::IoResult::Timeout;
  for (int i = 2; i <= 21; ++i) {
    loop.tick(i * 0.001);
  }
  device.read_result = device::IoResult::Ok;
  at(22, 0.0105);
  loop.tick(0.022);
  EXPECT_EQ(loop.fault(), FaultCause::None);
  at(23, 0.0215);
  loop.tick(0.023);
  EXPECT_EQ(loop.fault(), FaultCause::EncoderSpike);
}

TEST_F(DriveStatesFixture, NewCausesRoundTripThroughTheirNames) {
  for (const FaultCause cause : {FaultCause::DriveDisabled, FaultCause::FeedbackFrozen}) {
    EXPECT_EQ(fault_cause_from_string(to_string(cause)), cause);
  }
  EXPECT_EQ(kLastFaultCause, FaultCause::FeedbackFrozen);
}

}  // namespace
}  // namespace gearshift::control
