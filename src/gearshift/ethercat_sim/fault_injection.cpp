#include "gearshift/ethercat_sim/fault_injection.hpp"

#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>
#include <vector>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/text.hpp"
#include "gearshift/ethercat/sii.hpp"
#include "gearshift/ethercat_sim/dc_unit.hpp"

namespace gearshift::ethercat::sim {
namespace {

struct KindInfo {
  std::string_view name;
  FaultKind kind;
  std::string_view required;  // comma-separated keys
  std::string_view optional;
};

constexpr std::array<KindInfo, 12> kKinds{{
    {"power-off", FaultKind::power_off, "slave", ""},
    {"power-on", FaultKind::power_on, "slave", ""},
    {"break-chain", FaultKind::break_chain, "", ""},
    {"mend-chain", FaultKind::mend_chain, "", ""},
    {"wkc", FaultKind::working_counter, "", "delta,command,frames"},
    {"refuse", FaultKind::refuse_state, "slave,from,to,code", ""},
    {"sdo-abort", FaultKind::sdo_abort, "slave,index,code", ""},
    {"clock-step", FaultKind::clock_step, "slave,ns", ""},
    {"drift", FaultKind::clock_drift, "slave,ppm", ""},
    {"freeze-watchdog", FaultKind::freeze_watchdog, "slave", ""},
    {"emergency", FaultKind::emergency, "slave,code", "register"},
    {"corrupt-sii", FaultKind::corrupt_sii, "slave", ""},
}};

std::string hex(std::uint64_t value, int digits) {
  std::array<char, 24> text{};
  std::snprintf(text.data(), text.size(), "0x%0*llX", digits,
                static_cast<unsigned long long>(value));
  return text.data();
}

constexpr std::int64_t kMaxStepNs = 1'000'000'000'000;  // 1000 s

std::string kind_names() {
  std::string names;
  for (const KindInfo& k : kKinds) {
    names += (names.empty() ? "" : ", ") + std::string(k.name);
  }
  return names;
}

bool listed(std::string_view keys, std::string_view key) {
  for (const std::string_view k : split(keys, ',')) {
    if (!k.empty() && k == key) {
      return true;
    }
  }
  return false;
}

class SpecParser {
 public:
  SpecParser(std::string_view text, const std::string& where) : text_(text), where_(where) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(where_, "fault '" + std::string(text_) + "': " + what);
  }

  std::uint64_t number(std::string_view key, std::string_view value, std::uint64_t max) const {
    std::uint64_t parsed = 0;
    const bool hex = value.size() > 2 && value[0] == '0' && (value[1] == 'x' || value[1] == 'X');
    const std::string_view digits = hex ? value.substr(2) : value;
    const auto [end, error] =
        std::from_chars(digits.data(), digits.data() + digits.size(), parsed, hex ? 16 : 10);
    if (digits.empty() || error != std::errc{} || end != digits.data() + digits.size() ||
        parsed > max) {
      fail(std::string(key) + " must be a whole number from 0 to " + std::to_string(max) +
           " (decimal or 0x-hex), got '" + std::string(value) + "'");
    }
    return parsed;
  }

  std::int64_t signed_number(std::string_view key, std::string_view value,
                             std::int64_t limit) const {
    const bool negative = !value.empty() && value[0] == '-';
    const auto magnitude = static_cast<std::int64_t>(
        number(key, negative ? value.substr(1) : value, static_cast<std::uint64_t>(limit)));
    return negative ? -magnitude : magnitude;
  }

  double real(std::string_view key, std::string_view value, double limit) const {
    double parsed = 0.0;
    const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), parsed);
    if (value.empty() || error != std::errc{} || end != value.data() + value.size() ||
        !std::isfinite(parsed) || std::fabs(parsed) > limit) {
      fail(std::string(key) + " must be a number within +-" +
           std::to_string(static_cast<int>(limit)) + ", got '" + std::string(value) + "'");
    }
    return parsed;
  }

  AlState state(std::string_view key, std::string_view value) const {
    constexpr std::array<std::pair<std::string_view, AlState>, 5> kStates{{
        {"init", AlState::init},
        {"preop", AlState::preop},
        {"boot", AlState::boot},
        {"safeop", AlState::safeop},
        {"op", AlState::op},
    }};
    for (const auto& [name, s] : kStates) {
      if (value == name) {
        return s;
      }
    }
    fail(std::string(key) + " must be init, preop, safeop, op or boot, got '" + std::string(value) +
         "'");
  }

  Command command(std::string_view value) const {
    for (std::uint8_t code = 0; code <= 0x0E; ++code) {
      const auto c = static_cast<Command>(code);
      std::string name(command_name(c));
      for (char& ch : name) {
        ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
      }
      if (value == name) {
        return c;
      }
    }
    fail("command must be a datagram command such as lrw, brd or frmw, got '" + std::string(value) +
         "'");
  }

 private:
  std::string_view text_;
  const std::string& where_;
};

}  // namespace

std::string_view fault_spec_help() noexcept {
  return "KIND[:key=value,...][@SECONDS], KIND one of: power-off:slave=N, power-on:slave=N, "
         "break-chain, mend-chain, wkc:delta=D[,command=lrw][,frames=N], "
         "refuse:slave=N,from=STATE,to=STATE,code=C, sdo-abort:slave=N,index=I,code=C, "
         "clock-step:slave=N,ns=T, drift:slave=N,ppm=P, freeze-watchdog:slave=N, "
         "emergency:slave=N,code=C[,register=R], corrupt-sii:slave=N; @SECONDS: when, after the "
         "start";
}

FaultSpec parse_fault_spec(std::string_view text, const std::string& where) {
  const std::string_view spec_text = trim(text);
  const SpecParser parser(spec_text, where);
  if (spec_text.empty()) {
    parser.fail("empty; expected KIND[:key=value,...][@SECONDS]");
  }
  FaultSpec spec;
  std::string_view head = spec_text;
  if (const std::size_t at = spec_text.rfind('@'); at != std::string_view::npos) {
    spec.at_s = parser.real("the time after @", spec_text.substr(at + 1), 1e9);
    if (*spec.at_s < 0.0) {
      parser.fail("the time after @ must be seconds >= 0");
    }
    head = spec_text.substr(0, at);
  }
  const std::size_t colon = head.find(':');
  const std::string_view name = head.substr(0, colon);
  const KindInfo* info = nullptr;
  for (const KindInfo& k : kKinds) {
    if (k.name == name) {
      info = &k;
    }
  }
  if (info == nullptr) {
    parser.fail("unknown kind '" + std::string(name) + "' (expected one of " + kind_names() + ")");
  }
  spec.kind = info->kind;
  std::map<std::string_view, std::string_view> values;
  if (colon != std::string_view::npos) {
    for (const std::string_view item : split(head.substr(colon + 1), ',')) {
      const std::size_t equals = item.find('=');
      if (equals == std::string_view::npos || equals == 0) {
        parser.fail("expected key=value, got '" + std::string(item) + "'");
      }
      const std::string_view key = item.substr(0, equals);
      if (!listed(info->required, key) && !listed(info->optional, key)) {
        const std::string keys = std::string(info->required) +
                                 (info->required.empty() || info->optional.empty() ? "" : ",") +
                                 std::string(info->optional);
        parser.fail(std::string(name) + " takes " + (keys.empty() ? "no keys" : "keys " + keys) +
                    ", got '" + std::string(key) + "'");
      }
      if (!values.emplace(key, item.substr(equals + 1)).second) {
        parser.fail("key '" + std::string(key) + "' given twice");
      }
    }
  }
  for (const std::string_view key : split(info->required, ',')) {
    if (!key.empty() && values.count(key) == 0) {
      parser.fail(std::string(name) + " needs " + std::string(key) + "=...");
    }
  }
  for (const auto& [key, value] : values) {
    if (key == "slave") {
      spec.slave = parser.number(key, value, 0xFFFF);
    } else if (key == "delta") {
      spec.wkc_delta = static_cast<int>(parser.signed_number(key, value, 0xFFFF));
    } else if (key == "command") {
      spec.command = parser.command(value);
    } else if (key == "frames") {
      spec.frames = parser.number(key, value, UINT64_MAX);
      if (spec.frames == 0) {
        parser.fail("frames must be at least 1");
      }
    } else if (key == "from") {
      spec.from = parser.state(key, value);
    } else if (key == "to") {
      spec.to = parser.state(key, value);
    } else if (key == "code") {
      const std::uint64_t max = spec.kind == FaultKind::sdo_abort ? 0xFFFFFFFFU : 0xFFFFU;
      spec.code = static_cast<std::uint32_t>(parser.number(key, value, max));
    } else if (key == "index") {
      spec.index = static_cast<std::uint16_t>(parser.number(key, value, 0xFFFF));
    } else if (key == "register") {
      spec.error_register = static_cast<std::uint8_t>(parser.number(key, value, 0xFF));
    } else if (key == "ns") {
      spec.step_ns = parser.signed_number(key, value, kMaxStepNs);
    } else if (key == "ppm") {
      spec.ppm = parser.real(key, value, DcUnit::kMaxDriftPpm);
    }
  }
  return spec;
}

void check_fault_spec(const FaultSpec& spec, std::size_t slave_count, const std::string& where) {
  const bool names_slave = spec.kind != FaultKind::break_chain &&
                           spec.kind != FaultKind::mend_chain &&
                           spec.kind != FaultKind::working_counter;
  if (names_slave && spec.slave >= slave_count) {
    throw InputError(where, "fault names slave " + std::to_string(spec.slave) +
                                ", but the chain has " + std::to_string(slave_count) +
                                " (positions 0 to " +
                                std::to_string(slave_count == 0 ? 0 : slave_count - 1) + ")");
  }
}

std::string describe_fault(const FaultSpec& spec) {
  const std::string slave = "slave " + std::to_string(spec.slave);
  std::string what;
  switch (spec.kind) {
    case FaultKind::power_off:
      what = slave + " loses power";
      break;
    case FaultKind::power_on:
      what = slave + " gets power back";
      break;
    case FaultKind::break_chain:
      what = "the chain breaks (every frame lost)";
      break;
    case FaultKind::mend_chain:
      what = "the chain passes frames again";
      break;
    case FaultKind::working_counter:
      what = "working counters " + std::string(spec.wkc_delta < 0 ? "" : "+") +
             std::to_string(spec.wkc_delta) +
             (spec.command ? " on " + std::string(command_name(*spec.command)) : "");
      break;
    case FaultKind::refuse_state:
      what = slave + " refuses " + std::string(al_state_name(spec.from)) + " -> " +
             std::string(al_state_name(spec.to)) + " with AL status code " + hex(spec.code, 4) +
             " (" + std::string(al_status_code_text(static_cast<std::uint16_t>(spec.code))) + ")";
      break;
    case FaultKind::sdo_abort:
      what = slave + " aborts SDO access to index " + hex(spec.index, 4) + " with " +
             hex(spec.code, 8) + " (" + std::string(sdo_abort_text(spec.code)) + ")";
      break;
    case FaultKind::clock_step:
      what = slave + "'s clock jumps by " + std::to_string(spec.step_ns) + " ns";
      break;
    case FaultKind::clock_drift:
      what = slave + "'s clock drifts by " + std::to_string(spec.ppm) + " ppm";
      break;
    case FaultKind::freeze_watchdog:
      what = slave + "'s SM watchdog is no longer triggered";
      break;
    case FaultKind::emergency:
      what = slave + " sends emergency " + hex(spec.code, 4);
      break;
    case FaultKind::corrupt_sii:
      what = slave + "'s SII EEPROM has a byte of its header inverted (checksum mismatch)";
      break;
  }
  if (spec.at_s) {
    what += " at " + std::to_string(*spec.at_s) + " s";
  }
  return what;
}

void apply_fault(SlaveChain& chain, const FaultSpec& spec) {
  switch (spec.kind) {
    case FaultKind::break_chain:
      chain.set_broken(true);
      return;
    case FaultKind::mend_chain:
      chain.set_broken(false);
      return;
    case FaultKind::working_counter:
      chain.add_working_counter_error(spec.wkc_delta, spec.command, spec.frames);
      return;
    default:
      break;
  }
  if (spec.slave >= chain.size()) {
    return;
  }
  SimulatedSlave& slave = chain.slave(spec.slave);
  switch (spec.kind) {
    case FaultKind::power_off:
      chain.power_off(spec.slave);
      break;
    case FaultKind::power_on:
      chain.power_on(spec.slave);
      break;
    case FaultKind::refuse_state:
      slave.refuse_transition({spec.from, spec.to, static_cast<std::uint16_t>(spec.code)});
      break;
    case FaultKind::sdo_abort:
      slave.abort_sdo(spec.index, spec.code);
      break;
    case FaultKind::clock_step:
      slave.esc().dc().step(spec.step_ns);
      break;
    case FaultKind::clock_drift:
      slave.esc().dc().set_drift_ppm(spec.ppm);
      break;
    case FaultKind::freeze_watchdog:
      slave.freeze_watchdog(true);
      break;
    case FaultKind::emergency:
      slave.raise_emergency({static_cast<std::uint16_t>(spec.code), spec.error_register, {}});
      break;
    case FaultKind::corrupt_sii:
      // Word 4, the configured station alias: inside the checksummed words 0-6.
      slave.esc().eeprom().corrupt_byte(std::size_t{2} * sii_word::kStationAlias);
      break;
    default:
      break;
  }
}

}  // namespace gearshift::ethercat::sim
