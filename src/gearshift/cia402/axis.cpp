#include "gearshift/cia402/axis.hpp"

#include <algorithm>

namespace gearshift::cia402 {

namespace {

bool is_latched(AxisCondition condition) noexcept {
  return condition == AxisCondition::EnableTimedOut ||
         condition == AxisCondition::ModeNotConfirmed ||
         condition == AxisCondition::LeftOperationEnabled;
}

AxisSettings sanitized(AxisSettings settings) noexcept {
  settings.settle_cycles = std::max(settings.settle_cycles, 0);
  settings.enable_timeout_cycles = std::max(settings.enable_timeout_cycles, 1);
  settings.fault_reset_hold_cycles = std::max(settings.fault_reset_hold_cycles, 1);
  settings.fault_reset_timeout_cycles = std::max(settings.fault_reset_timeout_cycles, 1);
  settings.mode_confirm_timeout_cycles = std::max(settings.mode_confirm_timeout_cycles, 1);
  return settings;
}

}  // namespace

const char* to_string(AxisCondition condition) noexcept {
  switch (condition) {
    case AxisCondition::Disabled:
      return "disabled";
    case AxisCondition::Enabling:
      return "enabling";
    case AxisCondition::Enabled:
      return "enabled";
    case AxisCondition::Disabling:
      return "disabling";
    case AxisCondition::QuickStopping:
      return "quick_stopping";
    case AxisCondition::FaultResetting:
      return "fault_resetting";
    case AxisCondition::Fault:
      return "fault";
    case AxisCondition::EnableTimedOut:
      return "enable_timed_out";
    case AxisCondition::ModeNotConfirmed:
      return "mode_not_confirmed";
    case AxisCondition::LeftOperationEnabled:
      return "left_operation_enabled";
  }
  return "unknown";
}

Axis::Axis(const AxisSettings& settings) noexcept : settings_(sanitized(settings)) {}

void Axis::request_enable() noexcept { request_ = Request::Enable; }
void Axis::request_disable() noexcept { request_ = Request::Disable; }
void Axis::request_quick_stop() noexcept { request_ = Request::QuickStop; }
void Axis::request_fault_reset() noexcept { reset_pending_ = true; }

void Axis::take_request() noexcept {
  switch (request_) {
    case Request::None:
      return;
    case Request::Enable:
      if (!want_enabled_ || is_latched(condition_)) {
        // A new attempt: its own timeouts, from here.
        want_enabled_ = true;
        enable_cycles_ = 0;
        mode_wait_cycles_ = 0;
        enabled_streak_ = 0;
        if (is_latched(condition_)) {
          condition_ = AxisCondition::Disabled;
        }
      }
      want_quick_stop_ = false;
      disabling_ = false;
      break;
    case Request::Disable:
      want_enabled_ = false;
      want_quick_stop_ = false;
      disabling_ = true;
      break;
    case Request::QuickStop:
      want_enabled_ = false;
      want_quick_stop_ = true;
      disabling_ = false;
      break;
  }
  request_ = Request::None;
}

std::uint16_t Axis::step(std::uint16_t statusword, std::int8_t mode_display) noexcept {
  statusword_ = statusword;
  state_ = decode_state(statusword);
  take_request();
  const bool mode_confirmed = mode_display == settings_.mode;

  if (state_ == State::Fault || state_ == State::FaultReactionActive) {
    controlword_ = fault_controlword();
    return controlword_;
  }
  // The drive is out of Fault: a reset request now would reset a future
  // fault, so it is dropped.
  reset_pending_ = false;
  if (condition_ == AxisCondition::FaultResetting && reset_hold_left_ > 0) {
    // The drive acted on the edge; the pulse still runs its full length
    // (with no other command bit) so that its length never depends on the
    // drive's reaction time.
    --reset_hold_left_;
    controlword_ = controlword::kFaultResetCommand;
    return controlword_;
  }
  if (condition_ == AxisCondition::FaultResetting || condition_ == AxisCondition::Fault) {
    condition_ = AxisCondition::Disabled;
  }

  if (is_latched(condition_)) {
    enabled_streak_ = 0;
    controlword_ = controlword::kDisableVoltageCommand;
    return controlword_;
  }

  if (condition_ == AxisCondition::Enabled && want_enabled_ &&
      (state_ != State::OperationEnabled || !mode_confirmed)) {
    // Nobody asked: STO, a drive-side stop or a mode change. No torque,
    // the power stage off, and no new attempt until request_enable().
    condition_ = state_ == State::OperationEnabled ? AxisCondition::ModeNotConfirmed
                                                   : AxisCondition::LeftOperationEnabled;
    want_enabled_ = false;
    enabled_streak_ = 0;
    controlword_ = controlword::kDisableVoltageCommand;
    return controlword_;
  }

  if (want_quick_stop_) {
    enabled_streak_ = 0;
    if (state_ == State::SwitchOnDisabled || state_ == State::NotReadyToSwitchOn) {
      // Stopped (option codes 0-4 end here; 7 and 10 lead here directly).
      want_quick_stop_ = false;
      condition_ = AxisCondition::Disabled;
      controlword_ = controlword::kDisableVoltageCommand;
    } else {
      condition_ = AxisCondition::QuickStopping;
      controlword_ = controlword::kQuickStopCommand;
    }
    return controlword_;
  }

  if (want_enabled_) {
    controlword_ = enabling_controlword(mode_confirmed);
    return controlword_;
  }

  enabled_streak_ = 0;
  if (disabling_ && state_ != State::SwitchOnDisabled) {
    condition_ = AxisCondition::Disabling;
  } else {
    disabling_ = false;
    condition_ = AxisCondition::Disabled;
  }
  controlword_ = controlword::kDisableVoltageCommand;
  return controlword_;
}

std::uint16_t Axis::fault_controlword() noexcept {
  enabled_streak_ = 0;
  if (condition_ != AxisCondition::Fault && condition_ != AxisCondition::FaultResetting) {
    // First sight of the fault: it ends whatever was asked.
    want_enabled_ = false;
    want_quick_stop_ = false;
    disabling_ = false;
    condition_ = AxisCondition::Fault;
  }
  if (condition_ == AxisCondition::Fault && reset_pending_ && state_ == State::Fault) {
    reset_pending_ = false;
    condition_ = AxisCondition::FaultResetting;
    reset_hold_left_ = settings_.fault_reset_hold_cycles;
    reset_wait_left_ = settings_.fault_reset_timeout_cycles;
  } else if (condition_ == AxisCondition::FaultResetting) {
    reset_pending_ = false;  // one attempt at a time
  }
  if (condition_ != AxisCondition::FaultResetting) {
    return controlword::kDisableVoltageCommand;
  }
  if (reset_wait_left_ > 0) {
    --reset_wait_left_;
  }
  if (reset_hold_left_ > 0) {
    --reset_hold_left_;
    return controlword::kFaultResetCommand;
  }
  if (reset_wait_left_ == 0) {
    condition_ = AxisCondition::Fault;  // the cause stands: until the next request
  }
  return controlword::kDisableVoltageCommand;
}

std::uint16_t Axis::enabling_controlword(bool mode_confirmed) noexcept {
  if (condition_ != AxisCondition::Enabled) {
    condition_ = AxisCondition::Enabling;
    if (++enable_cycles_ > settings_.enable_timeout_cycles) {
      condition_ = AxisCondition::EnableTimedOut;
      want_enabled_ = false;
      enabled_streak_ = 0;
      return controlword::kDisableVoltageCommand;
    }
  }
  const bool ready_for_enable = state_ == State::SwitchedOn || state_ == State::OperationEnabled;
  if (ready_for_enable && !mode_confirmed) {
    enabled_streak_ = 0;
    if (++mode_wait_cycles_ > settings_.mode_confirm_timeout_cycles) {
      condition_ = AxisCondition::ModeNotConfirmed;
      want_enabled_ = false;
      return controlword::kDisableVoltageCommand;
    }
    // Operation enabled in another mode (found so at the request): back to
    // Switched on (disable operation) until the mode is displayed.
    return controlword::kSwitchOnCommand;
  }
  switch (state_) {
    case State::SwitchOnDisabled:
      enabled_streak_ = 0;
      return controlword::kShutdownCommand;
    case State::ReadyToSwitchOn:
      enabled_streak_ = 0;
      return controlword::kSwitchOnCommand;
    case State::SwitchedOn:
      enabled_streak_ = 0;
      return controlword::kEnableOperationCommand;
    case State::OperationEnabled:
      enabled_streak_ = std::min(enabled_streak_ + 1, settings_.settle_cycles);
      if (enabled_streak_ >= settings_.settle_cycles) {
        condition_ = AxisCondition::Enabled;
      }
      return controlword::kEnableOperationCommand;
    case State::QuickStopActive:
      // Back through Switch on disabled rather than transition 16, which
      // only some quick-stop option codes offer.
    case State::NotReadyToSwitchOn:
    case State::Fault:
    case State::FaultReactionActive:
    case State::Unknown:
      break;
  }
  enabled_streak_ = 0;
  return controlword::kDisableVoltageCommand;
}

}  // namespace gearshift::cia402
