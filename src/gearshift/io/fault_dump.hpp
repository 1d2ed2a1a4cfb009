// The fault dump (as libfranka's ControlException::log): when a fault
// latches, the last cycles of state and command up to and including the one
// that faulted (control::ControlLoop::fault_history) go to a CSV file with the
// telemetry log's columns (docs/telemetry.md) after '#' lines naming the cause:
//   # gearshift fault dump
//   # fault: velocity_limit
//   # cycles: 512
//   # <key>: <value>     (any metadata the caller adds: device, gearbox, ...)
//   tick,time_s,...      (the telemetry header, then one row per cycle)
// Values may be non-finite ("nan", "inf"): the cycle that faulted on a NaN
// shows it. Written off the tick, through <path>.partial and a rename.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "gearshift/control/fault.hpp"
#include "gearshift/control/telemetry.hpp"

namespace gearshift::io {

using DumpMetadata = std::vector<std::pair<std::string, std::string>>;

// Throws InputError(path, ...) if the file cannot be written.
void write_fault_dump(const std::string& path, control::FaultCause cause,
                      const std::vector<control::TelemetrySample>& cycles,
                      const DumpMetadata& metadata = {});

struct FaultDump {
  control::FaultCause cause{control::FaultCause::None};
  DumpMetadata metadata;                  // the '#' lines after the cause and count
  std::vector<std::string> header;        // the telemetry columns
  std::vector<std::vector<double>> rows;  // one per cycle, header.size() values each
};

// Parses a dump back (tests, tools). Throws InputError("<path>:<line>", ...)
// for a missing or unknown cause, a wrong header, a row of the wrong length
// or a field that is not a number, or a cycle count that does not match.
FaultDump read_fault_dump(const std::string& path);

}  // namespace gearshift::io
