#include "gearshift/ethercat_master/link.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "gearshift/ethercat_master/reply_matching.hpp"

namespace gearshift::ethercat::master {

namespace {

// A transaction never waits for more frames than this within one attempt,
// whatever arrives (a flood of stray frames cannot hold it past its deadline
// either: every receive has the attempt's deadline).
constexpr int kMaxFramesPerAttempt = 64;

}  // namespace

std::string describe_datagram(Command command, std::uint32_t address) {
  const auto adp = static_cast<std::uint16_t>(address);
  const auto ado = static_cast<std::uint16_t>(address >> 16);
  switch (command_addressing(command)) {
    case Addressing::logical:
      return fmt::format("{} {}", command_name(command), hex(address, 8));
    case Addressing::configured:
      return fmt::format("{} {} of station {}", command_name(command), hex(ado, 4), hex(adp, 4));
    case Addressing::auto_increment:
      return fmt::format("{} {} of position {}", command_name(command), hex(ado, 4),
                         static_cast<std::uint16_t>(0U - adp));
    case Addressing::broadcast:
    case Addressing::none:
      break;
  }
  return fmt::format("{} {}", command_name(command), hex(ado, 4));
}

Link::Link(Transport& transport, std::string interface_name, LinkSettings settings)
    : transport_(transport), interface_name_(std::move(interface_name)), settings_(settings) {
  settings_.attempts = std::max(settings_.attempts, 1);
}

CarryResult Link::carry_direct(Command command, std::uint32_t address, std::span<std::uint8_t> data,
                               std::int64_t deadline_ns) {
  const std::uint8_t index = next_index_;
  next_index_ = static_cast<std::uint8_t>((next_index_ + 1) % kLinkIndexCount);
  FrameBuilder builder(tx_);
  const auto length = static_cast<std::uint16_t>(data.size());
  const std::span<std::uint8_t> out = builder.append_logical(command, index, address, length);
  std::copy(data.begin(), data.end(), out.begin());
  const std::span<const std::uint8_t> frame = builder.finish();
  DatagramList sent;
  parse_frame(std::span<std::uint8_t>(tx_.data(), frame.size()), sent);

  const TransportStatus status = transport_.send(frame);
  ++counters_.frames_sent;
  if (status == TransportStatus::link_down) {
    return {CarryStatus::link_down, 0};
  }
  if (status != TransportStatus::ok) {
    return {CarryStatus::no_reply, 0};
  }
  DatagramList reply;
  for (int i = 0; i < kMaxFramesPerAttempt; ++i) {
    const ReceiveResult received = transport_.receive(rx_, deadline_ns);
    if (received.status == TransportStatus::link_down) {
      return {CarryStatus::link_down, 0};
    }
    if (received.status != TransportStatus::ok) {
      break;
    }
    switch (classify_reply(std::span<std::uint8_t>(rx_.data(), received.size), reply, sent,
                           IndexRange{0, kLinkIndexCount})) {
      case ReplyKind::match: {
        const std::span<const std::uint8_t> in = reply[0].data();
        std::copy(in.begin(), in.end(), data.begin());
        ++counters_.replies;
        return {CarryStatus::replied, reply[0].working_counter()};
      }
      case ReplyKind::late:
        ++counters_.late;
        break;
      case ReplyKind::foreign:
        ++counters_.foreign;
        break;
    }
  }
  ++counters_.timeouts;
  return {CarryStatus::no_reply, 0};
}

CarryResult Link::try_transact(Command command, std::uint32_t address,
                               std::span<std::uint8_t> data) {
  if (data.size() > kMaxDatagramDataBytes) {
    throw Error(fmt::format("{}: {} bytes do not fit one datagram (at most {})",
                            describe_datagram(command, address), data.size(),
                            kMaxDatagramDataBytes));
  }
  const std::int64_t deadline = monotonic_now_ns() + settings_.reply_timeout_ns;
  return carrier_ != nullptr ? carrier_->carry(command, address, data, deadline)
                             : carry_direct(command, address, data, deadline);
}

std::uint16_t Link::transact(Command command, std::uint32_t address, std::span<std::uint8_t> data) {
  if (data.size() > scratch_.size()) {
    throw Error(fmt::format("{}: {} bytes do not fit one datagram (at most {})",
                            describe_datagram(command, address), data.size(),
                            kMaxDatagramDataBytes));
  }
  // Every attempt sends the original data: a lost reply leaves `data` as is,
  // but a reply of a read overwrites it, and a retried write must not send
  // what an earlier attempt's reply brought back.
  std::copy(data.begin(), data.end(), scratch_.begin());
  const std::span<std::uint8_t> work(scratch_.data(), data.size());
  bool link_down = false;
  for (int attempt = 0; attempt < settings_.attempts; ++attempt) {
    const std::int64_t deadline = monotonic_now_ns() + settings_.reply_timeout_ns;
    std::copy(data.begin(), data.end(), work.begin());
    const CarryResult result = carrier_ != nullptr
                                   ? carrier_->carry(command, address, work, deadline)
                                   : carry_direct(command, address, work, deadline);
    if (result.status == CarryStatus::replied) {
      std::copy(work.begin(), work.end(), data.begin());
      return result.working_counter;
    }
    link_down = result.status == CarryStatus::link_down;
    if (link_down) {
      break;
    }
  }
  if (link_down) {
    throw Error(
        fmt::format("link down on {} ({})", interface_name_, describe_datagram(command, address)));
  }
  throw Error(fmt::format("no reply to {} on {} after {} attempts of {} ms",
                          describe_datagram(command, address), interface_name_, settings_.attempts,
                          settings_.reply_timeout_ns / 1'000'000.0));
}

void Link::check_single(const SlaveAddress& slave, Command command, std::uint16_t reg,
                        std::uint16_t working_counter) const {
  if (working_counter != 1) {
    throw Error(fmt::format("{}: {} of register {} answered with working counter {} (expected 1)",
                            slave_label(slave), command_name(command), hex(reg, 4),
                            working_counter));
  }
}

void Link::read_bytes(const SlaveAddress& slave, std::uint16_t reg, std::span<std::uint8_t> out) {
  std::fill(out.begin(), out.end(), std::uint8_t{0});
  check_single(slave, Command::fprd, reg,
               transact(Command::fprd, datagram_address(slave.station, reg), out));
}

void Link::write_bytes(const SlaveAddress& slave, std::uint16_t reg,
                       std::span<const std::uint8_t> bytes) {
  std::array<std::uint8_t, kMaxDatagramDataBytes> copy{};
  if (bytes.size() > copy.size()) {
    throw Error(
        fmt::format("{}: {} bytes do not fit one datagram", slave_label(slave), bytes.size()));
  }
  std::copy(bytes.begin(), bytes.end(), copy.begin());
  check_single(slave, Command::fpwr, reg,
               transact(Command::fpwr, datagram_address(slave.station, reg),
                        std::span<std::uint8_t>(copy.data(), bytes.size())));
}

}  // namespace gearshift::ethercat::master
