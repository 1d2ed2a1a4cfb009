// The simulated rig as gearshift's master meets it over the wire: bring-up
// to OP with the flexible mapping, the CiA 402 walk by controlwords, torque
// reaching the plant only in Operation enabled, one period of physics per
// process-data frame, the plan starting at the first frame with both
// drives enabled, and each fault as the master sees it.
#include "gearshift/rig/simulated_rig.hpp"

#include <cmath>
#include <thread>

#include <gtest/gtest.h>

#include "gearshift/akd/akd_profile.hpp"
#include "gearshift/cia402/controlword.hpp"
#include "rig/rig_bus.hpp"

namespace gearshift::rig::simulated_rig_test {

namespace ec = gearshift::ethercat;
using cia402::State;
using test_bus::rig_setup;
using test_bus::RigBus;

constexpr std::uint16_t kShutdown = cia402::controlword::kShutdownCommand;
constexpr std::uint16_t kSwitchOn = cia402::controlword::kSwitchOnCommand;
constexpr std::uint16_t kEnable = cia402::controlword::kEnableOperationCommand;
constexpr std::uint16_t kFaultReset = cia402::controlword::kFaultResetCommand;

TEST(SimulatedRig, BringsBothDrivesToOpWithTheFlexibleMappingAtTheCycleTimeWritten) {
  RigBus bus;
  bus.bring_up(test_bus::rig_bus_config(500'000));
  EXPECT_EQ(bus.rig.drive_al_state(0), ec::AlState::op);
  EXPECT_EQ(bus.rig.drive_al_state(1), ec::AlState::op);
  EXPECT_EQ(bus.rig.period_ns(), 500'000);
  EXPECT_TRUE(bus.cycle().working_counters_ok);
  EXPECT_EQ(bus.state(0), State::SwitchOnDisabled);  // power-on self test done
  EXPECT_EQ(bus.mode_display(0), akd::kCyclicSynchronousTorque);
}

TEST(SimulatedRig, WalksEachDriveToOperationEnabledOneConfirmedStateAtATime) {
  RigBus bus;
  bus.bring_up();
  bus.cycle();
  ASSERT_EQ(bus.state(0), State::SwitchOnDisabled);
  // Enable operation straight from Switch on disabled is no transition.
  EXPECT_EQ(bus.cycle_until(State::OperationEnabled, kEnable, 5), -1);
  EXPECT_EQ(bus.state(1), State::SwitchOnDisabled);
  // The statusword shows each state one frame after the controlword.
  EXPECT_EQ(bus.cycle_until(State::ReadyToSwitchOn, kShutdown), 2);
  EXPECT_EQ(bus.cycle_until(State::SwitchedOn, kSwitchOn), 2);
  EXPECT_EQ(bus.cycle_until(State::OperationEnabled, kEnable), 2);
  EXPECT_EQ(bus.cycle_until(State::SwitchOnDisabled, cia402::controlword::kDisableVoltageCommand),
            2);
}

TEST(SimulatedRig, TorqueReachesThePlantOnlyInOperationEnabledClampedToTheMaxTorque) {
  RigBus bus;
  bus.bring_up(test_bus::rig_bus_config(1'000'000, 1000));  // 0x6072 = 1000 per mille
  ASSERT_GT(bus.cycle_until(State::SwitchedOn, kShutdown, 5) +
                bus.cycle_until(State::SwitchedOn, kSwitchOn),
            0);
  for (int k = 0; k < 10; ++k) {
    bus.write_both(kSwitchOn, 500);
    bus.cycle();
    EXPECT_EQ(bus.rig.applied_motor_torque_nm(0), 0.0);
    EXPECT_EQ(bus.rig.applied_motor_torque_nm(1), 0.0);
  }
  ASSERT_GT(bus.cycle_until(State::OperationEnabled, kEnable), 0);
  bus.write(0, kEnable, 500);
  bus.write(1, kEnable, -3000);
  bus.cycle();  // the drives take the torque ...
  bus.cycle();  // ... and the plant runs under it
  const double rated_nm = test_bus::thesis_akd().axes[0].motor.rated_torque_nm;
  EXPECT_NEAR(bus.rig.applied_motor_torque_nm(0), 0.5 * rated_nm, 1e-12);
  EXPECT_NEAR(bus.rig.applied_motor_torque_nm(1), -1.0 * rated_nm, 1e-12);  // clamped
  bus.write_both(kSwitchOn, 500);                                           // disable operation
  bus.cycle();
  bus.cycle();
  EXPECT_EQ(bus.rig.applied_motor_torque_nm(0), 0.0);
}

TEST(SimulatedRig, ADriveThatTakesModeTenWithoutShowingItNeverAppliesTorque) {
  RigSetup setup = rig_setup();
  setup.torque_mode[1] = TorqueModeSupport::not_displayed;
  RigBus bus(std::move(setup));
  bus.bring_up();  // the SDO of 0x6060 = 10 is taken
  ASSERT_TRUE(bus.enable_both());
  for (int k = 0; k < 5; ++k) {
    bus.write_both(kEnable, 400);
    bus.cycle();
  }
  EXPECT_EQ(bus.mode_display(0), akd::kCyclicSynchronousTorque);
  EXPECT_EQ(bus.mode_display(1), 0);
  EXPECT_GT(bus.rig.applied_motor_torque_nm(0), 0.0);
  EXPECT_EQ(bus.rig.applied_motor_torque_nm(1), 0.0);
}

TEST(SimulatedRig, RunsOnePeriodOfPhysicsPerFrameUnderTheTorqueOfThePreviousFrame) {
  RigBus bus;
  bus.bring_up();
  ASSERT_TRUE(bus.enable_both());
  const std::uint64_t periods = bus.rig.counters().periods;
  const double time_s = bus.rig.plant().time_s();
  EXPECT_NEAR(time_s, static_cast<double>(periods) * 1e-3, 1e-9);
  bus.write(1, kEnable, 300);
  bus.cycle();
  EXPECT_EQ(bus.rig.applied_motor_torque_nm(1), 0.0);  // taken in this frame, applied in the next
  const std::int32_t velocity_before = bus.velocity(1);
  bus.cycle();
  EXPECT_GT(bus.rig.applied_motor_torque_nm(1), 0.0);
  // The frame that carried the period back already shows its effect: 0.36
  // N*m at the motor, 3.6 N*m at the joint, on about 0.05 kg*m^2 with the
  // hand, speed the motor up by some 7 rpm within the period (a frame later
  // it would still show the period before).
  EXPECT_GT(bus.velocity(1) - velocity_before, 3'000) << bus.velocity(1) << " " << velocity_before;
  for (int k = 0; k < 98; ++k) {
    bus.cycle();
  }
  EXPECT_EQ(bus.rig.counters().periods, periods + 100);
  EXPECT_NEAR(bus.rig.plant().time_s(), time_s + 0.1, 1e-9);
}

TEST(SimulatedRig, StartsThePlanAtTheFirstFrameWithBothDrivesEnabledAndHoldsTheKnobBefore) {
  RigBus bus(rig_setup({"move:0,0.03"}));
  bus.bring_up();
  // Only the selection drive enabled: the hand holds the knob at the start.
  for (const std::uint16_t controlword : {kShutdown, kSwitchOn, kEnable}) {
    for (int k = 0; k < 3; ++k) {
      bus.write(0, controlword);
      bus.cycle();
    }
  }
  ASSERT_EQ(bus.state(0), State::OperationEnabled);
  for (int k = 0; k < 300; ++k) {
    bus.write(0, kEnable);
    bus.cycle();
  }
  EXPECT_FALSE(bus.rig.counters().plan_start_period.has_value());
  EXPECT_LT(std::abs(bus.rig.plant().truth().knob_position_m.y), 0.002);
  // The engagement drive follows; the plan starts with the frame that
  // enabled it.
  bus.write(0, kEnable);
  bus.write(1, kShutdown);
  bus.cycle();
  bus.write(1, kSwitchOn);
  bus.cycle();
  bus.write(1, kEnable);
  bus.cycle();
  ASSERT_EQ(bus.rig.drive(1).state(), State::OperationEnabled);
  ASSERT_TRUE(bus.rig.counters().plan_start_period.has_value());
  EXPECT_EQ(*bus.rig.counters().plan_start_period, bus.rig.counters().periods);
  EXPECT_EQ(bus.rig.rig_time_s(), 0.0);
  for (int k = 0; k < 400; ++k) {
    bus.write_both(kEnable);
    bus.cycle();
  }
  EXPECT_NEAR(bus.rig.rig_time_s(), 0.4, 1e-9);
  EXPECT_GT(bus.rig.plant().truth().knob_position_m.y, 0.02);  // the hand moved it
}

// A rig brought to Operation enabled on both drives, with the plan (and
// the faults' clock) started.
RigBus& enabled(RigBus& bus) {
  bus.bring_up();
  EXPECT_TRUE(bus.enable_both());
  EXPECT_TRUE(bus.rig.counters().plan_start_period.has_value());
  return bus;
}

TEST(SimulatedRigFault, ADriveFaultShowsFaultWithItsErrorCodeAndResetsOnlyOnceItsCauseIsGone) {
  RigBus bus(rig_setup({"hold:1"}, {parse_rig_fault("drive-fault:engagement:501@0.01+0.02")}));
  enabled(bus);
  bool saw_reaction = false;
  for (int k = 0; k < 15; ++k) {
    bus.write_both(kEnable, 100);
    bus.cycle();
    saw_reaction = saw_reaction || bus.state(1) == State::FaultReactionActive;
  }
  EXPECT_TRUE(saw_reaction);
  EXPECT_EQ(bus.state(1), State::Fault);
  EXPECT_EQ(bus.state(0), State::OperationEnabled);
  EXPECT_EQ(bus.error_code(1), akd::error_code_for_fault(501));
  EXPECT_EQ(bus.rig.drive(1).fault_number(), 501);
  EXPECT_EQ(bus.rig.applied_motor_torque_nm(1), 0.0);
  // A reset edge while the cause stands is not taken.
  bus.write(1, kFaultReset);
  bus.cycle();
  bus.write(1, 0);
  bus.cycle();
  EXPECT_EQ(bus.state(1), State::Fault);
  for (int k = 0; k < 20; ++k) {  // the cause goes at 0.03 s
    bus.cycle();
  }
  EXPECT_EQ(bus.state(1), State::Fault);  // never by itself
  bus.write(1, kFaultReset);
  bus.cycle();
  bus.cycle();
  EXPECT_EQ(bus.state(1), State::SwitchOnDisabled);
  EXPECT_EQ(bus.error_code(1), 0);
  EXPECT_EQ(bus.rig.drive(1).fault_number(), 0);
}

TEST(SimulatedRigFault, SafeTorqueOffLeavesOperationEnabledWithoutAFaultAndBlocksEnabling) {
  RigBus bus(rig_setup({"hold:1"}, {parse_rig_fault("sto:selection@0.01+0.05")}));
  enabled(bus);
  for (int k = 0; k < 12; ++k) {
    bus.write_both(kEnable);
    bus.cycle();
  }
  EXPECT_EQ(bus.state(0), State::SwitchOnDisabled);
  EXPECT_EQ(bus.statusword(0) & cia402::statusword::kFault, 0);
  EXPECT_EQ(bus.state(1), State::OperationEnabled);
  // While it lasts the drive gets no further than Ready to switch on.
  for (const std::uint16_t controlword : {kShutdown, kSwitchOn, kEnable}) {
    for (int k = 0; k < 5; ++k) {
      bus.write(0, controlword);
      bus.cycle();
    }
  }
  EXPECT_EQ(bus.state(0), State::ReadyToSwitchOn);
  for (int k = 0; k < 40; ++k) {  // past 0.06 s
    bus.write(0, kShutdown);
    bus.cycle();
  }
  EXPECT_EQ(bus.cycle_until(State::OperationEnabled, kSwitchOn, 3), -1);
  bus.write(1, kEnable);
  for (int k = 0; k < 3; ++k) {
    bus.write(0, kEnable);
    bus.cycle();
  }
  EXPECT_EQ(bus.state(0), State::OperationEnabled);
}

TEST(SimulatedRigFault, DroppedFramesNeverComeBackToTheMasterForTheirLength) {
  RigBus bus(rig_setup({"hold:1"}, {parse_rig_fault("drop-frames@0.01+0.005")}));
  enabled(bus);
  int lost = 0;
  int returned_after = 0;
  for (int k = 0; k < 30; ++k) {
    bus.write_both(kEnable);
    const bool returned = bus.cycle().returned;
    lost += returned ? 0 : 1;
    returned_after = returned ? returned_after + 1 : 0;
  }
  EXPECT_EQ(lost, 5);
  EXPECT_GE(returned_after, 10);  // and frames come back after it
  EXPECT_EQ(bus.rig.counters().dropped_by_fault, 5U);
  ASSERT_EQ(bus.rig.faults().size(), 1U);
  EXPECT_EQ(bus.rig.faults()[0].struck_period, 10U);
  EXPECT_EQ(bus.rig.faults()[0].ended_period, 15U);
}

TEST(SimulatedRigFault, AFrozenPositionHoldsWhileTheVelocityStillShowsTheMotion) {
  RigBus bus(rig_setup({"move:0,0.03:0.3"}, {parse_rig_fault("freeze-position:engagement@0.05")}));
  enabled(bus);
  for (int k = 0; k < 60; ++k) {
    bus.write_both(kEnable);
    bus.cycle();
  }
  const std::int32_t frozen_at = bus.position(1);
  const std::int32_t selection_at = bus.position(0);
  bool moved = false;
  for (int k = 0; k < 50; ++k) {
    bus.write_both(kEnable);
    bus.cycle();
    EXPECT_EQ(bus.position(1), frozen_at);
    moved = moved || std::abs(bus.velocity(1)) > 10'000;  // 10 rpm at the motor
  }
  EXPECT_TRUE(moved);
  EXPECT_NE(bus.position(0), selection_at);  // the other axis is not frozen (noise at least)
}

TEST(SimulatedRigFault, AFaultArmedFromAnotherThreadStrikesFromTheNextFrameOnTheRigsClock) {
  RigBus bus(rig_setup({"hold:1"}));
  enabled(bus);
  for (int k = 0; k < 10; ++k) {
    bus.write_both(kEnable);
    bus.cycle();
  }
  // 0.005 s from the frame that takes it (the next), for 0.01 s.
  const double armed_at_s = bus.rig.rig_time_s();
  const auto armed_at_period = static_cast<std::uint64_t>(std::llround(armed_at_s / 0.001));
  const RigFault fault = parse_rig_fault("drive-fault:engagement:501@0.005+0.01");
  std::thread arming([&] { EXPECT_TRUE(bus.rig.arm_fault(fault)); });
  arming.join();
  int fault_cycles = 0;
  for (int k = 0; k < 30; ++k) {
    bus.write_both(kEnable);
    bus.cycle();
    fault_cycles += bus.state(1) == State::Fault ? 1 : 0;
  }
  EXPECT_GT(fault_cycles, 0);
  ASSERT_EQ(bus.rig.faults().size(), 1U);
  const FaultRecord& record = bus.rig.faults()[0];
  EXPECT_EQ(record.fault.text, fault.text);
  EXPECT_NEAR(record.fault.start_s, armed_at_s + 0.005, 1e-9);
  EXPECT_EQ(record.struck_period, armed_at_period + 5);
  EXPECT_EQ(record.ended_period, armed_at_period + 15);
  EXPECT_EQ(bus.rig.drive(1).fault_number(), 501);
}

TEST(SimulatedRigFault, ArmsAtMostItsCapacityOfFaults) {
  SimulatedRig rig(rig_setup({"hold:1"}));
  const RigFault fault = parse_rig_fault("sto@0+0.01");
  for (std::size_t k = 0; k < kMaxArmedFaults; ++k) {
    EXPECT_TRUE(rig.arm_fault(fault)) << k;
  }
  EXPECT_FALSE(rig.arm_fault(fault));
}

}  // namespace gearshift::rig::simulated_rig_test
