#include "gearshift/ethercat_master/mailbox_client.hpp"

#include <fmt/format.h>

#include "gearshift/ethercat/registers.hpp"
#include "gearshift/ethercat/wire.hpp"
#include "gearshift/ethercat_master/monotonic_sleep.hpp"

namespace gearshift::ethercat::master {

namespace {

constexpr std::uint8_t kSiiSmMailboxOut = 1;  // SII SyncManager type: mailbox master -> slave
constexpr std::uint8_t kSiiSmMailboxIn = 2;
constexpr std::uint16_t kSmStatusOffset = 5;
constexpr std::uint16_t kSmActivateOffset = 6;
constexpr std::uint16_t kSmPdiControlOffset = 7;
constexpr std::uint8_t kSmPdiRepeatAck = 0x02;  // PDI control bit 1: repeat acknowledged

std::uint8_t control_from_sii(const SiiInfo& sii, std::uint8_t type, std::uint8_t fallback) {
  for (const SiiSyncManager& sm : sii.sync_managers) {
    if (sm.type == type && sm.control != 0) {
      return sm.control;
    }
  }
  return fallback;
}

}  // namespace

MailboxClient::MailboxClient(Link& link, const SlaveAddress& slave, const SiiInfo& sii,
                             MailboxSettings settings)
    : link_(link), slave_(slave), settings_(settings) {
  if (sii.rx_mailbox.size < kMinMailboxBytes || sii.tx_mailbox.size < kMinMailboxBytes ||
      sii.rx_mailbox.size > kMaxDatagramDataBytes || sii.tx_mailbox.size > kMaxDatagramDataBytes) {
    throw Error(fmt::format(
        "{}: no usable mailbox in the SII (receive {} bytes at {}, send {} bytes at {}; "
        "{} to {} bytes needed)",
        slave_label(slave), sii.rx_mailbox.size, hex(sii.rx_mailbox.offset, 4), sii.tx_mailbox.size,
        hex(sii.tx_mailbox.offset, 4), kMinMailboxBytes, kMaxDatagramDataBytes));
  }
  sm0_ = SyncManagerRecord{sii.rx_mailbox.offset,
                           sii.rx_mailbox.size,
                           control_from_sii(sii, kSiiSmMailboxOut, kSmControlMailboxWrite),
                           0,
                           kSmActivateEnable,
                           0};
  sm1_ = SyncManagerRecord{sii.tx_mailbox.offset,
                           sii.tx_mailbox.size,
                           control_from_sii(sii, kSiiSmMailboxIn, kSmControlMailboxRead),
                           0,
                           kSmActivateEnable,
                           0};
  outgoing_.assign(sm0_.length, 0);
  incoming_.assign(sm1_.length, 0);
}

void MailboxClient::configure_sync_managers() {
  std::array<std::uint8_t, std::size_t{2} * kSmBytes> bytes{};
  sm0_.encode(std::span<std::uint8_t, kSmBytes>(bytes.data(), kSmBytes));
  sm1_.encode(std::span<std::uint8_t, kSmBytes>(bytes.data() + kSmBytes, kSmBytes));
  link_.write_bytes(slave_, sm_register(0), bytes);
}

std::uint8_t MailboxClient::next_counter() noexcept {
  counter_ = next_mailbox_counter(counter_);
  return counter_;
}

void MailboxClient::send() {
  const std::int64_t deadline = monotonic_now_ns() + settings_.send_timeout_ns;
  while (true) {
    const std::uint16_t wkc =
        link_.transact(Command::fpwr, datagram_address(slave_.station, sm0_.start), outgoing_);
    if (wkc == 1) {
      return;
    }
    if (monotonic_now_ns() >= deadline) {
      throw Error(fmt::format(
          "{}: mailbox still full after {} ms (FPWR {} answered with "
          "working counter {})",
          slave_label(slave_), settings_.send_timeout_ns / 1'000'000, hex(sm0_.start, 4), wkc));
    }
    sleep_for_ns(settings_.poll_interval_ns);
  }
}

bool MailboxClient::keep_if_emergency(std::span<const std::uint8_t> message) {
  MailboxHeader header;
  std::span<const std::uint8_t> payload;
  CoeService service{};
  if (decode_mailbox(message, header, payload) != MailboxError::none ||
      header.type != MailboxType::coe ||
      decode_coe_service(payload, service) != MailboxError::none ||
      service != CoeService::emergency) {
    return false;
  }
  ReceivedEmergency received;
  received.slave = slave_;
  if (decode_emergency(message, received.emergency) == MailboxError::none) {
    emergencies_.push_back(received);
    while (emergencies_.size() > settings_.max_emergencies) {
      emergencies_.pop_front();
    }
  }
  return true;
}

void MailboxClient::repeat_request(std::int64_t deadline_ns) {
  ++repeat_requests_;
  const auto activate =
      link_.read_register<std::uint8_t>(slave_, sm_register(1) + kSmActivateOffset);
  const auto toggled = static_cast<std::uint8_t>(activate ^ kSmActivateRepeat);
  link_.write_register<std::uint8_t>(slave_, sm_register(1) + kSmActivateOffset, toggled);
  const bool wanted = (toggled & kSmActivateRepeat) != 0;
  while (true) {
    const auto pdi =
        link_.read_register<std::uint8_t>(slave_, sm_register(1) + kSmPdiControlOffset);
    if (((pdi & kSmPdiRepeatAck) != 0) == wanted) {
      return;
    }
    if (monotonic_now_ns() >= deadline_ns) {
      throw Error(fmt::format("{}: mailbox repeat request not acknowledged within {} ms",
                              slave_label(slave_), settings_.receive_timeout_ns / 1'000'000));
    }
    sleep_for_ns(settings_.poll_interval_ns);
  }
}

std::span<const std::uint8_t> MailboxClient::receive() {
  const std::int64_t deadline = monotonic_now_ns() + settings_.receive_timeout_ns;
  while (true) {
    const auto status = link_.read_register<std::uint8_t>(slave_, sm_register(1) + kSmStatusOffset);
    if ((status & kSmStatusMailboxFull) != 0) {
      std::fill(incoming_.begin(), incoming_.end(), std::uint8_t{0});
      const CarryResult read = link_.try_transact(
          Command::fprd, datagram_address(slave_.station, sm1_.start), incoming_);
      if (read.status == CarryStatus::link_down) {
        throw Error(fmt::format("link down on {} (mailbox of {})", link_.interface_name(),
                                slave_label(slave_)));
      }
      if (read.status == CarryStatus::no_reply) {
        // The ESC freed the mailbox when its last byte was read: ask for the
        // message again.
        repeat_request(deadline);
        continue;
      }
      if (read.working_counter == 1) {
        MailboxHeader header;
        std::span<const std::uint8_t> payload;
        if (decode_mailbox(incoming_, header, payload) == MailboxError::none &&
            header.type == MailboxType::error) {
          const std::uint16_t detail = payload.size() >= 4 ? load_le16(payload.data() + 2) : 0;
          throw Error(fmt::format("{}: the slave answered with a mailbox error, detail {}",
                                  slave_label(slave_), hex(detail, 4)));
        }
        if (!keep_if_emergency(incoming_)) {
          return incoming_;
        }
        continue;
      }
    }
    if (monotonic_now_ns() >= deadline) {
      throw Error(fmt::format("{}: no mailbox reply within {} ms", slave_label(slave_),
                              settings_.receive_timeout_ns / 1'000'000));
    }
    sleep_for_ns(settings_.poll_interval_ns);
  }
}

}  // namespace gearshift::ethercat::master
