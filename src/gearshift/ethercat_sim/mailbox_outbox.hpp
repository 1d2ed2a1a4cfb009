// The messages a slave has for the master and that wait for its read
// mailbox (SM1) to be free: SDO responses, aborts, emergencies. A ring of
// fixed slots sized at construction; pushing onto a full ring drops the
// message and counts it (a real slave's queue is bounded too).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace gearshift::ethercat::sim {

class MailboxOutbox {
 public:
  MailboxOutbox(std::size_t slots, std::size_t message_bytes);

  // The next free slot (the read mailbox's whole size) to encode into, or
  // an empty span when every slot is taken.
  std::span<std::uint8_t> reserve() noexcept;
  // Queues the reserved slot's first `bytes` bytes (0 drops it).
  void commit(std::size_t bytes) noexcept;

  bool empty() const noexcept { return count_ == 0; }
  std::size_t size() const noexcept { return count_; }
  std::span<const std::uint8_t> front() const noexcept;
  void pop() noexcept;
  void clear() noexcept;
  std::size_t message_bytes() const noexcept { return message_bytes_; }
  std::uint64_t dropped() const noexcept { return dropped_; }

 private:
  std::size_t message_bytes_;
  std::vector<std::uint8_t> storage_;
  std::vector<std::size_t> sizes_;
  std::size_t head_ = 0;
  std::size_t count_ = 0;
  std::uint64_t dropped_ = 0;
};

}  // namespace gearshift::ethercat::sim
