// The CiA 402 power drive system state machine as the statusword 0x6041
// reports it (IEC 61800-7-201, CiA 402 part 2, "PDS FSA"). The state is
// decoded from masked bits: 0x4F for the states without a "switched on"
// pair, 0x6F for the rest (the same masks the ICube EtherCAT driver and
// ros2_canopen use). Bits 8, 14 and 15 are manufacturer-specific and bits
// 12-13 mode-specific: decoding never looks at them.
#pragma once

#include <cstdint>
#include <string>

namespace gearshift::cia402 {

enum class State : std::uint8_t {
  NotReadyToSwitchOn,
  SwitchOnDisabled,
  ReadyToSwitchOn,
  SwitchedOn,
  OperationEnabled,
  QuickStopActive,
  FaultReactionActive,
  Fault,
  Unknown,  // a bit pattern the standard's table does not list
};

// Stable snake_case name: "switch_on_disabled", "operation_enabled", ...
const char* to_string(State state) noexcept;
// The standard's wording: "Switch on disabled", "Operation enabled", ...
const char* display_name(State state) noexcept;

namespace statusword {
inline constexpr std::uint16_t kReadyToSwitchOn = 1U << 0;
inline constexpr std::uint16_t kSwitchedOn = 1U << 1;
inline constexpr std::uint16_t kOperationEnabled = 1U << 2;
inline constexpr std::uint16_t kFault = 1U << 3;
inline constexpr std::uint16_t kVoltageEnabled = 1U << 4;
inline constexpr std::uint16_t kQuickStop = 1U << 5;  // 0: a quick stop is active
inline constexpr std::uint16_t kSwitchOnDisabled = 1U << 6;
inline constexpr std::uint16_t kWarning = 1U << 7;
inline constexpr std::uint16_t kRemote = 1U << 9;
inline constexpr std::uint16_t kTargetReached = 1U << 10;
inline constexpr std::uint16_t kInternalLimitActive = 1U << 11;
// Bits 8, 14, 15.
inline constexpr std::uint16_t kManufacturerBits = (1U << 8) | (1U << 14) | (1U << 15);
}  // namespace statusword

State decode_state(std::uint16_t statusword) noexcept;

// The statusword a drive reports in `state`: the state bits of the table,
// with "voltage enabled" (bit 4) in the states with the power stage on
// (Ready to switch on 0x31, Switched on 0x33, Operation enabled 0x37,
// Quick stop active 0x17, Fault reaction active 0x1F; Switch on disabled
// 0x40, Not ready to switch on 0x00, Fault 0x08). The caller ORs in remote,
// warning, target reached and manufacturer bits. Unknown gives 0x41, which
// no state of the table has.
std::uint16_t state_bits(State state) noexcept;

// The name of statusword bit `bit` (0..15) as describe_statusword prints
// it: "ready to switch on", ..., "quick stop not active" for bit 5 (active
// low), "manufacturer specific" for 8, 14, 15; null past 15.
const char* statusword_bit_name(unsigned bit) noexcept;

// One line for users: the state and every set bit with its number,
// "0x0637: Operation enabled; set: ready to switch on (0), switched on (1),
// operation enabled (2), voltage enabled (4), quick stop not active (5),
// remote (9), target reached (10)"; "set: none" for 0. Not real-time.
std::string describe_statusword(std::uint16_t statusword);

}  // namespace gearshift::cia402
