#include "gearshift/akd/akd_profile.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace gearshift::akd {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kRadPerSecondPerRpm = kTwoPi / 60.0;

constexpr std::int64_t pow10(int exponent) noexcept {
  std::int64_t value = 1;
  for (int i = 0; i < exponent; ++i) {
    value *= 10;
  }
  return value;
}

struct FaultEntry {
  std::uint16_t number;
  const char* text;
  // 0x603F the fault is reported with; 0: the code of its group.
  std::uint16_t error_code;
};

// AKD fault numbers (the panel shows F<number>) and their texts [AKD-UG],
// sorted by number. The 0x603F codes are assumptions: the CiA 402 /
// DRIVECOM codes of the matching meaning (0x3210 DC link over-voltage,
// 0x3220 under-voltage, 0x4310 motor excess temperature, 0x2310 over
// current, 0x7300 sensor, 0x8100 communication, 0x9000 external), not
// read from an AKD.
//
// Verified against the AKD fault card (AKD User Guide fault table): 404-432.
// Verified against Kollmorgen's own pages: 602 (support forum, "F602 (Safe
// torque off)") and 706 (AKD webhelp, FAULT706.ACTION: "triggered if the
// fieldbus master stops sending cyclic set points").
// Recalled from the AKD User Guide, NOT verified against a stored copy:
// every other entry (101-303, 401-403, 501-531, 601, 603, 701-703). Check
// them against the fault list of the installed firmware.
constexpr FaultEntry kFaults[] = {
    {101, "Firmware incompatible", 0x6100},              // recalled
    {102, "Resident firmware failed", 0x6100},           // recalled
    {103, "Resident FPGA failed", 0x5000},               // recalled
    {104, "Operational FPGA failed", 0x5000},            // recalled
    {105, "Non-volatile memory stamp invalid", 0x5000},  // recalled
    {106, "Non-volatile memory data invalid", 0x5000},   // recalled
    {121, "Homing error", 0x6100},                       // recalled
    {123, "Invalid motion task", 0x6100},                // recalled
    {125, "Fieldbus synchronization lost", 0x8100},      // recalled
    {201, "Internal RAM failed", 0x5000},                // recalled
    {202, "External RAM failed", 0x5000},                // recalled
    {203, "Code integrity failed", 0x5000},              // recalled
    {301, "Motor overheated", 0x4310},                   // recalled
    {302, "Over speed", 0x8400},                         // recalled
    {303, "Runaway", 0x8400},                            // recalled
    {401, "Failed to set feedback type", 0x7300},        // recalled
    {402, "Analog signal amplitude fault", 0x7300},      // recalled
    {403, "EnDat communication fault", 0x7300},          // recalled
    {404, "Illegal Hall state (111, 000)", 0x7300},
    {405, "BiSS watchdog fault", 0x7300},
    {406, "BiSS multi cycle fault", 0x7300},
    {407, "BiSS sensor fault", 0x7300},
    {408, "SFD feedback fault", 0x7300},
    {409, "SFD feedback fault", 0x7300},
    {410, "SFD feedback fault", 0x7300},
    {411, "SFD feedback fault", 0x7300},
    {412, "SFD feedback fault", 0x7300},
    {413, "SFD feedback fault", 0x7300},
    {414, "SFD feedback fault", 0x7300},
    {415, "SFD feedback fault", 0x7300},
    {416, "SFD feedback fault", 0x7300},
    {417, "Broken wire in primary feedback", 0x7300},
    {418, "Primary feedback power supply", 0x7300},
    {419, "Encoder init procedure failed", 0x7300},
    {420, "FB3 EnDat communication fault", 0x7300},
    {421, "SFD resolver sensor fault", 0x7300},
    {423, "NV failure - extended multiturn", 0x7300},
    {424, "Resolver amplitude low", 0x7300},
    {425, "Resolver amplitude high", 0x7300},
    {426, "Resolver error", 0x7300},
    {427, "Analog low", 0x7300},
    {428, "Analog high", 0x7300},
    {429, "Incremental low", 0x7300},
    {430, "Incremental high", 0x7300},
    {431, "Secondary feedback Hall error", 0x7300},
    {432, "Communication fault (secondary feedback)", 0x7300},
    {501, "Bus over voltage", 0x3210},              // recalled
    {502, "Bus under voltage", 0x3220},             // recalled
    {503, "Bus capacitor overload", 0x3200},        // recalled
    {519, "Regen short circuit", 0x3200},           // recalled
    {521, "Regen over power", 0x3200},              // recalled
    {523, "Bus over voltage FPGA", 0x3210},         // recalled
    {524, "Drive foldback", 0x2300},                // recalled
    {525, "Output over current", 0x2310},           // recalled
    {526, "Current sensor short circuit", 0x2300},  // recalled
    {531, "Power stage fault", 0x5400},             // recalled
    {601, "Modbus data rate too high", 0x8100},     // recalled
    {602, "Safe torque off", 0x9000},
    {603, "OPMODE incompatible with CMDSOURCE", 0x6320},                    // recalled
    {701, "Fieldbus runtime", 0x8100},                                      // recalled
    {702, "Fieldbus communication lost", 0x8100},                           // recalled
    {703, "Emergency timeout occurred while axis should disable", 0x8000},  // recalled
    {706, "Fieldbus cyclic setpoints missing", 0x8100},
};

const FaultEntry* find_fault(std::uint16_t fault_number) noexcept {
  for (const FaultEntry& entry : kFaults) {
    if (entry.number == fault_number) {
      return &entry;
    }
  }
  return nullptr;
}

}  // namespace

std::optional<InterpolationPeriod> interpolation_period(std::int64_t cycle_ns) noexcept {
  if (cycle_ns < kMinCycleNs || cycle_ns > kMaxCycleNs) {
    return std::nullopt;
  }
  // period = units * 10^index s = units * 10^(index + 9) ns: try the largest
  // index first, so that each period has one encoding (1 ms is 1, -3, never
  // 10, -4 or 100, -5).
  for (int index = 0; index >= -9; --index) {
    const std::int64_t step_ns = pow10(index + 9);
    if (cycle_ns % step_ns == 0 && cycle_ns / step_ns <= std::numeric_limits<std::uint8_t>::max()) {
      return InterpolationPeriod{static_cast<std::uint8_t>(cycle_ns / step_ns),
                                 static_cast<std::int8_t>(index)};
    }
  }
  return std::nullopt;
}

std::optional<std::int64_t> cycle_ns(InterpolationPeriod period) noexcept {
  // Any encoding of a period in range decodes (250 us is 25, -5 and also
  // 250, -6): the drive is written the canonical one, but reads any.
  if (period.index > 0 || period.index < -18) {
    return std::nullopt;
  }
  std::int64_t ns = 0;
  if (period.index >= -9) {
    ns = static_cast<std::int64_t>(period.units) * pow10(period.index + 9);
  } else {
    const std::int64_t divisor = pow10(-9 - period.index);
    if (period.units % divisor != 0) {
      return std::nullopt;
    }
    ns = period.units / divisor;
  }
  if (ns < kMinCycleNs || ns > kMaxCycleNs) {
    return std::nullopt;
  }
  return ns;
}

std::int16_t torque_per_mille(double motor_torque_nm, const Scaling& scaling,
                              std::uint16_t max_per_mille) noexcept {
  if (!std::isfinite(motor_torque_nm) || !std::isfinite(scaling.rated_torque_nm) ||
      scaling.rated_torque_nm <= 0.0) {
    return 0;
  }
  const double limit = std::min<double>(max_per_mille, std::numeric_limits<std::int16_t>::max());
  const double per_mille =
      std::clamp(motor_torque_nm / scaling.rated_torque_nm * 1000.0, -limit, limit);
  return static_cast<std::int16_t>(std::lround(per_mille));
}

double torque_nm(std::int16_t per_mille, const Scaling& scaling) noexcept {
  return static_cast<double>(per_mille) / 1000.0 * scaling.rated_torque_nm;
}

double position_rad(std::int32_t counts, const Scaling& scaling) noexcept {
  if (!(scaling.counts_per_rev > 0.0)) {
    return 0.0;
  }
  return static_cast<double>(counts) / scaling.counts_per_rev * kTwoPi;
}

double velocity_rad_s(std::int32_t units, const Scaling& scaling) noexcept {
  return static_cast<double>(units) * scaling.velocity_rpm_per_unit * kRadPerSecondPerRpm;
}

std::int32_t velocity_units(double rad_s, const Scaling& scaling) noexcept {
  if (!std::isfinite(rad_s) || !std::isfinite(scaling.velocity_rpm_per_unit) ||
      scaling.velocity_rpm_per_unit <= 0.0) {
    return 0;
  }
  constexpr double kMax = std::numeric_limits<std::int32_t>::max();
  constexpr double kMin = std::numeric_limits<std::int32_t>::min();
  const double units =
      std::clamp(rad_s / kRadPerSecondPerRpm / scaling.velocity_rpm_per_unit, kMin, kMax);
  return static_cast<std::int32_t>(std::llround(units));
}

const char* fault_text(std::uint16_t fault_number) noexcept {
  const FaultEntry* entry = find_fault(fault_number);
  return entry != nullptr ? entry->text : nullptr;
}

std::uint16_t error_code_for_fault(std::uint16_t fault_number) noexcept {
  if (fault_number == 0) {
    return 0x0000;
  }
  if (const FaultEntry* entry = find_fault(fault_number)) {
    return entry->error_code;
  }
  // Assumption: a number not in the table gets the class code of its
  // hundred [CiA301], as the AKD groups its faults by hundreds.
  switch (fault_number / 100) {
    case 1:
      return 0x6000;  // firmware, configuration, motion: device software
    case 2:
      return 0x5000;  // memory, internal sensors: device hardware
    case 3:
      return 0x7100;  // motor and brake: additional modules (CiA 402: motor)
    case 4:
      return 0x7300;  // feedback: sensor
    case 5:
      return 0x3200;  // power stage and bus: voltage inside the device
    case 6:
      return 0x6000;  // device software
    case 7:
      return 0x8100;  // fieldbus: communication
    default:
      return 0x1000;  // generic
  }
}

const char* error_code_class(std::uint16_t error_code) noexcept {
  // The classes of CiA 301's emergency error codes (the high byte).
  const unsigned high = error_code >> 8U;
  switch (error_code >> 12U) {
    case 0x0:
      return high == 0x00 ? "no error" : "reserved";
    case 0x1:
      return "generic";
    case 0x2:
      return "current";
    case 0x3:
      return "voltage";
    case 0x4:
      return "temperature";
    case 0x5:
      return "device hardware";
    case 0x6:
      return "device software";
    case 0x7:
      return "additional modules";
    case 0x8:
      if (high == 0x81) {
        return "communication";
      }
      return high == 0x82 ? "protocol" : "monitoring";
    case 0x9:
      return "external";
    case 0xF:
      return high == 0xFF ? "device specific" : "additional functions";
    default:
      break;
  }
  return "reserved";
}

}  // namespace gearshift::akd
