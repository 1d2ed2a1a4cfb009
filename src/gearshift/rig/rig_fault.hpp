// Faults the simulated rig injects on request, from text a user types
// (`gearshift rig IFNAME --fault SPEC`):
//   KIND[:AXIS[:CODE]]@START[+LENGTH]
// START and LENGTH in seconds on the rig's clock, which starts with the
// plan, at the first frame in which both drives are in Operation enabled;
// without LENGTH the fault lasts until the rig is stopped. AXIS is
// `selection` or `engagement`; without it the fault strikes both drives.
//   drive-fault[:AXIS[:CODE]]  the drive raises AKD fault CODE (default 501,
//                              "Bus over voltage"): Fault reaction active,
//                              then Fault, 0x603F and 0x2001:01 set; after
//                              LENGTH the cause is gone, and an explicit
//                              fault reset is taken
//   sto[:AXIS]                 safe torque off: the drive leaves Operation
//                              enabled without a fault and cannot be
//                              enabled again while it lasts
//   drop-frames                the rig answers no frame (the master sees
//                              them lost)
//   freeze-position[:AXIS]     0x6064 keeps its value while 0x606C still
//                              shows the motor's velocity
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace gearshift::rig {

enum class RigFaultKind : std::uint8_t {
  drive_fault,
  safe_torque_off,
  drop_frames,
  freeze_position
};

inline constexpr std::uint16_t kDefaultAkdFault = 501;
// Plausible bounds: AKD fault numbers are three digits (F101..F9xx) on the
// drive's display [AKD-UG]; a fault starts within a day of the plan.
inline constexpr std::uint16_t kMaxAkdFaultNumber = 999;
inline constexpr double kMaxFaultTimeS = 86'400.0;

struct RigFault {
  RigFaultKind kind{RigFaultKind::drop_frames};
  std::optional<std::size_t> axis;  // none: both drives (drop-frames: always none)
  std::uint16_t code{0};            // drive-fault: the AKD fault number
  double start_s{0.0};
  std::optional<double> length_s;  // none: until the rig is stopped
  std::string text;                // the spec as written
};

// The syntax above, for --help.
std::string_view rig_fault_help() noexcept;

// Parses one spec. Throws InputError("--fault", "expected ..., got 'TEXT'")
// naming the part at fault and what was expected.
RigFault parse_rig_fault(std::string_view text);

// What the fault does, for the summary: "engagement drive: AKD fault 501
// (Bus over voltage) at 1.5 s for 0.5 s".
std::string describe(const RigFault& fault);

}  // namespace gearshift::rig
