// How frames reach the wire: one interface for the raw socket on a network
// interface and for the in-process chain of simulated slaves. Both are used
// from the bus cycle, so neither may allocate, lock or wait past a deadline.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace gearshift::ethercat {

constexpr std::int64_t kNsPerSecond = 1'000'000'000;

// CLOCK_MONOTONIC in ns: the time base of every receive deadline.
std::int64_t monotonic_now_ns() noexcept;

enum class TransportStatus : std::uint8_t {
  ok,
  timeout,    // no frame before the deadline
  link_down,  // the interface has no carrier or is down
  error,      // any other failure of the socket
};

std::string_view transport_status_name(TransportStatus status) noexcept;

struct ReceiveResult {
  TransportStatus status = TransportStatus::timeout;
  std::size_t size = 0;  // bytes copied into the buffer when ok
};

class Transport {
 public:
  virtual ~Transport() = default;
  // Sends one Ethernet frame (without FCS).
  virtual TransportStatus send(std::span<const std::uint8_t> frame) noexcept = 0;
  // Returns the next EtherCAT frame that arrives before `deadline_ns`
  // (monotonic), copied into `buffer` (at least kMaxFrameBytes), or timeout.
  // Frames the master sent itself are never returned.
  virtual ReceiveResult receive(std::span<std::uint8_t> buffer,
                                std::int64_t deadline_ns) noexcept = 0;
};

// What sits on the other end of the wire: processes a frame in place as the
// chain of slaves would (at the slaves' local time `now_ns`). Returns false
// when the frame does not come back (a broken chain).
class FrameProcessor {
 public:
  virtual ~FrameProcessor() = default;
  virtual bool process_frame(std::span<std::uint8_t> frame, std::int64_t now_ns) noexcept = 0;
};

}  // namespace gearshift::ethercat
