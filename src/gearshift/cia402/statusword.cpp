#include "gearshift/cia402/statusword.hpp"

#include <array>
#include <cstdio>

namespace gearshift::cia402 {

namespace {

// The standard's state table (IEC 61800-7-201 / CiA 402 part 2, statusword
// coding): bits 0-3, 5, 6 with 0x4F where bit 5 is "x", 0x6F elsewhere.
struct StatePattern {
  std::uint16_t mask;
  std::uint16_t value;
  State state;
};
constexpr std::array<StatePattern, 8> kStateTable{{
    {0x4F, 0x00, State::NotReadyToSwitchOn},
    {0x4F, 0x40, State::SwitchOnDisabled},
    {0x6F, 0x21, State::ReadyToSwitchOn},
    {0x6F, 0x23, State::SwitchedOn},
    {0x6F, 0x27, State::OperationEnabled},
    {0x6F, 0x07, State::QuickStopActive},
    {0x4F, 0x0F, State::FaultReactionActive},
    {0x4F, 0x08, State::Fault},
}};

constexpr std::array<const char*, 16> kBitNames{{
    "ready to switch on",
    "switched on",
    "operation enabled",
    "fault",
    "voltage enabled",
    "quick stop not active",  // bit 5 is active low: set means no quick stop
    "switch on disabled",
    "warning",
    "manufacturer specific",
    "remote",
    "target reached",
    "internal limit active",
    "mode specific",
    "mode specific",
    "manufacturer specific",
    "manufacturer specific",
}};

}  // namespace

const char* to_string(State state) noexcept {
  switch (state) {
    case State::NotReadyToSwitchOn:
      return "not_ready_to_switch_on";
    case State::SwitchOnDisabled:
      return "switch_on_disabled";
    case State::ReadyToSwitchOn:
      return "ready_to_switch_on";
    case State::SwitchedOn:
      return "switched_on";
    case State::OperationEnabled:
      return "operation_enabled";
    case State::QuickStopActive:
      return "quick_stop_active";
    case State::FaultReactionActive:
      return "fault_reaction_active";
    case State::Fault:
      return "fault";
    case State::Unknown:
      break;
  }
  return "unknown";
}

const char* display_name(State state) noexcept {
  switch (state) {
    case State::NotReadyToSwitchOn:
      return "Not ready to switch on";
    case State::SwitchOnDisabled:
      return "Switch on disabled";
    case State::ReadyToSwitchOn:
      return "Ready to switch on";
    case State::SwitchedOn:
      return "Switched on";
    case State::OperationEnabled:
      return "Operation enabled";
    case State::QuickStopActive:
      return "Quick stop active";
    case State::FaultReactionActive:
      return "Fault reaction active";
    case State::Fault:
      return "Fault";
    case State::Unknown:
      break;
  }
  return "Unknown state (not in the CiA 402 state table)";
}

const char* statusword_bit_name(unsigned bit) noexcept {
  return bit < kBitNames.size() ? kBitNames[bit] : nullptr;
}

State decode_state(std::uint16_t statusword) noexcept {
  for (const StatePattern& pattern : kStateTable) {
    if ((statusword & pattern.mask) == pattern.value) {
      return pattern.state;
    }
  }
  return State::Unknown;
}

std::uint16_t state_bits(State state) noexcept {
  using namespace statusword;
  constexpr std::uint16_t kOn = kReadyToSwitchOn | kSwitchedOn | kVoltageEnabled;
  switch (state) {
    case State::NotReadyToSwitchOn:
      return 0;
    case State::SwitchOnDisabled:
      return kSwitchOnDisabled;
    case State::ReadyToSwitchOn:
      return kReadyToSwitchOn | kVoltageEnabled | kQuickStop;
    case State::SwitchedOn:
      return kOn | kQuickStop;
    case State::OperationEnabled:
      return kOn | kOperationEnabled | kQuickStop;
    case State::QuickStopActive:
      return kOn | kOperationEnabled;
    case State::FaultReactionActive:
      return kOn | kOperationEnabled | kFault;
    case State::Fault:
      return kFault;
    case State::Unknown:
      break;
  }
  // Ready to switch on and switch on disabled at once: no state has it.
  return kReadyToSwitchOn | kSwitchOnDisabled;
}

std::string describe_statusword(std::uint16_t statusword) {
  char head[16];
  std::snprintf(head, sizeof head, "0x%04X", static_cast<unsigned>(statusword));
  std::string text = std::string(head) + ": " + display_name(decode_state(statusword)) + "; set: ";
  bool any = false;
  for (unsigned bit = 0; bit < kBitNames.size(); ++bit) {
    if ((statusword & (1U << bit)) == 0) {
      continue;
    }
    text += (any ? ", " : "") + std::string(kBitNames[bit]) + " (" + std::to_string(bit) + ")";
    any = true;
  }
  if (!any) {
    text += "none";
  }
  return text;
}

}  // namespace gearshift::cia402
