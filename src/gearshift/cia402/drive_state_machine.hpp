// The drive's side of the CiA 402 state machine, for simulated drives and
// for testing the master's side against the standard: the controlword in,
// the statusword and mode display out, once per cycle, with the transitions
// of IEC 61800-7-201 / CiA 402 part 2 (numbers as in the standard's figure):
//   0  Not ready to switch on (after power-on self test) -> 1 Switch on disabled
//   2  Switch on disabled --shutdown--> Ready to switch on
//   3  Ready to switch on --switch on--> Switched on
//   4  Switched on --enable operation--> Operation enabled
//   5  Operation enabled --disable operation--> Switched on
//   6  Switched on --shutdown--> Ready to switch on
//   7  Ready to switch on --quick stop / disable voltage--> Switch on disabled
//   8  Operation enabled --shutdown--> Ready to switch on
//   9  Operation enabled --disable voltage--> Switch on disabled
//   10 Switched on --quick stop / disable voltage--> Switch on disabled
//   11 Operation enabled --quick stop--> Quick stop active
//   12 Quick stop active --(ramp done, option codes 1-4) / disable voltage--> Switch on disabled
//   13 any --fault--> Fault reaction active;  14 --> Fault (reaction done)
//   15 Fault --fault reset (rising edge of bit 7), cause gone--> Switch on disabled
//   16 Quick stop active --enable operation (option codes 5-8)--> Operation enabled
// A drive may take several cycles per transition, refuse a mode of
// operation, and set manufacturer bits in its statusword (DriveBehaviour).
// Real-time safe.
#pragma once

#include <cstdint>

#include "gearshift/cia402/controlword.hpp"
#include "gearshift/cia402/statusword.hpp"

namespace gearshift::cia402 {

// The counts below are steps: "N cycles" means the statusword still shows
// the old state after N more step() calls, and the new one after the next.
// Negative counts are taken as 0.
struct DriveBehaviour {
  // Cycles a commanded transition (2-12, 15, 16) takes: with 0 the step
  // that brings the command already shows the new state; with N the old
  // state shows for N steps of the same command (a different command
  // meanwhile starts over).
  int transition_cycles{0};
  // Steps in Not ready to switch on after power-on (transition 0/1; no
  // command hurries it).
  int power_on_cycles{2};
  // Steps in Fault reaction active before Fault (0: straight to Fault).
  int fault_reaction_cycles{2};
  // 0x605A: 0 coast, 1-4 ramp then Switch on disabled, 5-8 ramp and stay in
  // Quick stop active. Assumption: 2 (quick-stop ramp), the AKD's default
  // is not verified.
  std::int16_t quick_stop_option_code{2};
  // Steps of the quick-stop ramp after entering Quick stop active (option
  // codes 1-8; 0 and the manufacturer-specific negative codes coast: off at
  // the next step). Codes outside 0-8 are taken as 0.
  int quick_stop_cycles{4};
  // Modes of operation the drive accepts (bit n set: mode n, 1..15; bit 0
  // unused). A written mode it does not accept leaves the display unchanged.
  std::uint16_t supported_modes{(1U << 1) | (1U << 3) | (1U << 4) | (1U << 6) | (1U << 7) |
                                (1U << 8) | (1U << 9) | (1U << 10)};
  // Steps from a written mode to the display showing it (0: the step that
  // brings it).
  int mode_change_cycles{1};
  // ORed into every statusword (the manufacturer-specific bits 8, 14, 15
  // and whatever else the drive sets, e.g. remote, bit 9). The state bits
  // (0-3, 5, 6) are masked out: they are the state machine's.
  std::uint16_t extra_status_bits{statusword::kRemote};
};

class DriveStateMachine {
 public:
  explicit DriveStateMachine(const DriveBehaviour& behaviour = {}) noexcept;

  // Power-on: Not ready to switch on, no fault, display mode 0 (STO, an
  // input, stays as set).
  void power_on() noexcept;
  // One cycle: the controlword and mode of operation (0x6060) the master
  // wrote.
  void step(std::uint16_t controlword, std::int8_t mode_of_operation) noexcept;

  // A fault (error code for 0x603F): Fault reaction active at once, then
  // Fault. The cause stays until clear_fault_condition(): a reset edge while
  // it stands is ignored, and not remembered. A successful reset clears the
  // error code.
  void raise_fault(std::uint16_t error_code) noexcept;
  void clear_fault_condition() noexcept;
  // Safe torque off: while active the drive cannot be in Operation enabled
  // (it drops to Switch on disabled without a fault and refuses to switch
  // on). Assumption: this is what an AKD reports on STO; the AKD also raises
  // a warning/fault number of its own that is not modelled here.
  void set_safe_torque_off(bool active) noexcept;

  State state() const noexcept { return state_; }
  std::uint16_t statusword() const noexcept;
  std::int8_t mode_display() const noexcept { return mode_display_; }
  std::uint16_t error_code() const noexcept { return error_code_; }
  // The power stage applies the target torque (Operation enabled only;
  // during a quick-stop ramp the drive applies its own ramp, modelled as
  // zero torque).
  bool torque_applied() const noexcept { return state_ == State::OperationEnabled; }
  const DriveBehaviour& behaviour() const noexcept { return behaviour_; }

 private:
  bool supports_mode(std::int8_t mode) const noexcept;
  void update_mode(std::int8_t mode) noexcept;
  State commanded_target(Command command) const noexcept;
  void advance_toward(State target) noexcept;
  void advance_automatic() noexcept;
  void enter(State state) noexcept;

  DriveBehaviour behaviour_;
  State state_{State::NotReadyToSwitchOn};
  State pending_{State::NotReadyToSwitchOn};  // the state a running transition goes to
  int pending_cycles_{0};
  std::int8_t mode_display_{0};
  std::int8_t requested_mode_{0};
  int mode_cycles_{0};
  std::uint16_t error_code_{0};
  bool fault_condition_{false};
  bool safe_torque_off_{false};
  bool last_reset_bit_{false};
  int quick_stop_left_{0};  // ramp cycles still to go in Quick stop active
};

}  // namespace gearshift::cia402
