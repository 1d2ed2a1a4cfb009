// Telling a frame received from the slaves apart: the reply to the frame the
// master is waiting for, a late reply to one it sent earlier (its index is in
// the same index range but not the current one), or a foreign frame (not
// processed by any ESC, malformed, another master's, a stray). Shared by the
// link's transactions and the cyclic exchange; no allocation.
#pragma once

#include <cstdint>
#include <span>

#include "gearshift/ethercat/frame.hpp"

namespace gearshift::ethercat::master {

enum class ReplyKind : std::uint8_t { match, late, foreign };

// A range of datagram indices one sender uses: [first, first + count).
struct IndexRange {
  std::uint8_t first = 0;
  std::uint8_t count = 0;
  constexpr bool contains(std::uint8_t index) const noexcept {
    return static_cast<std::uint8_t>(index - first) < count;
  }
};

// `received` is parsed into `reply`; it matches when it comes from this
// master's source address, went through an ESC and holds the datagrams of
// `sent` (same count, commands, indices and lengths) in order, with every NOP
// datagram's data as sent. No ESC touches a NOP (ETG.1000.4, command 0), so
// a NOP carrying a number of the sender's (the cyclic exchange's cycle) tells
// the reply to this frame from one to a frame sent a whole index range
// earlier: the 128 cyclic indices come round again after 128 cycles, 32 ms at
// 4 kHz, and a reply held that long in a queue is late, not this cycle's.
ReplyKind classify_reply(std::span<std::uint8_t> received, DatagramList& reply,
                         const DatagramList& sent, IndexRange range) noexcept;

}  // namespace gearshift::ethercat::master
