// The EtherCAT device against two simulated AKDs (the simulated rig) in one
// process: bring-up, the enable walk, torque on the wire, faults, lost
// frames, frozen feedback, shutdown and the keep-alive hand-over.
#include "gearshift/ethercat_device/ethercat_device.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>

#include <gtest/gtest.h>

#include "ethercat_device/akd_bench.hpp"
#include "ethercat_master/thrown_by.hpp"
#include "gearshift/akd/akd_profile.hpp"

namespace gearshift::ethercat_device {
namespace {

namespace master = ethercat::master;
using cia402::AxisCondition;
using testing_support::akd_settings;
using testing_support::AkdBench;
using testing_support::quick_settings;
using testing_support::thesis_akd;

TEST(EthercatDevice, BringUpWritesTheDrivesConfigurationAndReachesOp) {
  AkdBench bench;
  for (std::size_t axis = 0; axis < 2; ++axis) {
    // 1 ms = 1 x 10^-3 s, cyclic synchronous torque, the preset's peak
    // torque (0.56 N*m/A x 7 A = 3.92 N*m) in per mille of its rated 1.2 N*m.
    EXPECT_EQ(bench.object(axis, akd::kInterpolationTimePeriod, 1), 1U);
    EXPECT_EQ(static_cast<std::int8_t>(bench.object(axis, akd::kInterpolationTimePeriod, 2)), -3);
    EXPECT_EQ(bench.object(axis, akd::kModesOfOperation, 0), 10U);
    EXPECT_EQ(bench.object(axis, akd::kMaxTorque, 0), 3266U);
    EXPECT_EQ(bench.device->torque_limit_per_mille(axis), 3266);
    // The flexible mapping, assigned to SM2 and SM3.
    EXPECT_EQ(bench.object(axis, 0x1600, 0), 2U);
    EXPECT_EQ(bench.object(axis, 0x1600, 1), 0x60400010U);
    EXPECT_EQ(bench.object(axis, 0x1600, 2), 0x60710010U);
    EXPECT_EQ(bench.object(axis, 0x1C12, 1), 0x1600U);
    EXPECT_EQ(bench.object(axis, 0x1C13, 0), 3U);
    EXPECT_EQ(bench.object(axis, 0x1A02, 2), 0x60610008U);
    // SYNC0 at the cycle, the SM watchdog at 50 ms, OP.
    const ethercat::sim::Esc& esc = bench.chain.slave(axis).esc();
    EXPECT_EQ(esc.memory()[ethercat::reg::kDcActivation] & 0x03, 0x03);
    EXPECT_EQ(esc.watchdog_time_ns(), 50'000'000);
    EXPECT_EQ(bench.chain.slave(axis).state(), ethercat::AlState::op);
    // The drive's own figures, read back.
    EXPECT_DOUBLE_EQ(bench.device->scaling(axis).rated_torque_nm, 1.2);
    EXPECT_DOUBLE_EQ(bench.device->scaling(axis).counts_per_rev, 1048576.0);
  }
  EXPECT_EQ(bench.drive(0).cycle_time_ns(), 1'000'000);
  EXPECT_TRUE(bench.device->warnings().empty());
  EXPECT_EQ(bench.device->bus().state(), ethercat::AlState::op);
}

TEST(EthercatDevice, CapabilitiesAreThePresetsUnderTheBussName) {
  AkdBench bench;
  const device::DeviceCapabilities& caps = bench.device->capabilities();
  EXPECT_EQ(caps.name, "ethercat:rig0");
  EXPECT_NE(caps.description.find("thesis-akd"), std::string::npos) << caps.description;
  EXPECT_EQ(caps.supported_cycle_times_s,
            (std::vector<double>{0.00025, 0.0005, 0.001, 0.002, 0.004}));
  EXPECT_EQ(caps.command_delay_cycles, 1);
  EXPECT_FALSE(caps.has_knob_force_sensor);
  EXPECT_DOUBLE_EQ(caps.axes[1].transmission_ratio, 10.0);
}

TEST(EthercatDevice, ADriveWhoseRatedTorqueDiffersFromThePresetIsSaidInAWarning) {
  std::array<rig::AkdSettings, 2> drives = akd_settings();
  drives[1].rated_torque_nm = 1.5;  // the drive's motor, not the preset's
  AkdBench bench(quick_settings(), drives);
  ASSERT_EQ(bench.device->warnings().size(), 1U);
  EXPECT_EQ(bench.device->warnings()[0],
            "engagement drive (slave 1 (0x1002)): rated torque 0x6076 = 1500 mN*m, the preset "
            "says 1.2 N*m; torque is converted with the drive's figure");
  EXPECT_DOUBLE_EQ(bench.device->scaling(1).rated_torque_nm, 1.5);
  // The limit never exceeds the preset's peak in N*m: 3.92 N*m of 1.5 N*m.
  EXPECT_EQ(bench.device->torque_limit_per_mille(1), 2613);
}

TEST(EthercatDevice, ADriveThatAbortsTheModeIsRefusedNamingIt) {
  std::array<rig::AkdSettings, 2> drives = akd_settings();
  drives[1].torque_mode = rig::TorqueModeSupport::refused_by_abort;
  const master::Error error =
      master::testing_support::thrown_by([&] { AkdBench bench(quick_settings(), drives); });
  EXPECT_NE(std::string(error.what()).find("slave 1 (0x1002): SDO download 0x6060:00 aborted"),
            std::string::npos)
      << error.what();
}

TEST(EthercatDevice, ADriveThatDoesNotDisplayTheModeIsRefusedWithTheModeItShows) {
  std::array<rig::AkdSettings, 2> drives = akd_settings();
  drives[1].torque_mode = rig::TorqueModeSupport::not_displayed;
  ethercat::sim::SlaveChain chain(testing_support::chain_configs(drives));
  ethercat::InProcessTransport transport(chain);
  const master::Error error = master::testing_support::thrown_by(
      [&] { open_ethercat_device(transport, "rig0", thesis_akd(), quick_settings()); });
  const std::string message = error.what();
  EXPECT_EQ(message.rfind("engagement drive (slave 1 (0x1002)): 0x6060 = 10 (cyclic synchronous "
                          "torque) written, but 0x6061 displays ",
                          0),
            0U)
      << message;
  EXPECT_NE(message.find(": the drive refuses the mode"), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos);
  // The bus was taken down again.
  EXPECT_NE(chain.slave(0).state(), ethercat::AlState::op);
}

TEST(EthercatDevice, EnablingWalksThroughEnablingWithZeroTorqueOnTheWireUntilEnabled) {
  AkdBench bench;
  ASSERT_EQ(bench.tick(), device::IoResult::Ok);
  for (const device::AxisReading& axis : bench.reading.axes) {
    EXPECT_FALSE(axis.status.enabled);
    EXPECT_FALSE(axis.status.enabling);
    EXPECT_FALSE(axis.status.fault);
  }
  ASSERT_EQ(bench.device->enable(), device::IoResult::Ok);
  // A torque staged all along: none of it reaches the drives before they are enabled.
  const device::TorqueCommand command{{2.0, -3.0}};
  int enabling_ticks = 0;
  for (int k = 0; k < 100 && !bench.enabled(); ++k) {
    ASSERT_EQ(bench.device->write(command), device::IoResult::Ok);
    ASSERT_EQ(bench.tick(), device::IoResult::Ok);
    EXPECT_EQ(bench.wire_torque(0), 0) << "tick " << k;
    EXPECT_EQ(bench.wire_torque(1), 0) << "tick " << k;
    if (!bench.enabled()) {
      EXPECT_TRUE(bench.reading.axes[0].status.enabling);
      EXPECT_TRUE(bench.reading.axes[1].status.enabling);
      ++enabling_ticks;
    }
  }
  ASSERT_TRUE(bench.enabled());
  // Shutdown, switch on, enable operation, then two settle cycles.
  EXPECT_GE(enabling_ticks, 4);
  EXPECT_EQ(bench.drive(0).state(), cia402::State::OperationEnabled);
  // The next frame carries the torque: 2 N*m at the joint / 10 = 0.2 N*m at
  // the motor = 167 per mille of 1.2 N*m.
  bench.device->write(command);
  bench.tick();
  EXPECT_EQ(bench.wire_torque(0), 167);
  EXPECT_EQ(bench.wire_torque(1), -250);
  EXPECT_EQ(bench.object(1, akd::kTargetTorque, 0) & 0xFFFF, static_cast<std::uint16_t>(-250));
}

TEST(EthercatDevice, TorqueIsClampedToTheLimitOnTheWireAndSaidSo) {
  EthercatDeviceSettings settings = quick_settings();
  settings.torque_limit_fraction = 0.5;
  AkdBench bench(settings);
  EXPECT_EQ(bench.object(0, akd::kMaxTorque, 0), 1633U);  // 3.92 N*m x 0.5 of 1.2 N*m
  ASSERT_GT(bench.enable(), 0);
  bench.device->write({{100.0, -100.0}});
  bench.tick();
  EXPECT_EQ(bench.wire_torque(0), 1633);
  EXPECT_EQ(bench.wire_torque(1), -1633);
  EXPECT_TRUE(bench.reading.axes[0].status.current_limited);
  bench.device->write({{1.0, 0.0}});
  bench.tick();
  EXPECT_EQ(bench.wire_torque(0), 83);  // 0.1 N*m of 1.2 N*m
  EXPECT_FALSE(bench.reading.axes[0].status.current_limited);
}

TEST(EthercatDevice, NonFiniteTorqueIsRejectedAndZeroStaged) {
  AkdBench bench;
  ASSERT_GT(bench.enable(), 0);
  bench.device->write({{1.0, 1.0}});
  EXPECT_EQ(bench.device->write({{std::nan(""), 1.0}}), device::IoResult::Rejected);
  bench.tick();
  EXPECT_EQ(bench.wire_torque(0), 0);
  EXPECT_EQ(bench.wire_torque(1), 0);
}

TEST(EthercatDevice, AnglesComeFromTheCountsWithThePresetsZeroAndTransmission) {
  AkdBench bench;
  const sim::LeverModel& preset = thesis_akd();
  // 2^20 counts per motor turn, 10:1: a joint radian is 1668893.9 counts.
  const double counts_per_joint_rad = 1048576.0 * 10.0 / (2.0 * M_PI);
  for (const double angle_rad : {0.0, 0.25, -0.3}) {
    for (std::size_t axis = 0; axis < 2; ++axis) {
      bench.motors.motor[axis].position_counts = static_cast<std::int32_t>(
          preset.axes[axis].encoder.initial_count + std::llround(angle_rad * counts_per_joint_rad));
    }
    bench.tick();
    bench.tick();  // latched before the frame, reported in the next one at the latest
    for (std::size_t axis = 0; axis < 2; ++axis) {
      EXPECT_NEAR(bench.reading.axes[axis].angle_rad, angle_rad, 1e-6) << axis;
      EXPECT_EQ(bench.reading.axes[axis].raw_counts, bench.motors.motor[axis].position_counts);
    }
  }
}

TEST(EthercatDevice, TheCounterIsUnwrappedAcrossItsWrap) {
  AkdBench bench;
  bench.tick();
  bench.tick();
  const double start = bench.reading.axes[0].angle_rad;
  // Run the selection counter across +2^31 -> -2^31 in steps of 2^20 (one
  // motor turn per cycle): the angle keeps growing.
  std::int64_t count = bench.motors.motor[0].position_counts;
  const std::int64_t steps = (std::int64_t{1} << 31) / (1 << 20) + 4;
  for (std::int64_t k = 0; k < steps; ++k) {
    count += 1 << 20;
    bench.motors.motor[0].position_counts =
        static_cast<std::int32_t>(static_cast<std::uint32_t>(count));
    bench.tick();
  }
  bench.tick();
  ASSERT_LT(bench.reading.axes[0].raw_counts, 0);  // wrapped
  EXPECT_NEAR(bench.reading.axes[0].angle_rad - start,
              static_cast<double>(steps) * 2.0 * M_PI / 10.0, 1e-6);
}

TEST(EthercatDevice, ADriveFaultIsReportedWithItsCodeTorqueIsZeroAndOnlyAResetClearsIt) {
  AkdBench bench;
  ASSERT_GT(bench.enable(), 0);
  const device::TorqueCommand command{{1.0, 1.0}};
  bench.device->write(command);
  bench.tick();
  ASSERT_NE(bench.wire_torque(1), 0);
  bench.drive(1).raise_fault(501);
  const int seen = bench.tick_until([&] {
    bench.device->write(command);
    return bench.reading.axes[1].status.fault;
  });
  ASSERT_GT(seen, 0);
  EXPECT_EQ(bench.reading.axes[1].status.fault_code, akd::error_code_for_fault(501));
  EXPECT_FALSE(bench.reading.axes[1].status.enabled);
  // The exchange after the reading that showed the fault: zero for that
  // drive, whatever was staged.
  bench.device->write(command);
  bench.tick();
  EXPECT_EQ(bench.wire_torque(1), 0);
  EXPECT_EQ(bench.device->describe_fault(),
            "engagement drive: AKD fault 501 Bus over voltage (0x603F = 0x3210, voltage)");
  // The cause goes; the fault stays until asked.
  bench.drive(1).clear_fault_cause();
  for (int k = 0; k < 300; ++k) {
    bench.tick();
    ASSERT_TRUE(bench.reading.axes[1].status.fault) << k;
    ASSERT_EQ(bench.wire_controlword(1) & cia402::controlword::kFaultReset, 0) << k;
  }
  bench.device->reset_faults();
  bench.device->enable();
  EXPECT_GT(bench.tick_until([&] { return bench.enabled(); }), 0);
  EXPECT_EQ(bench.device->describe_fault(), "");
}

TEST(EthercatDevice, AResetRequestWithoutAFaultDoesNothing) {
  AkdBench bench;
  ASSERT_GT(bench.enable(), 0);
  bench.device->reset_faults();
  for (int k = 0; k < 20; ++k) {
    bench.tick();
    ASSERT_EQ(bench.wire_controlword(0) & cia402::controlword::kFaultReset, 0);
    ASSERT_TRUE(bench.enabled());
  }
}

TEST(EthercatDevice, SafeTorqueOffIsNeitherEnabledNorEnablingNorAFault) {
  AkdBench bench;
  ASSERT_GT(bench.enable(), 0);
  bench.drive(0).set_safe_torque_off(true);
  ASSERT_GT(bench.tick_until([&] { return !bench.reading.axes[0].status.enabled; }), 0);
  bench.tick();
  const device::DriveStatus& status = bench.reading.axes[0].status;
  EXPECT_FALSE(status.enabled);
  EXPECT_FALSE(status.enabling);
  EXPECT_FALSE(status.fault);
  EXPECT_EQ(bench.wire_torque(0), 0);
  EXPECT_NE(
      bench.device->describe_fault().find("selection drive: left Operation enabled by itself"),
      std::string::npos)
      << bench.device->describe_fault();
}

TEST(EthercatDevice, LostFramesAreTimeoutsThenABusFaultAndRecoverBringsItBack) {
  AkdBench bench;
  ASSERT_EQ(bench.tick(), device::IoResult::Ok);
  const std::uint64_t before = bench.reading.sequence;
  bench.transport.drop_replies(2);
  EXPECT_EQ(bench.tick(), device::IoResult::Timeout);
  EXPECT_EQ(bench.tick(), device::IoResult::Timeout);
  EXPECT_EQ(bench.reading.sequence, before);
  EXPECT_EQ(bench.tick(), device::IoResult::Ok);
  EXPECT_EQ(bench.reading.sequence, before + 1);
  // Past the supervision's limit (3 in a row): a bus fault.
  bench.transport.drop_replies(3);
  bench.tick();
  bench.tick();
  EXPECT_EQ(bench.tick(), device::IoResult::CommunicationError);
  EXPECT_EQ(bench.tick(), device::IoResult::CommunicationError);
  EXPECT_EQ(bench.device->enable(), device::IoResult::CommunicationError);
  EXPECT_EQ(bench.device->describe_fault().rfind("bus fault: frames_lost", 0), 0U)
      << bench.device->describe_fault();
  EXPECT_EQ(bench.device->status().frames_lost, 5U);
  bench.device->recover();
  EXPECT_EQ(bench.tick(), device::IoResult::Ok);
  EXPECT_EQ(bench.device->status().bus_fault.cause, master::BusFault::none);
}

// The engagement motor turning at 60 rpm (1 turn/s: 1048.576 counts per 1 ms
// cycle), as the drive reports it.
void turn(testing_support::AkdBench& bench) {
  rig::MotorFeedback& motor = bench.motors.motor[1];
  motor.velocity_units = 60'000;  // 0.001 rpm
  motor.position_counts += 1049;
}

TEST(EthercatDevice, AFrozenPositionWhileTheMotorTurnsIsFeedbackFrozen) {
  AkdBench bench;
  for (int k = 0; k < 50; ++k) {
    turn(bench);
    bench.tick();
    ASSERT_FALSE(bench.reading.axes[1].status.feedback_frozen) << k;
  }
  bench.drive(1).freeze_position(true);
  const int frozen = bench.tick_until([&] {
    turn(bench);
    return bench.reading.axes[1].status.feedback_frozen;
  });
  ASSERT_GT(frozen, 0);
  // About one window: 10 cycles at 1 kHz, and the frames the latch takes.
  EXPECT_GE(frozen, 10);
  EXPECT_LE(frozen, 13);
  EXPECT_FALSE(bench.reading.axes[0].status.feedback_frozen);
  EXPECT_NE(bench.device->describe_fault().find("engagement drive: position feedback frozen"),
            std::string::npos)
      << bench.device->describe_fault();
  // It thaws as soon as the position moves again.
  bench.drive(1).freeze_position(false);
  EXPECT_GT(bench.tick_until(
                [&] {
                  turn(bench);
                  return !bench.reading.axes[1].status.feedback_frozen;
                },
                3),
            0);
}

TEST(EthercatDevice, ALeverAtRestNeverFreezesWithItsPositionHeldAndItsVelocityRattling) {
  AkdBench bench;
  ASSERT_GT(bench.enable(), 0);
  bench.drive(0).freeze_position(true);
  bench.drive(1).freeze_position(true);
  for (int k = 0; k < 2000; ++k) {
    // A velocity differenced from a position jittering by a count or so:
    // 700 units (0.7 rpm, 12 counts in a 1 ms cycle) one way, then the
    // other. Any cycle alone looks like motion; the window does not.
    const std::int32_t rattle = (k % 2 == 0 ? 700 : -700);
    bench.motors.motor[0].velocity_units = rattle;
    bench.motors.motor[1].velocity_units = -rattle;
    bench.tick();
    ASSERT_FALSE(bench.reading.axes[0].status.feedback_frozen) << k;
    ASSERT_FALSE(bench.reading.axes[1].status.feedback_frozen) << k;
  }
}

TEST(EthercatDevice, ShutdownLeavesBothDrivesInSwitchOnDisabledAndTheBusInPreop) {
  AkdBench bench;
  ASSERT_GT(bench.enable(), 0);
  bench.device->write({{1.0, 1.0}});
  bench.tick();
  const ShutdownReport report = bench.device->shutdown();
  EXPECT_TRUE(report.drives_disabled);
  EXPECT_TRUE(report.problems.empty()) << report.problems.front();
  EXPECT_EQ(report.bus_state, ethercat::AlState::preop);
  for (std::size_t axis = 0; axis < 2; ++axis) {
    EXPECT_EQ(bench.drive(axis).state(), cia402::State::SwitchOnDisabled);
    EXPECT_EQ(bench.chain.slave(axis).state(), ethercat::AlState::preop);
    EXPECT_EQ(bench.drive(axis).commanded_motor_torque_nm(), 0.0);
  }
  // Again: nothing more happens.
  const std::size_t frames = bench.transport.frames_sent();
  EXPECT_EQ(bench.device->shutdown().bus_state, ethercat::AlState::preop);
  EXPECT_EQ(bench.transport.frames_sent(), frames);
  // No cycle after the shutdown.
  EXPECT_EQ(bench.tick(), device::IoResult::Timeout);
}

TEST(EthercatDevice, TheStatusShowsTheBusFiguresAndEachDrive) {
  AkdBench bench;
  ASSERT_GT(bench.enable(), 0);
  const EthercatDeviceStatus status = bench.device->status();
  EXPECT_GT(status.cycles, 5U);
  EXPECT_EQ(status.frames_lost, 0U);
  EXPECT_EQ(status.wkc_mismatches, 0U);
  EXPECT_EQ(status.bus_fault.cause, master::BusFault::none);
  for (const DriveSnapshot& drive : status.drives) {
    EXPECT_STREQ(drive.state_name(), "operation_enabled");
    EXPECT_STREQ(drive.condition_name(), "enabled");
    EXPECT_EQ(drive.mode_display, 10);
    EXPECT_EQ(drive.statusword & 0x6F, 0x27);
  }
  EXPECT_EQ(status.drives[1].position_counts, bench.reading.axes[1].raw_counts);
}

// --- the keep-alive thread and the hand-over ------------------------------------

EthercatDeviceSettings keep_alive_settings() {
  EthercatDeviceSettings settings = quick_settings();
  settings.keep_alive = true;
  settings.keep_alive_realtime.enabled = false;
  settings.shutdown_timeout_s = 0.05;  // a drive left in fault never gets there
  return settings;
}

std::uint64_t cycles_after(EthercatDevice& device, std::chrono::milliseconds wait) {
  const std::uint64_t before = device.status().cycles;
  std::this_thread::sleep_for(wait);
  return device.status().cycles - before;
}

TEST(EthercatDeviceKeepAlive, RunsTheProcessDataWhileNoControlThreadTicks) {
  AkdBench bench(keep_alive_settings());
  EXPECT_GT(cycles_after(*bench.device, std::chrono::milliseconds(50)), 5U);
  const EthercatDeviceStatus status = bench.device->status();
  EXPECT_FALSE(status.control_thread);
  EXPECT_EQ(status.bus_fault.cause, master::BusFault::none);
  // Asked to enable meanwhile, the drives stay disabled.
  bench.device->enable();
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  for (const DriveSnapshot& drive : bench.device->status().drives) {
    EXPECT_EQ(drive.state, cia402::State::SwitchOnDisabled);
    EXPECT_EQ(drive.target_torque_per_mille, 0);
  }
}

TEST(EthercatDeviceKeepAlive, TheControlThreadTakesTheCyclesOverAndHandsThemBack) {
  AkdBench bench(keep_alive_settings());
  // Without the hand-over the control thread's exchange runs no cycle.
  EXPECT_EQ(bench.tick(), device::IoResult::Timeout);
  bench.device->start_control();
  // The first exchange that finds the keep-alive between cycles takes over.
  ASSERT_GT(bench.tick_until([&] { return bench.device->status().control_thread; }, 1000), 0);
  // From now on the cycles are this thread's alone.
  const std::uint64_t before = bench.device->status().cycles;
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(bench.device->status().cycles, before);
  ASSERT_EQ(bench.device->enable(), device::IoResult::Ok);
  EXPECT_GT(bench.tick_until([&] { return bench.enabled(); }), 0);
  // A drive fault's text by SDO from another thread while this one ticks:
  // its SDO rides in this thread's frames.
  bench.drive(0).raise_fault(502);
  ASSERT_GT(bench.tick_until([&] { return bench.reading.axes[0].status.fault; }), 0);
  std::atomic<bool> done{false};
  std::string text;
  std::thread other([&] {
    text = bench.device->describe_fault();
    done.store(true);
  });
  for (int k = 0; k < 100000 && !done.load(); ++k) {
    bench.tick();
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  other.join();
  EXPECT_EQ(text, "selection drive: AKD fault 502 Bus under voltage (0x603F = 0x3220, voltage)");
  // Back to the keep-alive: it runs the cycles again, the drives disabled.
  bench.device->stop_control();
  EXPECT_GT(cycles_after(*bench.device, std::chrono::milliseconds(50)), 5U);
  EXPECT_FALSE(bench.device->status().control_thread);
  EXPECT_EQ(bench.tick(), device::IoResult::Timeout);
  const ShutdownReport report = bench.device->shutdown();
  EXPECT_EQ(report.bus_state, ethercat::AlState::preop);
}

}  // namespace
}  // namespace gearshift::ethercat_device
