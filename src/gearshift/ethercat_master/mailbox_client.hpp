// The mailbox of one slave, seen from the master (ETG.1000.4 and the Beckhoff
// ESC datasheet Section I, "SyncManager" mailbox mode; ETG.1000.6 5.6):
// SM0 (master -> slave) and SM1 (slave -> master) configured from the SII in
// one FPWR of 16 bytes; a message is sent by writing the whole SM0 area (the
// ESC marks it full when its last byte is written; working counter 0 means it
// is still full: retried until a deadline); a reply is received by polling
// SM1's status (bit 3, mailbox full) and reading the whole SM1 area (which
// frees it). A read whose reply was lost leaves the mailbox emptied: the
// repeat-request handshake (SM1 activate bit 1, acknowledged in its PDI
// control byte) has the slave put the same message back. CoE emergencies
// can arrive at any time; they are drained and kept, never handed to the SDO
// client in place of its reply.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <span>
#include <vector>

#include "gearshift/ethercat/mailbox.hpp"
#include "gearshift/ethercat/registers.hpp"
#include "gearshift/ethercat/sii.hpp"
#include "gearshift/ethercat_master/link.hpp"

namespace gearshift::ethercat::master {

struct MailboxSettings {
  // SOEM's defaults: a full mailbox may stay full 20 ms (EC_TIMEOUTTXM), a
  // reply may take 700 ms (EC_TIMEOUTRXM).
  std::int64_t send_timeout_ns = 20'000'000;
  std::int64_t receive_timeout_ns = 700'000'000;
  // Between two polls of SM1's status.
  std::int64_t poll_interval_ns = 20'000;
  // Emergencies kept (the oldest is dropped beyond this).
  std::size_t max_emergencies = 64;
};

struct ReceivedEmergency {
  SlaveAddress slave{};
  Emergency emergency{};
};

class MailboxClient {
 public:
  // The mailboxes (offset and size) as the SII gives them; SyncManager
  // control bytes from the SII's SyncManager category when it lists them.
  MailboxClient(Link& link, const SlaveAddress& slave, const SiiInfo& sii,
                MailboxSettings settings = {});
  MailboxClient(const MailboxClient&) = delete;
  MailboxClient& operator=(const MailboxClient&) = delete;

  // Writes SM0 and SM1 (one FPWR of 16 bytes at 0x0800); in INIT, before PREOP.
  void configure_sync_managers();

  // The whole SM0 area, for an encoder to write a message into.
  std::span<std::uint8_t> outgoing() noexcept { return outgoing_; }
  // Sends what outgoing() holds; throws Error when the mailbox stays full.
  void send();
  // The next message that is not an emergency (the whole SM1 area, valid
  // until the next receive); throws Error on a timeout or a mailbox error reply.
  std::span<const std::uint8_t> receive();
  // The counter of the next message (1..7, wrapping to 1).
  std::uint8_t next_counter() noexcept;

  const SlaveAddress& slave() const noexcept { return slave_; }
  const std::deque<ReceivedEmergency>& emergencies() const noexcept { return emergencies_; }
  void clear_emergencies() noexcept { emergencies_.clear(); }
  // Reads lost and repeated through the repeat-request handshake.
  std::size_t repeat_requests() const noexcept { return repeat_requests_; }

 private:
  void repeat_request(std::int64_t deadline_ns);
  // True when the message was an emergency (kept, not returned).
  bool keep_if_emergency(std::span<const std::uint8_t> message);

  Link& link_;
  SlaveAddress slave_;
  SyncManagerRecord sm0_{};
  SyncManagerRecord sm1_{};
  MailboxSettings settings_;
  std::vector<std::uint8_t> outgoing_;
  std::vector<std::uint8_t> incoming_;
  std::uint8_t counter_ = 0;
  std::deque<ReceivedEmergency> emergencies_;
  std::size_t repeat_requests_ = 0;
};

}  // namespace gearshift::ethercat::master
