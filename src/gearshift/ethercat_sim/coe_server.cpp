#include "gearshift/ethercat_sim/coe_server.hpp"

#include <algorithm>

#include "gearshift/ethercat/wire.hpp"
#include "gearshift/ethercat_sim/pdo_mapping.hpp"

namespace gearshift::ethercat::sim {
namespace {

constexpr std::uint16_t kMailboxErrorService = 0x0001;  // ETG.1000.4 5.5, type 0 payload

}  // namespace

CoeServer::CoeServer(ObjectDictionary& dictionary, std::size_t max_pdo_bytes,
                     SlaveApplication* firmware)
    : dictionary_(dictionary),
      max_pdo_bytes_(max_pdo_bytes),
      firmware_(firmware),
      buffer_(std::max(dictionary.max_entry_bytes(), dictionary.max_object_bytes()), 0) {}

void CoeServer::reset() noexcept {
  transfer_ = Transfer::none;
  request_counter_ = 0;
}

bool CoeServer::inject_abort(std::uint16_t index, std::uint32_t code) noexcept {
  for (std::size_t i = 0; i < injected_count_; ++i) {
    if (injected_[i].index == index) {
      injected_[i].code = code;
      return true;
    }
  }
  if (injected_count_ == injected_.size()) {
    return false;
  }
  injected_[injected_count_++] = {index, code};
  return true;
}

std::uint32_t CoeServer::injected_abort(std::uint16_t index) const noexcept {
  for (std::size_t i = 0; i < injected_count_; ++i) {
    if (injected_[i].index == index) {
      return injected_[i].code;
    }
  }
  return 0;
}

std::uint8_t CoeServer::next_counter() noexcept {
  counter_ = next_mailbox_counter(counter_);
  return counter_;
}

void CoeServer::send_abort(SdoAddress address, std::uint32_t code, MailboxOutbox& outbox) noexcept {
  transfer_ = Transfer::none;
  const std::span<std::uint8_t> slot = outbox.reserve();
  if (slot.empty()) {
    return;
  }
  outbox.commit(encode_sdo_abort(slot, next_counter(), address, code));
  ++counters_.aborts_sent;
}

void CoeServer::send_mailbox_error(std::uint16_t detail, MailboxOutbox& outbox) noexcept {
  const std::span<std::uint8_t> slot = outbox.reserve();
  if (slot.size() < kMailboxHeaderBytes + 4) {
    return;
  }
  std::fill(slot.begin(), slot.end(), std::uint8_t{0});
  MailboxHeader header;
  header.length = 4;
  header.type = MailboxType::error;
  header.counter = next_counter();
  header.encode(slot.first<kMailboxHeaderBytes>());
  store_le16(slot.data() + kMailboxHeaderBytes, kMailboxErrorService);
  store_le16(slot.data() + kMailboxHeaderBytes + 2, detail);
  outbox.commit(kMailboxHeaderBytes + 4);
  ++counters_.mailbox_errors_sent;
}

void CoeServer::queue_emergency(const Emergency& emergency, MailboxOutbox& outbox) noexcept {
  const std::span<std::uint8_t> slot = outbox.reserve();
  if (slot.empty()) {
    return;
  }
  outbox.commit(encode_emergency(slot, next_counter(), emergency));
  ++counters_.emergencies_sent;
}

void CoeServer::handle(std::span<const std::uint8_t> mailbox, AlState state,
                       MailboxOutbox& outbox) noexcept {
  MailboxHeader header;
  std::span<const std::uint8_t> payload;
  const MailboxError framing = decode_mailbox(mailbox, header, payload);
  if (framing != MailboxError::none) {
    send_mailbox_error(framing == MailboxError::length_past_end ? mailbox_error::kInvalidSize
                                                                : mailbox_error::kInvalidHeader,
                       outbox);
    return;
  }
  if (header.counter != 0 && header.counter == request_counter_) {
    ++counters_.repeats_ignored;
    return;
  }
  request_counter_ = header.counter;
  if (header.type != MailboxType::coe) {
    send_mailbox_error(mailbox_error::kUnsupportedProtocol, outbox);
    return;
  }
  CoeService service{};
  if (decode_coe_service(payload, service) != MailboxError::none) {
    send_mailbox_error(mailbox_error::kInvalidSize, outbox);
    return;
  }
  if (service != CoeService::sdo_request) {
    send_mailbox_error(mailbox_error::kServiceNotSupported, outbox);
    return;
  }
  SdoMessage request;
  const MailboxError error = decode_sdo_request(mailbox, request);
  ++counters_.requests;
  if (error != MailboxError::none) {
    const SdoAddress address = payload.size() >= kCoeHeaderBytes + 4
                                   ? SdoAddress{load_le16(payload.data() + kCoeHeaderBytes + 1),
                                                payload[kCoeHeaderBytes + 3]}
                                   : SdoAddress{};
    send_abort(address, sdo_abort::kUnknownCommand, outbox);
    return;
  }
  switch (request.kind) {
    case SdoKind::download_expedited_request:
    case SdoKind::download_normal_request:
      on_download_initiate(request, state, outbox);
      return;
    case SdoKind::download_segment_request:
      on_download_segment(request, state, outbox);
      return;
    case SdoKind::upload_request:
      on_upload_initiate(request, state, outbox);
      return;
    case SdoKind::upload_segment_request:
      on_upload_segment(request, outbox);
      return;
    case SdoKind::abort:
      transfer_ = Transfer::none;  // the client gave up; no answer
      return;
    default:
      send_abort(request.address, sdo_abort::kUnknownCommand, outbox);
      return;
  }
}

std::uint32_t CoeServer::store(SdoAddress address, AlState state,
                               std::span<const std::uint8_t> data) noexcept {
  if (const std::uint32_t refused = dictionary_.check_write(address, state, data.size());
      refused != 0) {
    return refused;
  }
  if (const std::uint32_t refused = check_pdo_write(dictionary_, address, data, max_pdo_bytes_);
      refused != 0) {
    return refused;
  }
  if (firmware_ != nullptr) {
    if (const std::uint32_t refused = firmware_->check_sdo_write(address, data, state);
        refused != 0) {
      return refused;
    }
  }
  return dictionary_.write(address, state, data);
}

void CoeServer::on_download_initiate(const SdoMessage& request, AlState state,
                                     MailboxOutbox& outbox) noexcept {
  transfer_ = Transfer::none;  // a new initiate ends any transfer in progress
  if (const std::uint32_t code = injected_abort(request.address.index); code != 0) {
    send_abort(request.address, code, outbox);
    return;
  }
  if (request.complete_access) {
    send_abort(request.address, sdo_abort::kUnsupportedAccess, outbox);
    return;
  }
  const bool segmented = request.kind == SdoKind::download_normal_request &&
                         request.complete_size > request.data.size();
  if (segmented) {
    // Refuse at once what cannot be written whatever the data (no object,
    // read-only, wrong state, wrong size), before the segments come.
    if (const std::uint32_t refused =
            dictionary_.check_write(request.address, state, request.complete_size);
        refused != 0) {
      send_abort(request.address, refused, outbox);
      return;
    }
    if (request.complete_size > buffer_.size()) {
      send_abort(request.address, sdo_abort::kDataTypeTooLong, outbox);
      return;
    }
    std::copy(request.data.begin(), request.data.end(), buffer_.begin());
    transfer_ = Transfer::download;
    transfer_address_ = request.address;
    transfer_size_ = request.complete_size;
    transfer_done_ = request.data.size();
    expected_toggle_ = false;
  } else if (const std::uint32_t refused = store(request.address, state, request.data);
             refused != 0) {
    send_abort(request.address, refused, outbox);
    return;
  }
  const std::span<std::uint8_t> slot = outbox.reserve();
  if (!slot.empty()) {
    outbox.commit(encode_sdo_download_response(slot, next_counter(), request.address));
  }
}

void CoeServer::on_download_segment(const SdoMessage& request, AlState state,
                                    MailboxOutbox& outbox) noexcept {
  if (transfer_ != Transfer::download) {
    send_abort({}, sdo_abort::kUnknownCommand, outbox);
    return;
  }
  if (request.toggle != expected_toggle_) {
    send_abort(transfer_address_, sdo_abort::kToggleBitNotAlternated, outbox);
    return;
  }
  if (transfer_done_ + request.data.size() > transfer_size_) {
    send_abort(transfer_address_, sdo_abort::kDataTypeTooLong, outbox);
    return;
  }
  std::copy(request.data.begin(), request.data.end(),
            buffer_.begin() + static_cast<std::ptrdiff_t>(transfer_done_));
  transfer_done_ += request.data.size();
  expected_toggle_ = !expected_toggle_;
  if (request.last_segment) {
    if (transfer_done_ != transfer_size_) {
      send_abort(transfer_address_, sdo_abort::kDataTypeTooShort, outbox);
      return;
    }
    transfer_ = Transfer::none;
    if (const std::uint32_t refused =
            store(transfer_address_, state,
                  std::span<const std::uint8_t>(buffer_.data(), transfer_size_));
        refused != 0) {
      send_abort(transfer_address_, refused, outbox);
      return;
    }
  }
  const std::span<std::uint8_t> slot = outbox.reserve();
  if (!slot.empty()) {
    outbox.commit(encode_sdo_download_segment_response(slot, next_counter(), request.toggle));
  }
}

std::uint32_t CoeServer::collect_complete(SdoAddress address, AlState state,
                                          std::size_t& bytes) noexcept {
  bytes = 0;
  const Object* object = dictionary_.find(address.index);
  if (object == nullptr) {
    return sdo_abort::kObjectDoesNotExist;
  }
  if (address.subindex > 1) {
    return sdo_abort::kUnsupportedAccess;
  }
  if (object->code == ObjectCode::variable) {
    if (const std::uint32_t refused = dictionary_.check_read({address.index, 0}, state);
        refused != 0) {
      return refused;
    }
    const auto value = object->entries.front().value();
    std::copy(value.begin(), value.end(), buffer_.begin());
    bytes = value.size();
    return 0;
  }
  if (address.subindex == 0) {
    // Subindex 0 travels as 16 bits in complete access (ETG.1000.6 5.6.2.1.1).
    buffer_[0] = object->count();
    buffer_[1] = 0;
    bytes = 2;
  }
  for (std::uint8_t s = 1; s <= object->count(); ++s) {
    const ObjectEntry* e = object->entry(s);
    if (e == nullptr) {
      continue;
    }
    if (data_type_bytes(e->type) == 0) {
      return 0x06010004;  // complete access not supported for variable-length entries
    }
    if (const std::uint32_t refused = dictionary_.check_read({address.index, s}, state);
        refused != 0) {
      return refused;
    }
    if (bytes + e->size > buffer_.size()) {
      return sdo_abort::kOutOfMemory;
    }
    std::copy(e->value().begin(), e->value().end(),
              buffer_.begin() + static_cast<std::ptrdiff_t>(bytes));
    bytes += e->size;
  }
  return 0;
}

void CoeServer::on_upload_initiate(const SdoMessage& request, AlState state,
                                   MailboxOutbox& outbox) noexcept {
  transfer_ = Transfer::none;
  if (const std::uint32_t code = injected_abort(request.address.index); code != 0) {
    send_abort(request.address, code, outbox);
    return;
  }
  std::size_t bytes = 0;
  if (request.complete_access) {
    if (const std::uint32_t refused = collect_complete(request.address, state, bytes);
        refused != 0) {
      send_abort(request.address, refused, outbox);
      return;
    }
  } else {
    if (const std::uint32_t refused = dictionary_.check_read(request.address, state);
        refused != 0) {
      send_abort(request.address, refused, outbox);
      return;
    }
    // A copy: the value may change (inputs) while its segments are read.
    const auto value = dictionary_.find(request.address.index, request.address.subindex)->value();
    std::copy(value.begin(), value.end(), buffer_.begin());
    bytes = value.size();
  }
  const std::span<std::uint8_t> slot = outbox.reserve();
  if (slot.empty()) {
    return;
  }
  const EncodedSdo encoded = encode_sdo_upload_response(
      slot, next_counter(), request.address, std::span<const std::uint8_t>(buffer_.data(), bytes),
      request.complete_access);
  outbox.commit(encoded.message_bytes);
  if (encoded.data_bytes < bytes) {
    transfer_ = Transfer::upload;
    transfer_address_ = request.address;
    transfer_size_ = bytes;
    transfer_done_ = encoded.data_bytes;
    expected_toggle_ = false;
  }
}

void CoeServer::on_upload_segment(const SdoMessage& request, MailboxOutbox& outbox) noexcept {
  if (transfer_ != Transfer::upload) {
    send_abort({}, sdo_abort::kUnknownCommand, outbox);
    return;
  }
  if (request.toggle != expected_toggle_) {
    send_abort(transfer_address_, sdo_abort::kToggleBitNotAlternated, outbox);
    return;
  }
  const std::span<std::uint8_t> slot = outbox.reserve();
  if (slot.empty()) {
    return;
  }
  const EncodedSdo encoded = encode_sdo_upload_segment_response(
      slot, next_counter(), request.toggle,
      std::span<const std::uint8_t>(buffer_.data() + transfer_done_,
                                    transfer_size_ - transfer_done_));
  outbox.commit(encoded.message_bytes);
  transfer_done_ += encoded.data_bytes;
  expected_toggle_ = !expected_toggle_;
  if (transfer_done_ >= transfer_size_) {
    transfer_ = Transfer::none;
  }
}

}  // namespace gearshift::ethercat::sim
