#include "gearshift/ethercat_master/sdo_client.hpp"

#include <algorithm>

#include <fmt/format.h>

namespace gearshift::ethercat::master {

namespace {

std::string_view kind_name(SdoKind kind) {
  switch (kind) {
    case SdoKind::download_response:
      return "download response";
    case SdoKind::download_segment_response:
      return "download segment response";
    case SdoKind::upload_expedited_response:
    case SdoKind::upload_normal_response:
      return "upload response";
    case SdoKind::upload_segment_response:
      return "upload segment response";
    case SdoKind::abort:
      return "abort";
    default:
      break;
  }
  return "request";
}

}  // namespace

std::string describe(SdoAddress address) {
  return fmt::format("{}:{:02X}", hex(address.index, 4), address.subindex);
}

void SdoClient::check_size(SdoAddress address, std::size_t got, std::size_t expected) const {
  if (got != expected) {
    throw Error(fmt::format("{}: SDO upload {} returned {} bytes, expected {}",
                            slave_label(mailbox_.slave()), describe(address), got, expected));
  }
}

SdoMessage SdoClient::exchange(const char* what, SdoAddress address, SdoKind expected,
                               SdoKind alternative) {
  mailbox_.send();
  const std::span<const std::uint8_t> reply = mailbox_.receive();
  SdoMessage message;
  const MailboxError error = decode_sdo_response(reply, message);
  const std::string prefix =
      fmt::format("{}: SDO {} {}", slave_label(mailbox_.slave()), what, describe(address));
  if (error != MailboxError::none) {
    throw Error(fmt::format("{}: malformed reply: {}", prefix, mailbox_error_text(error)));
  }
  if (message.kind == SdoKind::abort) {
    throw Error(fmt::format("{} aborted: {} {}", prefix, hex(message.abort_code, 8),
                            sdo_abort_text(message.abort_code)),
                0, message.abort_code);
  }
  if (message.kind != expected && message.kind != alternative) {
    throw Error(fmt::format("{}: the slave sent a {} instead of a {}", prefix,
                            kind_name(message.kind), kind_name(expected)));
  }
  const bool initiate =
      expected == SdoKind::download_response || expected == SdoKind::upload_expedited_response;
  if (initiate && message.address != address) {
    throw Error(fmt::format("{}: the reply is for {}", prefix, describe(message.address)));
  }
  return message;
}

std::vector<std::uint8_t> SdoClient::upload(SdoAddress address, bool complete_access) {
  const std::size_t bytes = encode_sdo_upload_initiate(mailbox_.outgoing(), mailbox_.next_counter(),
                                                       address, complete_access);
  if (bytes == 0) {
    throw Error(
        fmt::format("{}: mailbox too small for an SDO request", slave_label(mailbox_.slave())));
  }
  const SdoMessage first = exchange("upload", address, SdoKind::upload_expedited_response,
                                    SdoKind::upload_normal_response);
  std::vector<std::uint8_t> data(first.data.begin(), first.data.end());
  if (first.kind == SdoKind::upload_expedited_response) {
    return data;
  }
  const std::size_t total = first.complete_size;
  if (total > kMaxUploadBytes) {
    throw Error(fmt::format("{}: SDO upload {} announces {} bytes, more than the {} accepted",
                            slave_label(mailbox_.slave()), describe(address), total,
                            kMaxUploadBytes));
  }
  if (data.size() > total) {
    data.resize(total);
  }
  bool toggle = false;
  // Every segment carries at least one byte, so at most `total` segments.
  for (std::size_t segment = 0; data.size() < total && segment <= total; ++segment) {
    encode_sdo_upload_segment_request(mailbox_.outgoing(), mailbox_.next_counter(), toggle);
    const SdoMessage part = exchange("upload", address, SdoKind::upload_segment_response);
    if (part.toggle != toggle) {
      throw Error(fmt::format("{}: SDO upload {}: segment toggle bit did not alternate",
                              slave_label(mailbox_.slave()), describe(address)));
    }
    const std::size_t room = total - data.size();
    data.insert(data.end(), part.data.begin(),
                part.data.begin() + static_cast<std::ptrdiff_t>(std::min(room, part.data.size())));
    if (part.last_segment) {
      break;
    }
    toggle = !toggle;
  }
  if (data.size() != total) {
    throw Error(fmt::format("{}: SDO upload {} ended after {} of {} bytes",
                            slave_label(mailbox_.slave()), describe(address), data.size(), total));
  }
  return data;
}

void SdoClient::download(SdoAddress address, std::span<const std::uint8_t> data,
                         bool complete_access) {
  const EncodedSdo first = encode_sdo_download_initiate(
      mailbox_.outgoing(), mailbox_.next_counter(), address, data, complete_access);
  if (first.message_bytes == 0) {
    throw Error(
        fmt::format("{}: mailbox too small for an SDO request", slave_label(mailbox_.slave())));
  }
  exchange("download", address, SdoKind::download_response);
  std::span<const std::uint8_t> remaining = data.subspan(first.data_bytes);
  bool toggle = false;
  while (!remaining.empty()) {
    const EncodedSdo segment = encode_sdo_download_segment(
        mailbox_.outgoing(), mailbox_.next_counter(), toggle, remaining);
    const SdoMessage reply = exchange("download", address, SdoKind::download_segment_response);
    if (reply.toggle != toggle) {
      throw Error(fmt::format("{}: SDO download {}: segment toggle bit did not alternate",
                              slave_label(mailbox_.slave()), describe(address)));
    }
    remaining = remaining.subspan(segment.data_bytes);
    toggle = !toggle;
  }
}

std::string SdoClient::read_string(SdoAddress address) {
  const std::vector<std::uint8_t> bytes = upload(address);
  const auto end = std::find(bytes.begin(), bytes.end(), std::uint8_t{0});
  return {bytes.begin(), end};
}

void SdoClient::write_string(SdoAddress address, const std::string& text) {
  const auto* begin = reinterpret_cast<const std::uint8_t*>(text.data());
  download(address, std::span<const std::uint8_t>(begin, text.size()));
}

}  // namespace gearshift::ethercat::master
