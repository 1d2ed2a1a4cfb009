#include "gearshift/ethercat/in_process_transport.hpp"

#include <algorithm>

namespace gearshift::ethercat {

bool InProcessTransport::push(std::span<const std::uint8_t> frame) noexcept {
  if (count_ == kQueueFrames || frame.size() > kMaxFrameBytes) {
    return false;
  }
  Slot& slot = queue_[(head_ + count_) % kQueueFrames];
  std::copy(frame.begin(), frame.end(), slot.bytes.begin());
  slot.size = frame.size();
  ++count_;
  return true;
}

void InProcessTransport::inject_frame(std::span<const std::uint8_t> frame) noexcept { push(frame); }

void InProcessTransport::release_held_reply() noexcept {
  if (holding_) {
    holding_ = false;
    push(std::span<const std::uint8_t>(held_.bytes.data(), held_.size));
  }
}

TransportStatus InProcessTransport::send(std::span<const std::uint8_t> frame) noexcept {
  if (!link_up_) {
    return TransportStatus::link_down;
  }
  if (frame.size() > kMaxFrameBytes) {
    return TransportStatus::error;
  }
  ++frames_sent_;
  std::copy(frame.begin(), frame.end(), work_.bytes.begin());
  work_.size = frame.size();
  const std::int64_t now = manual_time_ ? now_ns_ : monotonic_now_ns();
  const bool returned =
      slaves_.process_frame(std::span<std::uint8_t>(work_.bytes.data(), work_.size), now);
  if (!returned) {
    return TransportStatus::ok;
  }
  if (drop_count_ > 0) {
    --drop_count_;
    return TransportStatus::ok;
  }
  if (delay_count_ > 0 && !holding_) {
    --delay_count_;
    held_ = work_;
    holding_ = true;
    return TransportStatus::ok;
  }
  push(std::span<const std::uint8_t>(work_.bytes.data(), work_.size));
  if (holding_) {
    holding_ = false;
    push(std::span<const std::uint8_t>(held_.bytes.data(), held_.size));
  }
  return TransportStatus::ok;
}

ReceiveResult InProcessTransport::receive(std::span<std::uint8_t> buffer,
                                          std::int64_t /*deadline_ns*/) noexcept {
  if (!link_up_) {
    return {TransportStatus::link_down, 0};
  }
  if (count_ == 0) {
    return {TransportStatus::timeout, 0};
  }
  const Slot& slot = queue_[head_];
  head_ = (head_ + 1) % kQueueFrames;
  --count_;
  if (slot.size > buffer.size()) {
    return {TransportStatus::error, 0};
  }
  std::copy_n(slot.bytes.begin(), slot.size, buffer.begin());
  return {TransportStatus::ok, slot.size};
}

}  // namespace gearshift::ethercat
