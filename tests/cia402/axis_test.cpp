// The master's CiA 402 sequencer against the drive-side state machine (and,
// where a drive model cannot produce the input, against statuswords fed by
// hand): one confirmed transition per cycle, zero torque until Operation
// enabled is settled with the mode displayed, faults reset only on request
// with the edge held, STO, quick stop, timeouts and disable.
#include "gearshift/cia402/axis.hpp"

#include <algorithm>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include "gearshift/cia402/drive_state_machine.hpp"

namespace gearshift::cia402 {
namespace {

constexpr std::int8_t kTorqueMode = 10;

// One axis wired to one simulated drive. Each cycle the axis reads the
// drive's last statusword and mode display and its controlword reaches the
// drive, which steps (the order of one frame on the bus). The mode of
// operation written is 10, as the device writes it.
struct Wire {
  explicit Wire(const DriveBehaviour& behaviour = {}, const AxisSettings& settings = {})
      : drive(behaviour), axis(settings) {}

  void cycle() {
    const std::uint16_t controlword = axis.step(drive.statusword(), drive.mode_display());
    seen.push_back(axis.state());
    controlwords.push_back(controlword);
    conditions.push_back(axis.condition());
    torque.push_back(axis.torque_allowed());
    drive.step(controlword, kTorqueMode);
  }
  void run(int cycles) {
    for (int k = 0; k < cycles; ++k) {
      cycle();
    }
  }
  // Cycles until the axis reports `condition` (at most `limit`); false if
  // it never does.
  bool run_until(AxisCondition condition, int limit = 2000) {
    for (int k = 0; k < limit; ++k) {
      cycle();
      if (axis.condition() == condition) {
        return true;
      }
    }
    return false;
  }
  // Asks to enable and runs until torque is allowed.
  bool enable() {
    axis.request_enable();
    return run_until(AxisCondition::Enabled);
  }
  void clear_history() {
    seen.clear();
    controlwords.clear();
    conditions.clear();
    torque.clear();
  }
  bool ever_sent_enable_operation() const {
    for (const std::uint16_t word : controlwords) {
      if (decode_command(word) == Command::EnableOperation) {
        return true;
      }
    }
    return false;
  }
  int cycles_in(AxisCondition condition) const {
    return static_cast<int>(std::count(conditions.begin(), conditions.end(), condition));
  }
  int cycles_seen(State state) const {
    return static_cast<int>(std::count(seen.begin(), seen.end(), state));
  }
  bool ever(AxisCondition condition) const { return cycles_in(condition) > 0; }
  bool ever_torque() const {
    for (const bool allowed : torque) {
      if (allowed) {
        return true;
      }
    }
    return false;
  }

  DriveStateMachine drive;
  Axis axis;
  std::vector<State> seen;
  std::vector<std::uint16_t> controlwords;
  std::vector<AxisCondition> conditions;
  std::vector<bool> torque;
};

template <typename T>
std::vector<T> without_repeats(const std::vector<T>& values) {
  std::vector<T> runs;
  for (const T& value : values) {
    if (runs.empty() || runs.back() != value) {
      runs.push_back(value);
    }
  }
  return runs;
}

// The bits of 0x6041 a drive may set besides the state: manufacturer bits
// 8, 14, 15, warning, remote, target reached, internal limit, the
// mode-specific 12 and 13.
constexpr std::uint16_t kEveryNonStateBit = 0xFF80;

class AxisEnabling : public ::testing::TestWithParam<int> {};

TEST_P(AxisEnabling, WalksFromPowerOnThroughEachStateInOrderOneConfirmedTransitionAtATime) {
  const int delay = GetParam();
  DriveBehaviour behaviour;
  behaviour.transition_cycles = delay;
  Wire wire(behaviour);
  ASSERT_TRUE(wire.enable());

  // Never a state skipped, never a step back.
  const std::vector<State> expected_states = {State::NotReadyToSwitchOn, State::SwitchOnDisabled,
                                              State::ReadyToSwitchOn, State::SwitchedOn,
                                              State::OperationEnabled};
  EXPECT_EQ(without_repeats(wire.seen), expected_states);
  const std::vector<std::uint16_t> expected_commands = {0x0000, 0x0006, 0x0007, 0x000F};
  EXPECT_EQ(without_repeats(wire.controlwords), expected_commands);
  // Each command is the one for the state just seen, and is held until the
  // statusword confirms it: one cycle more than the drive takes.
  for (std::size_t k = 0; k < wire.seen.size(); ++k) {
    switch (wire.seen[k]) {
      case State::NotReadyToSwitchOn:
        EXPECT_EQ(wire.controlwords[k], 0x0000) << k;
        break;
      case State::SwitchOnDisabled:
        EXPECT_EQ(wire.controlwords[k], 0x0006) << k;
        break;
      case State::ReadyToSwitchOn:
        EXPECT_EQ(wire.controlwords[k], 0x0007) << k;
        break;
      default:
        EXPECT_EQ(wire.controlwords[k], 0x000F) << k;
    }
  }
  int held_shutdown = 0;
  int held_switch_on = 0;
  for (const std::uint16_t word : wire.controlwords) {
    held_shutdown += word == 0x0006 ? 1 : 0;
    held_switch_on += word == 0x0007 ? 1 : 0;
  }
  EXPECT_EQ(held_shutdown, delay + 1);
  EXPECT_EQ(held_switch_on, delay + 1);
  // No torque before the last cycle (the second in Operation enabled).
  for (std::size_t k = 0; k + 1 < wire.torque.size(); ++k) {
    EXPECT_FALSE(wire.torque[k]) << k;
  }
  EXPECT_EQ(wire.seen[wire.seen.size() - 2], State::OperationEnabled);
  EXPECT_NE(wire.seen[wire.seen.size() - 3], State::OperationEnabled);
  // And it stays enabled.
  wire.run(100);
  EXPECT_EQ(wire.axis.condition(), AxisCondition::Enabled);
  EXPECT_EQ(wire.drive.state(), State::OperationEnabled);
}

TEST_P(AxisEnabling, ManufacturerAndStatusBitsInTheStatuswordChangeNothing) {
  DriveBehaviour behaviour;
  behaviour.transition_cycles = GetParam();
  Wire plain(behaviour);
  behaviour.extra_status_bits = kEveryNonStateBit;
  Wire marked(behaviour);
  plain.axis.request_enable();
  marked.axis.request_enable();
  plain.run(60);
  marked.run(60);
  EXPECT_EQ(marked.controlwords, plain.controlwords);
  EXPECT_EQ(marked.seen, plain.seen);
  EXPECT_EQ(marked.axis.condition(), AxisCondition::Enabled);
  EXPECT_EQ(marked.axis.last_statusword() & kEveryNonStateBit, kEveryNonStateBit);
}

INSTANTIATE_TEST_SUITE_P(TransitionCycles, AxisEnabling, ::testing::Values(0, 1, 5));

TEST(Axis, SendsDisableVoltageAndStaysDisabledUntilAskedToEnable) {
  Wire wire;
  wire.run(200);
  EXPECT_EQ(without_repeats(wire.controlwords), std::vector<std::uint16_t>{0x0000});
  EXPECT_EQ(wire.drive.state(), State::SwitchOnDisabled);
  EXPECT_EQ(wire.axis.condition(), AxisCondition::Disabled);
  EXPECT_FALSE(wire.ever_torque());
}

TEST(Axis, TorqueIsAllowedOnlyAfterOperationEnabledWasSeenForTheSettleCycles) {
  for (const int settle : {0, 1, 2, 5}) {
    AxisSettings settings;
    settings.settle_cycles = settle;
    Wire wire({}, settings);
    ASSERT_TRUE(wire.enable()) << settle;
    EXPECT_EQ(wire.cycles_seen(State::OperationEnabled), std::max(settle, 1)) << settle;
  }
}

TEST(Axis, ADriveThatRefusesModeTenNeverGetsEnableOperationAndReportsModeNotConfirmed) {
  DriveBehaviour behaviour;
  behaviour.supported_modes = (1U << 8) | (1U << 9);  // CSP and CSV, no CST
  AxisSettings settings;
  settings.mode_confirm_timeout_cycles = 50;
  Wire wire(behaviour, settings);
  wire.axis.request_enable();
  wire.run(3000);
  EXPECT_EQ(wire.axis.condition(), AxisCondition::ModeNotConfirmed);
  EXPECT_FALSE(wire.ever_torque());
  EXPECT_FALSE(wire.ever_sent_enable_operation());
  EXPECT_FALSE(wire.ever(AxisCondition::EnableTimedOut));
  EXPECT_NE(wire.drive.state(), State::OperationEnabled);
  // Reported once the drive was ready for enable operation and the bounded
  // wait was over, then the power stage is switched off.
  std::size_t first = 0;
  while (wire.conditions[first] != AxisCondition::ModeNotConfirmed) {
    ++first;
  }
  EXPECT_EQ(wire.seen[first], State::SwitchedOn);
  int waited_in_switched_on = 0;
  for (std::size_t k = 0; k < first; ++k) {
    waited_in_switched_on += wire.seen[k] == State::SwitchedOn ? 1 : 0;
  }
  EXPECT_EQ(waited_in_switched_on, 50);
  EXPECT_EQ(wire.drive.state(), State::SwitchOnDisabled);
  EXPECT_EQ(wire.axis.last_controlword(), controlword::kDisableVoltageCommand);
}

TEST(Axis, ALateModeDisplayHoldsTheAxisInSwitchedOnUntilItShowsTen) {
  DriveBehaviour behaviour;
  behaviour.mode_change_cycles = 40;
  Wire wire(behaviour);
  ASSERT_TRUE(wire.enable());
  // Enable operation went out only once the display showed 10.
  bool displayed = false;
  Wire replay(behaviour);
  replay.axis.request_enable();
  for (std::size_t k = 0; k < wire.controlwords.size(); ++k) {
    displayed = displayed || replay.drive.mode_display() == kTorqueMode;
    replay.cycle();
    if (decode_command(replay.controlwords.back()) == Command::EnableOperation) {
      EXPECT_TRUE(displayed) << k;
    }
  }
  EXPECT_GT(wire.cycles_seen(State::SwitchedOn), 30);
}

TEST(Axis, AModeDisplayThatChangesWhileEnabledStopsTorqueAtOnce) {
  Axis axis;
  axis.request_enable();
  for (int k = 0; k < 3; ++k) {
    axis.step(0x0237, kTorqueMode);
  }
  ASSERT_TRUE(axis.torque_allowed());
  const std::uint16_t controlword = axis.step(0x0237, 8);
  EXPECT_FALSE(axis.torque_allowed());
  EXPECT_EQ(axis.condition(), AxisCondition::ModeNotConfirmed);
  EXPECT_EQ(controlword, controlword::kDisableVoltageCommand);
}

TEST(Axis, AFaultWhileEnabledStopsTorqueAtOnceAndIsNeverResetWithoutARequest) {
  Wire wire;
  ASSERT_TRUE(wire.enable());
  wire.drive.raise_fault(0x3210);
  wire.clear_history();
  wire.cycle();
  EXPECT_FALSE(wire.axis.torque_allowed());
  EXPECT_EQ(wire.axis.condition(), AxisCondition::Fault);
  EXPECT_EQ(wire.controlwords.back(), controlword::kDisableVoltageCommand);
  wire.drive.clear_fault_condition();  // the cause is gone: still no reset
  wire.run(2000);
  EXPECT_EQ(wire.drive.state(), State::Fault);
  EXPECT_EQ(wire.axis.condition(), AxisCondition::Fault);
  for (const std::uint16_t word : wire.controlwords) {
    ASSERT_EQ(word & controlword::kFaultReset, 0);
  }
  EXPECT_FALSE(wire.ever_torque());
}

// The controlwords' bit 7: the number of rising edges and the cycles of
// each high run.
struct ResetPulses {
  int rising_edges = 0;
  std::vector<int> high_runs;
};
ResetPulses reset_pulses(const std::vector<std::uint16_t>& controlwords) {
  ResetPulses pulses;
  bool high = false;
  for (const std::uint16_t word : controlwords) {
    const bool bit = (word & controlword::kFaultReset) != 0;
    if (bit && !high) {
      ++pulses.rising_edges;
      pulses.high_runs.push_back(0);
    }
    if (bit) {
      ++pulses.high_runs.back();
      // The reset carries no other command.
      EXPECT_EQ(word, controlword::kFaultResetCommand);
    }
    high = bit;
  }
  return pulses;
}

TEST(Axis, AResetRequestGivesOneRisingEdgeHeldForTheHoldCyclesThenCleared) {
  AxisSettings settings;
  settings.fault_reset_hold_cycles = 4;
  Wire wire({}, settings);
  ASSERT_TRUE(wire.enable());
  wire.drive.raise_fault(0x2310);
  wire.run(10);
  wire.drive.clear_fault_condition();
  wire.clear_history();
  wire.axis.request_fault_reset();
  wire.run(100);
  const ResetPulses pulses = reset_pulses(wire.controlwords);
  EXPECT_EQ(pulses.rising_edges, 1);
  EXPECT_EQ(pulses.high_runs, std::vector<int>{4});
  EXPECT_EQ(wire.controlwords.front(), controlword::kFaultResetCommand);
  EXPECT_EQ(wire.conditions.front(), AxisCondition::FaultResetting);
  EXPECT_EQ(wire.drive.state(), State::SwitchOnDisabled);
  // The fault ended the enable request: no enabling after the reset.
  EXPECT_EQ(wire.axis.condition(), AxisCondition::Disabled);
  EXPECT_FALSE(wire.ever_torque());
  EXPECT_FALSE(wire.ever_sent_enable_operation());
}

TEST(Axis, AResetWhileTheCauseStandsFailsAndTheAxisStaysInFault) {
  AxisSettings settings;
  settings.fault_reset_hold_cycles = 3;
  settings.fault_reset_timeout_cycles = 20;
  Wire wire({}, settings);
  ASSERT_TRUE(wire.enable());
  wire.drive.raise_fault(0x4310);
  wire.run(10);
  wire.clear_history();
  wire.axis.request_fault_reset();
  wire.axis.request_enable();
  wire.run(200);
  const ResetPulses pulses = reset_pulses(wire.controlwords);
  EXPECT_EQ(pulses.rising_edges, 1);
  EXPECT_EQ(pulses.high_runs, std::vector<int>{3});
  EXPECT_EQ(wire.drive.state(), State::Fault);
  EXPECT_EQ(wire.axis.condition(), AxisCondition::Fault);
  // FaultResetting for the timeout, then Fault again.
  EXPECT_EQ(wire.cycles_in(AxisCondition::FaultResetting), 19);
  EXPECT_FALSE(wire.ever_torque());
  // The cause gone later does not reset it by itself; a new request does.
  wire.drive.clear_fault_condition();
  wire.run(100);
  EXPECT_EQ(wire.drive.state(), State::Fault);
  wire.axis.request_fault_reset();
  EXPECT_TRUE(wire.run_until(AxisCondition::Enabled));  // the enable request still stands
}

TEST(Axis, AResetWithAnEnableRequestAsTheControlLoopGivesThemEnablesAfterTheReset) {
  Wire wire;
  ASSERT_TRUE(wire.enable());
  wire.drive.raise_fault(0x8100);
  wire.run(10);
  wire.drive.clear_fault_condition();
  wire.clear_history();
  wire.axis.request_fault_reset();
  ASSERT_TRUE(wire.enable());
  const std::vector<State> expected = {State::Fault, State::SwitchOnDisabled,
                                       State::ReadyToSwitchOn, State::SwitchedOn,
                                       State::OperationEnabled};
  EXPECT_EQ(without_repeats(wire.seen), expected);
}

TEST(Axis, AResetRequestOutsideFaultIsDroppedAndNeverResetsALaterFault) {
  Wire wire;
  ASSERT_TRUE(wire.enable());
  wire.axis.request_fault_reset();
  wire.run(5);
  wire.drive.raise_fault(0x5000);
  wire.drive.clear_fault_condition();
  wire.run(500);
  EXPECT_EQ(wire.drive.state(), State::Fault);
  for (const std::uint16_t word : wire.controlwords) {
    ASSERT_EQ(word & controlword::kFaultReset, 0);
  }
}

TEST(Axis, AResetRequestDuringTheFaultReactionActsOnceTheDriveIsInFault) {
  DriveBehaviour behaviour;
  behaviour.fault_reaction_cycles = 10;
  Wire wire(behaviour);
  ASSERT_TRUE(wire.enable());
  wire.drive.raise_fault(0x5000);
  wire.drive.clear_fault_condition();
  wire.cycle();
  wire.axis.request_fault_reset();
  wire.clear_history();
  wire.run(60);
  EXPECT_EQ(reset_pulses(wire.controlwords).rising_edges, 1);
  EXPECT_EQ(wire.drive.state(), State::SwitchOnDisabled);
}

TEST(Axis, SafeTorqueOffWhileEnabledIsLeftOperationEnabledAndTheAxisDoesNotReEnableByItself) {
  Wire wire;
  ASSERT_TRUE(wire.enable());
  wire.drive.set_safe_torque_off(true);
  wire.clear_history();
  wire.cycle();
  EXPECT_FALSE(wire.axis.torque_allowed());
  EXPECT_EQ(wire.axis.condition(), AxisCondition::LeftOperationEnabled);
  EXPECT_EQ(wire.controlwords.back(), controlword::kDisableVoltageCommand);
  wire.drive.set_safe_torque_off(false);
  wire.run(1000);
  EXPECT_EQ(wire.axis.condition(), AxisCondition::LeftOperationEnabled);
  EXPECT_EQ(without_repeats(wire.controlwords), std::vector<std::uint16_t>{0x0000});
  EXPECT_EQ(wire.drive.state(), State::SwitchOnDisabled);
  EXPECT_FALSE(wire.ever_torque());
  // A disable request leaves the report standing; only a new enable
  // request starts over.
  wire.axis.request_disable();
  wire.run(10);
  EXPECT_EQ(wire.axis.condition(), AxisCondition::LeftOperationEnabled);
  wire.axis.request_enable();
  EXPECT_TRUE(wire.run_until(AxisCondition::Enabled));
}

TEST(Axis, ADriveSideQuickStopWhileEnabledIsLeftOperationEnabled) {
  Axis axis;
  axis.request_enable();
  for (int k = 0; k < 3; ++k) {
    axis.step(0x0237, kTorqueMode);
  }
  ASSERT_TRUE(axis.torque_allowed());
  axis.step(0x0217, kTorqueMode);  // Quick stop active, not asked for
  EXPECT_EQ(axis.condition(), AxisCondition::LeftOperationEnabled);
  EXPECT_EQ(axis.last_controlword(), controlword::kDisableVoltageCommand);
}

TEST(Axis, EnablingAgainWhileSafeTorqueOffStaysActiveTimesOut) {
  AxisSettings settings;
  settings.enable_timeout_cycles = 100;
  Wire wire({}, settings);
  ASSERT_TRUE(wire.enable());
  wire.drive.set_safe_torque_off(true);
  wire.run(5);
  wire.axis.request_enable();
  wire.clear_history();
  wire.run(300);
  EXPECT_EQ(wire.axis.condition(), AxisCondition::EnableTimedOut);
  EXPECT_FALSE(wire.ever_torque());
  EXPECT_EQ(wire.cycles_in(AxisCondition::Enabling), 100);
  EXPECT_EQ(wire.drive.state(), State::SwitchOnDisabled);
}

TEST(Axis, ADriveThatNeverLeavesNotReadyToSwitchOnTimesOutAndIsNotRetried) {
  DriveBehaviour behaviour;
  behaviour.power_on_cycles = 1'000'000;
  AxisSettings settings;
  settings.enable_timeout_cycles = 50;
  Wire wire(behaviour, settings);
  wire.axis.request_enable();
  wire.run(51);
  EXPECT_EQ(wire.conditions[49], AxisCondition::Enabling);
  EXPECT_EQ(wire.conditions[50], AxisCondition::EnableTimedOut);
  wire.run(500);
  EXPECT_EQ(wire.axis.condition(), AxisCondition::EnableTimedOut);
  EXPECT_EQ(without_repeats(wire.controlwords), std::vector<std::uint16_t>{0x0000});
}

TEST(Axis, QuickStopWhileEnabledStopsTorqueAtOnceAndEndsInSwitchOnDisabled) {
  DriveBehaviour behaviour;
  behaviour.quick_stop_option_code = 2;
  behaviour.quick_stop_cycles = 8;
  Wire wire(behaviour);
  ASSERT_TRUE(wire.enable());
  wire.axis.request_quick_stop();
  wire.clear_history();
  wire.cycle();
  EXPECT_FALSE(wire.axis.torque_allowed());
  EXPECT_EQ(wire.axis.condition(), AxisCondition::QuickStopping);
  EXPECT_EQ(wire.controlwords.back(), controlword::kQuickStopCommand);
  ASSERT_TRUE(wire.run_until(AxisCondition::Disabled, 100));
  const std::vector<State> expected = {State::OperationEnabled, State::QuickStopActive,
                                       State::SwitchOnDisabled};
  EXPECT_EQ(without_repeats(wire.seen), expected);
  wire.run(100);
  EXPECT_EQ(wire.drive.state(), State::SwitchOnDisabled);
  EXPECT_FALSE(wire.ever_torque());
}

TEST(Axis, AQuickStopThatStaysActiveEndsOnlyOnDisableOrAnEnableThroughSwitchOnDisabled) {
  DriveBehaviour behaviour;
  behaviour.quick_stop_option_code = 6;
  behaviour.quick_stop_cycles = 2;
  Wire wire(behaviour);
  ASSERT_TRUE(wire.enable());
  wire.axis.request_quick_stop();
  wire.run(100);
  EXPECT_EQ(wire.drive.state(), State::QuickStopActive);
  EXPECT_EQ(wire.axis.condition(), AxisCondition::QuickStopping);
  wire.clear_history();
  ASSERT_TRUE(wire.enable());
  // Not transition 16: back through Switch on disabled.
  const std::vector<State> expected = {State::QuickStopActive, State::SwitchOnDisabled,
                                       State::ReadyToSwitchOn, State::SwitchedOn,
                                       State::OperationEnabled};
  EXPECT_EQ(without_repeats(wire.seen), expected);
  wire.axis.request_quick_stop();
  wire.run(10);
  wire.axis.request_disable();
  EXPECT_TRUE(wire.run_until(AxisCondition::Disabled, 10));
  EXPECT_EQ(wire.drive.state(), State::SwitchOnDisabled);
}

TEST(Axis, DisableWhileEnabledStopsTorqueAtOnceAndReachesSwitchOnDisabled) {
  DriveBehaviour behaviour;
  behaviour.transition_cycles = 5;
  Wire wire(behaviour);
  ASSERT_TRUE(wire.enable());
  wire.axis.request_disable();
  wire.clear_history();
  wire.run(20);
  EXPECT_FALSE(wire.ever_torque());
  EXPECT_EQ(without_repeats(wire.controlwords), std::vector<std::uint16_t>{0x0000});
  const std::vector<AxisCondition> expected = {AxisCondition::Disabling, AxisCondition::Disabled};
  EXPECT_EQ(without_repeats(wire.conditions), expected);
  EXPECT_EQ(wire.cycles_in(AxisCondition::Disabling),
            6);  // the drive's 5 cycles and the one that confirms it
  EXPECT_EQ(wire.drive.state(), State::SwitchOnDisabled);
}

TEST(Axis, ARepeatedEnableRequestWhileEnabledKeepsTheTorque) {
  Wire wire;
  ASSERT_TRUE(wire.enable());
  wire.clear_history();
  for (int k = 0; k < 20; ++k) {
    wire.axis.request_enable();
    wire.cycle();
  }
  for (const bool allowed : wire.torque) {
    EXPECT_TRUE(allowed);
  }
}

TEST(Axis, AnUnknownStatuswordWhileEnabledCountsAsLeavingOperationEnabled) {
  Axis axis;
  axis.request_enable();
  for (int k = 0; k < 3; ++k) {
    axis.step(0x0237, kTorqueMode);
  }
  ASSERT_TRUE(axis.torque_allowed());
  axis.step(0x0001, kTorqueMode);
  EXPECT_EQ(axis.state(), State::Unknown);
  EXPECT_EQ(axis.condition(), AxisCondition::LeftOperationEnabled);
}

TEST(Axis, ConditionNamesAreDistinct) {
  const AxisCondition all[] = {AxisCondition::Disabled,
                               AxisCondition::Enabling,
                               AxisCondition::Enabled,
                               AxisCondition::Disabling,
                               AxisCondition::QuickStopping,
                               AxisCondition::FaultResetting,
                               AxisCondition::Fault,
                               AxisCondition::EnableTimedOut,
                               AxisCondition::ModeNotConfirmed,
                               AxisCondition::LeftOperationEnabled};
  for (const AxisCondition a : all) {
    for (const AxisCondition b : all) {
      if (a != b) {
        EXPECT_STRNE(to_string(a), to_string(b));
      }
    }
  }
  EXPECT_STREQ(to_string(AxisCondition::LeftOperationEnabled), "left_operation_enabled");
}

}  // namespace
}  // namespace gearshift::cia402
