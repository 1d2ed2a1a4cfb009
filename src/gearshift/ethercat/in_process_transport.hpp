// A transport wired straight to a FrameProcessor (the simulated slaves) in
// the same process: a frame sent is processed at once and its reply queued,
// so unit tests of the master are deterministic and need no network. Faults
// of the wire are injected here: a dropped or late reply, a link that is down.
// Not thread-safe: one thread at a time sends and receives (with the
// EtherCAT device, the one that runs the cycles; the device hands them from
// its keep-alive thread to the control thread and back, in order), and the
// slaves run inside that thread's send.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "gearshift/ethercat/frame.hpp"
#include "gearshift/ethercat/transport.hpp"

namespace gearshift::ethercat {

class InProcessTransport final : public Transport {
 public:
  static constexpr std::size_t kQueueFrames = 8;

  explicit InProcessTransport(FrameProcessor& slaves) noexcept : slaves_(slaves) {}

  TransportStatus send(std::span<const std::uint8_t> frame) noexcept override;
  // Never waits: the reply of a frame sent is already queued, or it never comes.
  ReceiveResult receive(std::span<std::uint8_t> buffer, std::int64_t deadline_ns) noexcept override;

  // The slaves' time: the monotonic clock unless a test sets its own.
  void use_manual_time(std::int64_t now_ns) noexcept {
    manual_time_ = true;
    now_ns_ = now_ns;
  }
  void advance_time(std::int64_t dt_ns) noexcept { now_ns_ += dt_ns; }

  // Fault injection.
  void drop_replies(std::size_t count) noexcept { drop_count_ = count; }
  // The replies to the next `count` frames are held back and delivered after
  // the reply to the frame that follows them (a late frame).
  void delay_replies(std::size_t count) noexcept { delay_count_ = count; }
  void set_link_up(bool up) noexcept { link_up_ = up; }
  // A reply held back by delay_replies() arrives now, without another frame.
  void release_held_reply() noexcept;
  // A frame the slaves did not send (another master, a stray) is queued.
  void inject_frame(std::span<const std::uint8_t> frame) noexcept;

  std::size_t frames_sent() const noexcept { return frames_sent_; }

 private:
  struct Slot {
    std::array<std::uint8_t, kMaxFrameBytes> bytes{};
    std::size_t size = 0;
  };
  bool push(std::span<const std::uint8_t> frame) noexcept;

  FrameProcessor& slaves_;
  std::array<Slot, kQueueFrames> queue_{};
  std::size_t head_ = 0;
  std::size_t count_ = 0;
  Slot held_{};
  bool holding_ = false;
  Slot work_{};
  bool manual_time_ = false;
  std::int64_t now_ns_ = 0;
  std::size_t drop_count_ = 0;
  std::size_t delay_count_ = 0;
  bool link_up_ = true;
  std::size_t frames_sent_ = 0;
};

}  // namespace gearshift::ethercat
