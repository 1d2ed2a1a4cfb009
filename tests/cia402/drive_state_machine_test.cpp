// The drive side of CiA 402 against the transitions of IEC 61800-7-201 /
// CiA 402 part 2: each numbered transition with its command, with drives
// that take 0, 1 and 5 cycles per transition; power-on, fault reaction and
// reset, quick-stop option codes, modes of operation, STO, status bits.
#include "gearshift/cia402/drive_state_machine.hpp"

#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

namespace gearshift::cia402 {
namespace {

constexpr std::int8_t kCst = 10;

// Steps the drive from power-on to `target` along the enabling path (and
// to Quick stop active from Operation enabled), waiting out each delay.
void bring_to(DriveStateMachine& drive, State target) {
  const auto step_until = [&](std::uint16_t controlword, State state) {
    for (int k = 0; k < 100 && drive.state() != state; ++k) {
      drive.step(controlword, kCst);
    }
    ASSERT_EQ(drive.state(), state);
  };
  step_until(controlword::kDisableVoltageCommand, State::SwitchOnDisabled);
  if (target == State::SwitchOnDisabled) {
    return;
  }
  step_until(controlword::kShutdownCommand, State::ReadyToSwitchOn);
  if (target == State::ReadyToSwitchOn) {
    return;
  }
  step_until(controlword::kSwitchOnCommand, State::SwitchedOn);
  if (target == State::SwitchedOn) {
    return;
  }
  step_until(controlword::kEnableOperationCommand, State::OperationEnabled);
  if (target == State::OperationEnabled) {
    return;
  }
  ASSERT_EQ(target, State::QuickStopActive);
  step_until(controlword::kQuickStopCommand, State::QuickStopActive);
}

struct Transition {
  int number;
  State from;
  std::uint16_t controlword;
  State to;
};

// The standard's transitions that a controlword causes.
const Transition kCommandedTransitions[] = {
    {2, State::SwitchOnDisabled, controlword::kShutdownCommand, State::ReadyToSwitchOn},
    {3, State::ReadyToSwitchOn, controlword::kSwitchOnCommand, State::SwitchedOn},
    {4, State::SwitchedOn, controlword::kEnableOperationCommand, State::OperationEnabled},
    {5, State::OperationEnabled, controlword::kDisableOperationCommand, State::SwitchedOn},
    {6, State::SwitchedOn, controlword::kShutdownCommand, State::ReadyToSwitchOn},
    {7, State::ReadyToSwitchOn, controlword::kDisableVoltageCommand, State::SwitchOnDisabled},
    {7, State::ReadyToSwitchOn, controlword::kQuickStopCommand, State::SwitchOnDisabled},
    {8, State::OperationEnabled, controlword::kShutdownCommand, State::ReadyToSwitchOn},
    {9, State::OperationEnabled, controlword::kDisableVoltageCommand, State::SwitchOnDisabled},
    {10, State::SwitchedOn, controlword::kDisableVoltageCommand, State::SwitchOnDisabled},
    {10, State::SwitchedOn, controlword::kQuickStopCommand, State::SwitchOnDisabled},
    {11, State::OperationEnabled, controlword::kQuickStopCommand, State::QuickStopActive},
    {12, State::QuickStopActive, controlword::kDisableVoltageCommand, State::SwitchOnDisabled},
    {16, State::QuickStopActive, controlword::kEnableOperationCommand, State::OperationEnabled},
};

class DriveTransitions : public ::testing::TestWithParam<int> {};

TEST_P(DriveTransitions, EachCommandedTransitionShowsAfterTheDriveTransitionCycles) {
  const int delay = GetParam();
  for (const Transition& t : kCommandedTransitions) {
    DriveBehaviour behaviour;
    behaviour.transition_cycles = delay;
    behaviour.quick_stop_option_code = 6;  // stays in Quick stop active: 12 and 16 exist
    behaviour.quick_stop_cycles = 1000;
    DriveStateMachine drive(behaviour);
    bring_to(drive, t.from);
    ASSERT_EQ(drive.state(), t.from) << "transition " << t.number;
    // The old state for `delay` replies, then the new one.
    for (int k = 0; k < delay; ++k) {
      drive.step(t.controlword, kCst);
      ASSERT_EQ(drive.state(), t.from) << "transition " << t.number << " reply " << k;
    }
    drive.step(t.controlword, kCst);
    EXPECT_EQ(drive.state(), t.to) << "transition " << t.number;
    EXPECT_EQ(decode_state(drive.statusword()), t.to) << "transition " << t.number;
  }
}

INSTANTIATE_TEST_SUITE_P(Delays, DriveTransitions, ::testing::Values(0, 1, 5));

TEST(DriveStateMachine, CommandsThatAreNoTransitionOfTheStateLeaveItAlone) {
  struct Case {
    State state;
    std::uint16_t controlword;
  };
  const Case cases[] = {
      {State::SwitchOnDisabled, controlword::kSwitchOnCommand},
      {State::SwitchOnDisabled, controlword::kEnableOperationCommand},
      {State::SwitchOnDisabled, controlword::kQuickStopCommand},
      {State::SwitchOnDisabled, controlword::kDisableVoltageCommand},
      {State::ReadyToSwitchOn, controlword::kShutdownCommand},
      {State::SwitchedOn, controlword::kSwitchOnCommand},
      {State::OperationEnabled, controlword::kEnableOperationCommand},
      {State::QuickStopActive, controlword::kQuickStopCommand},
      {State::QuickStopActive, controlword::kShutdownCommand},
  };
  for (const Case& c : cases) {
    DriveBehaviour behaviour;
    behaviour.quick_stop_option_code = 6;
    DriveStateMachine drive(behaviour);
    bring_to(drive, c.state);
    for (int k = 0; k < 20; ++k) {
      drive.step(c.controlword, kCst);
    }
    EXPECT_EQ(drive.state(), c.state) << to_string(c.state) << " 0x" << std::hex << c.controlword;
  }
}

TEST(DriveStateMachine,
     SwitchOnWithEnableOperationFromReadyToSwitchOnTakesTransitionThreeThenFour) {
  DriveStateMachine drive;
  bring_to(drive, State::ReadyToSwitchOn);
  drive.step(controlword::kEnableOperationCommand, kCst);
  EXPECT_EQ(drive.state(), State::SwitchedOn);
  drive.step(controlword::kEnableOperationCommand, kCst);
  EXPECT_EQ(drive.state(), State::OperationEnabled);
}

TEST(DriveStateMachine, ACommandChangedDuringASlowTransitionStartsOver) {
  DriveBehaviour behaviour;
  behaviour.transition_cycles = 5;
  DriveStateMachine drive(behaviour);
  bring_to(drive, State::SwitchOnDisabled);
  for (int k = 0; k < 3; ++k) {
    drive.step(controlword::kShutdownCommand, kCst);
  }
  drive.step(controlword::kDisableVoltageCommand, kCst);  // cancels
  for (int k = 0; k < 5; ++k) {
    drive.step(controlword::kShutdownCommand, kCst);
    EXPECT_EQ(drive.state(), State::SwitchOnDisabled) << k;
  }
  drive.step(controlword::kShutdownCommand, kCst);
  EXPECT_EQ(drive.state(), State::ReadyToSwitchOn);
}

TEST(DriveStateMachine, PowerOnShowsNotReadyToSwitchOnForThePowerOnCyclesThenSwitchOnDisabled) {
  DriveBehaviour behaviour;
  behaviour.power_on_cycles = 3;
  DriveStateMachine drive(behaviour);
  EXPECT_EQ(drive.state(), State::NotReadyToSwitchOn);
  EXPECT_EQ(drive.mode_display(), 0);
  for (int k = 0; k < 3; ++k) {
    // Transition 0/1 is the drive's own: no command hurries it.
    drive.step(controlword::kShutdownCommand, kCst);
    EXPECT_EQ(drive.state(), State::NotReadyToSwitchOn) << k;
  }
  drive.step(controlword::kShutdownCommand, kCst);
  EXPECT_EQ(drive.state(), State::SwitchOnDisabled);
  // power_on() starts over.
  bring_to(drive, State::OperationEnabled);
  drive.power_on();
  EXPECT_EQ(drive.state(), State::NotReadyToSwitchOn);
  EXPECT_EQ(drive.mode_display(), 0);
}

TEST(DriveStateMachine, AFaultInAnyStateGoesThroughFaultReactionToFault) {
  const State states[] = {State::NotReadyToSwitchOn, State::SwitchOnDisabled,
                          State::ReadyToSwitchOn,    State::SwitchedOn,
                          State::OperationEnabled,   State::QuickStopActive};
  for (const State from : states) {
    DriveBehaviour behaviour;
    behaviour.fault_reaction_cycles = 3;
    behaviour.quick_stop_option_code = 6;
    behaviour.power_on_cycles = 50;
    DriveStateMachine drive(behaviour);
    if (from != State::NotReadyToSwitchOn) {
      bring_to(drive, from);
    }
    drive.raise_fault(0x3210);  // 13
    EXPECT_EQ(drive.state(), State::FaultReactionActive) << to_string(from);
    EXPECT_FALSE(drive.torque_applied());
    for (int k = 0; k < 3; ++k) {
      drive.step(controlword::kEnableOperationCommand, kCst);
      EXPECT_EQ(drive.state(), State::FaultReactionActive) << to_string(from) << k;
    }
    drive.step(controlword::kEnableOperationCommand, kCst);  // 14
    EXPECT_EQ(drive.state(), State::Fault) << to_string(from);
    EXPECT_EQ(drive.error_code(), 0x3210);
  }
}

TEST(DriveStateMachine, FaultResetActsOnTheRisingEdgeOfBitSevenOnceTheCauseIsGone) {
  DriveStateMachine drive;
  bring_to(drive, State::OperationEnabled);
  drive.raise_fault(0x7300);
  for (int k = 0; k < 5; ++k) {
    drive.step(controlword::kDisableVoltageCommand, kCst);
  }
  ASSERT_EQ(drive.state(), State::Fault);
  // The cause stands: the edge is ignored, and not remembered.
  drive.step(controlword::kFaultResetCommand, kCst);
  drive.step(controlword::kFaultResetCommand, kCst);
  EXPECT_EQ(drive.state(), State::Fault);
  drive.clear_fault_condition();
  drive.step(controlword::kFaultResetCommand, kCst);  // still high: no edge
  drive.step(controlword::kDisableVoltageCommand, kCst);
  EXPECT_EQ(drive.state(), State::Fault);
  EXPECT_EQ(drive.error_code(), 0x7300);
  // Commands other than the reset do nothing in Fault.
  drive.step(controlword::kShutdownCommand, kCst);
  drive.step(controlword::kEnableOperationCommand, kCst);
  EXPECT_EQ(drive.state(), State::Fault);
  drive.step(controlword::kDisableVoltageCommand, kCst);
  drive.step(controlword::kFaultResetCommand, kCst);  // 15
  EXPECT_EQ(drive.state(), State::SwitchOnDisabled);
  EXPECT_EQ(drive.error_code(), 0);
}

TEST(DriveStateMachine, FaultResetTakesTheDriveTransitionCycles) {
  DriveBehaviour behaviour;
  behaviour.transition_cycles = 2;
  behaviour.fault_reaction_cycles = 0;
  DriveStateMachine drive(behaviour);
  bring_to(drive, State::SwitchOnDisabled);
  drive.raise_fault(0x5000);
  EXPECT_EQ(drive.state(), State::Fault);  // no reaction time
  drive.clear_fault_condition();
  drive.step(controlword::kFaultResetCommand, kCst);
  EXPECT_EQ(drive.state(), State::Fault);
  // Once taken, the edge completes whatever bit 7 does next.
  drive.step(controlword::kDisableVoltageCommand, kCst);
  EXPECT_EQ(drive.state(), State::Fault);
  drive.step(controlword::kDisableVoltageCommand, kCst);
  EXPECT_EQ(drive.state(), State::SwitchOnDisabled);
}

TEST(DriveStateMachine, QuickStopOptionCodesOneToFourRampThenSwitchOnDisabled) {
  for (const std::int16_t code : {1, 2, 3, 4}) {
    DriveBehaviour behaviour;
    behaviour.quick_stop_option_code = code;
    behaviour.quick_stop_cycles = 4;
    DriveStateMachine drive(behaviour);
    bring_to(drive, State::QuickStopActive);
    EXPECT_FALSE(drive.torque_applied());
    for (int k = 0; k < 4; ++k) {
      drive.step(controlword::kQuickStopCommand, kCst);
      EXPECT_EQ(drive.state(), State::QuickStopActive) << code << " " << k;
    }
    drive.step(controlword::kQuickStopCommand, kCst);  // 12, ramp done
    EXPECT_EQ(drive.state(), State::SwitchOnDisabled) << code;
  }
}

TEST(DriveStateMachine, QuickStopOptionCodeZeroDisablesAtOnce) {
  DriveBehaviour behaviour;
  behaviour.quick_stop_option_code = 0;
  behaviour.quick_stop_cycles = 50;
  DriveStateMachine drive(behaviour);
  bring_to(drive, State::QuickStopActive);
  drive.step(controlword::kQuickStopCommand, kCst);
  EXPECT_EQ(drive.state(), State::SwitchOnDisabled);
}

TEST(DriveStateMachine, QuickStopOptionCodesFiveToEightStayAndOfferTransitionSixteen) {
  for (const std::int16_t code : {5, 6, 7, 8}) {
    DriveBehaviour behaviour;
    behaviour.quick_stop_option_code = code;
    behaviour.quick_stop_cycles = 2;
    DriveStateMachine drive(behaviour);
    bring_to(drive, State::QuickStopActive);
    for (int k = 0; k < 20; ++k) {
      drive.step(controlword::kQuickStopCommand, kCst);
    }
    EXPECT_EQ(drive.state(), State::QuickStopActive) << code;
    drive.step(controlword::kEnableOperationCommand, kCst);
    EXPECT_EQ(drive.state(), State::OperationEnabled) << code;
  }
  // Codes 1-4 have no transition 16.
  DriveBehaviour behaviour;
  behaviour.quick_stop_option_code = 2;
  behaviour.quick_stop_cycles = 50;
  DriveStateMachine drive(behaviour);
  bring_to(drive, State::QuickStopActive);
  drive.step(controlword::kEnableOperationCommand, kCst);
  EXPECT_EQ(drive.state(), State::QuickStopActive);
}

TEST(DriveStateMachine, ASupportedModeIsDisplayedAfterTheModeChangeCycles) {
  DriveBehaviour behaviour;
  behaviour.mode_change_cycles = 3;
  DriveStateMachine drive(behaviour);
  for (int k = 0; k < 3; ++k) {
    drive.step(0, kCst);
    EXPECT_EQ(drive.mode_display(), 0) << k;
  }
  drive.step(0, kCst);
  EXPECT_EQ(drive.mode_display(), kCst);
  drive.step(0, 8);  // another supported mode: CSP
  for (int k = 0; k < 3; ++k) {
    drive.step(0, 8);
  }
  EXPECT_EQ(drive.mode_display(), 8);
}

TEST(DriveStateMachine, AModeTheDriveDoesNotSupportLeavesTheDisplayUnchanged) {
  DriveBehaviour behaviour;
  behaviour.supported_modes = (1U << 8) | (1U << 9);  // CSP and CSV only
  behaviour.mode_change_cycles = 0;
  DriveStateMachine drive(behaviour);
  drive.step(0, 8);
  EXPECT_EQ(drive.mode_display(), 8);
  for (int k = 0; k < 50; ++k) {
    drive.step(0, kCst);
  }
  EXPECT_EQ(drive.mode_display(), 8);
  drive.step(0, 0);
  drive.step(0, -3);
  EXPECT_EQ(drive.mode_display(), 8);
}

TEST(DriveStateMachine, SafeTorqueOffDropsToSwitchOnDisabledWithoutAFaultAndRefusesToSwitchOn) {
  for (const State from : {State::SwitchedOn, State::OperationEnabled, State::QuickStopActive}) {
    DriveBehaviour behaviour;
    behaviour.quick_stop_option_code = 6;
    DriveStateMachine drive(behaviour);
    bring_to(drive, from);
    drive.set_safe_torque_off(true);
    EXPECT_EQ(drive.state(), State::SwitchOnDisabled) << to_string(from);
    EXPECT_EQ(drive.error_code(), 0);
    EXPECT_FALSE(drive.torque_applied());
    // Shutdown still works (7 and 2 need no power stage); switch on does not.
    drive.step(controlword::kShutdownCommand, kCst);
    EXPECT_EQ(drive.state(), State::ReadyToSwitchOn);
    for (int k = 0; k < 20; ++k) {
      drive.step(controlword::kSwitchOnCommand, kCst);
    }
    EXPECT_EQ(drive.state(), State::ReadyToSwitchOn);
    drive.set_safe_torque_off(false);
    drive.step(controlword::kSwitchOnCommand, kCst);
    EXPECT_EQ(drive.state(), State::SwitchedOn);
  }
}

TEST(DriveStateMachine, SafeTorqueOffCancelsASwitchOnUnderWay) {
  DriveBehaviour behaviour;
  behaviour.transition_cycles = 3;
  DriveStateMachine drive(behaviour);
  bring_to(drive, State::ReadyToSwitchOn);
  drive.step(controlword::kSwitchOnCommand, kCst);
  drive.set_safe_torque_off(true);
  for (int k = 0; k < 10; ++k) {
    drive.step(controlword::kSwitchOnCommand, kCst);
  }
  EXPECT_EQ(drive.state(), State::ReadyToSwitchOn);
}

TEST(DriveStateMachine, StatuswordCarriesTheExtraBitsButNeverLetsThemChangeTheState) {
  DriveBehaviour behaviour;
  behaviour.extra_status_bits = 0xFFFF;  // also every state bit: those are masked out
  DriveStateMachine drive(behaviour);
  bring_to(drive, State::OperationEnabled);
  EXPECT_EQ(drive.statusword(), 0xFFB7);
  EXPECT_EQ(decode_state(drive.statusword()), State::OperationEnabled);
  DriveStateMachine plain;
  bring_to(plain, State::OperationEnabled);
  EXPECT_EQ(plain.statusword(), 0x0237);  // remote by default
}

TEST(DriveStateMachine, TorqueIsAppliedInOperationEnabledOnly) {
  DriveBehaviour behaviour;
  behaviour.quick_stop_option_code = 6;
  const State states[] = {State::SwitchOnDisabled, State::ReadyToSwitchOn, State::SwitchedOn,
                          State::OperationEnabled, State::QuickStopActive};
  for (const State state : states) {
    DriveStateMachine drive(behaviour);
    bring_to(drive, state);
    EXPECT_EQ(drive.torque_applied(), state == State::OperationEnabled) << to_string(state);
  }
}

}  // namespace
}  // namespace gearshift::cia402
