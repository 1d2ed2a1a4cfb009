// The CiA 402 controlword 0x6040 and the device control commands
// (IEC 61800-7-201 / CiA 402 part 2, table "Command coding"). Bits: 0 switch
// on, 1 enable voltage, 2 quick stop (active low), 3 enable operation, 7
// fault reset (acts on the rising edge), 8 halt.
#pragma once

#include <cstdint>

#include "gearshift/cia402/statusword.hpp"

namespace gearshift::cia402 {

namespace controlword {
inline constexpr std::uint16_t kSwitchOn = 1U << 0;
inline constexpr std::uint16_t kEnableVoltage = 1U << 1;
inline constexpr std::uint16_t kQuickStop = 1U << 2;  // 0: quick stop requested
inline constexpr std::uint16_t kEnableOperation = 1U << 3;
inline constexpr std::uint16_t kFaultReset = 1U << 7;
inline constexpr std::uint16_t kHalt = 1U << 8;

// The command values a master writes (bits 7, 3, 2, 1, 0 as the table gives).
inline constexpr std::uint16_t kShutdownCommand = 0x0006;          // transitions 2, 6, 8
inline constexpr std::uint16_t kSwitchOnCommand = 0x0007;          // 3
inline constexpr std::uint16_t kEnableOperationCommand = 0x000F;   // 4, 16
inline constexpr std::uint16_t kDisableOperationCommand = 0x0007;  // 5
inline constexpr std::uint16_t kDisableVoltageCommand = 0x0000;    // 7, 9, 10, 12
inline constexpr std::uint16_t kQuickStopCommand = 0x0002;         // 7, 10, 11
inline constexpr std::uint16_t kFaultResetCommand = 0x0080;        // 15 (rising edge)
}  // namespace controlword

// What a drive reads a controlword as (bits 7, 3, 2, 1, 0; the table's "x"
// bits ignored). Several commands share a bit pattern (switch on and
// disable operation are both 0x0007); which transition it causes depends
// on the state, which the drive knows.
enum class Command : std::uint8_t {
  DisableVoltage,   // bit 1 clear
  QuickStop,        // bit 1 set, bit 2 clear
  Shutdown,         // 0 x 1 1 0
  SwitchOn,         // 0 0 1 1 1 (also disable operation)
  EnableOperation,  // 0 1 1 1 1
  FaultReset,       // bit 7 set (acts on its rising edge)
};

Command decode_command(std::uint16_t controlword) noexcept;
const char* to_string(Command command) noexcept;

}  // namespace gearshift::cia402
