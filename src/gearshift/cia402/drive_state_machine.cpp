#include "gearshift/cia402/drive_state_machine.hpp"

#include <algorithm>

namespace gearshift::cia402 {

namespace {

// The state bits decode_state() looks at; DriveBehaviour::extra_status_bits
// never changes them.
constexpr std::uint16_t kStateMask = 0x006F;

DriveBehaviour sanitized(DriveBehaviour behaviour) noexcept {
  behaviour.transition_cycles = std::max(behaviour.transition_cycles, 0);
  behaviour.power_on_cycles = std::max(behaviour.power_on_cycles, 0);
  behaviour.fault_reaction_cycles = std::max(behaviour.fault_reaction_cycles, 0);
  behaviour.quick_stop_cycles = std::max(behaviour.quick_stop_cycles, 0);
  behaviour.mode_change_cycles = std::max(behaviour.mode_change_cycles, 0);
  return behaviour;
}

// 0x605A: 5-8 stay in Quick stop active after the ramp; 1-4 ramp, then
// Switch on disabled; 0 (and the manufacturer-specific negative codes,
// not modelled) disable the drive function at once.
bool stays_in_quick_stop(std::int16_t option_code) noexcept {
  return option_code >= 5 && option_code <= 8;
}
bool ramps(std::int16_t option_code) noexcept { return option_code >= 1 && option_code <= 8; }

}  // namespace

DriveStateMachine::DriveStateMachine(const DriveBehaviour& behaviour) noexcept
    : behaviour_(sanitized(behaviour)) {
  power_on();
}

void DriveStateMachine::power_on() noexcept {
  state_ = State::NotReadyToSwitchOn;
  pending_ = State::SwitchOnDisabled;  // transition 1, after the self test
  pending_cycles_ = behaviour_.power_on_cycles;
  mode_display_ = 0;
  requested_mode_ = 0;
  mode_cycles_ = -1;
  error_code_ = 0;
  fault_condition_ = false;
  last_reset_bit_ = false;
  quick_stop_left_ = 0;
}

bool DriveStateMachine::supports_mode(std::int8_t mode) const noexcept {
  return mode >= 1 && mode <= 15 && (behaviour_.supported_modes & (1U << mode)) != 0;
}

void DriveStateMachine::update_mode(std::int8_t mode) noexcept {
  if (mode != requested_mode_) {
    requested_mode_ = mode;
    // A mode the drive does not accept leaves the display as it was.
    mode_cycles_ =
        supports_mode(mode) && mode != mode_display_ ? behaviour_.mode_change_cycles : -1;
  }
  if (mode_cycles_ < 0) {
    return;
  }
  if (mode_cycles_ == 0) {
    mode_display_ = requested_mode_;
    mode_cycles_ = -1;
  } else {
    --mode_cycles_;
  }
}

State DriveStateMachine::commanded_target(Command command) const noexcept {
  const bool may_switch_on = !safe_torque_off_;
  switch (state_) {
    case State::SwitchOnDisabled:
      return command == Command::Shutdown ? State::ReadyToSwitchOn : state_;  // 2
    case State::ReadyToSwitchOn:
      switch (command) {
        case Command::SwitchOn:
        case Command::EnableOperation:  // "switch on + enable operation": 3, then 4
          return may_switch_on ? State::SwitchedOn : state_;
        case Command::DisableVoltage:
        case Command::QuickStop:
          return State::SwitchOnDisabled;  // 7
        default:
          return state_;
      }
    case State::SwitchedOn:
      switch (command) {
        case Command::EnableOperation:
          return may_switch_on ? State::OperationEnabled : state_;  // 4
        case Command::Shutdown:
          return State::ReadyToSwitchOn;  // 6
        case Command::DisableVoltage:
        case Command::QuickStop:
          return State::SwitchOnDisabled;  // 10
        default:
          return state_;
      }
    case State::OperationEnabled:
      switch (command) {
        case Command::SwitchOn:
          return State::SwitchedOn;  // 5 (disable operation)
        case Command::Shutdown:
          return State::ReadyToSwitchOn;  // 8
        case Command::DisableVoltage:
          return State::SwitchOnDisabled;  // 9
        case Command::QuickStop:
          return State::QuickStopActive;  // 11
        default:
          return state_;
      }
    case State::QuickStopActive:
      if (command == Command::DisableVoltage) {
        return State::SwitchOnDisabled;  // 12
      }
      if (command == Command::EnableOperation && may_switch_on &&
          stays_in_quick_stop(behaviour_.quick_stop_option_code)) {
        return State::OperationEnabled;  // 16
      }
      return state_;
    case State::NotReadyToSwitchOn:
    case State::FaultReactionActive:
    case State::Fault:
    case State::Unknown:
      break;
  }
  return state_;
}

void DriveStateMachine::enter(State state) noexcept {
  state_ = state;
  pending_ = state;
  pending_cycles_ = 0;
  if (state == State::QuickStopActive) {
    quick_stop_left_ = ramps(behaviour_.quick_stop_option_code) ? behaviour_.quick_stop_cycles : 0;
  }
  if (state == State::SwitchOnDisabled) {
    error_code_ = fault_condition_ ? error_code_ : 0;
  }
}

// A commanded transition: the statusword shows the new state after
// transition_cycles further cycles of the same command; a different command
// meanwhile starts over (or cancels it).
void DriveStateMachine::advance_toward(State target) noexcept {
  if (target == state_) {
    pending_ = state_;
    pending_cycles_ = 0;
    return;
  }
  if (target != pending_) {
    pending_ = target;
    pending_cycles_ = behaviour_.transition_cycles;
  }
  if (pending_cycles_ == 0) {
    enter(pending_);
  } else {
    --pending_cycles_;
  }
}

// An automatic transition (1, 14, and 15 once the edge was taken): it runs
// to its end whatever the controlword says.
void DriveStateMachine::advance_automatic() noexcept {
  if (pending_ == state_) {
    return;
  }
  if (pending_cycles_ == 0) {
    enter(pending_);
  } else {
    --pending_cycles_;
  }
}

void DriveStateMachine::step(std::uint16_t controlword, std::int8_t mode_of_operation) noexcept {
  update_mode(mode_of_operation);
  const bool reset_bit = (controlword & controlword::kFaultReset) != 0;
  const bool reset_edge = reset_bit && !last_reset_bit_;
  last_reset_bit_ = reset_bit;
  // Outside Fault a drive ignores bit 7 and reads the other bits.
  const Command command =
      decode_command(static_cast<std::uint16_t>(controlword & ~controlword::kFaultReset));

  switch (state_) {
    case State::NotReadyToSwitchOn:
    case State::FaultReactionActive:
      advance_automatic();
      return;
    case State::Fault:
      if (pending_ == State::SwitchOnDisabled) {
        advance_automatic();  // a reset under way
      } else if (reset_edge && !fault_condition_) {
        // 15. An edge while the cause stands is ignored, not remembered.
        pending_ = State::SwitchOnDisabled;
        pending_cycles_ = behaviour_.transition_cycles;
        advance_automatic();
      }
      return;
    case State::QuickStopActive: {
      const State target = commanded_target(command);
      if (target != state_) {
        advance_toward(target);
        return;
      }
      pending_ = state_;
      pending_cycles_ = 0;
      if (quick_stop_left_ > 0) {
        --quick_stop_left_;
      } else if (!stays_in_quick_stop(behaviour_.quick_stop_option_code)) {
        enter(State::SwitchOnDisabled);  // 12, the ramp done
      }
      return;
    }
    case State::SwitchOnDisabled:
    case State::ReadyToSwitchOn:
    case State::SwitchedOn:
    case State::OperationEnabled:
    case State::Unknown:
      advance_toward(commanded_target(command));
      return;
  }
}

void DriveStateMachine::raise_fault(std::uint16_t error_code) noexcept {
  error_code_ = error_code;
  fault_condition_ = true;
  if (state_ == State::Fault || state_ == State::FaultReactionActive) {
    if (state_ == State::Fault) {
      pending_ = State::Fault;  // a new fault stops a reset under way
      pending_cycles_ = 0;
    }
    return;
  }
  state_ = State::FaultReactionActive;  // 13
  pending_ = State::Fault;              // 14
  pending_cycles_ = behaviour_.fault_reaction_cycles;
  if (pending_cycles_ == 0) {
    enter(State::Fault);
  }
}

void DriveStateMachine::clear_fault_condition() noexcept { fault_condition_ = false; }

void DriveStateMachine::set_safe_torque_off(bool active) noexcept {
  safe_torque_off_ = active;
  if (!active) {
    return;
  }
  if (state_ == State::SwitchedOn || state_ == State::OperationEnabled ||
      state_ == State::QuickStopActive) {
    enter(State::SwitchOnDisabled);
  } else if (pending_ == State::SwitchedOn || pending_ == State::OperationEnabled) {
    pending_ = state_;
    pending_cycles_ = 0;
  }
}

std::uint16_t DriveStateMachine::statusword() const noexcept {
  return static_cast<std::uint16_t>(state_bits(state_) |
                                    (behaviour_.extra_status_bits & ~kStateMask));
}

}  // namespace gearshift::cia402
