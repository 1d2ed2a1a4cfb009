// What a WireRunner serves on a transport: frames processed in place as a
// line of slaves would, and the time that passes between frames (watchdogs,
// EEPROM, SYNC0). A SlaveChain is one; a simulated rig that owns a chain
// and the machine behind its drives is another. Both calls are real-time
// safe.
#pragma once

#include <cstdint>

#include "gearshift/ethercat/transport.hpp"

namespace gearshift::ethercat::sim {

class ServedSlaves : public FrameProcessor {
 public:
  // Time passes without a frame.
  virtual void advance(std::int64_t now_ns) noexcept = 0;
};

}  // namespace gearshift::ethercat::sim
