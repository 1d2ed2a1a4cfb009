#include "gearshift/ethercat/raw_socket_transport.hpp"

#include <cerrno>
#include <cstring>
#include <ctime>
#include <system_error>

#include <arpa/inet.h>
#include <linux/if_packet.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include "gearshift/ethercat/frame.hpp"
#include "gearshift/ethercat/wire.hpp"

namespace gearshift::ethercat {
namespace {

std::string errno_text(int error) { return std::generic_category().message(error); }

bool is_link_error(int error) noexcept { return error == ENETDOWN || error == ENXIO; }

}  // namespace

RawSocketTransport::RawSocketTransport(std::string_view interface_name, Role role,
                                       bool qdisc_bypass)
    : interface_name_(interface_name), role_(role) {
  const std::string unknown = "no network interface '" + interface_name_ + "'";
  // Interface names are at most IFNAMSIZ - 1 bytes and hold no NUL.
  if (interface_name_.empty() || interface_name_.size() >= IFNAMSIZ ||
      interface_name_.find('\0') != std::string::npos) {
    throw TransportError(unknown);
  }
  interface_index_ = static_cast<int>(::if_nametoindex(interface_name_.c_str()));
  if (interface_index_ == 0) {
    throw TransportError(unknown);
  }
  // Protocol 0 receives nothing until bind() names the EtherType and the
  // interface, so no frame of another interface is queued in between.
  fd_ = ::socket(AF_PACKET, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) {
    const int error = errno;
    if (error == EPERM || error == EACCES) {
      throw TransportError("opening a raw socket on " + interface_name_ +
                           " needs CAP_NET_RAW (run as root or `setcap cap_net_raw+ep`)");
    }
    throw TransportError("opening a raw socket on " + interface_name_ +
                         " failed: " + errno_text(error));
  }
  const auto fail = [&](const std::string& what) {
    const int error = errno;
    ::close(fd_);
    fd_ = -1;
    throw TransportError(what + " on " + interface_name_ + " failed: " + errno_text(error));
  };
  if (qdisc_bypass) {
    const int one = 1;
    if (::setsockopt(fd_, SOL_PACKET, PACKET_QDISC_BYPASS, &one, sizeof one) != 0) {
      fail("setting PACKET_QDISC_BYPASS");
    }
  }
  sockaddr_ll address{};
  address.sll_family = AF_PACKET;
  address.sll_protocol = htons(kEtherType);
  address.sll_ifindex = interface_index_;
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast): the sockets API
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    if (errno == ENODEV) {
      ::close(fd_);
      fd_ = -1;
      throw TransportError(unknown);
    }
    fail("binding the raw socket");
  }
}

RawSocketTransport::~RawSocketTransport() {
  if (fd_ >= 0) {
    ::close(fd_);
  }
}

TransportStatus RawSocketTransport::send(std::span<const std::uint8_t> frame) noexcept {
  // The socket never blocks; one retry covers a signal arriving mid-call.
  for (int attempt = 0; attempt < 2; ++attempt) {
    const ssize_t sent = ::send(fd_, frame.data(), frame.size(), 0);
    if (sent == static_cast<ssize_t>(frame.size())) {
      return TransportStatus::ok;
    }
    if (sent >= 0) {
      return TransportStatus::error;  // a packet socket sends all or nothing
    }
    if (is_link_error(errno)) {
      return TransportStatus::link_down;
    }
    if (errno != EINTR) {
      return TransportStatus::error;
    }
  }
  return TransportStatus::error;
}

bool RawSocketTransport::is_for_this_side(std::span<const std::uint8_t> frame) const noexcept {
  if (frame.size() < kEthernetHeaderBytes + kFrameHeaderBytes || frame[12] != (kEtherType >> 8) ||
      frame[13] != (kEtherType & 0xFF) ||
      (load_le16(frame.data() + kEthernetHeaderBytes) >> 12) != kFrameTypeDatagrams) {
    return false;
  }
  return frame_was_processed(frame) == (role_ == Role::master);
}

bool RawSocketTransport::link_is_up() noexcept {
  ifreq request{};
  std::memcpy(request.ifr_name, interface_name_.c_str(), interface_name_.size() + 1);
  if (::ioctl(fd_, SIOCGIFFLAGS, &request) != 0) {
    return false;  // the interface is gone
  }
  const unsigned flags = static_cast<unsigned short>(request.ifr_flags);
  return (flags & IFF_UP) != 0 && (flags & IFF_RUNNING) != 0;
}

ReceiveResult RawSocketTransport::receive(std::span<std::uint8_t> buffer,
                                          std::int64_t deadline_ns) noexcept {
  // Every round reads a frame or waits; the time is checked after every
  // dropped frame and before every wait, so a flood of foreign frames cannot
  // hold the caller past the deadline.
  while (true) {
    const ssize_t received = ::recv(fd_, buffer.data(), buffer.size(), MSG_TRUNC);
    if (received >= 0) {
      const auto size = static_cast<std::size_t>(received);
      if (size <= buffer.size() && is_for_this_side(buffer.first(size))) {
        return {TransportStatus::ok, size};
      }
      ++frames_dropped_foreign_;
      if (monotonic_now_ns() < deadline_ns) {
        continue;
      }
      return {link_is_up() ? TransportStatus::timeout : TransportStatus::link_down, 0};
    }
    const int error = errno;
    if (is_link_error(error)) {
      return {TransportStatus::link_down, 0};
    }
    if (error == EINTR) {
      continue;
    }
    if (error != EAGAIN && error != EWOULDBLOCK) {
      return {TransportStatus::error, 0};
    }
    const std::int64_t remaining_ns = deadline_ns - monotonic_now_ns();
    if (remaining_ns <= 0) {
      return {link_is_up() ? TransportStatus::timeout : TransportStatus::link_down, 0};
    }
    const timespec timeout{static_cast<std::time_t>(remaining_ns / kNsPerSecond),
                           static_cast<long>(remaining_ns % kNsPerSecond)};
    pollfd waiting{fd_, POLLIN, 0};
    if (::ppoll(&waiting, 1, &timeout, nullptr) < 0 && errno != EINTR) {
      return {TransportStatus::error, 0};
    }
  }
}

}  // namespace gearshift::ethercat
