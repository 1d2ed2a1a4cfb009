// The master's side of one CiA 402 axis: each cycle it reads the drive's
// statusword and mode display and writes the next controlword, one
// confirmed transition at a time (the next command only once the statusword
// shows the state the previous one asked for), as ros2_canopen's
// nextStateForEnabling and KickCAT's DS402 state machine sequence it:
//   Fault --(reset edge, only on request)--> Switch on disabled
//   Switch on disabled --shutdown--> Ready to switch on --switch on-->
//   Switched on --enable operation--> Operation enabled.
// Target torque is allowed only in Operation enabled, seen for
// `settle_cycles` cycles in a row with the mode display confirming the
// configured mode (10, cyclic synchronous torque); everywhere else the
// caller writes zero. A fault is never reset by itself: only
// request_fault_reset() produces the rising edge of bit 7, held for
// `fault_reset_hold_cycles` and then cleared (a drive's slow loop can miss a
// one-cycle pulse, yarp-devices#215). Real-time safe: noexcept, no
// allocation, bounded.
#pragma once

#include <cstdint>

#include "gearshift/cia402/controlword.hpp"
#include "gearshift/cia402/statusword.hpp"

namespace gearshift::cia402 {

struct AxisSettings {
  // The mode of operation the drive must display (0x6061) before it is
  // enabled: 10, cyclic synchronous torque.
  std::int8_t mode{10};
  // Cycles Operation enabled must be seen in a row before torque is allowed.
  int settle_cycles{2};
  // Enabling (from the request to torque allowed) may take this many
  // cycles; then the axis reports EnableTimeout and asks for disable voltage.
  int enable_timeout_cycles{1000};
  // The fault reset bit is held high this many cycles, then cleared.
  int fault_reset_hold_cycles{4};
  // After the reset edge the drive must leave Fault within this many cycles,
  // else the fault stands (condition Fault again) until the next request.
  int fault_reset_timeout_cycles{400};
  // Cycles the drive may sit in Switched on (ready for enable operation)
  // without displaying `mode`; then the axis reports ModeNotConfirmed and
  // asks for disable voltage. Shorter than enable_timeout_cycles, so that a
  // refused mode is reported as such.
  int mode_confirm_timeout_cycles{200};
};

// What the axis is doing, for the device above it.
enum class AxisCondition : std::uint8_t {
  Disabled,              // not asked to enable (any state but Fault)
  Enabling,              // walking toward Operation enabled
  Enabled,               // torque allowed
  Disabling,             // asked to disable, not yet at Switch on disabled
  QuickStopping,         // quick stop requested or active
  FaultResetting,        // the reset edge was given, waiting for the drive
  Fault,                 // the drive is in Fault or Fault reaction active
  EnableTimedOut,        // enabling took longer than enable_timeout_cycles
  ModeNotConfirmed,      // Operation enabled would be reached without the mode displayed
  LeftOperationEnabled,  // was Enabled and the drive left by itself (STO, drive-side stop)
};
const char* to_string(AxisCondition condition) noexcept;

class Axis {
 public:
  explicit Axis(const AxisSettings& settings = {}) noexcept;

  // Requests, taken at the next step(); of enable, disable and quick stop
  // the last one before a step counts. Enable clears EnableTimedOut,
  // ModeNotConfirmed and LeftOperationEnabled (a new attempt); it never
  // resets a fault. A fault ends the enable request it interrupts: after the
  // reset the axis enables only if request_enable() came after the fault
  // (before or after the reset request). Disable and quick stop leave those
  // three conditions standing (the axis already asks for disable voltage).
  // A fault reset request outside Fault is dropped, so it can never reset a
  // later fault; during Fault reaction active it waits for Fault.
  void request_enable() noexcept;
  void request_disable() noexcept;  // to Switch on disabled (disable voltage)
  void request_quick_stop() noexcept;
  void request_fault_reset() noexcept;  // one rising edge of bit 7

  // One cycle: the statusword and mode display just received in, the
  // controlword to send out.
  std::uint16_t step(std::uint16_t statusword, std::int8_t mode_display) noexcept;

  State state() const noexcept { return state_; }  // as last decoded
  AxisCondition condition() const noexcept { return condition_; }
  bool torque_allowed() const noexcept { return condition_ == AxisCondition::Enabled; }
  const AxisSettings& settings() const noexcept { return settings_; }
  std::uint16_t last_statusword() const noexcept { return statusword_; }
  std::uint16_t last_controlword() const noexcept { return controlword_; }

 private:
  enum class Request : std::uint8_t { None, Enable, Disable, QuickStop };
  void take_request() noexcept;
  std::uint16_t fault_controlword() noexcept;
  std::uint16_t enabling_controlword(bool mode_confirmed) noexcept;

  AxisSettings settings_;
  // Internal fields are the implementation's; declared here so the axis
  // needs no allocation.
  State state_{State::Unknown};
  AxisCondition condition_{AxisCondition::Disabled};
  std::uint16_t statusword_{0};
  std::uint16_t controlword_{controlword::kDisableVoltageCommand};
  bool want_enabled_{false};
  bool want_quick_stop_{false};
  bool reset_pending_{false};
  int reset_hold_left_{0};
  int reset_wait_left_{0};
  int enabled_streak_{0};
  int enable_cycles_{0};
  int mode_wait_cycles_{0};
  Request request_{Request::None};
  bool disabling_{false};
};

}  // namespace gearshift::cia402
