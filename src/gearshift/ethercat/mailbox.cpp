#include "gearshift/ethercat/mailbox.hpp"

#include <algorithm>

#include "gearshift/ethercat/wire.hpp"

namespace gearshift::ethercat {
namespace {

// Offsets inside a mailbox message (mailbox header, CoE header, SDO body).
constexpr std::size_t kCoeOffset = kMailboxHeaderBytes;
constexpr std::size_t kSdoOffset = kCoeOffset + kCoeHeaderBytes;
constexpr std::size_t kSdoDataOffset = kSdoOffset + 4;  // the 4 data / size bytes
constexpr std::size_t kNormalDataOffset = kSdoOffset + kSdoHeaderBytes;
constexpr std::size_t kSegmentDataOffset = kSdoOffset + 1;  // after the command byte
// CoE pads every SDO message to a mailbox length of at least 10 (CoE header
// and 8 SDO bytes); a short segment carries 7 data bytes, n of them unused
// (ETG.1000.6, 5.6.2.3 / 5.6.2.5).
constexpr std::uint16_t kMinSdoLength = kCoeHeaderBytes + kSdoHeaderBytes;
constexpr std::size_t kSegmentMinDataBytes = 7;
constexpr std::size_t kExpeditedMaxBytes = 4;

// Command specifiers (bits 5-7 of the SDO command byte, CiA 301, 7.2.4.3).
constexpr std::uint8_t kSpecifierShift = 5;
constexpr std::uint8_t kClientDownloadSegment = 0;
constexpr std::uint8_t kClientDownloadInitiate = 1;
constexpr std::uint8_t kClientUploadInitiate = 2;
constexpr std::uint8_t kClientUploadSegment = 3;
constexpr std::uint8_t kServerUploadSegment = 0;
constexpr std::uint8_t kServerDownloadSegment = 1;
constexpr std::uint8_t kServerUploadInitiate = 2;
constexpr std::uint8_t kServerDownloadInitiate = 3;
constexpr std::uint8_t kAbortSpecifier = 4;

// Flags of the command byte.
constexpr std::uint8_t kSizeIndicated = 0x01;   // initiate: s
constexpr std::uint8_t kExpedited = 0x02;       // initiate: e
constexpr std::uint8_t kCompleteAccess = 0x10;  // initiate (CoE only)
constexpr std::uint8_t kToggle = 0x10;          // segments
constexpr std::uint8_t kLastSegment = 0x01;     // segments: c

constexpr std::uint8_t specifier_bits(std::uint8_t specifier) noexcept {
  return static_cast<std::uint8_t>(specifier << kSpecifierShift);
}

// The command byte of a segment request or response without data.
constexpr std::uint8_t toggled(std::uint8_t specifier, bool toggle) noexcept {
  return static_cast<std::uint8_t>(specifier_bits(specifier) | (toggle ? kToggle : 0));
}

// Writes the mailbox and CoE headers of a message with `length` bytes after
// the mailbox header, and zeroes the rest of `out` (the whole mailbox is
// written to the slave, so no stale bytes of an earlier message remain).
void write_headers(std::span<std::uint8_t> out, std::uint8_t counter, std::uint16_t length,
                   CoeService service) noexcept {
  MailboxHeader header;
  header.length = length;
  header.type = MailboxType::coe;
  header.counter = counter;
  header.encode(out.first<kMailboxHeaderBytes>());
  store_le16(out.data() + kCoeOffset,
             static_cast<std::uint16_t>(static_cast<unsigned>(service) << 12));
  std::fill(out.begin() + kSdoOffset, out.end(), std::uint8_t{0});
}

// An SDO message with the 8-byte body: command, index, subindex, 4 bytes.
std::size_t encode_plain(std::span<std::uint8_t> out, std::uint8_t counter, CoeService service,
                         std::uint8_t command, SdoAddress address,
                         std::uint32_t value = 0) noexcept {
  if (out.size() < kMinMailboxBytes) {
    return 0;
  }
  write_headers(out, counter, kMinSdoLength, service);
  out[kSdoOffset] = command;
  store_le16(out.data() + kSdoOffset + 1, address.index);
  out[kSdoOffset + 3] = address.subindex;
  store_le32(out.data() + kSdoDataOffset, value);
  return kMinMailboxBytes;
}

// An initiate message carrying `data`: expedited for 1..4 bytes, otherwise
// with the complete size and the part that fits after the SDO header.
EncodedSdo encode_initiate(std::span<std::uint8_t> out, std::uint8_t counter, CoeService service,
                           std::uint8_t specifier, SdoAddress address,
                           std::span<const std::uint8_t> data, bool complete_access) noexcept {
  if (out.size() < kMinMailboxBytes) {
    return {};
  }
  const std::uint8_t access = complete_access ? kCompleteAccess : 0;
  if (!data.empty() && data.size() <= kExpeditedMaxBytes) {
    const auto unused = static_cast<std::uint8_t>(kExpeditedMaxBytes - data.size());
    const auto command = static_cast<std::uint8_t>(specifier_bits(specifier) | access |
                                                   (unused << 2) | kExpedited | kSizeIndicated);
    const std::size_t bytes = encode_plain(out, counter, service, command, address);
    std::copy(data.begin(), data.end(), out.begin() + kSdoDataOffset);
    return {bytes, data.size()};
  }
  const std::size_t room = out.size() - kNormalDataOffset;
  const std::size_t carried = std::min(data.size(), room);
  const auto command =
      static_cast<std::uint8_t>(specifier_bits(specifier) | access | kSizeIndicated);
  encode_plain(out, counter, service, command, address, static_cast<std::uint32_t>(data.size()));
  std::copy_n(data.begin(), carried, out.begin() + kNormalDataOffset);
  const auto length = static_cast<std::uint16_t>(kMinSdoLength + carried);
  store_le16(out.data(), length);
  return {kMailboxHeaderBytes + length, carried};
}

// A download or upload segment: as many bytes as fit, padded to 7 with the
// number of unused bytes in bits 1-3 when fewer than 7 remain.
EncodedSdo encode_segment(std::span<std::uint8_t> out, std::uint8_t counter, CoeService service,
                          std::uint8_t specifier, bool toggle,
                          std::span<const std::uint8_t> remaining) noexcept {
  if (out.size() < kMinMailboxBytes) {
    return {};
  }
  const std::size_t room = out.size() - kSegmentDataOffset;
  const std::size_t carried = std::min(remaining.size(), room);
  const bool last = carried == remaining.size();
  const std::size_t unused = carried < kSegmentMinDataBytes ? kSegmentMinDataBytes - carried : 0;
  const auto length = static_cast<std::uint16_t>(kCoeHeaderBytes + 1 + carried + unused);
  write_headers(out, counter, length, service);
  out[kSdoOffset] = static_cast<std::uint8_t>(specifier_bits(specifier) | (toggle ? kToggle : 0) |
                                              (unused << 1) | (last ? kLastSegment : 0));
  std::copy_n(remaining.begin(), carried, out.begin() + kSegmentDataOffset);
  return {kMailboxHeaderBytes + length, carried};
}

// The fields common to both directions' decoders: the mailbox, CoE and SDO
// headers' checks, and the 8-byte body's address.
MailboxError decode_sdo_common(std::span<const std::uint8_t> message, SdoMessage& out,
                               std::span<const std::uint8_t>& payload) noexcept {
  out = SdoMessage{};
  MailboxHeader header;
  if (const MailboxError error = decode_mailbox(message, header, payload);
      error != MailboxError::none) {
    return error;
  }
  if (header.type != MailboxType::coe) {
    return MailboxError::not_coe;
  }
  CoeService service{};
  if (const MailboxError error = decode_coe_service(payload, service);
      error != MailboxError::none) {
    return error;
  }
  if (service != CoeService::sdo_request && service != CoeService::sdo_response) {
    return MailboxError::not_sdo;
  }
  if (payload.size() < kMinSdoLength) {
    return MailboxError::bad_coe;
  }
  out.service = service;
  out.counter = header.counter;
  const std::uint8_t* body = payload.data() + kCoeHeaderBytes;
  out.address.index = load_le16(body + 1);
  out.address.subindex = body[3];
  return MailboxError::none;
}

// The command byte of a decoded message's payload.
std::uint8_t command_of(std::span<const std::uint8_t> payload) noexcept {
  return payload[kCoeHeaderBytes];
}

// Initiate with data: expedited (size from the unused-bytes field, 4 when
// not indicated) or normal (complete size, then data up to that size).
MailboxError decode_initiate_data(std::span<const std::uint8_t> payload, SdoMessage& out,
                                  SdoKind expedited_kind, SdoKind normal_kind) noexcept {
  const std::uint8_t command = command_of(payload);
  const std::uint8_t* body = payload.data() + kCoeHeaderBytes;
  out.complete_access = (command & kCompleteAccess) != 0;
  if ((command & kExpedited) != 0) {
    const std::size_t size =
        (command & kSizeIndicated) != 0 ? kExpeditedMaxBytes - ((command >> 2) & 0x3U) : 4;
    out.kind = expedited_kind;
    out.data = payload.subspan(kCoeHeaderBytes + 4, size);
    return MailboxError::none;
  }
  if ((command & kSizeIndicated) == 0) {
    return MailboxError::unknown_command;  // neither expedited nor sized: reserved
  }
  out.kind = normal_kind;
  out.complete_size = load_le32(body + 4);
  const std::span<const std::uint8_t> rest = payload.subspan(kMinSdoLength);
  out.data = rest.first(std::min<std::size_t>(rest.size(), out.complete_size));
  return MailboxError::none;
}

void decode_segment(std::span<const std::uint8_t> payload, SdoMessage& out, SdoKind kind) noexcept {
  const std::uint8_t command = command_of(payload);
  out.kind = kind;
  out.address = {};
  out.toggle = (command & kToggle) != 0;
  out.last_segment = (command & kLastSegment) != 0;
  const std::size_t unused = (command >> 1) & 0x7U;
  const std::span<const std::uint8_t> rest = payload.subspan(kCoeHeaderBytes + 1);
  // The unused-bytes field counts within the 7-byte minimum; a longer
  // segment uses all its bytes.
  out.data = unused == 0 ? rest : rest.first(kSegmentMinDataBytes - unused);
}

void decode_abort(std::span<const std::uint8_t> payload, SdoMessage& out) noexcept {
  out.kind = SdoKind::abort;
  out.abort_code = load_le32(payload.data() + kCoeHeaderBytes + 4);
}

}  // namespace

void MailboxHeader::encode(std::span<std::uint8_t, kMailboxHeaderBytes> out) const noexcept {
  store_le16(out.data(), length);
  store_le16(out.data() + 2, address);
  out[4] = static_cast<std::uint8_t>((channel & 0x3FU) | ((priority & 0x3U) << 6));
  out[5] =
      static_cast<std::uint8_t>((static_cast<unsigned>(type) & 0xFU) | ((counter & 0x7U) << 4));
}

MailboxHeader MailboxHeader::decode(
    std::span<const std::uint8_t, kMailboxHeaderBytes> in) noexcept {
  MailboxHeader header;
  header.length = load_le16(in.data());
  header.address = load_le16(in.data() + 2);
  header.channel = static_cast<std::uint8_t>(in[4] & 0x3FU);
  header.priority = static_cast<std::uint8_t>(in[4] >> 6);
  header.type = static_cast<MailboxType>(in[5] & 0xFU);
  header.counter = static_cast<std::uint8_t>((in[5] >> 4) & 0x7U);
  return header;
}

EncodedSdo encode_sdo_download_initiate(std::span<std::uint8_t> out, std::uint8_t counter,
                                        SdoAddress address, std::span<const std::uint8_t> data,
                                        bool complete_access) noexcept {
  return encode_initiate(out, counter, CoeService::sdo_request, kClientDownloadInitiate, address,
                         data, complete_access);
}

EncodedSdo encode_sdo_download_segment(std::span<std::uint8_t> out, std::uint8_t counter,
                                       bool toggle,
                                       std::span<const std::uint8_t> remaining) noexcept {
  return encode_segment(out, counter, CoeService::sdo_request, kClientDownloadSegment, toggle,
                        remaining);
}

std::size_t encode_sdo_upload_initiate(std::span<std::uint8_t> out, std::uint8_t counter,
                                       SdoAddress address, bool complete_access) noexcept {
  const auto command = static_cast<std::uint8_t>(specifier_bits(kClientUploadInitiate) |
                                                 (complete_access ? kCompleteAccess : 0));
  return encode_plain(out, counter, CoeService::sdo_request, command, address);
}

std::size_t encode_sdo_upload_segment_request(std::span<std::uint8_t> out, std::uint8_t counter,
                                              bool toggle) noexcept {
  return encode_plain(out, counter, CoeService::sdo_request, toggled(kClientUploadSegment, toggle),
                      {});
}

std::size_t encode_sdo_abort(std::span<std::uint8_t> out, std::uint8_t counter, SdoAddress address,
                             std::uint32_t abort_code, CoeService service) noexcept {
  return encode_plain(out, counter, service, specifier_bits(kAbortSpecifier), address, abort_code);
}

std::size_t encode_sdo_download_response(std::span<std::uint8_t> out, std::uint8_t counter,
                                         SdoAddress address) noexcept {
  return encode_plain(out, counter, CoeService::sdo_response,
                      specifier_bits(kServerDownloadInitiate), address);
}

std::size_t encode_sdo_download_segment_response(std::span<std::uint8_t> out, std::uint8_t counter,
                                                 bool toggle) noexcept {
  return encode_plain(out, counter, CoeService::sdo_response,
                      toggled(kServerDownloadSegment, toggle), {});
}

EncodedSdo encode_sdo_upload_response(std::span<std::uint8_t> out, std::uint8_t counter,
                                      SdoAddress address, std::span<const std::uint8_t> data,
                                      bool complete_access) noexcept {
  return encode_initiate(out, counter, CoeService::sdo_response, kServerUploadInitiate, address,
                         data, complete_access);
}

EncodedSdo encode_sdo_upload_segment_response(std::span<std::uint8_t> out, std::uint8_t counter,
                                              bool toggle,
                                              std::span<const std::uint8_t> remaining) noexcept {
  return encode_segment(out, counter, CoeService::sdo_response, kServerUploadSegment, toggle,
                        remaining);
}

std::size_t encode_emergency(std::span<std::uint8_t> out, std::uint8_t counter,
                             const Emergency& emergency) noexcept {
  if (out.size() < kMinMailboxBytes) {
    return 0;
  }
  write_headers(out, counter, kMinSdoLength, CoeService::emergency);
  store_le16(out.data() + kSdoOffset, emergency.error_code);
  out[kSdoOffset + 2] = emergency.error_register;
  std::copy(emergency.data.begin(), emergency.data.end(), out.begin() + kSdoOffset + 3);
  return kMinMailboxBytes;
}

std::string_view mailbox_error_text(MailboxError error) noexcept {
  switch (error) {
    case MailboxError::none:
      return "no error";
    case MailboxError::too_short:
      return "mailbox message shorter than its 6-byte header";
    case MailboxError::length_past_end:
      return "mailbox length runs past the end of the mailbox";
    case MailboxError::not_coe:
      return "mailbox message is not CoE";
    case MailboxError::bad_coe:
      return "CoE message too short for its service";
    case MailboxError::unknown_command:
      return "unknown SDO command specifier";
    case MailboxError::not_sdo:
      return "CoE service is not an SDO request or response";
    case MailboxError::not_emergency:
      return "CoE service is not an emergency";
  }
  return "unknown mailbox error";
}

MailboxError decode_mailbox(std::span<const std::uint8_t> in, MailboxHeader& header,
                            std::span<const std::uint8_t>& payload) noexcept {
  payload = {};
  if (in.size() < kMailboxHeaderBytes) {
    return MailboxError::too_short;
  }
  header = MailboxHeader::decode(in.first<kMailboxHeaderBytes>());
  if (kMailboxHeaderBytes + header.length > in.size()) {
    return MailboxError::length_past_end;
  }
  payload = in.subspan(kMailboxHeaderBytes, header.length);
  return MailboxError::none;
}

MailboxError decode_coe_service(std::span<const std::uint8_t> payload,
                                CoeService& service) noexcept {
  if (payload.size() < kCoeHeaderBytes) {
    return MailboxError::bad_coe;
  }
  service = static_cast<CoeService>(load_le16(payload.data()) >> 12);
  return MailboxError::none;
}

MailboxError decode_sdo_request(std::span<const std::uint8_t> message, SdoMessage& out) noexcept {
  std::span<const std::uint8_t> payload;
  if (const MailboxError error = decode_sdo_common(message, out, payload);
      error != MailboxError::none) {
    return error;
  }
  const std::uint8_t command = command_of(payload);
  switch (command >> kSpecifierShift) {
    case kClientDownloadInitiate:
      return decode_initiate_data(payload, out, SdoKind::download_expedited_request,
                                  SdoKind::download_normal_request);
    case kClientDownloadSegment:
      decode_segment(payload, out, SdoKind::download_segment_request);
      return MailboxError::none;
    case kClientUploadInitiate:
      out.kind = SdoKind::upload_request;
      out.complete_access = (command & kCompleteAccess) != 0;
      return MailboxError::none;
    case kClientUploadSegment:
      out.kind = SdoKind::upload_segment_request;
      out.address = {};
      out.toggle = (command & kToggle) != 0;
      return MailboxError::none;
    case kAbortSpecifier:
      decode_abort(payload, out);
      return MailboxError::none;
    default:
      return MailboxError::unknown_command;
  }
}

MailboxError decode_sdo_response(std::span<const std::uint8_t> message, SdoMessage& out) noexcept {
  std::span<const std::uint8_t> payload;
  if (const MailboxError error = decode_sdo_common(message, out, payload);
      error != MailboxError::none) {
    return error;
  }
  const std::uint8_t command = command_of(payload);
  switch (command >> kSpecifierShift) {
    case kServerDownloadInitiate:
      out.kind = SdoKind::download_response;
      return MailboxError::none;
    case kServerDownloadSegment:
      out.kind = SdoKind::download_segment_response;
      out.address = {};
      out.toggle = (command & kToggle) != 0;
      return MailboxError::none;
    case kServerUploadInitiate:
      return decode_initiate_data(payload, out, SdoKind::upload_expedited_response,
                                  SdoKind::upload_normal_response);
    case kServerUploadSegment:
      decode_segment(payload, out, SdoKind::upload_segment_response);
      return MailboxError::none;
    case kAbortSpecifier:
      decode_abort(payload, out);
      return MailboxError::none;
    default:
      return MailboxError::unknown_command;
  }
}

MailboxError decode_emergency(std::span<const std::uint8_t> message, Emergency& out) noexcept {
  out = Emergency{};
  MailboxHeader header;
  std::span<const std::uint8_t> payload;
  if (const MailboxError error = decode_mailbox(message, header, payload);
      error != MailboxError::none) {
    return error;
  }
  if (header.type != MailboxType::coe) {
    return MailboxError::not_coe;
  }
  CoeService service{};
  if (const MailboxError error = decode_coe_service(payload, service);
      error != MailboxError::none) {
    return error;
  }
  if (service != CoeService::emergency) {
    return MailboxError::not_emergency;
  }
  if (payload.size() < kMinSdoLength) {
    return MailboxError::bad_coe;
  }
  const std::uint8_t* body = payload.data() + kCoeHeaderBytes;
  out.error_code = load_le16(body);
  out.error_register = body[2];
  std::copy_n(body + 3, out.data.size(), out.data.begin());
  return MailboxError::none;
}

std::string_view sdo_abort_text(std::uint32_t abort_code) noexcept {
  // CiA 301, 7.2.4.3.17 Table 22, with the CoE additions of ETG.1000.6
  // (0x06010004..6).
  switch (abort_code) {
    case 0x05030000:
      return "toggle bit not alternated";
    case 0x05040000:
      return "SDO protocol timed out";
    case 0x05040001:
      return "client/server command specifier not valid or unknown";
    case 0x05040002:
      return "invalid block size";
    case 0x05040003:
      return "invalid sequence number";
    case 0x05040004:
      return "CRC error";
    case 0x05040005:
      return "out of memory";
    case 0x06010000:
      return "unsupported access to an object";
    case 0x06010001:
      return "attempt to read a write only object";
    case 0x06010002:
      return "attempt to write a read only object";
    case 0x06010003:
      return "subindex cannot be written, subindex 0 must be 0 for write access";
    case 0x06010004:
      return "SDO complete access not supported for objects of variable length";
    case 0x06010005:
      return "object length exceeds mailbox size";
    case 0x06010006:
      return "object mapped to RxPDO, SDO download blocked";
    case 0x06020000:
      return "object does not exist in the object dictionary";
    case 0x06040041:
      return "object cannot be mapped to the PDO";
    case 0x06040042:
      return "the number and length of the objects to be mapped would exceed the PDO length";
    case 0x06040043:
      return "general parameter incompatibility";
    case 0x06040047:
      return "general internal incompatibility in the device";
    case 0x06060000:
      return "access failed due to a hardware error";
    case 0x06070010:
      return "data type does not match, length of service parameter does not match";
    case 0x06070012:
      return "data type does not match, length of service parameter too high";
    case 0x06070013:
      return "data type does not match, length of service parameter too low";
    case 0x06090011:
      return "subindex does not exist";
    case 0x06090030:
      return "value range of parameter exceeded";
    case 0x06090031:
      return "value of parameter written too high";
    case 0x06090032:
      return "value of parameter written too low";
    case 0x06090036:
      return "maximum value is less than minimum value";
    case 0x060A0023:
      return "resource not available: SDO connection";
    case 0x08000000:
      return "general error";
    case 0x08000020:
      return "data cannot be transferred or stored to the application";
    case 0x08000021:
      return "data cannot be transferred or stored to the application because of local control";
    case 0x08000022:
      return "data cannot be transferred or stored to the application because of the present "
             "device state";
    case 0x08000023:
      return "object dictionary dynamic generation failed or no object dictionary is present";
    case 0x08000024:
      return "no data available";
    default:
      return "unknown SDO abort code";
  }
}

}  // namespace gearshift::ethercat
