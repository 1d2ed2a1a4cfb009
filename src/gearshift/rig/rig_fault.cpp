#include "gearshift/rig/rig_fault.hpp"

#include <charconv>
#include <cmath>
#include <string>

#include <fmt/format.h>

#include "gearshift/akd/akd_profile.hpp"
#include "gearshift/core/input_error.hpp"
#include "gearshift/core/text.hpp"

namespace gearshift::rig {
namespace {

constexpr const char* kOption = "--fault";
constexpr const char* kSyntax = "KIND[:AXIS[:CODE]]@START[+LENGTH]";

[[noreturn]] void fail(std::string_view text, const std::string& what) {
  throw InputError(kOption, fmt::format("fault '{}': {}", text, what));
}

double parse_seconds(std::string_view text, std::string_view field, std::string_view spec,
                     bool allow_zero) {
  double value = 0.0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  const bool parsed = error == std::errc() && end == text.data() + text.size();
  if (!parsed || !std::isfinite(value) || value < 0.0 || (!allow_zero && value == 0.0) ||
      value > kMaxFaultTimeS) {
    fail(spec, fmt::format("expected {} in seconds, a number in {}0, {:g}], got '{}'", field,
                           allow_zero ? "[" : "(", kMaxFaultTimeS, text));
  }
  return value;
}

}  // namespace

std::string_view rig_fault_help() noexcept {
  return "KIND[:AXIS[:CODE]]@START[+LENGTH], times in s from the start of the plan (LENGTH: "
         "until stopped); KIND drive-fault[:AXIS[:CODE]] (AKD fault CODE, default 501), "
         "sto[:AXIS] (safe torque off), drop-frames, freeze-position[:AXIS]; AXIS selection or "
         "engagement (default: both drives)";
}

RigFault parse_rig_fault(std::string_view text) {
  RigFault fault;
  fault.text = std::string(text);
  const std::string_view spec = trim(text);
  const std::size_t at = spec.find('@');
  if (at == std::string_view::npos) {
    fail(text, fmt::format("expected {} with a start time after '@'", kSyntax));
  }
  const std::string_view head = spec.substr(0, at);
  const std::string_view when = spec.substr(at + 1);
  const std::size_t plus = when.find('+');
  fault.start_s = parse_seconds(when.substr(0, plus), "START", text, true);
  if (plus != std::string_view::npos) {
    fault.length_s = parse_seconds(when.substr(plus + 1), "LENGTH", text, false);
  }

  const std::vector<std::string_view> parts = split(head, ':');
  const std::string_view kind = parts[0];
  if (kind == "drive-fault") {
    fault.kind = RigFaultKind::drive_fault;
  } else if (kind == "sto") {
    fault.kind = RigFaultKind::safe_torque_off;
  } else if (kind == "drop-frames") {
    fault.kind = RigFaultKind::drop_frames;
  } else if (kind == "freeze-position") {
    fault.kind = RigFaultKind::freeze_position;
  } else {
    fail(text, fmt::format("expected {} with KIND drive-fault, sto, drop-frames or "
                           "freeze-position, got '{}'",
                           kSyntax, kind));
  }
  const std::size_t most_parts = fault.kind == RigFaultKind::drive_fault   ? 3
                                 : fault.kind == RigFaultKind::drop_frames ? 1
                                                                           : 2;
  if (parts.size() > most_parts) {
    fail(text,
         fault.kind == RigFaultKind::drop_frames
             ? std::string("expected drop-frames@START[+LENGTH] (it takes no axis)")
             : fmt::format("expected {}{}@START[+LENGTH], got {} fields before '@'", kind,
                           fault.kind == RigFaultKind::drive_fault ? "[:AXIS[:CODE]]" : "[:AXIS]",
                           parts.size()));
  }
  if (parts.size() >= 2) {
    if (parts[1] == "selection") {
      fault.axis = 0;
    } else if (parts[1] == "engagement") {
      fault.axis = 1;
    } else {
      fail(text, fmt::format("expected AXIS selection or engagement, got '{}'", parts[1]));
    }
  }
  if (fault.kind == RigFaultKind::drive_fault) {
    fault.code = kDefaultAkdFault;
    if (parts.size() == 3) {
      const std::string_view code = parts[2];
      unsigned value = 0;
      const auto [end, error] = std::from_chars(code.data(), code.data() + code.size(), value);
      if (error != std::errc() || end != code.data() + code.size() || value < 1 ||
          value > kMaxAkdFaultNumber) {
        fail(text, fmt::format("expected CODE, an AKD fault number in [1, {}], got '{}'",
                               kMaxAkdFaultNumber, code));
      }
      fault.code = static_cast<std::uint16_t>(value);
    }
  }
  return fault;
}

std::string describe(const RigFault& fault) {
  const std::string drive = !fault.axis        ? "both drives"
                            : *fault.axis == 0 ? "selection drive"
                                               : "engagement drive";
  std::string what;
  switch (fault.kind) {
    case RigFaultKind::drive_fault: {
      const char* text = akd::fault_text(fault.code);
      what = fmt::format("{}: AKD fault {}{}", drive, fault.code,
                         text != nullptr ? fmt::format(" ({})", text) : std::string());
      break;
    }
    case RigFaultKind::safe_torque_off:
      what = drive + ": safe torque off";
      break;
    case RigFaultKind::drop_frames:
      what = "no frame answered";
      break;
    case RigFaultKind::freeze_position:
      what = drive + ": position actual frozen";
      break;
  }
  return what + fmt::format(" at {:g} s", fault.start_s) +
         (fault.length_s ? fmt::format(" for {:g} s", *fault.length_s)
                         : std::string(" until stopped"));
}

}  // namespace gearshift::rig
