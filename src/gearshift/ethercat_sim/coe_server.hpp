// The CoE SDO server of a simulated slave (ETG.1000.6 5.6.2, the SDO
// protocol of CiA 301 7.2.4.3 as CoE carries it): it takes the message the
// master wrote into the receive mailbox and queues its answer for the send
// mailbox.
// - expedited, normal and segmented upload and download; the toggle bit
//   is checked (0x05030000 when not alternated); a segment without a
//   transfer in progress, or an unknown command, aborts with 0x05040001;
// - complete access for upload (subindex 0 as 16 bits, then the entries);
//   complete-access download is refused with 0x06010000 (the SII does not
//   advertise complete access);
// - aborts with the codes of ObjectDictionary::check_* and check_pdo_write;
//   aborts go out as CoE service 2 (SDO request), as slaves send them;
// - then the firmware's own checks (SlaveApplication::check_sdo_write);
// - a message with the same mailbox counter as the one before is a repeat
//   and is not processed again (ETG.1000.4 5.5: the counter detects
//   duplicates); the counter is forgotten when the slave goes to INIT;
// - a message of another mailbox protocol gets a mailbox error reply
//   (type 0, "unsupported protocol"); another CoE service "service not
//   supported";
// - emergencies are queued on request (a test hook).
// Nothing here allocates after construction.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "gearshift/ethercat/mailbox.hpp"
#include "gearshift/ethercat/registers.hpp"
#include "gearshift/ethercat_sim/mailbox_outbox.hpp"
#include "gearshift/ethercat_sim/object_dictionary.hpp"
#include "gearshift/ethercat_sim/slave_application.hpp"

namespace gearshift::ethercat::sim {

struct CoeServerCounters {
  std::uint64_t requests = 0;
  std::uint64_t aborts_sent = 0;
  std::uint64_t repeats_ignored = 0;
  std::uint64_t mailbox_errors_sent = 0;
  std::uint64_t emergencies_sent = 0;
};

// Mailbox error codes (ETG.1000.4 Table 29, mailbox type 0).
namespace mailbox_error {
constexpr std::uint16_t kSyntax = 0x0001;
constexpr std::uint16_t kUnsupportedProtocol = 0x0002;
constexpr std::uint16_t kServiceNotSupported = 0x0004;
constexpr std::uint16_t kInvalidHeader = 0x0005;
constexpr std::uint16_t kInvalidSize = 0x0008;
}  // namespace mailbox_error

class CoeServer {
 public:
  static constexpr std::size_t kMaxInjectedAborts = 8;

  // `max_pdo_bytes`: the longest PDO mapping accepted. Replies are encoded
  // for the outbox's slots (the send mailbox's size). `firmware` (may be
  // null) checks every download last; it must outlive the server.
  CoeServer(ObjectDictionary& dictionary, std::size_t max_pdo_bytes,
            SlaveApplication* firmware = nullptr);

  // One message from the receive mailbox (its whole area), handled in AL
  // state `state`; replies are queued into `outbox`.
  void handle(std::span<const std::uint8_t> mailbox, AlState state, MailboxOutbox& outbox) noexcept;
  // Queues a CoE emergency.
  void queue_emergency(const Emergency& emergency, MailboxOutbox& outbox) noexcept;
  // INIT: any transfer is dropped and the repeat detection forgotten.
  void reset() noexcept;

  // Fault injection: every SDO access to `index` aborts with `code`
  // (until cleared). False when the table is full.
  bool inject_abort(std::uint16_t index, std::uint32_t code) noexcept;
  void clear_injected_aborts() noexcept { injected_count_ = 0; }

  const CoeServerCounters& counters() const noexcept { return counters_; }
  bool transfer_in_progress() const noexcept { return transfer_ != Transfer::none; }

 private:
  enum class Transfer : std::uint8_t { none, upload, download };

  void on_download_initiate(const SdoMessage& request, AlState state,
                            MailboxOutbox& outbox) noexcept;
  void on_download_segment(const SdoMessage& request, AlState state,
                           MailboxOutbox& outbox) noexcept;
  void on_upload_initiate(const SdoMessage& request, AlState state, MailboxOutbox& outbox) noexcept;
  void on_upload_segment(const SdoMessage& request, MailboxOutbox& outbox) noexcept;
  // Collects an object for complete access into the transfer buffer;
  // returns the abort code or 0.
  std::uint32_t collect_complete(SdoAddress address, AlState state, std::size_t& bytes) noexcept;
  std::uint32_t store(SdoAddress address, AlState state,
                      std::span<const std::uint8_t> data) noexcept;
  std::uint32_t injected_abort(std::uint16_t index) const noexcept;
  void send_abort(SdoAddress address, std::uint32_t code, MailboxOutbox& outbox) noexcept;
  void send_mailbox_error(std::uint16_t detail, MailboxOutbox& outbox) noexcept;
  std::uint8_t next_counter() noexcept;

  struct InjectedAbort {
    std::uint16_t index = 0;
    std::uint32_t code = 0;
  };

  ObjectDictionary& dictionary_;
  std::size_t max_pdo_bytes_;
  SlaveApplication* firmware_;
  std::vector<std::uint8_t> buffer_;  // the value of the transfer in progress
  Transfer transfer_ = Transfer::none;
  SdoAddress transfer_address_{};
  std::size_t transfer_size_ = 0;
  std::size_t transfer_done_ = 0;
  bool expected_toggle_ = false;
  std::uint8_t counter_ = 0;          // of the last message sent
  std::uint8_t request_counter_ = 0;  // of the last message received
  std::array<InjectedAbort, kMaxInjectedAborts> injected_{};
  std::size_t injected_count_ = 0;
  CoeServerCounters counters_{};
};

}  // namespace gearshift::ethercat::sim
