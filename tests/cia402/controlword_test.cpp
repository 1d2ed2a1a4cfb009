// The controlword as a drive reads it: the command coding table of
// IEC 61800-7-201 / CiA 402 part 2 (bits 7, 3, 2, 1, 0; "x" bits and the
// bits outside the command ignored).
#include "gearshift/cia402/controlword.hpp"

#include <cstdint>

#include <gtest/gtest.h>

namespace gearshift::cia402 {
namespace {

// The table, row by row: a pattern over bits 7, 3, 2, 1, 0 where -1 is "x".
struct CommandRow {
  int bit7, bit3, bit2, bit1, bit0;
  Command command;
};
constexpr CommandRow kCommandTable[] = {
    {0, -1, 1, 1, 0, Command::Shutdown},       {0, 0, 1, 1, 1, Command::SwitchOn},
    {0, 1, 1, 1, 1, Command::EnableOperation}, {0, -1, -1, 0, -1, Command::DisableVoltage},
    {0, -1, 0, 1, -1, Command::QuickStop},     {1, -1, -1, -1, -1, Command::FaultReset},
};

bool matches(int pattern, std::uint32_t word, unsigned bit) {
  return pattern < 0 || static_cast<int>((word >> bit) & 1U) == pattern;
}

TEST(Controlword, EveryWordDecodesAsTheOneRowOfTheCommandTableItMatches) {
  for (std::uint32_t word = 0; word <= 0xFFFF; ++word) {
    int matching_rows = 0;
    for (const CommandRow& row : kCommandTable) {
      if (matches(row.bit7, word, 7) && matches(row.bit3, word, 3) && matches(row.bit2, word, 2) &&
          matches(row.bit1, word, 1) && matches(row.bit0, word, 0)) {
        ++matching_rows;
        ASSERT_EQ(decode_command(static_cast<std::uint16_t>(word)), row.command)
            << "0x" << std::hex << word;
      }
    }
    // The table covers every pattern exactly once.
    ASSERT_EQ(matching_rows, 1) << "0x" << std::hex << word;
  }
}

TEST(Controlword, TheCommandValuesAMasterWritesAreTheirCommands) {
  EXPECT_EQ(decode_command(controlword::kShutdownCommand), Command::Shutdown);
  EXPECT_EQ(decode_command(controlword::kSwitchOnCommand), Command::SwitchOn);
  EXPECT_EQ(decode_command(controlword::kEnableOperationCommand), Command::EnableOperation);
  EXPECT_EQ(decode_command(controlword::kDisableOperationCommand), Command::SwitchOn);
  EXPECT_EQ(decode_command(controlword::kDisableVoltageCommand), Command::DisableVoltage);
  EXPECT_EQ(decode_command(controlword::kQuickStopCommand), Command::QuickStop);
  EXPECT_EQ(decode_command(controlword::kFaultResetCommand), Command::FaultReset);
  // Halt (bit 8) and the mode-specific bits do not change the command.
  EXPECT_EQ(decode_command(0x010F), Command::EnableOperation);
  EXPECT_EQ(decode_command(0xFE76), Command::Shutdown);
}

TEST(Controlword, CommandNamesAreDistinct) {
  const Command all[] = {Command::DisableVoltage, Command::QuickStop,       Command::Shutdown,
                         Command::SwitchOn,       Command::EnableOperation, Command::FaultReset};
  for (const Command a : all) {
    for (const Command b : all) {
      if (a != b) {
        EXPECT_STRNE(to_string(a), to_string(b));
      }
    }
  }
  EXPECT_STREQ(to_string(Command::EnableOperation), "enable_operation");
}

}  // namespace
}  // namespace gearshift::cia402
