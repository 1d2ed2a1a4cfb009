// The transport on a real network interface: a Linux packet socket
// (AF_PACKET, SOCK_RAW) bound to one interface and to EtherType 0x88A4, so
// it receives EtherCAT frames only and never its own outgoing ones (packet(7);
// checked on a veth pair). The master and the simulated slaves both use it;
// each side keeps only the frames meant for it, told apart by the bit every
// ESC sets in the source address (see frame.hpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

#include "gearshift/ethercat/transport.hpp"

namespace gearshift::ethercat {

// Opening a transport failed; the message is one line naming the interface
// and the cause ("no network interface 'ecm9'", the missing capability).
class TransportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class RawSocketTransport final : public Transport {
 public:
  // Which frames receive() returns: the master keeps the frames that went
  // through an ESC (source processed bit set), the simulated slaves keep the
  // ones that did not (the master's requests).
  enum class Role : std::uint8_t { master, slaves };

  // Opens and binds the socket (not real-time). Throws TransportError for an
  // unknown interface, a missing CAP_NET_RAW, or any other socket failure.
  // The interface is used as it is: nothing is brought up or reconfigured.
  //
  // qdisc_bypass sets PACKET_QDISC_BYPASS: sent frames skip the kernel's
  // queueing layer, a little less latency on a real NIC's queue, at the cost
  // of a frame dropped instead of queued when the NIC's transmit ring is
  // full. Off by default: veth has no queue, so it changes nothing there,
  // and on a real NIC a lost frame costs a cycle while the queue is empty in
  // a healthy cycle anyway.
  explicit RawSocketTransport(std::string_view interface_name, Role role = Role::master,
                              bool qdisc_bypass = false);
  ~RawSocketTransport() override;
  RawSocketTransport(const RawSocketTransport&) = delete;
  RawSocketTransport& operator=(const RawSocketTransport&) = delete;

  // One send() system call; link_down when the interface is down (ENETDOWN,
  // ENXIO), error for anything else (e.g. a full transmit queue).
  TransportStatus send(std::span<const std::uint8_t> frame) noexcept override;

  // Reads frames until one for this side arrives, waiting with ppoll() for
  // at most the time left to `deadline_ns` (monotonic). Frames that are not
  // EtherCAT datagram frames, that came from this side (processed bit wrong
  // for the role), or that do not fit `buffer` are dropped and counted.
  // When nothing came, the interface's flags are read once (SIOCGIFFLAGS):
  // link_down if it is down or has no carrier, timeout otherwise. Allocates
  // nothing. The wait may end later than the deadline only by the kernel's
  // timer slack (50 us by default, 0 for SCHED_FIFO threads).
  ReceiveResult receive(std::span<std::uint8_t> buffer, std::int64_t deadline_ns) noexcept override;

  // Frames received and dropped because they were not for this side.
  std::size_t frames_dropped_foreign() const noexcept { return frames_dropped_foreign_; }
  const std::string& interface_name() const noexcept { return interface_name_; }
  int interface_index() const noexcept { return interface_index_; }
  Role role() const noexcept { return role_; }

 private:
  // IFF_UP and IFF_RUNNING (carrier) of the interface.
  bool link_is_up() noexcept;
  bool is_for_this_side(std::span<const std::uint8_t> frame) const noexcept;

  std::string interface_name_;
  int interface_index_ = 0;
  Role role_;
  int fd_ = -1;
  std::size_t frames_dropped_foreign_ = 0;
};

}  // namespace gearshift::ethercat
