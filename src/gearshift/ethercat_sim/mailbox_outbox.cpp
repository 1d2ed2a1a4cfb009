#include "gearshift/ethercat_sim/mailbox_outbox.hpp"

#include <algorithm>

namespace gearshift::ethercat::sim {

MailboxOutbox::MailboxOutbox(std::size_t slots, std::size_t message_bytes)
    : message_bytes_(message_bytes),
      storage_(std::max<std::size_t>(slots, 1) * message_bytes, 0),
      sizes_(std::max<std::size_t>(slots, 1), 0) {}

std::span<std::uint8_t> MailboxOutbox::reserve() noexcept {
  if (count_ == sizes_.size()) {
    ++dropped_;
    return {};
  }
  const std::size_t slot = (head_ + count_) % sizes_.size();
  return std::span<std::uint8_t>(storage_).subspan(slot * message_bytes_, message_bytes_);
}

void MailboxOutbox::commit(std::size_t bytes) noexcept {
  if (count_ == sizes_.size() || bytes == 0) {
    return;
  }
  sizes_[(head_ + count_) % sizes_.size()] = std::min(bytes, message_bytes_);
  ++count_;
}

std::span<const std::uint8_t> MailboxOutbox::front() const noexcept {
  if (count_ == 0) {
    return {};
  }
  return std::span<const std::uint8_t>(storage_).subspan(head_ * message_bytes_, sizes_[head_]);
}

void MailboxOutbox::pop() noexcept {
  if (count_ > 0) {
    head_ = (head_ + 1) % sizes_.size();
    --count_;
  }
}

void MailboxOutbox::clear() noexcept {
  head_ = 0;
  count_ = 0;
}

}  // namespace gearshift::ethercat::sim
