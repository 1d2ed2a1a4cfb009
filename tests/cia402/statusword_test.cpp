// The statusword codec against the state table of IEC 61800-7-201 /
// CiA 402 part 2: every state decodes from its pattern whatever the bits
// the table marks "x" and the bits outside the state bits say.
#include "gearshift/cia402/statusword.hpp"

#include <array>
#include <cstdint>
#include <string>

#include <gtest/gtest.h>

namespace gearshift::cia402 {
namespace {

struct StateRow {
  State state;
  std::uint16_t mask;
  std::uint16_t value;
};

// The standard's table, written out here independently of the decoder.
constexpr std::array<StateRow, 8> kStateTable{{
    {State::NotReadyToSwitchOn, 0x4F, 0x00},
    {State::SwitchOnDisabled, 0x4F, 0x40},
    {State::ReadyToSwitchOn, 0x6F, 0x21},
    {State::SwitchedOn, 0x6F, 0x23},
    {State::OperationEnabled, 0x6F, 0x27},
    {State::QuickStopActive, 0x6F, 0x07},
    {State::FaultReactionActive, 0x4F, 0x0F},
    {State::Fault, 0x4F, 0x08},
}};

TEST(Statusword, EveryStateOfTheTableDecodesWhateverItsDontCareBitsSay) {
  for (const StateRow& row : kStateTable) {
    // Every combination of the bits the row does not fix (bit 4 always, bit
    // 5 where the mask is 0x4F, and bits 7..15).
    const auto free_bits = static_cast<std::uint16_t>(~row.mask);
    int combinations = 0;
    for (std::uint32_t word = 0; word <= 0xFFFF; ++word) {
      if ((word & row.mask) != row.value) {
        continue;
      }
      ++combinations;
      ASSERT_EQ(decode_state(static_cast<std::uint16_t>(word)), row.state)
          << to_string(row.state) << " from 0x" << std::hex << word;
    }
    EXPECT_EQ(combinations, 1 << __builtin_popcount(free_bits)) << to_string(row.state);
  }
}

TEST(Statusword, PatternsOutsideTheTableDecodeAsUnknown) {
  int unknown = 0;
  for (std::uint32_t low = 0; low <= 0x7F; ++low) {
    bool listed = false;
    for (const StateRow& row : kStateTable) {
      listed = listed || (low & row.mask) == row.value;
    }
    const State decoded = decode_state(static_cast<std::uint16_t>(low | 0xFF80));
    if (!listed) {
      ++unknown;
      EXPECT_EQ(decoded, State::Unknown) << std::hex << low;
    } else {
      EXPECT_NE(decoded, State::Unknown) << std::hex << low;
    }
  }
  EXPECT_GT(unknown, 0);
}

TEST(Statusword, StateBitsOfEachStateDecodeAsThatStateAlsoWithManufacturerAndStatusBitsSet) {
  constexpr std::uint16_t kOthers = statusword::kManufacturerBits | statusword::kWarning |
                                    statusword::kRemote | statusword::kTargetReached |
                                    statusword::kInternalLimitActive | (1U << 12) | (1U << 13);
  for (const StateRow& row : kStateTable) {
    const std::uint16_t bits = state_bits(row.state);
    EXPECT_EQ(bits & row.mask, row.value) << to_string(row.state);
    EXPECT_EQ(decode_state(bits), row.state);
    EXPECT_EQ(decode_state(static_cast<std::uint16_t>(bits | kOthers)), row.state)
        << to_string(row.state);
  }
  EXPECT_EQ(decode_state(state_bits(State::Unknown)), State::Unknown);
}

TEST(Statusword, StateBitsAreTheValuesDrivesReport) {
  EXPECT_EQ(state_bits(State::SwitchOnDisabled), 0x0040);
  EXPECT_EQ(state_bits(State::ReadyToSwitchOn), 0x0031);
  EXPECT_EQ(state_bits(State::SwitchedOn), 0x0033);
  EXPECT_EQ(state_bits(State::OperationEnabled), 0x0037);
  EXPECT_EQ(state_bits(State::QuickStopActive), 0x0017);
  EXPECT_EQ(state_bits(State::FaultReactionActive), 0x001F);
  EXPECT_EQ(state_bits(State::Fault), 0x0008);
  EXPECT_EQ(state_bits(State::NotReadyToSwitchOn), 0x0000);
}

TEST(Statusword, NamesAreStableAndDistinct) {
  EXPECT_STREQ(to_string(State::SwitchOnDisabled), "switch_on_disabled");
  EXPECT_STREQ(to_string(State::OperationEnabled), "operation_enabled");
  EXPECT_STREQ(display_name(State::OperationEnabled), "Operation enabled");
  EXPECT_STREQ(display_name(State::QuickStopActive), "Quick stop active");
  for (const StateRow& a : kStateTable) {
    for (const StateRow& b : kStateTable) {
      if (a.state != b.state) {
        EXPECT_STRNE(to_string(a.state), to_string(b.state));
        EXPECT_STRNE(display_name(a.state), display_name(b.state));
      }
    }
  }
}

TEST(Statusword, DescriptionNamesTheStateAndEverySetBitWithItsNumber) {
  EXPECT_EQ(describe_statusword(0x0637),
            "0x0637: Operation enabled; set: ready to switch on (0), switched on (1), "
            "operation enabled (2), voltage enabled (4), quick stop not active (5), remote (9), "
            "target reached (10)");
  EXPECT_EQ(describe_statusword(0x0000), "0x0000: Not ready to switch on; set: none");
  const std::string manufacturer = describe_statusword(0xC108);
  EXPECT_EQ(manufacturer,
            "0xC108: Fault; set: fault (3), manufacturer specific (8), manufacturer specific "
            "(14), manufacturer specific (15)");
  EXPECT_NE(describe_statusword(0x0001).find("Unknown state"), std::string::npos);
}

TEST(Statusword, BitNamesCoverSixteenBits) {
  for (unsigned bit = 0; bit < 16; ++bit) {
    EXPECT_NE(statusword_bit_name(bit), nullptr) << bit;
  }
  EXPECT_EQ(statusword_bit_name(16), nullptr);
  EXPECT_STREQ(statusword_bit_name(3), "fault");
}

}  // namespace
}  // namespace gearshift::cia402
