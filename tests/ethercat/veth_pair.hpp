// The veth pair the EtherCAT tests make in a private network namespace.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <span>
#include <string>

#include "ethercat/shell_command.hpp"
#include "gearshift/ethercat/transport.hpp"

namespace gearshift::ethercat::test_support {

// The veth pair of the EtherCAT tests in a fresh network namespace: ecm0
// for the master, ecs0 for the simulated slaves, both up.
constexpr const char* kCreateVethPair =
    "ip link add ecm0 type veth peer name ecs0 && ip link set ecm0 up && ip link set ecs0 up";

// A new veth pair's carrier comes up asynchronously: receives until one
// ends in a timeout rather than link_down (at most 1 s), then waits until
// both ends have their queue discipline (at most 1 s more): the kernel
// attaches it just after the carrier shows, and until then a sent frame is
// dropped without an error (two CI runs lost the first frame that way).
// Returns the last receive's status.
inline TransportStatus wait_for_carrier(Transport& transport, std::span<std::uint8_t> buffer) {
  constexpr std::int64_t kWaitNs = 10'000'000;
  ReceiveResult result;
  for (int i = 0; i < 100 && result.status != TransportStatus::timeout; ++i) {
    result = transport.receive(buffer, monotonic_now_ns() + kWaitNs);
  }
  for (int i = 0; i < 100; ++i) {
    // `ip` shows "qdisc noop" until the queue discipline is attached.
    if (std::system("ip -o link show ecm0 | grep -q 'qdisc noop' || "
                    "ip -o link show ecs0 | grep -q 'qdisc noop'") != 0) {
      break;
    }
    transport.receive(buffer, monotonic_now_ns() + kWaitNs);
  }
  return result.status;
}

}  // namespace gearshift::ethercat::test_support
