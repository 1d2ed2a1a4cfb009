// The mailbox and CoE SDO message formats, shared by the master's SDO client
// and the simulated slaves' SDO server. A mailbox message is a 6-byte
// mailbox header, then (for CoE) a 2-byte CoE header and the SDO body of
// CiA 301 as CoE carries it (ETG.1000.6, 5.6 "CoE"; the SDO commands of
// CiA 301, 7.2.4.3). Encoders write whole mailbox messages into a caller's
// buffer; decoders return views into the caller's bytes.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace gearshift::ethercat {

constexpr std::size_t kMailboxHeaderBytes = 6;
constexpr std::size_t kCoeHeaderBytes = 2;
// Command byte, index, subindex and 4 data (or size) bytes.
constexpr std::size_t kSdoHeaderBytes = 8;
// The smallest mailbox that holds an SDO initiate message.
constexpr std::size_t kMinMailboxBytes = kMailboxHeaderBytes + kCoeHeaderBytes + kSdoHeaderBytes;

enum class MailboxType : std::uint8_t {
  error = 0x0,
  aoe = 0x1,
  eoe = 0x2,
  coe = 0x3,
  foe = 0x4,
  soe = 0x5,
  voe = 0xF,
};

// Supported mailbox protocols, SII word 0x001C.
namespace mailbox_protocol {
constexpr std::uint16_t kAoe = 0x0001;
constexpr std::uint16_t kEoe = 0x0002;
constexpr std::uint16_t kCoe = 0x0004;
constexpr std::uint16_t kFoe = 0x0008;
constexpr std::uint16_t kSoe = 0x0010;
constexpr std::uint16_t kVoe = 0x0020;
}  // namespace mailbox_protocol

struct MailboxHeader {
  std::uint16_t length = 0;  // bytes after this header
  std::uint16_t address = 0;
  std::uint8_t channel = 0;
  std::uint8_t priority = 0;
  MailboxType type = MailboxType::coe;
  std::uint8_t counter = 0;  // 1..7; 0 is reserved

  void encode(std::span<std::uint8_t, kMailboxHeaderBytes> out) const noexcept;
  static MailboxHeader decode(std::span<const std::uint8_t, kMailboxHeaderBytes> in) noexcept;
};

// The session counter runs 1..7 and wraps to 1.
constexpr std::uint8_t next_mailbox_counter(std::uint8_t counter) noexcept {
  return counter >= 7 ? 1 : static_cast<std::uint8_t>(counter + 1);
}

enum class CoeService : std::uint8_t {
  emergency = 1,
  sdo_request = 2,
  sdo_response = 3,
  tx_pdo = 4,
  rx_pdo = 5,
  tx_pdo_remote_request = 6,
  rx_pdo_remote_request = 7,
  sdo_information = 8,
};

struct SdoAddress {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  friend bool operator==(const SdoAddress&, const SdoAddress&) = default;
};

enum class SdoKind : std::uint8_t {
  // client -> server
  download_expedited_request,
  download_normal_request,  // size indicated, first part of the data
  download_segment_request,
  upload_request,
  upload_segment_request,
  // server -> client
  download_response,
  download_segment_response,
  upload_expedited_response,
  upload_normal_response,  // complete size, first part of the data
  upload_segment_response,
  // either way
  abort,
};

struct SdoMessage {
  SdoKind kind = SdoKind::abort;
  CoeService service = CoeService::sdo_request;
  std::uint8_t counter = 0;         // mailbox counter of the message
  SdoAddress address{};             // initiate messages and abort
  bool complete_access = false;     // initiate messages
  bool toggle = false;              // segment messages
  bool last_segment = false;        // segment messages
  std::uint32_t complete_size = 0;  // normal initiate messages
  std::uint32_t abort_code = 0;
  std::span<const std::uint8_t> data{};  // expedited (1..4 bytes), normal first part, segment
};

// What an encoder wrote: the mailbox message's length, and how many of the
// given data bytes it carries (the rest go into segments).
struct EncodedSdo {
  std::size_t message_bytes = 0;  // 0 when `out` cannot hold the message
  std::size_t data_bytes = 0;
};

// Every encoder zeroes the bytes of `out` after the message (the whole
// mailbox goes to the slave) and returns 0 bytes written when `out` is
// smaller than kMinMailboxBytes.
//
// Client side. `out` is the slave's receive mailbox (its whole size):
// the data that fits goes into the initiate message, the rest into segments.
// Data of 1..4 bytes is sent expedited; no data at all is a normal download
// of complete size 0.
EncodedSdo encode_sdo_download_initiate(std::span<std::uint8_t> out, std::uint8_t counter,
                                        SdoAddress address, std::span<const std::uint8_t> data,
                                        bool complete_access = false) noexcept;
EncodedSdo encode_sdo_download_segment(std::span<std::uint8_t> out, std::uint8_t counter,
                                       bool toggle,
                                       std::span<const std::uint8_t> remaining) noexcept;
std::size_t encode_sdo_upload_initiate(std::span<std::uint8_t> out, std::uint8_t counter,
                                       SdoAddress address, bool complete_access = false) noexcept;
std::size_t encode_sdo_upload_segment_request(std::span<std::uint8_t> out, std::uint8_t counter,
                                              bool toggle) noexcept;
// An abort, from either side. Sent as an SDO request (CoE service 2), as
// slaves do and as Wireshark decodes it (it shows the abort code only then).
std::size_t encode_sdo_abort(std::span<std::uint8_t> out, std::uint8_t counter, SdoAddress address,
                             std::uint32_t abort_code,
                             CoeService service = CoeService::sdo_request) noexcept;

// Server side.
std::size_t encode_sdo_download_response(std::span<std::uint8_t> out, std::uint8_t counter,
                                         SdoAddress address) noexcept;
std::size_t encode_sdo_download_segment_response(std::span<std::uint8_t> out, std::uint8_t counter,
                                                 bool toggle) noexcept;
// Expedited for 1..4 bytes; otherwise normal with the complete size and the
// part that fits, the rest in upload segments.
EncodedSdo encode_sdo_upload_response(std::span<std::uint8_t> out, std::uint8_t counter,
                                      SdoAddress address, std::span<const std::uint8_t> data,
                                      bool complete_access = false) noexcept;
EncodedSdo encode_sdo_upload_segment_response(std::span<std::uint8_t> out, std::uint8_t counter,
                                              bool toggle,
                                              std::span<const std::uint8_t> remaining) noexcept;

// CoE emergency (CiA 301 EMCY as CoE carries it: error code, error register,
// 5 manufacturer bytes).
struct Emergency {
  std::uint16_t error_code = 0;
  std::uint8_t error_register = 0;
  std::array<std::uint8_t, 5> data{};
};
std::size_t encode_emergency(std::span<std::uint8_t> out, std::uint8_t counter,
                             const Emergency& emergency) noexcept;

enum class MailboxError : std::uint8_t {
  none,
  too_short,        // shorter than the mailbox header
  length_past_end,  // the header's length runs past the buffer
  not_coe,          // another mailbox protocol
  bad_coe,          // CoE body too short for its service
  unknown_command,  // an SDO command byte this direction does not use
  not_sdo,          // a CoE service other than SDO request/response
  not_emergency,    // decode_emergency given another CoE service
};
std::string_view mailbox_error_text(MailboxError error) noexcept;

// Splits a mailbox message into its header and payload (the bytes after the
// header, `header.length` of them; padding after them is ignored).
MailboxError decode_mailbox(std::span<const std::uint8_t> in, MailboxHeader& header,
                            std::span<const std::uint8_t>& payload) noexcept;

// CoE header of a CoE payload: its service (bits 12-15).
MailboxError decode_coe_service(std::span<const std::uint8_t> payload,
                                CoeService& service) noexcept;

// A whole mailbox message (header included) as the server sees it: a
// client request or an abort.
MailboxError decode_sdo_request(std::span<const std::uint8_t> message, SdoMessage& out) noexcept;
// As the client sees it: a server response or an abort.
MailboxError decode_sdo_response(std::span<const std::uint8_t> message, SdoMessage& out) noexcept;
MailboxError decode_emergency(std::span<const std::uint8_t> message, Emergency& out) noexcept;

// CiA 301 / ETG.1000.6 SDO abort codes, e.g. 0x06020000 "object does not
// exist in the object dictionary"; "unknown SDO abort code" otherwise.
std::string_view sdo_abort_text(std::uint32_t abort_code) noexcept;

namespace sdo_abort {
constexpr std::uint32_t kToggleBitNotAlternated = 0x05030000;
constexpr std::uint32_t kTimeout = 0x05040000;
constexpr std::uint32_t kUnknownCommand = 0x05040001;
constexpr std::uint32_t kOutOfMemory = 0x05040005;
constexpr std::uint32_t kUnsupportedAccess = 0x06010000;
constexpr std::uint32_t kWriteOnly = 0x06010001;
constexpr std::uint32_t kReadOnly = 0x06010002;
constexpr std::uint32_t kSubindexZeroMustBeZero = 0x06010003;  // complete access not supported
constexpr std::uint32_t kObjectDoesNotExist = 0x06020000;
constexpr std::uint32_t kCannotMapToPdo = 0x06040041;
constexpr std::uint32_t kPdoLengthExceeded = 0x06040042;
constexpr std::uint32_t kGeneralParameterIncompatibility = 0x06040043;
constexpr std::uint32_t kDataTypeMismatch = 0x06070010;
constexpr std::uint32_t kDataTypeTooLong = 0x06070012;
constexpr std::uint32_t kDataTypeTooShort = 0x06070013;
constexpr std::uint32_t kSubindexDoesNotExist = 0x06090011;
constexpr std::uint32_t kValueOutOfRange = 0x06090030;
constexpr std::uint32_t kValueTooHigh = 0x06090031;
constexpr std::uint32_t kValueTooLow = 0x06090032;
constexpr std::uint32_t kGeneralError = 0x08000000;
constexpr std::uint32_t kCannotStoreOrTransfer = 0x08000020;
constexpr std::uint32_t kCannotStoreLocalControl = 0x08000021;
constexpr std::uint32_t kCannotStoreDeviceState = 0x08000022;
}  // namespace sdo_abort

}  // namespace gearshift::ethercat
