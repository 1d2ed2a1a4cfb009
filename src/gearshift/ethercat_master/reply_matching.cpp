#include "gearshift/ethercat_master/reply_matching.hpp"

#include <algorithm>

namespace gearshift::ethercat::master {

namespace {

// The master's source address, whether or not an ESC has set its bit on the
// way: a frame from another source (another master, a stray) is foreign.
// (The master's own address already has that bit set, so the bit alone
// cannot tell a returned frame from one that never passed an ESC.)
bool from_this_master(std::span<const std::uint8_t> frame) noexcept {
  MacAddress source = frame_source(frame);
  source[0] = static_cast<std::uint8_t>(source[0] | kProcessedSourceBit);
  MacAddress own = kMasterMac;
  own[0] = static_cast<std::uint8_t>(own[0] | kProcessedSourceBit);
  return source == own;
}

}  // namespace

ReplyKind classify_reply(std::span<std::uint8_t> received, DatagramList& reply,
                         const DatagramList& sent, IndexRange range) noexcept {
  if (parse_frame(received, reply) != FrameError::none || !frame_was_processed(received) ||
      !from_this_master(received) || sent.count == 0) {
    return ReplyKind::foreign;
  }
  const bool same_shape = [&] {
    if (reply.count != sent.count) {
      return false;
    }
    for (std::size_t i = 0; i < sent.count; ++i) {
      if (reply[i].command_code() != sent[i].command_code() ||
          reply[i].index() != sent[i].index() || reply[i].length() != sent[i].length()) {
        return false;
      }
    }
    return true;
  }();
  if (same_shape) {
    for (std::size_t i = 0; i < sent.count; ++i) {
      if (sent[i].command_code() == static_cast<std::uint8_t>(Command::nop)) {
        const std::span<const std::uint8_t> mine = sent[i].data();
        const std::span<const std::uint8_t> back = reply[i].data();
        if (!std::equal(mine.begin(), mine.end(), back.begin(), back.end())) {
          return ReplyKind::late;
        }
      }
    }
    return ReplyKind::match;
  }
  if (range.contains(reply[0].index()) && reply[0].index() != sent[0].index()) {
    return ReplyKind::late;
  }
  return ReplyKind::foreign;
}

}  // namespace gearshift::ethercat::master
